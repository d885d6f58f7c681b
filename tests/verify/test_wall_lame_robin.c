/* Independent verification of the Robin (tissue support) kernels of fsi/wall.h: the thick-walled cylinder
 * under internal pressure on a spring foundation (Lame with a Robin outer boundary, plane strain), solved with
 * this program's own assembly loop on the solid region of the tube mesh, as tests/verify/test_wall_lame.c
 * (docs/verification-physics.md "Lame with tissue support").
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

/* Element stiffness over the solid tets and the Robin faces of the outer wall (the kernel under test). */
static int lr_assemble(const dof_mesh *dm, const dof_field *f, int normal, la_mat A) {
  wall_material mat;
  UTIL_CHECK(wall_material_init(wr_E, wr_nu, 1.0, &mat));
  fe_quad q, qf;
  UTIL_CHECK(wall_quadrature(&q));
  UTIL_CHECK(fe_quad_tri(4, &qf));
  static fe_tet_p2_table T;
  static fe_tri_p2_table S;
  static double K[WALL_NDOF][WALL_NDOF], Kf[WALL_FACE_NDOF][WALL_FACE_NDOF];
  int64_t g[30];
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    double xv[4][3];
    for (int a = 0; a < 4; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->tet_lnode[10 * t + a] + c];
    UTIL_CHECK(fe_tet_p2_eval(xv, &q, &T));
    wall_stiffness(&T, &mat, K);
    dof_field_tet_gids(f, dm, t, g);
    UTIL_CHECK(la_mat_sum_block(A, 30, g, 30, g, &K[0][0]));
  }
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

/* Pressure load +P n_iface on Gamma (n_iface: fluid -> solid, radially outward). */
static int lr_load(const dof_mesh *dm, const dof_field *f, la_vec b) {
  fe_quad qf;
  UTIL_CHECK(fe_quad_tri(4, &qf));
  static fe_tri_p2_table S;
  int64_t g[18];
  for (int e = 0; e < dm->niface; e++) {
    double xv[3][3], F[18];
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->iface_lnode[6 * e + a] + c];
    UTIL_CHECK(fe_tri_p2_eval(xv, &qf, &S));
    memset(F, 0, sizeof F);
    for (int k = 0; k < S.npts; k++)
      for (int a = 0; a < 6; a++)
        for (int c = 0; c < 3; c++) F[3 * a + c] += S.wda[k] * wr_P * S.geom.n[c] * S.phi2[k][a];
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) g[3 * a + c] = dof_field_gid(f, dm->iface_lnode[6 * e + a], c);
    UTIL_CHECK(la_vec_sum_values(b, 18, g, F));
  }
  return UTIL_OK;
}

/* u_z = 0 on the end annuli, u_x = 0 on x = 0, u_y = 0 on y = 0 (identity rows, zero load). */
static int lr_constraints(const dof_mesh *dm, const dof_field *f, la_mat A, la_vec b) {
  int64_t *rows;
  UTIL_CALLOC(rows, (size_t)f->nowned + 1);
  int nrows = 0;
  double *bv = la_vec_data(b), tol = 1e-9;
  for (int i = 0; i < f->nowned_nodes; i++) {
    int l = f->owned_lnode[i], fl = dm->node_flags[l];
    const double *xn = &dm->node_xyz[3 * l];
    int fix[3] = {fabs(xn[0]) < tol, fabs(xn[1]) < tol,
                  (fl & (DOF_NODE_FACE(MESH_FACE_WALL_INLET) | DOF_NODE_FACE(MESH_FACE_WALL_OUTLET))) != 0};
    for (int c = 0; c < 3; c++)
      if (fix[c]) rows[nrows++] = dof_field_gid(f, l, c), bv[3 * i + c] = 0.0;
  }
  int st = la_mat_set_rows_identity(A, nrows, rows);
  free(rows);
  UTIL_CHECK(st);
  return UTIL_OK;
}

