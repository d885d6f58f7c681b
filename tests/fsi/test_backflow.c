/* Backflow stabilisation kernel (fsi/backflow.h, docs/formulation-fluid.md "Backflow stabilisation") on a
 * tilted P2 triangle with the section quadrature (degree 4), for each kernel form (P = I inertial, P = I - n n^T
 * tangential, and the inertial form with the flipped normal -n that `reversed` uses on a section whose mean
 * flow enters; "inflow" below is s u.n < 0 with s = -1 for that form, +1 otherwise):
 *   1. finite differences: the Jacobian A of the term vs central differences of Rf, for random nodal
 *      velocities whose u.n changes sign on the face (inflow and outflow quadrature points), relative
 *      error <= 1e-7 (eps 1e-6: truncation ~1e-12, cancellation ~1e-10; points closer to the kink
 *      u.n = 0 than the perturbation are excluded);
 *   2. energy: sum_a Rf . u_a = -(beta rho/2) int min(u.n, 0) |P u|^2 = fsi_backflow_dissipation >= 0 to
 *      1e-12 relative for every random field, and > 0 when there is inflow;
 *   3. analytic: a constant inflow u (u.n < 0) gives sum_a Rf[a] = -(beta rho/2)(u.n) P u area and the
 *      dissipation -(beta rho/2)(u.n)|P u|^2 area (quadrature exact), to 1e-13 relative; for the tangential
 *      form the load is orthogonal to n (|sum Rf . n| <= 1e-13 |sum Rf|), and a normal inflow u = -2 n
 *      gives exactly 0;
 *   4. pure outflow (u.n > 0 at every point) and beta = 0: Rf and A stay exactly 0;
 *   5. `reversed`: fsi_backflow_section_form gives inertial for Q >= 0 and the flipped form for Q < 0 (the
 *      others unchanged), and fsi_backflow_face_flow of a constant u is (u.n) area to 1e-14;
 *   6. the surface-gradient regularisation int c rho h^2 (-u.n)_+ grad_G u : grad_G v (fsi_backflow_gradient_face):
 *      FD Jacobian (as 1, <= 1e-7), energy identity sum Rf . u = fsi_backflow_gradient_dissipation > 0
 *      (1e-12), a constant inflow gives a zero load (|Rf| <= 1e-13 of the inertial term's scale), outflow
 *      gives exactly 0, and the analytic field u = -n + alpha (x.t) t (t tangent, u.n = -1 everywhere,
 *      grad_G u = alpha t t^T) dissipates c rho h^2 alpha^2 area with h^2 = 4 area/sqrt 3, to 1e-13. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi/backflow.h"
#include "lamina_test.h"
#include "test_must.h"
#include "util/util.h"

static const double BETA = 1.3, RHO = 1.06;
static int FORM; /* the form under test, FSI_BACKFLOW_* */
static const char *const FORM_NAME[] = {"inertial", "tangential", "reversed", "inertial (flipped normal)"};
static double SGN(void) { return FORM == FSI_BACKFLOW_INERTIAL_FLIPPED ? -1.0 : 1.0; } /* s of the form */

static double urand(void) { return 2.0 * rand() / RAND_MAX - 1.0; }

static void face(fe_tri_p2_table *tri) {
  const double xv[3][3] = {{0.1, -0.2, 0.3}, {0.9, 0.1, 0.5}, {0.2, 0.8, 0.1}};
  fe_quad q;
  TEST_MUST(fe_quad_tri(4, &q));
  TEST_MUST(fe_tri_p2_eval(xv, &q, tri));
}

/* min over quadrature points of |u.n| and the number of inflow points. */
static double kink_distance(const fe_tri_p2_table *tri, const double ue[6][3], int *inflow) {
  double m = 1e300;
  *inflow = 0;
  for (int q = 0; q < tri->npts; q++) {
    double un = 0;
    for (int b = 0; b < 6; b++)
      for (int j = 0; j < 3; j++) un += tri->phi2[q][b] * ue[b][j] * tri->geom.n[j];
    if (fabs(un) < m) m = fabs(un);
    if (SGN() * un < 0) (*inflow)++;
  }
  return m;
}

static void residual(const fe_tri_p2_table *tri, const double ue[6][3], double R[18]) {
  memset(R, 0, 18 * sizeof R[0]);
  fsi_backflow_face(tri, FORM, BETA, RHO, ue, R, NULL);
}

