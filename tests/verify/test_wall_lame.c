/* Independent verification of the wall kernels (fsi/wall.h): the thick-walled cylinder under internal
 * pressure (Lame, plane strain), solved with this program's own assembly loop on the solid region of the
 * tube mesh (docs/verification-physics.md); the set-up, load, constraints, solve and error integrals are
 * shared with test_wall_lame_robin.c in lame_common.h.
 *
 *   test_wall_lame OUT
 *
 * Wall R = 0.5, H = 0.2, L = 1, E = 3, nu = 0.3 (scaled units: the test measures relative errors).
 * Load: internal pressure P on Gamma. The fluid pushes the wall outward: the traction on the wall is
 * sigma_f n_s = -P n_s = +P n_iface, with n_s the solid's outward normal (pointing into the fluid) and
 * n_iface the interface normal from fluid into solid (dof_mesh iface arrays); the load vector is
 * b[3a+c] += int_Gamma P n_iface,c phi_a dA (and the test checks that n_iface points radially outward).
 * Ends: sliding (u_z = 0 on both end annuli, u_r free); rigid motions in the plane are removed by the
 * symmetry conditions u_x = 0 on nodes of the plane x = 0 and u_y = 0 on nodes of y = 0, both exactly
 * satisfied by the radial field. Outer wall traction-free. The exact solution is plane-strain Lame:
 *   u_r = A r + B/r, A = P R^2 (1+nu)(1-2nu) / (E ((R+H)^2 - R^2)), B = P R^2 (R+H)^2 (1+nu) / (E ((R+H)^2 - R^2)),
 *   u_theta = u_z = 0.
 * Solver: GMRES + ML (SA, 3 PDE equations, rigid-body null space from the coordinates).
 * Asserts at refinements 2, 3, 4: the relative L2 error of u_r decreases, order >= 1.5 (the polygonal
 * boundary limits it to 2), <= 1% at the finest level; ||u_theta||/||u_r|| and ||u_z||/||u_r|| <= 1%
 * and decreasing. The wall strain of the solution (fsi/post_kernel.h: eps = sym grad d_s at the tet
 * centroids) against the Lame strains eps_rr = A - B/r^2, eps_tt = A + B/r^2, eps_zz = 0 at the centroid
 * radius: the largest error relative to max eps_tt decreases with order >= 1.5 and is <= 2% at the finest
 * level (docs/verification-physics.md "Derived outputs"). Writes the numbers to OUT. */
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
#include "post_kernel.h"
#include "wall.h"
#include "test_must.h"
#include "lame_common.h"

static const double wl_R = 0.5, wl_H = 0.2, wl_L = 1.0, wl_E = 3.0, wl_nu = 0.3, wl_P = 0.01;
static const int FIRST = 2;


/* Lame plane-strain radial displacement u_r(r) = A r + B / r. */
static void lame_ab(double *A, double *B) {
  double b2 = (wl_R + wl_H) * (wl_R + wl_H), a2 = wl_R * wl_R, den = wl_E * (b2 - a2);
  *A = wl_P * a2 * (1 + wl_nu) * (1 - 2 * wl_nu) / den, *B = wl_P * a2 * b2 * (1 + wl_nu) / den;
}
static double lame_ur(double r) {
  double A, B;
  lame_ab(&A, &B);
  return A * r + B / r;
}

typedef struct {
  double err_r, rel_theta, rel_z, min_normal; /* relative errors; min of n_iface . e_r over Gamma points */
  double err_strain;                          /* max over tets of the centroid strain error / max eps_tt */
  int64_t ndof;
  int iters;
} wl_result;

