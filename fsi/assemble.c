/* fsi assembly: the monolithic residual and the fluid Jacobian blocks through the element kernels,
 * and the constant blocks S (wall + membrane + Robin) and G (extension) (fsi.h, docs/architecture.md "Block system"). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "backflow.h"
#include "fluid.h"
#include "fsi.h"
#include "geometry.h"
#include "prestress.h"
#include "util/util.h"

/* Element scratch of one problem (reentrant assembly: no static tables). */
struct fsi_scratch {
  fe_tet_p2_table tet;
  fe_tri_p2_table tri;
  fluid_elem_jac fjac;
  double a30[30][30], a18[18][18];
  double *section_q; /* [registry boundary]: flow rate of the `reversed` backflow sections (assemble_section_flow) */
  int nsection_q;
};

int fsi_scratch_create(fsi_scratch **out) {
  *out = util_calloc(1, sizeof **out);
  if (!*out) return UTIL_ERROR(UTIL_ERR_MEMORY, "assembly: no memory for the element scratch (%zu bytes)",
                               sizeof **out);
  return UTIL_OK;
}
void fsi_scratch_free(fsi_scratch **s) {
  if (*s) free((*s)->section_q);
  free(*s);
  *s = NULL;
}

static void tet_xv(const dof_mesh *dm, int t, double xv[4][3]) {
  for (int a = 0; a < 4; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->tet_lnode[10 * t + a] + c];
}
static void tri_xv(const dof_mesh *dm, const int *lnode, double xv[3][3]) {
  for (int a = 0; a < 3; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * lnode[a] + c];
}

/* out[a*nc + c] = overlap values of field f at the nn local nodes lnode[0..nn). */
static void gather(const dof_field *f, const int *lnode, int nn, const double *ovl, double *out) {
  int nc = f->ncomp;
  for (int a = 0; a < nn; a++)
    for (int c = 0; c < nc; c++) {
      int lid = dof_field_lid(f, lnode[a], c);
      out[a * nc + c] = lid >= 0 ? ovl[lid] : 0.0;
    }
}
static void node_gids(const dof_field *f, const int *lnode, int nn, int64_t *g) {
  for (int a = 0; a < nn; a++)
    for (int c = 0; c < f->ncomp; c++) g[a * f->ncomp + c] = dof_field_gid(f, lnode[a], c);
}

int fsi_mono_get(const fsi_problem *P, la_vec X, int f, la_vec xf) {
  const double *x = la_vec_data(X);
  memcpy(la_vec_data(xf), x + P->mono.offset[f], sizeof(double) * (size_t)P->field[f].nowned);
  return UTIL_OK;
}
int fsi_mono_set(const fsi_problem *P, la_vec X, int f, la_vec xf) {
  double *x = la_vec_data(X);
  memcpy(x + P->mono.offset[f], la_vec_data(xf), sizeof(double) * (size_t)P->field[f].nowned);
  return UTIL_OK;
}

static int scatter_state(fsi_problem *P, la_vec X) {
  for (int f = 0; f < FSI_NFIELDS; f++) {
    UTIL_CHECK(fsi_mono_get(P, X, f, P->own[f]));
    UTIL_CHECK(la_vec_import(P->ovl[f], P->own[f], P->field[f].import));
  }
  return UTIL_OK;
}

/* Face f carries a Robin support (registry condition robin with k_s or c_s > 0): its constants. */
static int robin_face(const fsi_problem *P, int f, double *ks, double *cs, int *normal) {
  const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, P->dm.face_tag[f]);
  if (!b || b->condition != CONFIG_COND_ROBIN) return 0;
  *ks = b->robin_stiffness, *cs = b->robin_damping, *normal = b->robin_components == CONFIG_ROBIN_NORMAL;
  return *ks > 0 || *cs > 0;
}

/* ---- fluid: residual, Jacobian blocks, Neumann loads ----------------------------------------- */
static int assemble_sections(fsi_problem *P, int jac);

/* fluid_element failed on local tet t (an inverted ALE map, J <= 0): the same status with a message that
 * names the element (global id), its region, its centroid in the reference configuration and the time being
 * solved (the run adds the step and a hint, docs/running.md "Robust solves"). */