/* 1 and 2 on one random field; returns 1 if it was used (mixed signs, not near the kink). */
static int check_random(const fe_tri_p2_table *tri, double *worst_fd, double *worst_energy) {
  double ue[6][3], R[18], A[18][18];
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) ue[a][c] = urand() + 0.3 * tri->geom.n[c];
  int inflow;
  const double eps = 1e-6;
  if (kink_distance(tri, ue, &inflow) < 1e-3 || inflow == 0 || inflow == tri->npts) return 0;
  memset(R, 0, sizeof R);
  memset(A, 0, sizeof A);
  fsi_backflow_face(tri, FORM, BETA, RHO, ue, R, A);
  double num = 0, den = 0;
  for (int col = 0; col < 18; col++) {
    double up[6][3], um[6][3], Rp[18], Rm[18];
    memcpy(up, ue, sizeof up), memcpy(um, ue, sizeof um);
    up[col / 3][col % 3] += eps, um[col / 3][col % 3] -= eps;
    residual(tri, up, Rp), residual(tri, um, Rm);
    for (int row = 0; row < 18; row++) {
      double fd = (Rp[row] - Rm[row]) / (2 * eps);
      num += (fd - A[row][col]) * (fd - A[row][col]), den += A[row][col] * A[row][col];
    }
  }
  double rel = sqrt(num / den);
  if (rel > *worst_fd) *worst_fd = rel;
  double power = 0;
  for (int k = 0; k < 18; k++) power += R[k] * ue[k / 3][k % 3];
  double d = fsi_backflow_dissipation(tri, FORM, BETA, RHO, ue);
  double e = fabs(power - d) / fabs(d);
  if (e > *worst_energy) *worst_energy = e;
  EXPECT(d > 0, "dissipation %.3e of a field with %d inflow points is not > 0", d, inflow);
  return 1;
}

static void test_analytic(const fe_tri_p2_table *tri) {
  const double *n = tri->geom.n;
  const double sg = SGN();
  double u[3] = {0.4 - 2 * sg * n[0], -0.7 - 2 * sg * n[1], 0.2 - 2 * sg * n[2]}, ue[6][3], R[18] = {0};
  double un = sg * (u[0] * n[0] + u[1] * n[1] + u[2] * n[2]), pu[3], t = FORM == FSI_BACKFLOW_TANGENTIAL ? un : 0.0;
  for (int c = 0; c < 3; c++) pu[c] = u[c] - t * n[c]; /* P u */
  double pu2 = pu[0] * pu[0] + pu[1] * pu[1] + pu[2] * pu[2];
  for (int a = 0; a < 6; a++) memcpy(ue[a], u, sizeof u);
  fsi_backflow_face(tri, FORM, BETA, RHO, ue, R, NULL);
  double worst = 0, sum[3] = {0, 0, 0};
  for (int c = 0; c < 3; c++) {
    double exact = -0.5 * BETA * RHO * un * pu[c] * tri->area;
    for (int a = 0; a < 6; a++) sum[c] += R[3 * a + c];
    worst = fmax(worst, fabs(sum[c] - exact) / fabs(exact));
  }
  double d = fsi_backflow_dissipation(tri, FORM, BETA, RHO, ue), dx = -0.5 * BETA * RHO * un * pu2 * tri->area;
  double sn = sum[0] * n[0] + sum[1] * n[1] + sum[2] * n[2], smag = sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
  printf("%s: constant inflow u.n = %.4f: load error %.3e, normal part of the load %.3e, dissipation %.6e (exact %.6e)\n",
         FORM_NAME[FORM], un, worst, sn, d, dx);
  EXPECT(un < 0 && worst <= 1e-13, "constant inflow: relative load error %.3e", worst);
  EXPECT(fabs(d - dx) <= 1e-13 * dx, "dissipation %.16e vs exact %.16e", d, dx);
  if (FORM != FSI_BACKFLOW_TANGENTIAL) return;
  EXPECT(fabs(sn) <= 1e-13 * smag, "tangential form: load has a normal part %.3e of %.3e", sn, smag);
  double R0[18] = {0};
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) ue[a][c] = -2.0 * n[c];
  fsi_backflow_face(tri, FORM, BETA, RHO, ue, R0, NULL);
  double r0 = 0;
  for (int i = 0; i < 18; i++) r0 = fmax(r0, fabs(R0[i]));
  EXPECT(r0 <= 1e-15, "tangential form: a normal inflow gives a load %.3e, expected 0", r0);
}

