/* Independent verification of the Robin (tissue support) kernels of fsi/wall.h: the thick-walled cylinder
 * under internal pressure on a spring foundation (Lame with a Robin outer boundary, plane strain), solved with
 * this program's own assembly loop on the solid region of the tube mesh, as tests/verify/test_wall_lame.c
 * (docs/verification-physics.md "Lame with tissue support"); the set-up, stiffness, load, constraints, solve
 * and error integrals are shared with it in lame_common.h.
 *
 *   test_wall_lame_robin all|normal OUT
 *
 * Wall a = R = 0.5, b = R + H = 0.7, L = 1, E = 3, nu = 0.3, internal pressure P (scaled units). Outer
 * surface: the Robin support of [boundary outer_wall] with stiffness k_s on every component (all, kernel
 * wall_robin_jacobian) or on the normal component only (normal, wall_robin_normal_jacobian); for the
 * radial field both give sigma_rr(b) = -k_s u_r(b). Ends sliding (u_z = 0), symmetry planes x = 0 (u_x = 0)
 * and y = 0 (u_y = 0), all exact for the radial field. Exact solution u_r = A r + B/r with
 *   sigma_rr(r) = 2(lambda + mu) A - 2 mu B / r^2,
 *   sigma_rr(a) = -P,  sigma_rr(b) = -k_s (A b + B / b)                              (2x2 system for A, B).
 * k_s = 1 roughly halves u_r(b) (u_r(b) with the spring / without it is printed).
 * Asserts at refinements 2..5: the relative L2 error of u_r decreases with order >= ORDER_MIN = 1.9 between
 * every pair of levels (P2 on the inscribed polygon of the circles: the geometry error O(h^2) caps the
 * order at 2 instead of 3; measured 1.98-2.00, docs/verification-physics.md), <= 1% at the finest level; ||u_theta||/||u_r|| and
 * ||u_z||/||u_r|| <= 1% and decreasing; with the spring off the exact solution would differ by more than
 * 20 times the finest error (the spring is measurable). Writes the errors to OUT. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dof/dof.h"
#include "fe/fe.h"
#include "la/la.h"
#include "mesh/mesh.h"
#include "util/util.h"
#include "lamina_test.h"
#include "wall.h"
#include "test_must.h"
#include "lame_common.h"

static const double wr_R = 0.5, wr_H = 0.2, wr_L = 1.0, wr_E = 3.0, wr_nu = 0.3, wr_P = 0.01, wr_K = 1.0;
static const double ORDER_MIN = 1.9;
enum { FIRST = 2, NLEVEL = 4 };

/* A, B of u_r = A r + B/r for the spring k (k = 0: classical Lame). */
static void lr_ab(double k, double *A, double *B) {
  const double mu = wr_E / (2 * (1 + wr_nu)), lam = wr_E * wr_nu / ((1 + wr_nu) * (1 - 2 * wr_nu));
  const double a = wr_R, b = wr_R + wr_H;
  /* [2(lam+mu)        -2mu/a^2        ] [A]   [-P]
   * [2(lam+mu) + k b  -2mu/b^2 + k/b  ] [B] = [ 0] */
  const double m11 = 2 * (lam + mu), m12 = -2 * mu / (a * a), m21 = 2 * (lam + mu) + k * b, m22 = -2 * mu / (b * b) + k / b;
  const double det = m11 * m22 - m12 * m21;
  *A = (-wr_P * m22) / det, *B = (m21 * wr_P) / det;
}
static double lr_ur(double k, double r) {
  double A, B;
  lr_ab(k, &A, &B);
  return A * r + B / r;
}

typedef struct {
  double err_r, rel_theta, rel_z, err_free; /* err_free: |u_r,exact(k) - u_r,exact(0)| / |u_r| */
  int64_t ndof;
  int iters;
} lr_result;

/* Element stiffness over the solid tets (lame_stiffness) and the Robin faces of the outer wall (the kernel
 * under test). */
static int lr_assemble(const dof_mesh *dm, const dof_field *f, int normal, la_mat A) {
  UTIL_CHECK(lame_stiffness(dm, f, wr_E, wr_nu, A));
  fe_quad qf;
  UTIL_CHECK(fe_quad_tri(4, &qf));
  static fe_tri_p2_table S;
  static double Kf[WALL_FACE_NDOF][WALL_FACE_NDOF];
  int64_t g[18];
  for (int e = 0; e < dm->nface; e++) {
    if (dm->face_tag[e] != MESH_FACE_OUTER) continue;
    const int *ln = &dm->face_lnode[6 * e];
    double xv[3][3];
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * ln[a] + c];
    UTIL_CHECK(fe_tri_p2_eval(xv, &qf, &S));
    /* static: c_v = 0 (the damping term is checked by the FD tests) */
    (normal ? wall_robin_normal_jacobian : wall_robin_jacobian)(&S, wr_K, 0.0, 0.0, Kf);
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) g[3 * a + c] = dof_field_gid(f, ln[a], c);
    UTIL_CHECK(la_mat_sum_block(A, 18, g, 18, g, &Kf[0][0]));
  }
  return UTIL_OK;
}

