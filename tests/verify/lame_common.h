/* Shared set-up of the thick-walled cylinder (Lame) verification tests of the wall kernels, fsi/wall.h:
 * tests/verify/test_wall_lame.c (plane-strain Lame under internal pressure) and
 * tests/verify/test_wall_lame_robin.c (the same with a spring-supported outer wall), both described in
 * docs/verification-physics.md ("Lame" and "Lame with tissue support"). Each test keeps its exact
 * solution, its own kernels under test beyond the plain stiffness, its assertions and its output; this
 * header holds the parts they share, on the solid region of the one-layer tube mesh:
 *
 *   lame_system_create   tube mesh on rank 0 (n_circ 8, one axial/lumen/layer cell, given refinement),
 *                        dof_mesh_build (metis), the P2 displacement field "d" on the solid, the tet graph,
 *                        the matrix A and the vectors b, x (owned) and xo (overlap);
 *   lame_system_free     releases all of it;
 *   lame_stiffness       sums the wall_stiffness element matrices (E, nu) of the solid tets into A;
 *   lame_pressure_load   sums the internal pressure load int_Gamma P n_iface,c phi_a dA into b (n_iface:
 *                        fluid -> solid, radially outward) and, if asked, the global min of n_iface . e_r
 *                        over the quadrature points of Gamma;
 *   lame_constraints     identity rows and zero load for u_z = 0 on the end annuli, u_x = 0 on x = 0 and
 *                        u_y = 0 on y = 0 (all exact for the radial field), after the assembly of A and b;
 *   lame_solve           GMRES (rtol 1e-11, 1000 iterations) + ML (SA, 3 equations, rigid-body modes from
 *                        the coordinates) for A x = b, then x imported into xo;
 *   lame_tet_gather      vertex coordinates and P2 nodal displacements (from xo) of one tet;
 *   lame_error_sums      the global wall integrals s[0] = int (u_r,h - u_r)^2, s[1] = int u_r^2,
 *                        s[2] = int u_theta,h^2, s[3] = int u_z,h^2 against the exact u_r(r), and, given a
 *                        second radial field u_alt(r), s[4] = int (u_alt - u_r)^2 (degree-6 tet rule).
 *
 * Status-returning functions return UTIL_OK or the first error (UTIL_CHECK). Include after the lamina
 * headers dof/dof.h, fe/fe.h, la/la.h, mesh/mesh.h, util/util.h and wall.h. */
#ifndef LAMINA_TESTS_VERIFY_LAME_COMMON_H
#define LAMINA_TESTS_VERIFY_LAME_COMMON_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  dof_mesh dm;
  dof_field f;
  la_graph G;
  la_mat A;
  la_vec b, x, xo;
} lame_system;

/* Tube of radius R, wall thickness H and length L at the given refinement; the system is empty (zero). */
static inline int lame_system_create(int level, double R, double H, double L, lame_system *s) {
  mesh m;
  memset(&m, 0, sizeof m);
  int st = 0;
  if (util_rank() == 0) {
    mesh_tube_params p;
    mesh_tube_params_default(&p);
    p.radius = R, p.length = L, p.nlayers = 1, p.thickness[0] = H;
    p.n_circ = 8, p.n_axial = 1, p.n_radial_lumen = 1, p.n_radial_layer = 1, p.refinement = level;
    st = mesh_tube_create(&p, &m);
  }
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(dof_mesh_build(util_rank() == 0 ? &m : NULL, "metis", 1.05, &s->dm));
  mesh_free(&m);
  UTIL_CHECK(dof_field_create(&s->dm, "d", 2, 3, DOF_KIND_SOLID, &s->f));
  UTIL_CHECK(dof_graph_tets(&s->dm, &s->f, &s->f, DOF_KIND_SOLID, &s->G));
  UTIL_CHECK(la_mat_create(s->G, &s->A));
  UTIL_CHECK(la_vec_create(s->f.owned, &s->b));
  UTIL_CHECK(la_vec_create(s->f.owned, &s->x));
  UTIL_CHECK(la_vec_create(s->f.overlap, &s->xo));
  return UTIL_OK;
}

static inline void lame_system_free(lame_system *s) {
  la_vec_destroy(&s->b), la_vec_destroy(&s->x), la_vec_destroy(&s->xo);
  la_mat_destroy(&s->A);
  la_graph_destroy(&s->G);
  dof_field_free(&s->f);
  dof_mesh_free(&s->dm);
}

/* Wall stiffness (wall_stiffness, material E, nu) of the solid tets summed into A. */
static inline int lame_stiffness(const dof_mesh *dm, const dof_field *f, double E, double nu, la_mat A) {
  wall_material mat;
  UTIL_CHECK(wall_material_init(E, nu, 1.0, &mat));
  fe_quad q;
  UTIL_CHECK(wall_quadrature(&q));
  static fe_tet_p2_table T;
  static double K[WALL_NDOF][WALL_NDOF];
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
  return UTIL_OK;
}

/* Pressure load +P n_iface on Gamma summed into b; min_normal (may be NULL): the global minimum of
 * n_iface . e_r over the quadrature points of Gamma (1 if no point is smaller). */