static int fluid_element_failed(const fsi_problem *P, int t, int st, const double xv[4][3]) {
  const dof_mesh *dm = &P->dm;
  char cause[512];
  snprintf(cause, sizeof cause, "%s", util_error_cause());
  util_error_clear();
  const fsi_registry_region_info *reg = fsi_registry_region(&P->reg, dm->tet_region[t]);
  double c[3];
  for (int k = 0; k < 3; k++) c[k] = 0.25 * (xv[0][k] + xv[1][k] + xv[2][k] + xv[3][k]);
  return util_error(st, __func__, __FILE__, __LINE__,
                    "%s in fluid element %lld (region %s, centroid (%.4g, %.4g, %.4g) cm) at t = %.6g s (dt = %.4g s)",
                    cause, (long long)dm->tet_gid[t],
                    reg ? reg->name : "?", c[0], c[1], c[2], P->time, P->bdf.dt);
}

static int assemble_fluid(fsi_problem *P, int jac) {
  const dof_mesh *dm = &P->dm;
  fluid_params prm = {P->cfg.fluid.density, P->cfg.fluid.viscosity, P->bdf.a[0], P->bdf.dt};
  fe_quad q;
  UTIL_CHECK(fluid_quadrature(&q));
  fsi_scratch *W = P->ws; /* per-problem element scratch (reentrant: no static tables) */

  const double *uo = la_vec_data(P->ovl[FSI_U]), *po = la_vec_data(P->ovl[FSI_P]);
  const double *dfo = la_vec_data(P->ovl[FSI_DF]), *uh = la_vec_data(P->uhist_o), *dh = la_vec_data(P->dhist_o);
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    double xv[4][3], u[10][3], p[4], df[10][3], uhist[10][3], dhist[10][3], Ru[30], Rp[4];
    const int *ln = &dm->tet_lnode[10 * t];
    tet_xv(dm, t, xv);
    UTIL_CHECK(fe_tet_p2_eval(xv, &q, &W->tet));
    gather(&P->field[FSI_U], ln, 10, uo, &u[0][0]);
    gather(&P->field[FSI_P], ln, 4, po, p);
    gather(&P->field[FSI_DF], ln, 10, dfo, &df[0][0]);
    gather(&P->field[FSI_U], ln, 10, uh, &uhist[0][0]);
    gather(&P->field[FSI_DF], ln, 10, dh, &dhist[0][0]);
    int st = fluid_element(&prm, &W->tet, u, p, df, uhist, dhist, Ru, Rp, jac ? &W->fjac : NULL, P->shape_derivatives);
    if (st == UTIL_ERR_SOLVER) return fluid_element_failed(P, t, st, xv); /* J <= 0 */
    if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
    int64_t gu[30], gp[4], gd[30];
    node_gids(&P->field[FSI_U], ln, 10, gu);
    node_gids(&P->field[FSI_P], ln, 4, gp);
    node_gids(&P->field[FSI_DF], ln, 10, gd);
    UTIL_CHECK(la_vec_sum_values(P->res[FSI_U], 30, gu, Ru));
    UTIL_CHECK(la_vec_sum_values(P->res[FSI_P], 4, gp, Rp));
    if (!jac) continue;
    UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_F].mat, 30, gu, 30, gu, &W->fjac.F[0][0]));
    UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_BT].mat, 30, gu, 4, gp, &W->fjac.Bt[0][0]));
    UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_B].mat, 4, gp, 30, gu, &W->fjac.B[0][0]));
    if (P->shape_derivatives) {
      UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_SDU].mat, 30, gu, 30, gd, &W->fjac.SDu[0][0]));
      UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_SDP].mat, 4, gp, 30, gd, &W->fjac.SDp[0][0]));
    }
  }
  UTIL_CHECK(assemble_sections(P, jac));
  return UTIL_OK;
}

/* Backflow stabilisation of one section face (backflow.h, docs/formulation-fluid.md "Backflow
 * stabilisation"): R_u += -(beta rho/2) int min(u.n, 0) (P u).v of the boundary's beta and form added to Rf,
 * its exact Jacobian to F. The face table W->tri is evaluated; d_f = 0 on the sections, so no shape
 * derivative. */
_Static_assert((int)CONFIG_BACKFLOW_INERTIAL == (int)FSI_BACKFLOW_INERTIAL &&
                   (int)CONFIG_BACKFLOW_TANGENTIAL == (int)FSI_BACKFLOW_TANGENTIAL &&
                   (int)CONFIG_BACKFLOW_REVERSED == (int)FSI_BACKFLOW_REVERSED,
               "[boundary NAME] backflow_form stores the kernel's form");
