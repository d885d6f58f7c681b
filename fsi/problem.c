/* fsi problem: distributed mesh, the five fields, the monolithic map, the block graphs and matrices,
 * Dirichlet sets and the assembly workspace (fsi.h; docs/architecture.md). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "geometry.h"
#include "prestress.h"
#include "util/util.h"

static const char *const BLOCK_NAMES[FSI_NBLOCKS] = {"F", "Bt", "B", "SDu", "SDp", "S", "G",
                                                     "C1", "C1t", "C2", "C1s_t", "C3"};
static const int BLOCK_RC[FSI_NBLOCKS][2] = {
    {FSI_U, FSI_U},  {FSI_U, FSI_P},    {FSI_P, FSI_U},   {FSI_U, FSI_DF},  {FSI_P, FSI_DF},  {FSI_DS, FSI_DS},
    {FSI_DF, FSI_DF}, {FSI_LAM, FSI_U}, {FSI_U, FSI_LAM}, {FSI_LAM, FSI_DS}, {FSI_DS, FSI_LAM}, {FSI_DF, FSI_DS}};

/* This rank's part of the mesh and the restart fingerprint (fsi_case_dof_mesh: in memory from rank 0, or read
 * from an offline-partitioned directory; docs/parallel.md). */
static int problem_mesh(const config *c, fsi_problem *P) {
  fsi_mesh_info info;
  UTIL_CHECK(fsi_case_dof_mesh(c, &P->dm, &info));
  P->mesh_fingerprint = info.fingerprint;
  return UTIL_OK;
}

static int problem_fields(fsi_problem *P) {
  dof_mesh *dm = &P->dm;
  UTIL_CHECK(dof_field_create(dm, "u", 2, 3, DOF_KIND_FLUID, &P->field[FSI_U]));
  UTIL_CHECK(dof_field_create(dm, "p", 1, 1, DOF_KIND_FLUID, &P->field[FSI_P]));
  UTIL_CHECK(dof_field_create(dm, "d_s", 2, 3, DOF_KIND_SOLID, &P->field[FSI_DS]));
  char *in_set;
  UTIL_CALLOC(in_set, dm->nnode + 1);
  for (int l = 0; l < dm->nnode; l++) in_set[l] = (dm->node_flags[l] & DOF_NODE_COUPLED) ? 1 : 0;
  int st = dof_field_create_nodeset(dm, "lambda", 3, in_set, &P->field[FSI_LAM]);
  free(in_set);
  UTIL_CHECK(st);
  UTIL_CHECK(dof_field_create(dm, "d_f", 2, 3, DOF_KIND_FLUID, &P->field[FSI_DF]));
  const dof_field *f[FSI_NFIELDS];
  for (int i = 0; i < FSI_NFIELDS; i++) f[i] = &P->field[i];
  UTIL_CHECK(dof_mono_create(f, FSI_NFIELDS, &P->mono));
  return UTIL_OK;
}

static int problem_vectors(fsi_problem *P) {
  UTIL_CHECK(fsi_scratch_create(&P->ws));
  for (int i = 0; i < FSI_NFIELDS; i++) {
    UTIL_CHECK(la_vec_create(P->field[i].owned, &P->own[i]));
    UTIL_CHECK(la_vec_create(P->field[i].overlap, &P->ovl[i]));
    UTIL_CHECK(la_vec_create(P->field[i].owned, &P->res[i]));
    UTIL_CHECK(la_vec_create(P->field[i].owned, &P->tmp[i]));
  }
  UTIL_CHECK(la_vec_create(P->field[FSI_U].overlap, &P->uhist_o));
  UTIL_CHECK(la_vec_create(P->field[FSI_DF].overlap, &P->dhist_o));
  UTIL_CHECK(la_vec_create(P->field[FSI_DS].overlap, &P->ahist_o));
  UTIL_CHECK(la_vec_create(P->field[FSI_DS].overlap, &P->vhist_o));
  return UTIL_OK;
}

/* Node sets of the Dirichlet rows: ring nodes (Gamma on a section, both sides Dirichlet) and the nodes of
 * every boundary whose condition is `clamped` (registry). */
enum { PROBLEM_RING = 0, PROBLEM_CLAMPED = 1 };
static int problem_node_in(const fsi_problem *P, int l, int set) {
  if (set == PROBLEM_RING) return (P->dm.node_flags[l] & DOF_NODE_RING) != 0;
  const int *tags = NULL;
  int n = dof_mesh_node_faces(&P->dm, l, &tags);
  return fsi_registry_tags_match(&P->reg, tags, n, FSI_REGISTRY_COND(CONFIG_COND_CLAMPED));
}