static inline int lame_pressure_load(const dof_mesh *dm, const dof_field *f, double P, la_vec b,
                                     double *min_normal) {
  fe_quad qf;
  UTIL_CHECK(fe_quad_tri(4, &qf));
  static fe_tri_p2_table S;
  int64_t g[18];
  double nmin = 1.0;
  for (int e = 0; e < dm->niface; e++) {
    double xv[3][3], F[18];
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->iface_lnode[6 * e + a] + c];
    UTIL_CHECK(fe_tri_p2_eval(xv, &qf, &S));
    memset(F, 0, sizeof F);
    for (int k = 0; k < S.npts; k++) {
      if (min_normal) {
        double r = hypot(S.x[k][0], S.x[k][1]);
        double nr = (S.geom.n[0] * S.x[k][0] + S.geom.n[1] * S.x[k][1]) / r;
        if (nr < nmin) nmin = nr;
      }
      for (int a = 0; a < 6; a++)
        for (int c = 0; c < 3; c++) F[3 * a + c] += S.wda[k] * P * S.geom.n[c] * S.phi2[k][a];
    }
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) g[3 * a + c] = dof_field_gid(f, dm->iface_lnode[6 * e + a], c);
    UTIL_CHECK(la_vec_sum_values(b, 18, g, F));
  }
  if (min_normal) {
    double nm[1] = {-nmin};
    UTIL_CHECK(util_allreduce_max_double(nm, 1));
    *min_normal = -nm[0];
  }
  return UTIL_OK;
}

/* u_z = 0 on the end annuli, u_x = 0 on x = 0, u_y = 0 on y = 0: identity rows of the assembled A, zero
 * entries of the assembled b. */
static inline int lame_constraints(const dof_mesh *dm, const dof_field *f, la_mat A, la_vec b) {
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

/* GMRES + ML for A x = b from x = 0, x imported into xo; iters: the GMRES iterations. name labels the
 * error message if GMRES does not converge (UTIL_ERR_SOLVER). */
static inline int lame_solve(lame_system *s, const char *name, int *iters) {
  la_ml_params mp;
  la_ml_params_default(&mp);
  mp.pde_equations = 3;
  la_prec M = NULL;
  UTIL_CHECK(la_prec_ml_create(s->A, &mp, dof_field_owned_xyz(&s->f), &M));
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = 1e-11;
  gp.max_iters = 1000;
  la_gmres_result gr;
  UTIL_CHECK(la_vec_set(s->x, 0.0));
  int st = la_gmres_solve(s->A, NULL, NULL, s->f.owned, M, NULL, NULL, s->b, s->x, &gp, &gr);
  la_prec_destroy(&M);
  UTIL_CHECK(st);
  if (!gr.converged)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "%s: GMRES did not converge (%d iterations, residual %g)", name,
                      gr.iterations, gr.residual);
  *iters = gr.iterations;
  UTIL_CHECK(la_vec_import(s->xo, s->x, s->f.import));
  return UTIL_OK;
}

/* Vertex coordinates xv and P2 nodal displacements d (from the overlap values xo) of tet t. */
static inline void lame_tet_gather(const dof_mesh *dm, const dof_field *f, const double *xo, int t,
                                   double xv[4][3], double d[10][3]) {
  for (int a = 0; a < 4; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->tet_lnode[10 * t + a] + c];
  for (int a = 0; a < 10; a++)
    for (int c = 0; c < 3; c++) d[a][c] = xo[dof_field_lid(f, dm->tet_lnode[10 * t + a], c)];
}

/* Global error integrals over the solid tets of the solution xo (overlap values) against the exact radial
 * displacement ur(r): s[0..3] as in the top comment; u_alt != NULL adds s[4] = int (u_alt - ur)^2 (s must
 * then hold 5 values, else 4). */
static inline int lame_error_sums(const dof_mesh *dm, const dof_field *f, const double *xo, double (*ur)(double),
                                  double (*u_alt)(double), double *s) {
  const int ns = u_alt ? 5 : 4;
  fe_quad qe;
  UTIL_CHECK(fe_quad_tet(6, &qe));
  static fe_tet_p2_table T;
  for (int i = 0; i < ns; i++) s[i] = 0;
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    double xv[4][3], d[10][3];
    lame_tet_gather(dm, f, xo, t, xv, d);
    UTIL_CHECK(fe_tet_p2_eval(xv, &qe, &T));
    for (int k = 0; k < T.npts; k++) {
      double u[3] = {0, 0, 0};
      for (int a = 0; a < 10; a++)
        for (int c = 0; c < 3; c++) u[c] += T.phi2[k][a] * d[a][c];
      double r = hypot(T.x[k][0], T.x[k][1]), er[2] = {T.x[k][0] / r, T.x[k][1] / r};
      double urh = u[0] * er[0] + u[1] * er[1], ut = -u[0] * er[1] + u[1] * er[0], ue = ur(r);
      s[0] += T.wdx[k] * (urh - ue) * (urh - ue);
      s[1] += T.wdx[k] * ue * ue;
      s[2] += T.wdx[k] * ut * ut;
      s[3] += T.wdx[k] * u[2] * u[2];
      if (u_alt) {
        double u0 = u_alt(r);
        s[4] += T.wdx[k] * (u0 - ue) * (u0 - ue);
      }
    }
  }
  UTIL_CHECK(util_allreduce_sum_double(s, ns));
  return UTIL_OK;
}

#endif
