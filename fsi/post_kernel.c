/* fsi post kernels: symmetric 3x3 eigen-solver, strain at a P2 tet, wall shear stress on a fluid face,
 * the TAWSS/OSI cycle accumulator (fsi/post_kernel.h; docs/output.md "Derived fields"). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fe/fe.h"
#include "fluid.h"
#include "post_kernel.h"
#include "util/util.h"

/* ---- kernels ------------------------------------------------------------------------------------- */
/* One Jacobi rotation zeroing a[p][r] (Numerical Recipes' convention): a <- J^T a J, v <- v J with
 * J_pp = J_rr = c, J_pr = s, J_rp = -s, t = tan of the rotation angle, the smaller root of
 * t^2 + 2 theta t - 1 = 0, theta = (a_rr - a_pp) / (2 a_pr). */
static void jacobi_rotate(double a[3][3], double v[3][3], int p, int r) {
  double theta = (a[r][r] - a[p][p]) / (2 * a[p][r]);
  double t = fabs(theta) > 1e150 ? 0.5 / theta : (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
  double c = 1 / sqrt(t * t + 1), s = t * c;
  double J[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, tmp[3][3];
  J[p][p] = c, J[r][r] = c, J[p][r] = s, J[r][p] = -s;
  fe_mat3_tmul(J, a, tmp); /* J^T a */
  fe_mat3_mul(tmp, J, a);
  a[p][r] = a[r][p] = 0;   /* exact by construction; keeps the sweep monotone */
  for (int i = 0; i < 3; i++)
    for (int j = i + 1; j < 3; j++) a[j][i] = a[i][j] = 0.5 * (a[i][j] + a[j][i]);
  fe_mat3_mul(v, J, tmp);
  memcpy(v, tmp, sizeof tmp);
}

/* Cyclic Jacobi (Golub & Van Loan 8.5): sweeps over (0,1), (0,2), (1,2) until the off-diagonal part is
 * below 1e-18 of the Frobenius norm (quadratic convergence: 3-6 sweeps), then a descending sort. */
int fsi_post_eig_sym3(const double ain[3][3], double lam[3], double q[3][3]) {
  double a[3][3], v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) a[i][j] = 0.5 * (ain[i][j] + ain[j][i]);
  int sweep = 0;
  for (; sweep < 50; sweep++) {
    double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    double all = 2 * off + a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off == 0 || off <= 1e-36 * all) break;
    static const int pr[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (int k = 0; k < 3; k++)
      if (a[pr[k][0]][pr[k][1]] != 0) jacobi_rotate(a, v, pr[k][0], pr[k][1]);
  }
  int idx[3] = {0, 1, 2};
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2 - i; j++)
      if (a[idx[j]][idx[j]] < a[idx[j + 1]][idx[j + 1]]) {
        int t = idx[j];
        idx[j] = idx[j + 1], idx[j + 1] = t;
      }
  for (int k = 0; k < 3; k++) {
    lam[k] = a[idx[k]][idx[k]];
    if (q)
      for (int i = 0; i < 3; i++) q[i][k] = v[i][idx[k]];
  }
  return sweep;
}

/* eps = 1/2 (grad d + grad d^T) at the centroid xi = (1/4, 1/4, 1/4), grad d = sum_a d_a (x) grad phi_a
 * (docs/output.md "Wall strain"; grad d is linear on the tet: centroid value = cell average). */
int fsi_post_strain_tet(const double xv[4][3], const double d[10][3], double eps[3][3]) {
  fe_tet_geom g;
  UTIL_CHECK(fe_tet_geometry(xv, &g));
  static const double xi[3] = {0.25, 0.25, 0.25};
  double phi[10], dphi[10][3], gd[3][3] = {{0}};
  fe_tet_p2_basis(xi, phi, dphi);
  for (int a = 0; a < 10; a++) {
    double G[3];
    fe_tet_grad(&g, dphi[a], G);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) gd[i][j] += d[a][i] * G[j];
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) eps[i][j] = 0.5 * (gd[i][j] + gd[j][i]);
  return UTIL_OK;
}