static void test_zero(const fe_tri_p2_table *tri) {
  double ue[6][3], R[18] = {0}, A[18][18] = {{0}}, amax = 0, rmax = 0;
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) ue[a][c] = 0.3 * urand() + 2.0 * SGN() * tri->geom.n[c]; /* s u.n >= 2 - 0.3 sqrt 3 > 0 */
  fsi_backflow_face(tri, FORM, BETA, RHO, ue, R, A);
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) ue[a][c] -= 4.0 * SGN() * tri->geom.n[c];
  fsi_backflow_face(tri, FORM, 0.0, RHO, ue, R, A); /* inflow with beta = 0 */
  for (int i = 0; i < 18; i++) {
    rmax = fmax(rmax, fabs(R[i]));
    for (int j = 0; j < 18; j++) amax = fmax(amax, fabs(A[i][j]));
  }
  EXPECT(rmax == 0 && amax == 0, "outflow / beta = 0: |Rf| %.3e |A| %.3e, expected exactly 0", rmax, amax);
  EXPECT(fsi_backflow_dissipation(tri, FORM, BETA, RHO, ue) > 0, "inflow field has no dissipation");
}

static void test_reversed(const fe_tri_p2_table *tri) {
  EXPECT(fsi_backflow_section_form(FSI_BACKFLOW_REVERSED, 0.0) == FSI_BACKFLOW_INERTIAL &&
             fsi_backflow_section_form(FSI_BACKFLOW_REVERSED, 2.0) == FSI_BACKFLOW_INERTIAL &&
             fsi_backflow_section_form(FSI_BACKFLOW_REVERSED, -1e-30) == FSI_BACKFLOW_INERTIAL_FLIPPED &&
             fsi_backflow_section_form(FSI_BACKFLOW_TANGENTIAL, -1.0) == FSI_BACKFLOW_TANGENTIAL &&
             fsi_backflow_section_form(FSI_BACKFLOW_INERTIAL, -1.0) == FSI_BACKFLOW_INERTIAL,
         "fsi_backflow_section_form does not resolve `reversed` by the sign of Q");
  const double *n = tri->geom.n, u[3] = {0.3, -1.1, 0.7};
  double ue[6][3];
  for (int a = 0; a < 6; a++) memcpy(ue[a], u, sizeof u);
  double Q = fsi_backflow_face_flow(tri, ue), Qx = (u[0] * n[0] + u[1] * n[1] + u[2] * n[2]) * tri->area;
  printf("face flow of a constant u: %.16e (exact %.16e)\n", Q, Qx);
  EXPECT(fabs(Q - Qx) <= 1e-14 * fabs(Qx), "face flow %.16e vs exact %.16e", Q, Qx);
}