/* Owned DoFs (gid and owned lid) of the nodes of field f in node set `set`. */
static int problem_dirichlet(const fsi_problem *P, int f, int set, int *n, int64_t **gid, int **lid) {
  const dof_field *fd = &P->field[f];
  UTIL_ALLOC(*gid, fd->nowned + 1);
  UTIL_ALLOC(*lid, fd->nowned + 1);
  *n = 0;
  for (int i = 0; i < fd->nowned_nodes; i++) {
    int l = fd->owned_lnode[i];
    if (!problem_node_in(P, l, set)) continue;
    for (int c = 0; c < fd->ncomp; c++) {
      (*gid)[*n] = dof_field_gid(fd, l, c);
      (*lid)[*n] = fd->ncomp * i + c;
      (*n)++;
    }
  }
  return UTIL_OK;
}

static int problem_blocks(fsi_problem *P) {
  for (int b = 0; b < FSI_NBLOCKS; b++) {
    P->blk[b].name = BLOCK_NAMES[b];
    P->blk[b].row = BLOCK_RC[b][0];
    P->blk[b].col = BLOCK_RC[b][1];
  }
  const int tet_blocks[] = {FSI_BLK_F, FSI_BLK_BT, FSI_BLK_B, FSI_BLK_SDU, FSI_BLK_SDP, FSI_BLK_S, FSI_BLK_G};
  for (int k = 0; k < 7; k++) {
    fsi_block *B = &P->blk[tet_blocks[k]];
    int kind = tet_blocks[k] == FSI_BLK_S ? DOF_KIND_SOLID : DOF_KIND_FLUID;
    UTIL_CHECK(dof_graph_tets(&P->dm, &P->field[B->row], &P->field[B->col], kind, &B->graph));
  }
  UTIL_CHECK(fsi_coupling_create(P));
  for (int b = 0; b < FSI_NBLOCKS; b++)
    if (!P->blk[b].mat) UTIL_CHECK(la_mat_create(P->blk[b].graph, &P->blk[b].mat));
  return UTIL_OK;
}

int fsi_problem_create(const config *c, fsi_problem *P) {
  memset(P, 0, sizeof *P);
  P->cfg = *c;
  P->shape_derivatives = c->newton.shape_derivatives;
  UTIL_CHECK(problem_mesh(c, P));
  UTIL_CHECK(problem_fields(P));
  UTIL_CHECK(problem_vectors(P));
  UTIL_CHECK(membrane_material_init(c->membrane.young, c->membrane.poisson, c->membrane.density,
                                    c->membrane.thickness, MEMBRANE_PAPER, &P->membrane));
  UTIL_ALLOC(P->membrane_tri, P->dm.niface + 1); /* one material per local Gamma triangle: uniform today */
  for (int e = 0; e < P->dm.niface; e++) P->membrane_tri[e] = P->membrane;
  UTIL_CHECK(fsi_stent_setup(c, P)); /* per-quadrature-point materials (fsi/stent.h) */
  UTIL_CHECK(util_agree(fsi_registry_build(c, P->dm.region, P->dm.nregion, P->dm.boundary, P->dm.nboundary, &P->reg)));
  if (util_rank() == 0) fsi_registry_log(&P->reg);
  UTIL_CHECK(problem_dirichlet(P, FSI_U, PROBLEM_RING, &P->n_dir_u, &P->dir_u_gid, &P->dir_u_lid));
  UTIL_CHECK(fsi_profile_setup(P)); /* flow_rate sections: their u rows join the Dirichlet set (fsi/profile.h) */
  UTIL_CHECK(problem_dirichlet(P, FSI_DS, PROBLEM_CLAMPED, &P->n_dir_s, &P->dir_s_gid, &P->dir_s_lid));
  UTIL_CHECK(problem_blocks(P));
  UTIL_CHECK(fsi_outlets_create(P)); /* after the Dirichlet sets: v_k is zero on their rows */
  UTIL_CHECK(fsi_assemble_geometry(P));
  UTIL_CHECK(fsi_prestress_setup(P)); /* before S: S carries the prestress's geometric stiffness */
  UTIL_CHECK(fsi_problem_set_bdf(P, c->time.scheme == CONFIG_TIME_BDF1 ? 1 : 2));
  return UTIL_OK;
}

int fsi_problem_set_bdf(fsi_problem *P, int order) {
  timeint_bdf b;
  UTIL_CHECK(timeint_bdf_init(order, P->cfg.time.dt, &b));
  if (P->bdf.order == b.order && P->bdf.dt == b.dt) return UTIL_OK;
  P->bdf = b;
  UTIL_CHECK(fsi_assemble_structure(P));
  UTIL_CHECK(fsi_coupling_set_c2(P, timeint_velocity_coeff(&b)));
  return UTIL_OK;
}