static int assemble_backflow(fsi_problem *P, const fsi_registry_boundary_info *b, const int *ln, const int64_t g[18],
                             double Rf[18], int jac) {
  fsi_scratch *W = P->ws;
  double ue[6][3];
  gather(&P->field[FSI_U], ln, 6, la_vec_data(P->ovl[FSI_U]), &ue[0][0]);
  if (jac) memset(W->a18, 0, sizeof W->a18);
  int i = (int)(b - P->reg.boundary);
  int form = fsi_backflow_section_form(b->backflow_form, i < W->nsection_q ? W->section_q[i] : 0.0);
  if (b->backflow > 0) fsi_backflow_face(&W->tri, form, b->backflow, P->cfg.fluid.density, ue, Rf, jac ? W->a18 : NULL);
  /* the surface-gradient regularisation int c rho h^2 (-u.n)_+ grad_G u : grad_G v (backflow.h) */
  if (b->backflow_gradient > 0)
    fsi_backflow_gradient_face(&W->tri, b->backflow_gradient, P->cfg.fluid.density, ue, Rf, jac ? W->a18 : NULL);
  if (jac) UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_F].mat, 18, g, 18, g, &W->a18[0][0]));
  return UTIL_OK;
}

/* A boundary whose backflow term needs its flow rate (backflow_form = reversed). */
static int section_needs_flow(const fsi_registry_boundary_info *b) {
  return b && fsi_registry_condition_is_fluid(b->condition) && b->backflow > 0 &&
         b->backflow_form == CONFIG_BACKFLOW_REVERSED;
}

/* This rank's part of W->section_q[i] = int u.n over registry boundary i (`reversed` sections only). */
static int section_flow_local(fsi_problem *P) {
  const dof_mesh *dm = &P->dm;
  fsi_scratch *W = P->ws;
  fe_quad q2;
  UTIL_CHECK(fe_quad_tri(4, &q2)); /* the rule of assemble_sections */
  for (int f = 0; f < dm->nface; f++) {
    const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, dm->face_tag[f]);
    if (!section_needs_flow(b)) continue;
    const int *ln = &dm->face_lnode[6 * f];
    double xv[3][3], ue[6][3];
    tri_xv(dm, ln, xv);
    UTIL_CHECK(fe_tri_p2_eval(xv, &q2, &W->tri));
    gather(&P->field[FSI_U], ln, 6, la_vec_data(P->ovl[FSI_U]), &ue[0][0]);
    W->section_q[b - P->reg.boundary] += fsi_backflow_face_flow(&W->tri, ue);
  }
  return UTIL_OK;
}

/* The flow rates of the `reversed` backflow sections at the current iterate (backflow.h
 * FSI_BACKFLOW_REVERSED; each face belongs to one rank, then one allreduce). Collective; nothing to do
 * (and no communication) when no section uses the form (the registry is the same on every rank). */