void fsi_post_principal(const double eps[3][3], double pr[3], double *gamma_max) {
  (void)fsi_post_eig_sym3(eps, pr, NULL);
  *gamma_max = pr[0] - pr[2];
}

/* tau_w = -(sigma n - (n . sigma n) n) at the face centroid s = (1/3, 1/3) (fluid_face_traction: sigma and
 * the deformed normal of the ALE map x + d_f, n out of the fluid): the shear the FLUID exerts on the wall,
 * along the near-wall flow (docs/output.md "Wall shear stress"). */
int fsi_post_wss_face(const double xv[4][3], int f, const double u[10][3], const double p[4],
                      const double df[10][3], double mu, double tau[3]) {
  fe_tet_geom g;
  UTIL_CHECK(fe_tet_geometry(xv, &g));
  fluid_params prm = {0.0, mu, 1.0, 1.0}; /* only mu enters the stress */
  static const double s[2] = {1.0 / 3.0, 1.0 / 3.0};
  double t[3];
  UTIL_CHECK(fluid_face_traction(&prm, &g, f, s, u, p, df, NULL, NULL, t));
  for (int c = 0; c < 3; c++) tau[c] = -t[c]; /* sigma n is the wall's traction on the fluid */
  return UTIL_OK;
}

/* ---- cycle accumulator --------------------------------------------------------------------------- */
int fsi_post_cycle_create(int n, fsi_post_cycle *c) {
  memset(c, 0, sizeof *c);
  c->n = n;
  UTIL_CALLOC(c->acc, FSI_POST_NACC * n + 1);
  UTIL_CALLOC(c->tawss, n + 1);
  UTIL_CALLOC(c->osi, n + 1);
  return UTIL_OK;
}

void fsi_post_cycle_free(fsi_post_cycle *c) {
  free(c->acc), free(c->tawss), free(c->osi);
  memset(c, 0, sizeof *c);
}

void fsi_post_cycle_begin(fsi_post_cycle *c, const double *tau) {
  for (int e = 0; e < c->n; e++) {
    double *a = &c->acc[FSI_POST_NACC * e];
    a[0] = a[1] = a[2] = a[3] = 0;
    a[4] = tau[3 * e], a[5] = tau[3 * e + 1], a[6] = tau[3 * e + 2];
  }
}

/* Trapezoid: int_{t-dt}^{t} g dt ~ dt/2 (g(t-dt) + g(t)) for g = tau_w and g = |tau_w|. */
void fsi_post_cycle_add(fsi_post_cycle *c, const double *tau, double dt) {
  for (int e = 0; e < c->n; e++) {
    double *a = &c->acc[FSI_POST_NACC * e];
    const double *t = &tau[3 * e];
    double m0 = sqrt(a[4] * a[4] + a[5] * a[5] + a[6] * a[6]), m1 = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (int k = 0; k < 3; k++) a[k] += 0.5 * dt * (a[4 + k] + t[k]);
    a[3] += 0.5 * dt * (m0 + m1);
    a[4] = t[0], a[5] = t[1], a[6] = t[2];
  }
}

/* TAWSS = (1/T) int |tau| dt, OSI = 1/2 (1 - |int tau dt| / int |tau| dt) (docs/output.md "TAWSS and OSI"). */
void fsi_post_cycle_finish(fsi_post_cycle *c, double T) {
  for (int e = 0; e < c->n; e++) {
    double *a = &c->acc[FSI_POST_NACC * e];
    double iv = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), im = a[3];
    c->tawss[e] = im / T;
    c->osi[e] = im > 0 ? 0.5 * (1 - fmin(1.0, iv / im)) : 0.0;
    a[0] = a[1] = a[2] = a[3] = 0;
  }
}