/* 6: the surface-gradient regularisation (backflow.h fsi_backflow_gradient_face). */
static const double CG = 0.7; /* its c */
static void gradient_residual(const fe_tri_p2_table *tri, const double ue[6][3], double R[18]) {
  memset(R, 0, 18 * sizeof R[0]);
  fsi_backflow_gradient_face(tri, CG, RHO, ue, R, NULL);
}
static void test_gradient(const fe_tri_p2_table *tri) {
  const double *n = tri->geom.n, eps = 1e-6;
  double worst_fd = 0, worst_energy = 0;
  int used = 0;
  FORM = FSI_BACKFLOW_INERTIAL; /* kink_distance: inflow is u.n < 0 */
  srand(777);
  for (int trial = 0; trial < 200 && used < 40; trial++) {
    double ue[6][3], R[18] = {0}, A[18][18] = {{0}};
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) ue[a][c] = urand() + 0.3 * n[c];
    int inflow;
    if (kink_distance(tri, ue, &inflow) < 1e-3 || inflow == 0 || inflow == tri->npts) continue;
    used++;
    fsi_backflow_gradient_face(tri, CG, RHO, ue, R, A);
    double num = 0, den = 0;
    for (int col = 0; col < 18; col++) {
      double up[6][3], um[6][3], Rp[18], Rm[18];
      memcpy(up, ue, sizeof up), memcpy(um, ue, sizeof um);
      up[col / 3][col % 3] += eps, um[col / 3][col % 3] -= eps;
      gradient_residual(tri, up, Rp), gradient_residual(tri, um, Rm);
      for (int row = 0; row < 18; row++) {
        double fd = (Rp[row] - Rm[row]) / (2 * eps);
        num += (fd - A[row][col]) * (fd - A[row][col]), den += A[row][col] * A[row][col];
      }
    }
    worst_fd = fmax(worst_fd, sqrt(num / den));
    double power = 0, d = fsi_backflow_gradient_dissipation(tri, CG, RHO, ue);
    for (int k = 0; k < 18; k++) power += R[k] * ue[k / 3][k % 3];
    worst_energy = fmax(worst_energy, fabs(power - d) / fabs(d));
    EXPECT(d > 0, "gradient: dissipation %.3e of a field with %d inflow points is not > 0", d, inflow);
  }
  printf("gradient: %d random fields: worst FD Jacobian error %.3e, worst energy identity error %.3e\n", used,
         worst_fd, worst_energy);
  EXPECT(used >= 20, "gradient: only %d usable random fields", used);
  EXPECT(worst_fd <= 1e-7, "gradient: FD Jacobian error %.3e", worst_fd);
  EXPECT(worst_energy <= 1e-12, "gradient: energy identity error %.3e", worst_energy);
  /* constant inflow: no gradient, no load; outflow: exactly 0 */
  double ue[6][3], R[18] = {0}, A[18][18] = {{0}}, rmax = 0, amax = 0;
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) ue[a][c] = 0.4 * (c == 0) - 2.0 * n[c];
  fsi_backflow_gradient_face(tri, CG, RHO, ue, R, NULL);
  for (int i = 0; i < 18; i++) rmax = fmax(rmax, fabs(R[i]));
  double scale = 0.5 * CG * RHO * 2.0 * 2.0 * tri->area;
  printf("gradient: constant inflow: max |Rf| %.3e (scale %.3e)\n", rmax, scale);
  EXPECT(rmax <= 1e-13 * scale, "gradient: constant inflow gives a load %.3e", rmax);
  memset(R, 0, sizeof R), rmax = 0;
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) ue[a][c] = 0.3 * urand() + 2.0 * n[c];
  fsi_backflow_gradient_face(tri, CG, RHO, ue, R, A);
  for (int i = 0; i < 18; i++) {
    rmax = fmax(rmax, fabs(R[i]));
    for (int j = 0; j < 18; j++) amax = fmax(amax, fabs(A[i][j]));
  }
  EXPECT(rmax == 0 && amax == 0, "gradient: outflow gives |Rf| %.3e |A| %.3e, expected exactly 0", rmax, amax);
  /* analytic: u = -n + alpha (x.t) t, nodes: vertices of the face, then the midpoints of fe_tri_edge */
  const double xv[3][3] = {{0.1, -0.2, 0.3}, {0.9, 0.1, 0.5}, {0.2, 0.8, 0.1}}, alpha = 1.7; /* face() */
  double t[3] = {xv[1][0] - xv[0][0], xv[1][1] - xv[0][1], xv[1][2] - xv[0][2]}, tl;
  tl = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  for (int c = 0; c < 3; c++) t[c] /= tl;
  for (int a = 0; a < 6; a++) {
    double x[3];
    for (int c = 0; c < 3; c++)
      x[c] = a < 3 ? xv[a][c] : 0.5 * (xv[fe_tri_edge[a - 3][0]][c] + xv[fe_tri_edge[a - 3][1]][c]);
    double xt = x[0] * t[0] + x[1] * t[1] + x[2] * t[2];
    for (int c = 0; c < 3; c++) ue[a][c] = -n[c] + alpha * xt * t[c];
  }
  double d = fsi_backflow_gradient_dissipation(tri, CG, RHO, ue);
  double dx = CG * RHO * 4.0 * tri->area / sqrt(3.0) * alpha * alpha * tri->area;
  printf("gradient: linear tangential field: dissipation %.16e (exact %.16e)\n", d, dx);
  EXPECT(fabs(d - dx) <= 1e-13 * dx, "gradient: dissipation %.16e vs exact %.16e", d, dx);
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  fe_tri_p2_table tri;
  face(&tri);
  const int forms[] = {FSI_BACKFLOW_INERTIAL, FSI_BACKFLOW_TANGENTIAL, FSI_BACKFLOW_INERTIAL_FLIPPED};
  for (int k = 0; k < 3; k++) {
    FORM = forms[k];
    srand(4242);
    double worst_fd = 0, worst_energy = 0;
    int used = 0;
    for (int trial = 0; trial < 200 && used < 40; trial++) used += check_random(&tri, &worst_fd, &worst_energy);
    printf("%s: %d random fields with inflow and outflow points: worst FD Jacobian error %.3e, worst energy "
           "identity error %.3e\n", FORM_NAME[FORM], used, worst_fd, worst_energy);
    EXPECT(used >= 20, "only %d usable random fields", used);
    EXPECT(worst_fd <= 1e-7, "FD Jacobian error %.3e", worst_fd);
    EXPECT(worst_energy <= 1e-12, "energy identity error %.3e", worst_energy);
    test_analytic(&tri);
    test_zero(&tri);
  }
  test_reversed(&tri);
  test_gradient(&tri);
  util_finalize();
  printf("test_backflow: %s\n", fails ? "FAILED" : "passed");
  return fails ? 1 : 0;
}