static int assemble_section_flow(fsi_problem *P) {
  fsi_scratch *W = P->ws;
  int nb = fsi_registry_nboundary(&P->reg), any = 0;
  for (int i = 0; i < nb; i++) any |= section_needs_flow(&P->reg.boundary[i]);
  if (!any) return UTIL_OK;
  int st = UTIL_OK;
  if (W->nsection_q < nb) {
    free(W->section_q), W->nsection_q = 0;
    W->section_q = util_calloc((size_t)nb, sizeof *W->section_q);
    if (W->section_q) W->nsection_q = nb;
    else st = UTIL_ERROR(UTIL_ERR_MEMORY, "assembly: no memory for %d section flow rates", nb);
  }
  if (!st) memset(W->section_q, 0, (size_t)nb * sizeof *W->section_q), st = section_flow_local(P);
  st = util_agree(st);
  if (!st) st = util_allreduce_sum_double(W->section_q, nb);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Inlet/outlet loads on the fluid momentum rows (d_f = 0 on the sections: reference geometry), p the gauge
 * load p(t) - p_ref (docs/registry.md "Reference pressure"):
 *   kind = normal_stress   sigma n = -p n:            R_u += int p n.v
 *   kind = total_pressure  paper eq. 24:             R_u += int (p - rho/2 |u|^2) n.v,
 *     with its Jacobian dR[a,c]/du[b,j] = -rho int u_j phi_b n_c phi_a added to F;
 *   and on a boundary with backflow = beta > 0 the backflow stabilisation (assemble_backflow). */
static int assemble_sections(fsi_problem *P, int jac) {
  const dof_mesh *dm = &P->dm;
  fe_quad q2;
  UTIL_CHECK(fe_quad_tri(4, &q2));
  fsi_scratch *W = P->ws;
  const double rho = P->cfg.fluid.density, *uo = la_vec_data(P->ovl[FSI_U]);
  for (int f = 0; f < dm->nface; f++) {
    /* every fluid boundary of the registry: normal_stress or total_pressure with its own p(t) (flow_rate
     * sections are Dirichlet rows: fsi/profile.h) */
    const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, dm->face_tag[f]);
    /* loads: the pressure sections and the 0D outlets (a flow_rate section's rows are Dirichlet rows) */
    if (!b || !(fsi_registry_condition_is_pressure(b->condition) || fsi_registry_condition_is_zerod(b->condition)))
      continue;
    int total = b->condition == CONFIG_COND_TOTAL_PRESSURE;
    /* the gauge load p - p_ref of the step [t^n, t^{n+1}] (docs/registry.md "Waveforms": a pulse's step
     * average; "Reference pressure": the fluid's pressure unknown is p - p_ref) */
    double pv = fsi_registry_load_step(b, P->time - P->bdf.dt, P->time), xv[3][3], Rf[18];
    int zk = fsi_outlets_index(&P->zd, b->tag);
    /* a 0D outlet: P = alpha Q + beta (fsi/zerod.h (Z2)), absolute, loaded as P - p_ref; its Jacobian is
     * low-rank and p_ref-free */
    if (zk >= 0) pv = P->zd.P[zk] - b->reference_pressure;
    if (pv == 0.0 && !total && !(b->backflow > 0) && !(b->backflow_gradient > 0)) continue;
    const int *ln = &dm->face_lnode[6 * f];
    tri_xv(dm, ln, xv);
    UTIL_CHECK(fe_tri_p2_eval(xv, &q2, &W->tri));
    fluid_neumann_face(&W->tri, pv, Rf);
    int64_t g[18];
    node_gids(&P->field[FSI_U], ln, 6, g);
    if (total) {
      double (*A)[18] = W->a18;
      double ue[6][3];
      gather(&P->field[FSI_U], ln, 6, uo, &ue[0][0]);
      memset(A, 0, sizeof W->a18);
      const double *n = W->tri.geom.n;
      for (int qp = 0; qp < W->tri.npts; qp++) {
        double uq[3] = {0, 0, 0};
        for (int b = 0; b < 6; b++)
          for (int j = 0; j < 3; j++) uq[j] += W->tri.phi2[qp][b] * ue[b][j];
        double w = W->tri.wda[qp], u2 = uq[0] * uq[0] + uq[1] * uq[1] + uq[2] * uq[2];
        for (int a = 0; a < 6; a++)
          for (int c = 0; c < 3; c++) {
            Rf[3 * a + c] -= w * 0.5 * rho * u2 * n[c] * W->tri.phi2[qp][a];
            for (int b = 0; jac && b < 6; b++)
              for (int j = 0; j < 3; j++) A[3 * a + c][3 * b + j] -= w * rho * uq[j] * W->tri.phi2[qp][b] * n[c] * W->tri.phi2[qp][a];
          }
      }
      if (jac) UTIL_CHECK(la_mat_sum_block(P->blk[FSI_BLK_F].mat, 18, g, 18, g, &A[0][0]));
    }
    if (b->backflow > 0 || b->backflow_gradient > 0) UTIL_CHECK(assemble_backflow(P, b, ln, g, Rf, jac));
    UTIL_CHECK(la_vec_sum_values(P->res[FSI_U], 18, g, Rf));
  }
  return UTIL_OK;
}

