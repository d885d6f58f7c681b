/* zerod: lumped-parameter (0D) outlet models coupled implicitly to the fluid (docs/formulation-fluid.md
 * "0D outlets", keys in docs/registry.md "0D outlets").
 *
 * Every kind is a linear ODE system in its state x (m <= 2 capacitor pressures) driven by the outlet's flow
 * rate Q = int_Gamma u.n (outward normal: Q > 0 leaves the fluid domain), with the outlet pressure P:
 *     M dx/dt = A x + e Q + f(t),        P = c.x + r Q + s(t)                                 (Z1)
 *   resistance  m = 0:  P = R Q + Pd
 *   rcr         m = 1:  x = Pc (the capacitor):  C dPc/dt = Q - (Pc - Pd)/Rd,  P = Pc + Rp Q
 *   coronary    m = 2 (Kim et al. 2010; P -Ra- node 1 (Ca to ground) -Ram- node 2 (Cim to Pim(t)) -Rv- Pv):
 *               x1 = P1, x2 = P2 - Pim:  Ca dx1/dt  = Q - (x1 - x2 - Pim)/Ram,
 *                                        Cim dx2/dt = (x1 - x2 - Pim)/Ram - (x2 + Pim - Pv)/Rv,  P = x1 + Ra Q
 * BDF in time with the fluid's coefficients, dx/dt ~ (a0 x^{n+1} + h)/dt, h = a1 x^n + a2 x^{n-1}, eliminates
 * x^{n+1} exactly: K x^{n+1} = e Q + g with K = a0 M/dt - A, g = f(t^{n+1}) - M h/dt, so the outlet pressure is
 * affine in the flow of the same step,
 *     P^{n+1} = alpha Q^{n+1} + beta,   alpha = r + c.K^{-1} e,   beta = s + c.K^{-1} g          (Z2)
 * (alpha > 0 for every kind: the outlet dissipates). The Newton Jacobian of the traction -P n on the section
 * is then the rank-one term alpha v v^T with v = int_Gamma phi n (fsi/outlets.h).
 *
 * Kinds are data: one table row each (name, condition, state count, keys, system builder). */
#ifndef LAMINA_FSI_ZEROD_H
#define LAMINA_FSI_ZEROD_H

#include <stdint.h>

#include "io/config.h"
#include "timeint.h"

#define FSI_ZEROD_MAX_STATE 2

/* The parameters of one outlet (config_boundary's 0D keys) and which were given (CONFIG_BOUNDARY_* bits). */
typedef struct fsi_zerod_params {
  double r, pd, rp, c, rd, p0, ra, ram, rv, ca, cim, pv;
  uint64_t given;
} fsi_zerod_params;

/* The linear system (Z1) of one kind at time t (the coronary's f and s depend on Pim(t)). */
typedef struct fsi_zerod_system {
  int m;
  double M[FSI_ZEROD_MAX_STATE][FSI_ZEROD_MAX_STATE], A[FSI_ZEROD_MAX_STATE][FSI_ZEROD_MAX_STATE];
  double e[FSI_ZEROD_MAX_STATE], f[FSI_ZEROD_MAX_STATE], c[FSI_ZEROD_MAX_STATE];
  double r, s;
} fsi_zerod_system;

typedef struct fsi_zerod_kind {
  const char *name;        /* the condition's name in the data file */
  int condition;           /* CONFIG_COND_* */
  int nstate;              /* m */
  const char *state[FSI_ZEROD_MAX_STATE]; /* names of the states (steps.csv columns STATE_NAME) */
  uint64_t keys;           /* CONFIG_BOUNDARY_* bits of its parameters */
  uint64_t required;       /* of those, the ones that must be given and > 0 */
  int uses_waveform;       /* 1: the boundary's waveform is a driving pressure (coronary: Pim(t)) */
  /* (Z1) at driving pressure w (Pim(t) for the coronary, unused otherwise) */
  void (*system)(const fsi_zerod_params *p, double w, fsi_zerod_system *out);
  /* x from a given initial pressure p0 (rcr: Pc = p0; coronary: P1 = P2 = p0) */
  void (*from_p0)(const fsi_zerod_params *p, double w, double *x);
  /* the resistors' dissipation rate at state x and flow Q */
  double (*dissipation)(const fsi_zerod_params *p, double w, const double *x, double Q);
} fsi_zerod_kind;

/* The kind of a condition, NULL if it is not a 0D outlet; by name, NULL if unknown. */
const fsi_zerod_kind *fsi_zerod_kind_of_condition(int condition);
const fsi_zerod_kind *fsi_zerod_kind_find(const char *name);
/* The section's 0D values and their given bits. */
void fsi_zerod_params_from_section(const config_boundary *s, fsi_zerod_params *p);
/* Required keys given and > 0 (UTIL_ERR_INPUT naming the face group, where, the key and what is allowed). */
int fsi_zerod_params_check(const fsi_zerod_kind *k, const char *group, const char *where, const fsi_zerod_params *p)
    __attribute__((warn_unused_result));
/* "rcr Rp 100 C 1e-4 Rd 1000 Pd 0 (P0: from flow)" */
void fsi_zerod_params_describe(const fsi_zerod_kind *k, const fsi_zerod_params *p, char *buf, size_t n);

/* (Z2): alpha and beta of the step with BDF coefficients b, driving pressure w at t^{n+1}, history x_n,
 * x_nm1 (m values each; x_nm1 unused for BDF1). */
void fsi_zerod_step(const fsi_zerod_kind *k, const fsi_zerod_params *p, const timeint_bdf *b, double w,
                    const double *x_n, const double *x_nm1, double *alpha, double *beta);
/* x^{n+1} = K^{-1} (e Q + g) for the converged flow Q of the step. */
void fsi_zerod_advance(const fsi_zerod_kind *k, const fsi_zerod_params *p, const timeint_bdf *b, double w,
                       const double *x_n, const double *x_nm1, double Q, double *x_new);
/* The initial state: from p0 when given, else the steady state -A x = e Q0 + f for the initial flow Q0. */
void fsi_zerod_initial(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, double Q0, double *x);
/* The outlet pressure P = c.x + r Q + s of a state and flow. */
double fsi_zerod_pressure(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, const double *x, double Q);
/* Energy of the state: stored 1/2 x^T M x [erg]; and the dissipation rate [erg/s] of the resistors at state x
 * and flow Q (docs/formulation-fluid.md "0D outlets": with pd = pv = Pim = 0, P Q = d/dt stored + dissipation). */
double fsi_zerod_stored(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, const double *x);
double fsi_zerod_dissipation(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, const double *x, double Q);

#endif
