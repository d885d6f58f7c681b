/* prestress: the initial wall stress of [wall] prestress_pressure (prestress.h, docs/formulation-structure.md
 * "Prestress"). */
#include "prestress.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

/* Vertex coordinates of the nn-vertex simplex with local P2 nodes ln. */
static void ps_xv(const dof_mesh *dm, const int *ln, int nv, double (*xv)[3]) {
  for (int a = 0; a < nv; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * ln[a] + c];
}

/* Overlap values of d_s at the nn nodes ln (out[3a+c]) and their gids. */
static void ps_gather(const dof_field *f, const int *ln, int nn, const double *ovl, double *out, int64_t *g) {
  for (int a = 0; a < nn; a++)
    for (int c = 0; c < 3; c++) {
      int lid = dof_field_lid(f, ln[a], c);
      out[3 * a + c] = lid >= 0 ? ovl[lid] : 0.0;
      g[3 * a + c] = dof_field_gid(f, ln[a], c);
    }
}

/* A[3a+i][3b+i] += w ∇φa·σ ∇φb for the nn nodes with gradients gr (the geometric stiffness integrand). */
static void ps_geo_add(int nn, const double (*gr)[3], const double sig[3][3], double w, double *A, int ld) {
  for (int a = 0; a < nn; a++)
    for (int b = 0; b < nn; b++) {
      double s = 0.0;
      for (int k = 0; k < 3; k++)
        for (int l = 0; l < 3; l++) s += gr[a][k] * sig[k][l] * gr[b][l];
      for (int i = 0; i < 3; i++) A[(3 * a + i) * ld + 3 * b + i] += w * s;
    }
}

/* Wall part of K_geo: ∫ ∇φa·σ0 ∇φb, σ0 = Σ(d0) at the quadrature points (prestress.h). */
static int ps_geo_wall(fsi_problem *P, const double *d0, la_mat M) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fs = &P->field[FSI_DS];
  fe_quad q;
  UTIL_CHECK(wall_quadrature(&q));
  fe_tet_p2_table *T;
  double(*A)[WALL_NDOF];
  UTIL_ALLOC(T, 1);
  UTIL_ALLOC(A, WALL_NDOF);
  int st = UTIL_OK;
  for (int t = 0; t < dm->ntet && !st; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    const int *ln = &dm->tet_lnode[10 * t];
    double xv[4][3], de[30];
    int64_t g[30];
    wall_material mat;
    st = fsi_registry_wall_material(&P->reg, dm->tet_region[t], &mat);
    ps_xv(dm, ln, 4, xv);
    if (!st) st = fe_tet_p2_eval(xv, &q, T);
    if (st) break;
    ps_gather(fs, ln, 10, d0, de, g);
    memset(A, 0, sizeof(double) * WALL_NDOF * WALL_NDOF);
    for (int k = 0; k < T->npts; k++) {
      double sig[3][3];
      wall_stress_at(&T->geom, &mat, q.xi[k], de, sig);
      ps_geo_add(10, (const double(*)[3])T->dphi2[k], (const double(*)[3])sig, T->wdx[k], &A[0][0], WALL_NDOF);
    }
    st = la_mat_sum_block(M, 30, g, 30, g, &A[0][0]);
  }
  free(T), free(A);
  UTIL_CHECK(st);
  return UTIL_OK;
}

/* Membrane part of K_geo: ∫_Γ h ∇_γφa·Π0 ∇_γφb, Π0 = Π_γ(d0) with the material of each quadrature point. */
static int ps_geo_membrane(fsi_problem *P, const double *d0, la_mat M) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fs = &P->field[FSI_DS];
  fe_quad q;
  UTIL_CHECK(membrane_quadrature(&q));
  fe_tri_p2_table *T;
  UTIL_ALLOC(T, 1);
  int st = UTIL_OK;
  for (int e = 0; e < dm->niface && !st; e++) {
    if (!(P->membrane_tri[e].h > 0)) continue;
    const int *ln = &dm->iface_lnode[6 * e];
    const membrane_material *const *mq = FSI_MEMBRANE_QP(P, e);
    double xv[3][3], de[18], A[18][18];
    int64_t g[18];
    ps_xv(dm, ln, 3, xv);
    if ((st = fe_tri_p2_eval(xv, &q, T))) break;
    ps_gather(fs, ln, 6, d0, de, g);
    memset(A, 0, sizeof A);
    for (int k = 0; k < T->npts; k++) {
      double Pi[3][3];
      membrane_stress_at(&T->geom, mq[k], q.xi[k], de, Pi);
      ps_geo_add(6, (const double(*)[3])T->dphi2[k], (const double(*)[3])Pi, mq[k]->h * T->wda[k], &A[0][0], 18);
    }
    st = la_mat_sum_block(M, 18, g, 18, g, &A[0][0]);
  }
  free(T);
  UTIL_CHECK(st);
  return UTIL_OK;
}