/* ---- wall, membrane and Robin residuals (their Jacobian is the constant S) ---------------------- */
static int assemble_wall(fsi_problem *P) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fs = &P->field[FSI_DS];
  double c_a = timeint_accel_coeff(&P->bdf), c_v = timeint_velocity_coeff(&P->bdf);
  const double *d = la_vec_data(P->ovl[FSI_DS]), *ah = la_vec_data(P->ahist_o), *vh = la_vec_data(P->vhist_o);
  fe_quad q, q2;
  UTIL_CHECK(wall_quadrature(&q));
  UTIL_CHECK(membrane_quadrature(&q2));
  fsi_scratch *W = P->ws;

  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    const int *ln = &dm->tet_lnode[10 * t];
    double xv[4][3], de[30], ae[30], R[30];
    wall_material mat;
    UTIL_CHECK(fsi_registry_wall_material(&P->reg, dm->tet_region[t], &mat));
    tet_xv(dm, t, xv);
    UTIL_CHECK(fe_tet_p2_eval(xv, &q, &W->tet));
    gather(fs, ln, 10, d, de);
    gather(fs, ln, 10, ah, ae);
    wall_residual(&W->tet, &mat, c_a, de, ae, R);
    int64_t g[30];
    node_gids(fs, ln, 10, g);
    UTIL_CHECK(la_vec_sum_values(P->res[FSI_DS], 30, g, R));
  }
  for (int e = 0; e < dm->niface; e++) {
    if (!(P->membrane_tri[e].h > 0)) continue;
    const int *ln = &dm->iface_lnode[6 * e];
    double xv[3][3], de[18], ae[18], R[18];
    tri_xv(dm, ln, xv);
    UTIL_CHECK(fe_tri_p2_eval(xv, &q2, &W->tri));
    gather(fs, ln, 6, d, de);
    gather(fs, ln, 6, ah, ae);
    membrane_residual_pts(&W->tri, FSI_MEMBRANE_QP(P, e), c_a, de, ae, R);
    int64_t g[18];
    node_gids(fs, ln, 6, g);
    UTIL_CHECK(la_vec_sum_values(P->res[FSI_DS], 18, g, R));
  }
  for (int f = 0; f < dm->nface; f++) {
    double ks, cs;
    int nrm;
    if (!robin_face(P, f, &ks, &cs, &nrm)) continue;
    const int *ln = &dm->face_lnode[6 * f];
    double xv[3][3], de[18], ve[18], R[18];
    tri_xv(dm, ln, xv);
    UTIL_CHECK(fe_tri_p2_eval(xv, &q2, &W->tri));
    gather(fs, ln, 6, d, de);
    gather(fs, ln, 6, vh, ve);
    (nrm ? wall_robin_normal_residual : wall_robin_residual)(&W->tri, ks, cs, c_v, de, ve, R);
    int64_t g[18];
    node_gids(fs, ln, 6, g);
    UTIL_CHECK(la_vec_sum_values(P->res[FSI_DS], 18, g, R));
  }
  return UTIL_OK;
}

/* y += A x (A a block, x and y field owned vectors; tmp of y's field as scratch). */
static int add_apply(fsi_problem *P, int b, la_vec x, la_vec y) {
  la_vec t = P->tmp[P->blk[b].row];
  UTIL_CHECK(la_mat_apply(P->blk[b].mat, x, t));
  UTIL_CHECK(la_vec_axpby(y, 1.0, t, 1.0));
  return UTIL_OK;
}

/* The linear rows and terms: C1t lambda, -lambda on the wall, the kinematic row and the geometry row. */
static int assemble_linear(fsi_problem *P) {
  double *ru = la_vec_data(P->res[FSI_U]), *rs = la_vec_data(P->res[FSI_DS]);
  const double *u = la_vec_data(P->own[FSI_U]), *d = la_vec_data(P->own[FSI_DS]);
  for (int i = 0; i < P->n_dir_u; i++) ru[P->dir_u_lid[i]] = u[P->dir_u_lid[i]];
  fsi_profile_apply(&P->inflow, &P->reg, P->time, ru); /* flow_rate rows: R = u - Q(t^{n+1}) g (fsi/profile.h) */
  for (int i = 0; i < P->n_dir_s; i++) rs[P->dir_s_lid[i]] = d[P->dir_s_lid[i]];
  UTIL_CHECK(add_apply(P, FSI_BLK_C1T, P->own[FSI_LAM], P->res[FSI_U]));
  UTIL_CHECK(add_apply(P, FSI_BLK_C1ST, P->own[FSI_LAM], P->res[FSI_DS]));
  /* lambda row: u - (c_v d_s + v_hist) */
  UTIL_CHECK(la_vec_set(P->res[FSI_LAM], 0.0));
  UTIL_CHECK(add_apply(P, FSI_BLK_C1, P->own[FSI_U], P->res[FSI_LAM]));
  UTIL_CHECK(add_apply(P, FSI_BLK_C2, P->own[FSI_DS], P->res[FSI_LAM]));
  const dof_field *lam = &P->field[FSI_LAM];
  double *rl = la_vec_data(P->res[FSI_LAM]);
  const double *vh = la_vec_data(P->vhist_o);
  for (int i = 0; i < lam->nowned_nodes; i++)
    for (int c = 0; c < 3; c++) rl[3 * i + c] -= vh[dof_field_lid(&P->field[FSI_DS], lam->owned_lnode[i], c)];
  /* geometry row: G d_f + C3 d_s */
  UTIL_CHECK(la_mat_apply(P->blk[FSI_BLK_G].mat, P->own[FSI_DF], P->res[FSI_DF]));
  UTIL_CHECK(add_apply(P, FSI_BLK_C3, P->own[FSI_DS], P->res[FSI_DF]));
  return UTIL_OK;
}