static int wl_level(int level, wl_result *res) {
  lame_system sys;
  UTIL_CHECK(lame_system_create(level, wl_R, wl_H, wl_L, &sys));
  const dof_mesh *dm = &sys.dm;
  const dof_field *f = &sys.f;
  UTIL_CHECK(lame_stiffness(dm, f, wl_E, wl_nu, sys.A));
  UTIL_CHECK(lame_pressure_load(dm, f, wl_P, sys.b, &res->min_normal));
  UTIL_CHECK(la_mat_assemble(sys.A));
  UTIL_CHECK(la_vec_assemble(sys.b));
  UTIL_CHECK(lame_constraints(dm, f, sys.A, sys.b));
  UTIL_CHECK(lame_solve(&sys, "Lame", &res->iters));
  /* errors: s = { int (u_r,h - u_r)^2, int u_r^2, int u_theta,h^2, int u_z,h^2 } over the wall */
  const double *xv_o = la_vec_data(sys.xo);
  double s[4];
  UTIL_CHECK(lame_error_sums(dm, f, xv_o, lame_ur, NULL, s));
  /* centroid strain (fsi/post_kernel.h) against the Lame strains */
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    double xv[4][3], d[10][3];
    lame_tet_gather(dm, f, xv_o, t, xv, d);
    double eps[3][3], xc[3] = {0, 0, 0}, A, B, v[3];
    UTIL_CHECK(fsi_post_strain_tet(xv, d, eps));
    lame_ab(&A, &B);
    for (int a = 0; a < 4; a++)
      for (int c = 0; c < 3; c++) xc[c] += 0.25 * xv[a][c];
    double r = hypot(xc[0], xc[1]), er[3] = {xc[0] / r, xc[1] / r, 0}, et[3] = {-er[1], er[0], 0}, ez[3] = {0, 0, 1};
    fe_mat3_vec(eps, er, v);
    double e = fabs(fe_vec3_dot(er, v) - (A - B / (r * r)));
    fe_mat3_vec(eps, et, v);
    e = fmax(e, fabs(fe_vec3_dot(et, v) - (A + B / (r * r))));
    fe_mat3_vec(eps, ez, v);
    e = fmax(e, fabs(fe_vec3_dot(ez, v)));
    res->err_strain = fmax(res->err_strain, e / (A + B / (wl_R * wl_R)));
  }
  UTIL_CHECK(util_allreduce_max_double(&res->err_strain, 1));
  res->err_r = sqrt(s[0] / s[1]);
  res->rel_theta = sqrt(s[2] / s[1]);
  res->rel_z = sqrt(s[3] / s[1]);
  res->ndof = f->nglobal;
  lame_system_free(&sys);
  return 0;
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: test_wall_lame OUT\n");
    return 2;
  }
  CHECK(util_init(&argc, &argv));
  setvbuf(stdout, NULL, _IOLBF, 0);
  wl_result r[3];
  memset(r, 0, sizeof r);
  for (int k = 0; k < 3; k++) {
    double t0 = util_wtime();
    CHECK(wl_level(FIRST + k, &r[k]));
    if (util_rank() == 0)
      printf("Lame refinement %d: %lld DoFs, GMRES %d it, |u_r - u_r,h|/|u_r| %.4e, |u_theta,h|/|u_r| %.4e, "
             "|u_z,h|/|u_r| %.4e, min n_iface.e_r %.4f, max strain error / max eps_tt %.4e (%.2f s)\n",
             FIRST + k, (long long)r[k].ndof, r[k].iters, r[k].err_r, r[k].rel_theta, r[k].rel_z, r[k].min_normal,
             r[k].err_strain,
             util_wtime() - t0);
    EXPECT(r[k].min_normal > 0.9, "interface normal not radially outward (min n.e_r = %g)", r[k].min_normal);
    EXPECT(r[k].rel_theta <= 1e-2, "u_theta/u_r = %.3e > 1%%", r[k].rel_theta);
    EXPECT(r[k].rel_z <= 1e-2, "u_z/u_r = %.3e > 1%%", r[k].rel_z);
  }
  for (int k = 1; k < 3; k++) {
    double o = log(r[k - 1].err_r / r[k].err_r) / log((double)(FIRST + k) / (FIRST + k - 1));
    if (util_rank() == 0) printf("Lame order refinement %d->%d: u_r L2 %.3f\n", FIRST + k - 1, FIRST + k, o);
    EXPECT(o >= 1.5, "u_r error order %.3f < 1.5", o);
    double os = log(r[k - 1].err_strain / r[k].err_strain) / log((double)(FIRST + k) / (FIRST + k - 1));
    if (util_rank() == 0) printf("Lame order refinement %d->%d: centroid strain (max) %.3f\n", FIRST + k - 1, FIRST + k, os);
    EXPECT(os >= 1.5, "strain error order %.3f < 1.5", os);
    EXPECT(r[k].rel_theta < r[k - 1].rel_theta, "u_theta does not decrease (%.3e -> %.3e)", r[k - 1].rel_theta,
           r[k].rel_theta);
    EXPECT(r[k].rel_z < r[k - 1].rel_z, "u_z does not decrease (%.3e -> %.3e)", r[k - 1].rel_z, r[k].rel_z);
  }
  EXPECT(r[2].err_r <= 1e-2, "finest relative u_r error %.3e > 1%%", r[2].err_r);
  EXPECT(r[2].err_strain <= 2e-2, "finest strain error %.3e > 2%%", r[2].err_strain);
  if (util_rank() == 0) {
    FILE *fo = fopen(argv[1], "w");
    EXPECT(fo != NULL, "cannot write %s", argv[1]);
    for (int k = 0; fo && k < 3; k++)
      fprintf(fo, "%.17g %.17g %.17g\n", r[k].err_r, r[k].rel_theta, r[k].rel_z);
    if (fo) fclose(fo);
  }
  int total = fails;
  util_finalize();
  if (total == 0) printf("test_wall_lame: passed\n");
  return total ? 1 : 0;
}