/* f(p0): ∫_Γ p0 n·φ_a on the d_s rows, n the interface normal from the fluid into the wall (dof.h). */
static int ps_load(fsi_problem *P, la_vec b) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fs = &P->field[FSI_DS];
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(4, &q)); /* p0 φ_a: degree 2 on a straight triangle */
  fe_tri_p2_table *T;
  UTIL_ALLOC(T, 1);
  int st = UTIL_OK;
  for (int e = 0; e < dm->niface && !st; e++) {
    const int *ln = &dm->iface_lnode[6 * e];
    double xv[3][3], F[18] = {0}, unused[18];
    int64_t g[18];
    ps_xv(dm, ln, 3, xv);
    if ((st = fe_tri_p2_eval(xv, &q, T))) break;
    for (int k = 0; k < T->npts; k++)
      for (int a = 0; a < 6; a++)
        for (int c = 0; c < 3; c++) F[3 * a + c] += T->wda[k] * P->prestress->p0 * T->geom.n[c] * T->phi2[k][a];
    ps_gather(fs, ln, 6, la_vec_data(P->ovl[FSI_DS]), unused, g);
    st = la_vec_sum_values(b, 18, g, F);
  }
  free(T);
  UTIL_CHECK(st);
  UTIL_CHECK(la_vec_assemble(b));
  double *bv = la_vec_data(b);
  for (int i = 0; i < P->n_dir_s; i++) bv[P->dir_s_lid[i]] = 0.0; /* clamped: d0 = 0 */
  return UTIL_OK;
}

/* K0 d0 = b by GMRES + ML (SA, 3 equations, rigid-body modes from the coordinates), relative tolerance 1e-12. */
static int ps_solve(fsi_problem *P, la_mat K0, la_vec b) {
  fsi_prestress *ps = P->prestress;
  const dof_field *fs = &P->field[FSI_DS];
  la_ml_params mp;
  la_ml_params_default(&mp);
  mp.pde_equations = 3;
  la_prec M = NULL;
  UTIL_CHECK(la_prec_ml_create(K0, &mp, dof_field_owned_xyz(fs), &M));
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = 1e-12;
  gp.max_iters = 2000;
  la_gmres_result gr;
  int st = la_vec_set(ps->d0, 0.0);
  if (!st) st = la_gmres_solve(K0, NULL, NULL, fs->owned, M, NULL, NULL, b, ps->d0, &gp, &gr);
  la_prec_destroy(&M);
  UTIL_CHECK(st);
  ps->iterations = gr.iterations, ps->residual = gr.residual;
  if (!gr.converged)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "[wall] prestress_pressure = %g: the static solve K d0 = f(p0) did not converge "
                      "(%d GMRES iterations, relative residual %g); the wall needs a support (clamped ends or a "
                      "robin outer_wall) for a static equilibrium", ps->p0, gr.iterations, gr.residual);
  return UTIL_OK;
}

/* d0, f0 = K0 d0 and max |d0| from the static stiffness K0 (on S's graph). */
static int ps_static(fsi_problem *P, la_mat K0) {
  fsi_prestress *ps = P->prestress;
  const dof_field *fs = &P->field[FSI_DS];
  la_vec b;
  UTIL_CHECK(fsi_assemble_structure_static(P, K0));
  UTIL_CHECK(la_vec_create(fs->owned, &b));
  int st = ps_load(P, b);
  if (!st) st = ps_solve(P, K0, b);
  la_vec_destroy(&b);
  UTIL_CHECK(st);
  UTIL_CHECK(la_mat_apply(K0, ps->d0, ps->f0));
  double *f0 = la_vec_data(ps->f0), m[1] = {0.0};
  for (int i = 0; i < P->n_dir_s; i++) f0[P->dir_s_lid[i]] = 0.0;
  const double *d0 = la_vec_data(ps->d0);
  for (int i = 0; i < fs->nowned; i++) m[0] = fmax(m[0], fabs(d0[i]));
  UTIL_CHECK(util_allreduce_max_double(m, 1));
  ps->d0_max = m[0];
  UTIL_CHECK(la_vec_import(ps->d0_o, ps->d0, fs->import));
  return UTIL_OK;
}