int fsi_assemble(fsi_problem *P, la_vec X, la_vec R, int jac) {
  UTIL_CHECK(scatter_state(P, X));
  for (int f = 0; f < FSI_NFIELDS; f++) UTIL_CHECK(la_vec_set(P->res[f], 0.0));
  const int fluid_blocks[] = {FSI_BLK_F, FSI_BLK_BT, FSI_BLK_B, FSI_BLK_SDU, FSI_BLK_SDP};
  if (jac)
    for (int k = 0; k < 5; k++) UTIL_CHECK(la_mat_zero(P->blk[fluid_blocks[k]].mat));
  UTIL_CHECK(fsi_outlets_pressures(P)); /* collective, so before the fluid loop that may fail on one rank */
  UTIL_CHECK(assemble_section_flow(P)); /* collective, before the fluid loop (which may stop on one rank) */
  UTIL_CHECK(util_agree(assemble_fluid(P, jac)));
  UTIL_CHECK(assemble_wall(P));
  for (int f = 0; f < FSI_NFIELDS; f++) UTIL_CHECK(la_vec_assemble(P->res[f]));
  UTIL_CHECK(fsi_prestress_add_residual(P)); /* owned: f0 + K_geo d_s (fsi/prestress.h) */
  if (jac) {
    for (int k = 0; k < 5; k++) UTIL_CHECK(la_mat_assemble(P->blk[fluid_blocks[k]].mat));
    UTIL_CHECK(la_mat_set_rows_identity(P->blk[FSI_BLK_F].mat, P->n_dir_u, P->dir_u_gid));
    UTIL_CHECK(la_mat_set_rows_zero(P->blk[FSI_BLK_BT].mat, P->n_dir_u, P->dir_u_gid));
    UTIL_CHECK(la_mat_set_rows_zero(P->blk[FSI_BLK_SDU].mat, P->n_dir_u, P->dir_u_gid));
  }
  UTIL_CHECK(assemble_linear(P));
  if (R)
    for (int f = 0; f < FSI_NFIELDS; f++) UTIL_CHECK(fsi_mono_set(P, R, f, P->res[f]));
  return UTIL_OK;
}

/* ---- constant blocks ------------------------------------------------------------------------------ */
/* The wall, membrane and Robin element blocks with the coefficients c_a, c_v summed into S (zeroed first;
 * not assembled). */
static int structure_blocks(fsi_problem *P, la_mat S, double c_a, double c_v) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fs = &P->field[FSI_DS];
  UTIL_CHECK(la_mat_zero(S));
  fe_quad q, q2;
  UTIL_CHECK(wall_quadrature(&q));
  UTIL_CHECK(membrane_quadrature(&q2));
  fsi_scratch *W = P->ws;

  double (*A)[30] = W->a30, (*A2)[18] = W->a18;
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    double xv[4][3];
    wall_material mat;
    UTIL_CHECK(fsi_registry_wall_material(&P->reg, dm->tet_region[t], &mat));
    tet_xv(dm, t, xv);
    UTIL_CHECK(fe_tet_p2_eval(xv, &q, &W->tet));
    wall_jacobian(&W->tet, &mat, c_a, A);
    int64_t g[30];
    node_gids(fs, &dm->tet_lnode[10 * t], 10, g);
    UTIL_CHECK(la_mat_sum_block(S, 30, g, 30, g, &A[0][0]));
  }
  for (int e = 0; e < dm->niface; e++) {
    if (!(P->membrane_tri[e].h > 0)) continue;
    double xv[3][3];
    tri_xv(dm, &dm->iface_lnode[6 * e], xv);
    UTIL_CHECK(fe_tri_p2_eval(xv, &q2, &W->tri));
    membrane_jacobian_pts(&W->tri, FSI_MEMBRANE_QP(P, e), c_a, A2);
    int64_t g[18];
    node_gids(fs, &dm->iface_lnode[6 * e], 6, g);
    UTIL_CHECK(la_mat_sum_block(S, 18, g, 18, g, &A2[0][0]));
  }
  for (int f = 0; f < dm->nface; f++) {
    double ks, cs, xv[3][3];
    int nrm;
    if (!robin_face(P, f, &ks, &cs, &nrm)) continue;
    tri_xv(dm, &dm->face_lnode[6 * f], xv);
    UTIL_CHECK(fe_tri_p2_eval(xv, &q2, &W->tri));
    (nrm ? wall_robin_normal_jacobian : wall_robin_jacobian)(&W->tri, ks, cs, c_v, A2);
    int64_t g[18];
    node_gids(fs, &dm->face_lnode[6 * f], 6, g);
    UTIL_CHECK(la_mat_sum_block(S, 18, g, 18, g, &A2[0][0]));
  }
  return UTIL_OK;
}

