/* zerod: the 0D outlet kinds and their exact BDF elimination (zerod.h; docs/formulation-fluid.md "0D outlets"). */
#define _POSIX_C_SOURCE 200809L
#include "zerod.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/util.h"

/* ---- the kinds: (Z1) of zerod.h ------------------------------------------------------------------- */
static void zd_clear(int m, double r, double s, fsi_zerod_system *o) {
  memset(o, 0, sizeof *o);
  o->m = m, o->r = r, o->s = s;
}

/* resistance: P = R Q + Pd */
static void zd_resistance(const fsi_zerod_params *p, double w, fsi_zerod_system *o) {
  (void)w;
  zd_clear(0, p->r, p->pd, o);
}

/* rcr: C dPc/dt = Q - (Pc - Pd)/Rd, P = Pc + Rp Q */
static void zd_rcr(const fsi_zerod_params *p, double w, fsi_zerod_system *o) {
  (void)w;
  zd_clear(1, p->rp, 0.0, o);
  o->M[0][0] = p->c, o->A[0][0] = -1.0 / p->rd, o->e[0] = 1.0, o->f[0] = p->pd / p->rd, o->c[0] = 1.0;
}
static void zd_rcr_p0(const fsi_zerod_params *p, double w, double *x) {
  (void)w;
  x[0] = p->p0;
}
static double zd_rcr_diss(const fsi_zerod_params *p, double w, const double *x, double Q) {
  (void)w;
  return p->rp * Q * Q + (x[0] - p->pd) * (x[0] - p->pd) / p->rd;
}

/* coronary (Kim et al. 2010), x1 = P1, x2 = P2 - Pim, w = Pim(t):
 *   Ca  dx1/dt = Q - (x1 - x2 - w)/Ram
 *   Cim dx2/dt = (x1 - x2 - w)/Ram - (x2 + w - Pv)/Rv,    P = x1 + Ra Q */
static void zd_coronary(const fsi_zerod_params *p, double w, fsi_zerod_system *o) {
  zd_clear(2, p->ra, 0.0, o);
  const double gm = 1.0 / p->ram, gv = 1.0 / p->rv;
  o->M[0][0] = p->ca, o->M[1][1] = p->cim;
  o->A[0][0] = -gm, o->A[0][1] = gm;
  o->A[1][0] = gm, o->A[1][1] = -gm - gv;
  o->e[0] = 1.0;
  o->f[0] = gm * w, o->f[1] = -gm * w - gv * (w - p->pv);
  o->c[0] = 1.0;
}
static void zd_coronary_p0(const fsi_zerod_params *p, double w, double *x) { x[0] = p->p0, x[1] = p->p0 - w; }
static double zd_coronary_diss(const fsi_zerod_params *p, double w, const double *x, double Q) {
  double dm = x[0] - x[1] - w, dv = x[1] + w - p->pv;
  return p->ra * Q * Q + dm * dm / p->ram + dv * dv / p->rv;
}

static double zd_resistance_diss(const fsi_zerod_params *p, double w, const double *x, double Q) {
  (void)w, (void)x;
  return p->r * Q * Q;
}

static const fsi_zerod_kind ZD_KINDS[] = {
    {"resistance", CONFIG_COND_RESISTANCE, 0, {NULL, NULL}, CONFIG_BOUNDARY_R | CONFIG_BOUNDARY_PD, CONFIG_BOUNDARY_R, 0,
     zd_resistance, NULL, zd_resistance_diss},
    {"rcr", CONFIG_COND_RCR, 1, {"Pc", NULL},
     CONFIG_BOUNDARY_RP | CONFIG_BOUNDARY_C | CONFIG_BOUNDARY_RD | CONFIG_BOUNDARY_PD | CONFIG_BOUNDARY_P0,
     CONFIG_BOUNDARY_C | CONFIG_BOUNDARY_RD, 0, zd_rcr, zd_rcr_p0, zd_rcr_diss},
    {"coronary", CONFIG_COND_CORONARY, 2, {"P1", "P2mPim"},
     CONFIG_BOUNDARY_RA | CONFIG_BOUNDARY_RAM | CONFIG_BOUNDARY_RV | CONFIG_BOUNDARY_CA | CONFIG_BOUNDARY_CIM |
         CONFIG_BOUNDARY_PV | CONFIG_BOUNDARY_P0,
     CONFIG_BOUNDARY_RAM | CONFIG_BOUNDARY_RV | CONFIG_BOUNDARY_CA | CONFIG_BOUNDARY_CIM, 1, zd_coronary, zd_coronary_p0,
     zd_coronary_diss},
};
#define ZD_NKINDS ((int)(sizeof ZD_KINDS / sizeof ZD_KINDS[0]))