static int ps_create(fsi_problem *P) {
  const config_wall *w = &P->cfg.wall;
  UTIL_CALLOC(P->prestress, 1);
  fsi_prestress *ps = P->prestress;
  ps->p0 = w->prestress_pressure, ps->geometric = w->prestress_geometric;
  const dof_field *fs = &P->field[FSI_DS];
  UTIL_CHECK(la_vec_create(fs->owned, &ps->d0));
  UTIL_CHECK(la_vec_create(fs->overlap, &ps->d0_o));
  UTIL_CHECK(la_vec_create(fs->owned, &ps->f0));
  la_mat K0;
  UTIL_CHECK(la_mat_create(P->blk[FSI_BLK_S].graph, &K0));
  int st = ps_static(P, K0);
  la_mat_destroy(&K0);
  UTIL_CHECK(st);
  if (!ps->geometric) return UTIL_OK;
  UTIL_CHECK(la_mat_create(P->blk[FSI_BLK_S].graph, &ps->kgeo));
  UTIL_CHECK(la_mat_zero(ps->kgeo));
  UTIL_CHECK(fsi_prestress_add_jacobian(P, ps->kgeo));
  UTIL_CHECK(la_mat_assemble(ps->kgeo));
  return UTIL_OK;
}

int fsi_prestress_setup(fsi_problem *P) {
  P->prestress = NULL;
  if (!(P->cfg.wall.prestress_pressure > 0)) return UTIL_OK;
  UTIL_CHECK(ps_create(P));
  const fsi_prestress *ps = P->prestress;
  if (util_rank() == 0)
    util_log(UTIL_LOG_INFO, "prestress: p0 = %g dyne/cm^2, static solve %d GMRES iterations (relative residual "
             "%.2e), inflation removed max |d0| = %.4e cm, geometric stiffness %s", ps->p0, ps->iterations,
             ps->residual, ps->d0_max, ps->geometric ? "on" : "off");
  return UTIL_OK;
}

int fsi_prestress_add_jacobian(fsi_problem *P, la_mat S) {
  const fsi_prestress *ps = P->prestress;
  if (!ps || !ps->geometric) return UTIL_OK;
  const double *d0 = la_vec_data(ps->d0_o);
  UTIL_CHECK(ps_geo_wall(P, d0, S));
  UTIL_CHECK(ps_geo_membrane(P, d0, S));
  return UTIL_OK;
}

int fsi_prestress_add_residual(fsi_problem *P) {
  const fsi_prestress *ps = P->prestress;
  if (!ps) return UTIL_OK;
  UTIL_CHECK(la_vec_axpby(P->res[FSI_DS], 1.0, ps->f0, 1.0));
  if (!ps->kgeo) return UTIL_OK;
  UTIL_CHECK(la_mat_apply(ps->kgeo, P->own[FSI_DS], P->tmp[FSI_DS]));
  UTIL_CHECK(la_vec_axpby(P->res[FSI_DS], 1.0, P->tmp[FSI_DS], 1.0));
  return UTIL_OK;
}

int fsi_prestress_info(const fsi_problem *P, int *iterations, double *residual, double *d0_max) {
  const fsi_prestress *ps = P->prestress;
  *iterations = ps ? ps->iterations : 0, *residual = ps ? ps->residual : 0.0, *d0_max = ps ? ps->d0_max : 0.0;
  return ps != NULL;
}

void fsi_prestress_free(fsi_problem *P) {
  fsi_prestress *ps = P->prestress;
  if (!ps) return;
  if (ps->d0) la_vec_destroy(&ps->d0);
  if (ps->d0_o) la_vec_destroy(&ps->d0_o);
  if (ps->f0) la_vec_destroy(&ps->f0);
  if (ps->kgeo) la_mat_destroy(&ps->kgeo);
  free(ps);
  P->prestress = NULL;
}