int fsi_assemble_structure_static(fsi_problem *P, la_mat K) {
  UTIL_CHECK(structure_blocks(P, K, 0.0, 0.0));
  UTIL_CHECK(la_mat_assemble(K));
  UTIL_CHECK(la_mat_set_rows_identity(K, P->n_dir_s, P->dir_s_gid));
  return UTIL_OK;
}

int fsi_assemble_structure(fsi_problem *P) {
  la_mat S = P->blk[FSI_BLK_S].mat;
  UTIL_CHECK(structure_blocks(P, S, timeint_accel_coeff(&P->bdf), timeint_velocity_coeff(&P->bdf)));
  UTIL_CHECK(fsi_prestress_add_jacobian(P, S)); /* geometric stiffness of the prestress, if on */
  UTIL_CHECK(la_mat_assemble(S));
  UTIL_CHECK(la_mat_set_rows_identity(S, P->n_dir_s, P->dir_s_gid));
  UTIL_CHECK(la_mat_set_rows_zero(P->blk[FSI_BLK_C1ST].mat, P->n_dir_s, P->dir_s_gid));
  return UTIL_OK;
}

int fsi_assemble_geometry(fsi_problem *P) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fd = &P->field[FSI_DF];
  la_mat G = P->blk[FSI_BLK_G].mat;
  /* V_0 = mean fluid tet volume */
  double vol[2] = {0, 0};
  for (int t = 0; t < dm->ntet; t++)
    if (dm->tet_kind[t] == MESH_KIND_FLUID) {
      double xv[4][3];
      tet_xv(dm, t, xv);
      fe_tet_geom g;
      UTIL_CHECK(fe_tet_geometry(xv, &g));
      vol[0] += g.detJ / 6, vol[1] += 1;
    }
  UTIL_CHECK(util_allreduce_sum_double(vol, 2));
  geometry_params gp;
  int kind = P->cfg.geometry.extension == CONFIG_EXTENSION_ELASTIC ? GEOMETRY_ELASTIC : GEOMETRY_HARMONIC;
  UTIL_CHECK(geometry_params_init(kind, 1.0, P->cfg.geometry.poisson, P->cfg.geometry.chi,
                                  vol[1] > 0 ? vol[0] / vol[1] : 1.0, &gp));
  UTIL_CHECK(la_mat_zero(G));
  fe_quad q;
  UTIL_CHECK(geometry_quadrature(&q));
  fsi_scratch *W = P->ws;
  double (*A)[30] = W->a30;
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    double xv[4][3];
    tet_xv(dm, t, xv);
    UTIL_CHECK(fe_tet_p2_eval(xv, &q, &W->tet));
    geometry_matrix(&W->tet, &gp, A);
    int64_t g[30];
    node_gids(fd, &dm->tet_lnode[10 * t], 10, g);
    UTIL_CHECK(la_mat_sum_block(G, 30, g, 30, g, &A[0][0]));
  }
  UTIL_CHECK(la_mat_assemble(G));
  /* identity rows on Gamma (coupled and rings) and on every fluid section (every fluid-face condition of the
   * registry: pressure sections, 0D outlets, flow-rate sections), so d_f = 0 there */
  int n = 0;
  int64_t *gid;
  int *lid;
  const unsigned sections = fsi_registry_fluid_conditions();
  UTIL_ALLOC(gid, fd->nowned + 1);
  UTIL_ALLOC(lid, fd->nowned + 1);
  for (int i = 0; i < fd->nowned_nodes; i++) {
    int l = fd->owned_lnode[i];
    const int *tags = NULL;
    int nt = dof_mesh_node_faces(&P->dm, l, &tags);
    if ((P->dm.node_flags[l] & DOF_NODE_FACE(MESH_FACE_INTERFACE)) || fsi_registry_tags_match(&P->reg, tags, nt, sections))
      for (int c = 0; c < 3; c++) gid[n++] = dof_field_gid(fd, l, c);
  }
  int st = la_mat_set_rows_identity(G, n, gid);
  free(gid), free(lid);
  UTIL_CHECK(st);
  return UTIL_OK;
}