/* Errors of the solution x (overlap) against the exact field: relative L2 of u_r, u_theta, u_z. */
static int lr_errors(const dof_mesh *dm, const dof_field *f, const double *xo, lr_result *res) {
  fe_quad qe;
  UTIL_CHECK(fe_quad_tet(6, &qe));
  static fe_tet_p2_table T;
  double s[5] = {0, 0, 0, 0, 0};
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    double xv[4][3], d[10][3];
    for (int a = 0; a < 4; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->tet_lnode[10 * t + a] + c];
    for (int a = 0; a < 10; a++)
      for (int c = 0; c < 3; c++) d[a][c] = xo[dof_field_lid(f, dm->tet_lnode[10 * t + a], c)];
    UTIL_CHECK(fe_tet_p2_eval(xv, &qe, &T));
    for (int k = 0; k < T.npts; k++) {
      double u[3] = {0, 0, 0};
      for (int a = 0; a < 10; a++)
        for (int c = 0; c < 3; c++) u[c] += T.phi2[k][a] * d[a][c];
      double r = hypot(T.x[k][0], T.x[k][1]), er[2] = {T.x[k][0] / r, T.x[k][1] / r};
      double ur = u[0] * er[0] + u[1] * er[1], ut = -u[0] * er[1] + u[1] * er[0], ue = lr_ur(wr_K, r);
      double u0 = lr_ur(0.0, r);
      s[0] += T.wdx[k] * (ur - ue) * (ur - ue);
      s[1] += T.wdx[k] * ue * ue;
      s[2] += T.wdx[k] * ut * ut;
      s[3] += T.wdx[k] * u[2] * u[2];
      s[4] += T.wdx[k] * (u0 - ue) * (u0 - ue);
    }
  }
  UTIL_CHECK(util_allreduce_sum_double(s, 5));
  res->err_r = sqrt(s[0] / s[1]), res->rel_theta = sqrt(s[2] / s[1]), res->rel_z = sqrt(s[3] / s[1]);
  res->err_free = sqrt(s[4] / s[1]);
  return UTIL_OK;
}

static int lr_level(int level, int normal, lr_result *res) {
  mesh m;
  memset(&m, 0, sizeof m);
  int st = 0;
  if (util_rank() == 0) {
    mesh_tube_params p;
    mesh_tube_params_default(&p);
    p.radius = wr_R, p.length = wr_L, p.nlayers = 1, p.thickness[0] = wr_H;
    p.n_circ = 8, p.n_axial = 1, p.n_radial_lumen = 1, p.n_radial_layer = 1, p.refinement = level;
    st = mesh_tube_create(&p, &m);
  }
  UTIL_CHECK(util_agree(st));
  dof_mesh dm;
  UTIL_CHECK(dof_mesh_build(util_rank() == 0 ? &m : NULL, "metis", 1.05, &dm));
  mesh_free(&m);
  dof_field f;
  UTIL_CHECK(dof_field_create(&dm, "d", 2, 3, DOF_KIND_SOLID, &f));
  la_graph G;
  la_mat A;
  la_vec b, x, xo;
  UTIL_CHECK(dof_graph_tets(&dm, &f, &f, DOF_KIND_SOLID, &G));
  UTIL_CHECK(la_mat_create(G, &A));
  UTIL_CHECK(la_vec_create(f.owned, &b));
  UTIL_CHECK(la_vec_create(f.owned, &x));
  UTIL_CHECK(la_vec_create(f.overlap, &xo));
  UTIL_CHECK(lr_assemble(&dm, &f, normal, A));
  UTIL_CHECK(lr_load(&dm, &f, b));
  UTIL_CHECK(la_mat_assemble(A));
  UTIL_CHECK(la_vec_assemble(b));
  UTIL_CHECK(lr_constraints(&dm, &f, A, b));
  la_ml_params mp;
  la_ml_params_default(&mp);
  mp.pde_equations = 3;
  la_prec M = NULL;
  UTIL_CHECK(la_prec_ml_create(A, &mp, dof_field_owned_xyz(&f), &M));
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = 1e-11;
  gp.max_iters = 1000;
  la_gmres_result gr;
  UTIL_CHECK(la_vec_set(x, 0.0));
  UTIL_CHECK(la_gmres_solve(A, NULL, NULL, f.owned, M, NULL, NULL, b, x, &gp, &gr));
  la_prec_destroy(&M);
  if (!gr.converged)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "Lame-Robin: GMRES did not converge (%d iterations, residual %g)",
                      gr.iterations, gr.residual);
  res->iters = gr.iterations;
  UTIL_CHECK(la_vec_import(xo, x, f.import));
  UTIL_CHECK(lr_errors(&dm, &f, la_vec_data(xo), res));
  res->ndof = f.nglobal;
  la_vec_destroy(&b), la_vec_destroy(&x), la_vec_destroy(&xo);
  la_mat_destroy(&A);
  la_graph_destroy(&G);
  dof_field_free(&f);
  dof_mesh_free(&dm);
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
