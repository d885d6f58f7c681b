/* timeint: BDF coefficients and the wall's first-order BDF form (docs/formulation-structure.md "Time discretisation",
 * docs/formulation-structure.md "Time discretisation").
 *
 * BDFk derivative of a nodal quantity y at level n+1:
 *     ∂t y ≈ (a0 yⁿ⁺¹ + a1 yⁿ + a2 yⁿ⁻¹) / Δt,  BDF1: a = (1, −1, 0),  BDF2: a = (3/2, −2, 1/2).
 * The wall (and the membrane riding on its interface DoFs) uses the same formula on the displacement
 * and on the velocity (first-order form of ρ ∂tt d − div Σ = 0, paper eq. 7):
 *     vⁿ⁺¹ = (a0 dⁿ⁺¹ + a1 dⁿ + a2 dⁿ⁻¹)/Δt = c_v dⁿ⁺¹ + v_hist,
 *         c_v = a0/Δt,              v_hist = (a1 dⁿ + a2 dⁿ⁻¹)/Δt,
 *     aⁿ⁺¹ = (a0 vⁿ⁺¹ + a1 vⁿ + a2 vⁿ⁻¹)/Δt = c_a dⁿ⁺¹ + a_hist,
 *         c_a = a0²/Δt²,            a_hist = (a0 v_hist + a1 vⁿ + a2 vⁿ⁻¹)/Δt.
 * For BDF2 c_a = 9/(4Δt²): the factor of the wall mass in S = (9/(4Δt²))ρM + K (docs/architecture.md "Block system"), and
 * c_v = 3/(2Δt): the factor of the C2 block. After a converged step the new velocity is
 * vⁿ⁺¹ = c_v dⁿ⁺¹ + v_hist (timeint_velocity) and the history shifts (timeint_shift).
 * All array helpers act on plain nodal arrays of length n (any layout, entry by entry). */
#ifndef LAMINA_TIMEINT_H
#define LAMINA_TIMEINT_H

#include <stddef.h>

typedef struct {
  int order;   /* 1 (BDF1, backward Euler) or 2 (BDF2) */
  double dt;   /* time step Δt > 0 */
  double a[3]; /* a0, a1, a2 (a2 = 0 for BDF1) */
} timeint_bdf;

/* Fill b for BDF order 1 or 2 and step dt. UTIL_ERR_INPUT if order is not 1/2 or dt <= 0 (not finite). */
__attribute__((warn_unused_result)) int timeint_bdf_init(int order, double dt, timeint_bdf *b);
/* Variable-step BDF2 for a step dt after a step dt_prev (levels t^{n+1} - t^n = dt, t^n - t^{n-1} =
 * dt_prev), omega = dt / dt_prev: the derivative of the quadratic through the three levels at t^{n+1},
 *     a0 = (1 + 2 omega)/(1 + omega),  a1 = -(1 + omega),  a2 = omega^2/(1 + omega)
 * (exact for quadratics: second order; omega = 1 gives 3/2, -2, 1/2; zero-stable for omega < 1 + sqrt 2).
 * UTIL_ERR_INPUT if dt or dt_prev is not positive and finite or omega > 1 + sqrt 2. */
__attribute__((warn_unused_result)) int timeint_bdf_init_variable(double dt, double dt_prev, timeint_bdf *b);

/* c_v = a0/Δt (velocity per unit new displacement) and c_a = a0²/Δt² (acceleration per unit new
 * displacement; 9/(4Δt²) for BDF2). */
double timeint_velocity_coeff(const timeint_bdf *b);
double timeint_accel_coeff(const timeint_bdf *b);

/* v_hist[i] = (a1 d_n[i] + a2 d_nm1[i]) / Δt. d_nm1 may be NULL for BDF1. */
void timeint_velocity_history(const timeint_bdf *b, size_t n, const double *d_n, const double *d_nm1,
                              double *v_hist);
/* a_hist[i] = (a0 v_hist[i] + a1 v_n[i] + a2 v_nm1[i]) / Δt with v_hist from d_n, d_nm1 as above.
 * d_nm1, v_nm1 may be NULL for BDF1. */
void timeint_accel_history(const timeint_bdf *b, size_t n, const double *d_n, const double *d_nm1,
                           const double *v_n, const double *v_nm1, double *a_hist);
/* v_new[i] = c_v d_new[i] + (a1 d_n[i] + a2 d_nm1[i]) / Δt  (the velocity of the converged step). */
void timeint_velocity(const timeint_bdf *b, size_t n, const double *d_new, const double *d_n,
                      const double *d_nm1, double *v_new);
/* Shift the history after a step: y_nm1 <- y_n, y_n <- y_new (y_nm1 may be NULL). */
void timeint_shift(size_t n, const double *y_new, double *y_n, double *y_nm1);

#endif