/* ---- energy (eq. 25) ------------------------------------------------------------------------------ */
static int owned_to_overlap(fsi_problem *P, int f, const double *y, la_vec out) {
  memcpy(la_vec_data(P->tmp[f]), y, sizeof(double) * (size_t)P->field[f].nowned);
  UTIL_CHECK(la_vec_import(out, P->tmp[f], P->field[f].import));
  return UTIL_OK;
}

int fsi_energy(fsi_problem *P, const fsi_state *S, double e[5]) {
  UTIL_CHECK(fsi_energy_state(P, la_vec_data(S->h[FSI_H_U][0]), la_vec_data(S->h[FSI_H_DF][0]),
                              la_vec_data(S->h[FSI_H_DS][0]), la_vec_data(S->h[FSI_H_VS][0]), e));
  return UTIL_OK;
}

int fsi_energy_state(fsi_problem *P, const double *u_own, const double *df_own, const double *ds_own,
                     const double *vs_own, double e[5]) {
  const dof_mesh *dm = &P->dm;
  la_vec uo = P->ovl[FSI_U], dfo = P->ovl[FSI_DF], dso = P->ovl[FSI_DS], vso;
  UTIL_CHECK(la_vec_create(P->field[FSI_DS].overlap, &vso));
  UTIL_CHECK(owned_to_overlap(P, FSI_U, u_own, uo));
  UTIL_CHECK(owned_to_overlap(P, FSI_DF, df_own, dfo));
  UTIL_CHECK(owned_to_overlap(P, FSI_DS, ds_own, dso));
  UTIL_CHECK(owned_to_overlap(P, FSI_DS, vs_own, vso));
  fluid_params prm = {P->cfg.fluid.density, P->cfg.fluid.viscosity, 1.0, 1.0};
  fe_quad qf, qw, qm;
  UTIL_CHECK(fluid_quadrature(&qf));
  UTIL_CHECK(wall_quadrature(&qw));
  UTIL_CHECK(membrane_quadrature(&qm));
  fsi_scratch *W = P->ws;

  for (int k = 0; k < 5; k++) e[k] = 0;
  const double *u = la_vec_data(uo), *df = la_vec_data(dfo), *d = la_vec_data(dso), *v = la_vec_data(vso);
  int st = UTIL_OK;
  for (int t = 0; t < dm->ntet && !st; t++) {
    const int *ln = &dm->tet_lnode[10 * t];
    double xv[4][3];
    tet_xv(dm, t, xv);
    if (dm->tet_kind[t] == MESH_KIND_FLUID) {
      double ue[10][3], de[10][3], kin, dis;
      st = fe_tet_p2_eval(xv, &qf, &W->tet);
      gather(&P->field[FSI_U], ln, 10, u, &ue[0][0]);
      gather(&P->field[FSI_DF], ln, 10, df, &de[0][0]);
      if (!st) st = fluid_element_energy(&prm, &W->tet, ue, de, &kin, &dis);
      e[0] += kin;
    } else {
      double de[30], ve[30];
      wall_material mat;
      st = fsi_registry_wall_material(&P->reg, dm->tet_region[t], &mat);
      if (!st) st = fe_tet_p2_eval(xv, &qw, &W->tet);
      gather(&P->field[FSI_DS], ln, 10, d, de);
      gather(&P->field[FSI_DS], ln, 10, v, ve);
      e[1] += wall_kinetic_energy(&W->tet, mat.rho, ve);
      e[2] += wall_elastic_energy(&W->tet, &mat, de);
    }
  }
  for (int f = 0; !st && f < dm->niface; f++) {
    const membrane_material *mm = &P->membrane_tri[f];
    if (!(mm->h > 0)) continue;
    const int *ln = &dm->iface_lnode[6 * f];
    double xv[3][3], de[18], ve[18];
    tri_xv(dm, ln, xv);
    st = fe_tri_p2_eval(xv, &qm, &W->tri);
    gather(&P->field[FSI_DS], ln, 6, d, de);
    gather(&P->field[FSI_DS], ln, 6, v, ve);
    e[3] += membrane_elastic_energy_pts(&W->tri, FSI_MEMBRANE_QP(P, f), de) +
            membrane_kinetic_energy_pts(&W->tri, FSI_MEMBRANE_QP(P, f), ve);
  }
  la_vec_destroy(&vso);
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(util_allreduce_sum_double(e, 4));
  e[4] = e[0] + e[1] + e[2] + e[3];
  return UTIL_OK;
}