/* Exact u_r with the spring and without it (lame_error_sums: the spring's effect). */
static double lr_ur_spring(double r) { return lr_ur(wr_K, r); }
static double lr_ur_free(double r) { return lr_ur(0.0, r); }

static int lr_level(int level, int normal, lr_result *res) {
  lame_system sys;
  UTIL_CHECK(lame_system_create(level, wr_R, wr_H, wr_L, &sys));
  UTIL_CHECK(lr_assemble(&sys.dm, &sys.f, normal, sys.A));
  UTIL_CHECK(lame_pressure_load(&sys.dm, &sys.f, wr_P, sys.b, NULL));
  UTIL_CHECK(la_mat_assemble(sys.A));
  UTIL_CHECK(la_vec_assemble(sys.b));
  UTIL_CHECK(lame_constraints(&sys.dm, &sys.f, sys.A, sys.b));
  UTIL_CHECK(lame_solve(&sys, "Lame-Robin", &res->iters));
  /* relative L2 errors of u_r, u_theta, u_z and the spring's effect */
  double s[5];
  UTIL_CHECK(lame_error_sums(&sys.dm, &sys.f, la_vec_data(sys.xo), lr_ur_spring, lr_ur_free, s));
  res->err_r = sqrt(s[0] / s[1]), res->rel_theta = sqrt(s[2] / s[1]), res->rel_z = sqrt(s[3] / s[1]);
  res->err_free = sqrt(s[4] / s[1]);
  res->ndof = sys.f.nglobal;
  lame_system_free(&sys);
  return 0;
}

int main(int argc, char **argv) {
  if (argc != 3 || (strcmp(argv[1], "all") && strcmp(argv[1], "normal"))) {
    fprintf(stderr, "usage: test_wall_lame_robin all|normal OUT\n");
    return 2;
  }
  CHECK(util_init(&argc, &argv));
  setvbuf(stdout, NULL, _IOLBF, 0);
  const int normal = !strcmp(argv[1], "normal");
  lr_result r[NLEVEL];
  memset(r, 0, sizeof r);
  if (util_rank() == 0)
    printf("Lame-Robin (%s components): k_s = %g, u_r(b) with spring / without = %.4f\n", argv[1], wr_K,
           lr_ur(wr_K, wr_R + wr_H) / lr_ur(0.0, wr_R + wr_H));
  for (int k = 0; k < NLEVEL; k++) {
    double t0 = util_wtime();
    CHECK(lr_level(FIRST + k, normal, &r[k]));
    if (util_rank() == 0)
      printf("Lame-Robin refinement %d: %lld DoFs, GMRES %d it, |u_r - u_r,h|/|u_r| %.4e, |u_theta,h|/|u_r| %.4e, "
             "|u_z,h|/|u_r| %.4e (%.2f s)\n", FIRST + k, (long long)r[k].ndof, r[k].iters, r[k].err_r,
             r[k].rel_theta, r[k].rel_z, util_wtime() - t0);
    EXPECT(r[k].rel_theta <= 1e-2, "u_theta/u_r = %.3e > 1%%", r[k].rel_theta);
    EXPECT(r[k].rel_z <= 1e-2, "u_z/u_r = %.3e > 1%%", r[k].rel_z);
  }
  for (int k = 1; k < NLEVEL; k++) {
    double o = log(r[k - 1].err_r / r[k].err_r) / log((double)(FIRST + k) / (FIRST + k - 1));
    if (util_rank() == 0) printf("Lame-Robin order refinement %d->%d: u_r L2 %.3f\n", FIRST + k - 1, FIRST + k, o);
    EXPECT(o >= ORDER_MIN, "u_r error order %.3f < %.2f", o, ORDER_MIN);
    EXPECT(r[k].rel_theta < r[k - 1].rel_theta, "u_theta does not decrease (%.3e -> %.3e)", r[k - 1].rel_theta,
           r[k].rel_theta);
    EXPECT(r[k].rel_z < r[k - 1].rel_z || r[k].rel_z < 1e-12, "u_z does not decrease (%.3e -> %.3e)", r[k - 1].rel_z,
           r[k].rel_z);
  }
  const lr_result *fin = &r[NLEVEL - 1];
  EXPECT(fin->err_r <= 1e-2, "finest relative u_r error %.3e > 1%%", fin->err_r);
  EXPECT(fin->err_free >= 20 * fin->err_r, "the spring changes u_r by %.3e only (finest error %.3e)", fin->err_free,
         fin->err_r);
  if (util_rank() == 0) {
    printf("Lame-Robin: spring effect |u_r(k_s) - u_r(0)|/|u_r| = %.4e\n", fin->err_free);
    FILE *fo = fopen(argv[2], "w");
    EXPECT(fo != NULL, "cannot write %s", argv[2]);
    for (int k = 0; fo && k < NLEVEL; k++) fprintf(fo, "%.17g %.17g %.17g\n", r[k].err_r, r[k].rel_theta, r[k].rel_z);
    if (fo) fclose(fo);
  }
  int total = fails;
  util_finalize();
  if (total == 0) printf("test_wall_lame_robin: passed\n");
  return total ? 1 : 0;
}