/* Owned combination a1 y_n + a2 y_nm1 imported to the overlap vector out. */
static int history_combo(fsi_problem *P, int f, la_vec vn, la_vec vnm1, la_vec out) {
  const double *yn = la_vec_data(vn), *ynm1 = la_vec_data(vnm1);
  double *t = la_vec_data(P->tmp[f]);
  for (int i = 0; i < P->field[f].nowned; i++) t[i] = P->bdf.a[1] * yn[i] + P->bdf.a[2] * ynm1[i];
  UTIL_CHECK(la_vec_import(out, P->tmp[f], P->field[f].import));
  return UTIL_OK;
}

int fsi_problem_update_history(fsi_problem *P, const fsi_state *S) {
  UTIL_CHECK(history_combo(P, FSI_U, S->h[FSI_H_U][0], S->h[FSI_H_U][1], P->uhist_o));
  UTIL_CHECK(history_combo(P, FSI_DF, S->h[FSI_H_DF][0], S->h[FSI_H_DF][1], P->dhist_o));
  size_t ns = (size_t)P->field[FSI_DS].nowned;
  double *t = la_vec_data(P->tmp[FSI_DS]);
  const double *dn = la_vec_data(S->h[FSI_H_DS][0]), *dnm1 = la_vec_data(S->h[FSI_H_DS][1]);
  timeint_accel_history(&P->bdf, ns, dn, dnm1, la_vec_data(S->h[FSI_H_VS][0]), la_vec_data(S->h[FSI_H_VS][1]), t);
  UTIL_CHECK(la_vec_import(P->ahist_o, P->tmp[FSI_DS], P->field[FSI_DS].import));
  timeint_velocity_history(&P->bdf, ns, dn, dnm1, t);
  UTIL_CHECK(la_vec_import(P->vhist_o, P->tmp[FSI_DS], P->field[FSI_DS].import));
  /* 0D outlets: their history and (Z2) of the step (fsi/zerod.h) */
  if (S->nzd != P->zd.nstate)
    return UTIL_ERROR(UTIL_ERR_INTERNAL, "history: the state has %d 0D states, the problem %d", S->nzd, P->zd.nstate);
  memcpy(P->zd.xn, S->zd[0], sizeof(double) * (size_t)S->nzd);
  memcpy(P->zd.xnm1, S->zd[1], sizeof(double) * (size_t)S->nzd);
  fsi_outlets_prepare(P);
  return UTIL_OK;
}

double fsi_problem_inlet_pressure(const fsi_problem *P, double t) {
  const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, MESH_FACE_INLET);
  return b && fsi_registry_condition_is_pressure(b->condition) ? fsi_registry_pressure(b, t) : 0.0;
}

double fsi_problem_inlet_load(const fsi_problem *P) {
  const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, MESH_FACE_INLET);
  return b ? fsi_registry_pressure_step(b, P->time - P->bdf.dt, P->time) : 0.0;
}

int64_t fsi_problem_ndof(const fsi_problem *P, int f) { return P->field[f].nglobal; }

void fsi_problem_free(fsi_problem *P) {
  for (int b = 0; b < FSI_NBLOCKS; b++) {
    if (P->blk[b].mat) la_mat_destroy(&P->blk[b].mat);
    if (P->blk[b].graph) la_graph_destroy(&P->blk[b].graph);
  }
  la_vec *v[] = {&P->uhist_o, &P->dhist_o, &P->ahist_o, &P->vhist_o};
  for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
    if (*v[i]) la_vec_destroy(v[i]);
  for (int i = 0; i < FSI_NFIELDS; i++) {
    if (P->own[i]) la_vec_destroy(&P->own[i]);
    if (P->ovl[i]) la_vec_destroy(&P->ovl[i]);
    if (P->res[i]) la_vec_destroy(&P->res[i]);
    if (P->tmp[i]) la_vec_destroy(&P->tmp[i]);
  }
  free(P->dir_u_gid), free(P->dir_u_lid), free(P->dir_s_gid), free(P->dir_s_lid);
  fsi_profile_free(&P->inflow);
  free(P->membrane_tri);
  fsi_outlets_free(&P->zd);
  fsi_stent_problem_free(P);
  fsi_prestress_free(P);
  fsi_scratch_free(&P->ws);
  fsi_registry_free(&P->reg);
  dof_mono_free(&P->mono);
  for (int i = 0; i < FSI_NFIELDS; i++) dof_field_free(&P->field[i]);
  dof_mesh_free(&P->dm);
  memset(P, 0, sizeof *P);
}