const fsi_zerod_kind *fsi_zerod_kind_of_condition(int condition) {
  for (int i = 0; i < ZD_NKINDS; i++)
    if (ZD_KINDS[i].condition == condition) return &ZD_KINDS[i];
  return NULL;
}

const fsi_zerod_kind *fsi_zerod_kind_find(const char *name) {
  for (int i = 0; i < ZD_NKINDS; i++)
    if (!strcmp(ZD_KINDS[i].name, name)) return &ZD_KINDS[i];
  return NULL;
}

/* ---- parameters ------------------------------------------------------------------------------------ */
static const struct {
  uint64_t bit;
  const char *key;
  size_t off;
} ZD_KEYS[] = {
    {CONFIG_BOUNDARY_R, "r", offsetof(fsi_zerod_params, r)},       {CONFIG_BOUNDARY_PD, "pd", offsetof(fsi_zerod_params, pd)},
    {CONFIG_BOUNDARY_RP, "rp", offsetof(fsi_zerod_params, rp)},    {CONFIG_BOUNDARY_C, "c", offsetof(fsi_zerod_params, c)},
    {CONFIG_BOUNDARY_RD, "rd", offsetof(fsi_zerod_params, rd)},    {CONFIG_BOUNDARY_P0, "p0", offsetof(fsi_zerod_params, p0)},
    {CONFIG_BOUNDARY_RA, "ra", offsetof(fsi_zerod_params, ra)},    {CONFIG_BOUNDARY_RAM, "ram", offsetof(fsi_zerod_params, ram)},
    {CONFIG_BOUNDARY_RV, "rv", offsetof(fsi_zerod_params, rv)},    {CONFIG_BOUNDARY_CA, "ca", offsetof(fsi_zerod_params, ca)},
    {CONFIG_BOUNDARY_CIM, "cim", offsetof(fsi_zerod_params, cim)}, {CONFIG_BOUNDARY_PV, "pv", offsetof(fsi_zerod_params, pv)},
};
#define ZD_NKEYS ((int)(sizeof ZD_KEYS / sizeof ZD_KEYS[0]))
static double zd_get(const fsi_zerod_params *p, int i) { return *(const double *)((const char *)p + ZD_KEYS[i].off); }

void fsi_zerod_params_from_section(const config_boundary *s, fsi_zerod_params *p) {
  const double v[ZD_NKEYS] = {s->r, s->pd, s->rp, s->c, s->rd, s->p0, s->ra, s->ram, s->rv, s->ca, s->cim, s->pv};
  for (int i = 0; i < ZD_NKEYS; i++) {
    if (!(s->set & ZD_KEYS[i].bit)) continue;
    *(double *)((char *)p + ZD_KEYS[i].off) = v[i];
    p->given |= ZD_KEYS[i].bit;
  }
}

static void zd_key_list(uint64_t mask, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < ZD_NKEYS && len < n; i++)
    if (mask & ZD_KEYS[i].bit) len += (size_t)snprintf(buf + len, n - len, "%s%s", len ? ", " : "", ZD_KEYS[i].key);
}

int fsi_zerod_params_check(const fsi_zerod_kind *k, const char *group, const char *where, const fsi_zerod_params *p) {
  char need[128];
  zd_key_list(k->required, need, sizeof need);
  for (int i = 0; i < ZD_NKEYS; i++) {
    if (!(k->required & ZD_KEYS[i].bit)) continue;
    if (!(p->given & ZD_KEYS[i].bit))
      return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] %s: condition = %s needs %s; allowed: %s > 0 in [boundary %s] "
                        "(required: %s; docs/registry.md \"0D outlets\")", group, where, k->name, ZD_KEYS[i].key,
                        ZD_KEYS[i].key, group, need);
    if (!(zd_get(p, i) > 0) || !isfinite(zd_get(p, i)))
      return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] %s: %s = %g; allowed: a finite value > 0 for condition = %s",
                        group, where, ZD_KEYS[i].key, zd_get(p, i), k->name);
  }
  return UTIL_OK;
}

void fsi_zerod_params_describe(const fsi_zerod_kind *k, const fsi_zerod_params *p, char *buf, size_t n) {
  size_t len = (size_t)snprintf(buf, n, "%s", k->name);
  for (int i = 0; i < ZD_NKEYS && len < n; i++)
    if ((k->keys & ZD_KEYS[i].bit) && ZD_KEYS[i].bit != CONFIG_BOUNDARY_P0)
      len += (size_t)snprintf(buf + len, n - len, " %s %g", ZD_KEYS[i].key, zd_get(p, i));
  if (len < n && (k->keys & CONFIG_BOUNDARY_P0)) {
    if (p->given & CONFIG_BOUNDARY_P0) snprintf(buf + len, n - len, " p0 %g", p->p0);
    else snprintf(buf + len, n - len, " (p0 from the initial flow)");
  }
}

/* ---- the step (Z2) --------------------------------------------------------------------------------- */
/* Solve the m x m system K y = b (m <= 2; K is non-singular: a0 M/dt - A has a positive diagonal and is
 * diagonally dominant for every kind). */
static void zd_solve(int m, double K[2][2], const double *b, double *y) {
  if (m == 1) y[0] = b[0] / K[0][0];
  if (m != 2) return;
  double det = K[0][0] * K[1][1] - K[0][1] * K[1][0];
  y[0] = (K[1][1] * b[0] - K[0][1] * b[1]) / det;
  y[1] = (K[0][0] * b[1] - K[1][0] * b[0]) / det;
}

/* K = a0 M/dt - A and g = f - M h/dt, h = a1 x_n + a2 x_nm1. */
static void zd_step_system(const fsi_zerod_system *z, const timeint_bdf *b, const double *x_n, const double *x_nm1,
                           double K[2][2], double *g) {
  double h[FSI_ZEROD_MAX_STATE] = {0, 0};
  for (int i = 0; i < z->m; i++) h[i] = b->a[1] * x_n[i] + (b->order > 1 && x_nm1 ? b->a[2] * x_nm1[i] : 0.0);
  for (int i = 0; i < z->m; i++) {
    g[i] = z->f[i];
    for (int j = 0; j < z->m; j++) {
      K[i][j] = b->a[0] * z->M[i][j] / b->dt - z->A[i][j];
      g[i] -= z->M[i][j] * h[j] / b->dt;
    }
  }
}

static double zd_dot(int m, const double *a, const double *b) {
  double s = 0;
  for (int i = 0; i < m; i++) s += a[i] * b[i];
  return s;
}

void fsi_zerod_step(const fsi_zerod_kind *k, const fsi_zerod_params *p, const timeint_bdf *b, double w,
                    const double *x_n, const double *x_nm1, double *alpha, double *beta) {
  fsi_zerod_system z;
  k->system(p, w, &z);
  double K[2][2], g[2], ye[2] = {0, 0}, yg[2] = {0, 0};
  zd_step_system(&z, b, x_n, x_nm1, K, g);
  zd_solve(z.m, K, z.e, ye);
  zd_solve(z.m, K, g, yg);
  *alpha = z.r + zd_dot(z.m, z.c, ye);
  *beta = z.s + zd_dot(z.m, z.c, yg);
}

void fsi_zerod_advance(const fsi_zerod_kind *k, const fsi_zerod_params *p, const timeint_bdf *b, double w,
                       const double *x_n, const double *x_nm1, double Q, double *x_new) {
  fsi_zerod_system z;
  k->system(p, w, &z);
  double K[2][2], g[2], rhs[2];
  zd_step_system(&z, b, x_n, x_nm1, K, g);
  for (int i = 0; i < z.m; i++) rhs[i] = z.e[i] * Q + g[i];
  zd_solve(z.m, K, rhs, x_new);
}

void fsi_zerod_initial(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, double Q0, double *x) {
  if (k->nstate == 0) return;
  if ((p->given & CONFIG_BOUNDARY_P0) && k->from_p0) {
    k->from_p0(p, w, x);
    return;
  }
  fsi_zerod_system z;
  k->system(p, w, &z);
  double K[2][2], rhs[2];
  for (int i = 0; i < z.m; i++) {
    rhs[i] = z.e[i] * Q0 + z.f[i];
    for (int j = 0; j < z.m; j++) K[i][j] = -z.A[i][j];
  }
  zd_solve(z.m, K, rhs, x);
}

double fsi_zerod_pressure(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, const double *x, double Q) {
  fsi_zerod_system z;
  k->system(p, w, &z);
  return zd_dot(z.m, z.c, x) + z.r * Q + z.s;
}

double fsi_zerod_stored(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, const double *x) {
  fsi_zerod_system z;
  k->system(p, w, &z);
  double e = 0;
  for (int i = 0; i < z.m; i++)
    for (int j = 0; j < z.m; j++) e += 0.5 * x[i] * z.M[i][j] * x[j];
  return e;
}

double fsi_zerod_dissipation(const fsi_zerod_kind *k, const fsi_zerod_params *p, double w, const double *x, double Q) {
  return k->dissipation(p, w, x, Q);
}
