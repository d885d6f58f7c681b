/* fsi problem: distributed mesh, the five fields, the monolithic map, the block graphs and matrices,
 * Dirichlet sets and state/history vectors (fsi.h; DESIGN.md sections 3-4). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "geometry.h"
#include "util/util.h"

static const char *const BLOCK_NAMES[FSI_NBLOCKS] = {"F", "Bt", "B", "SDu", "SDp", "S", "G",
                                                     "C1", "C1t", "C2", "C1s_t", "C3"};
static const int BLOCK_RC[FSI_NBLOCKS][2] = {
    {FSI_U, FSI_U},  {FSI_U, FSI_P},    {FSI_P, FSI_U},   {FSI_U, FSI_DF},  {FSI_P, FSI_DF},  {FSI_DS, FSI_DS},
    {FSI_DF, FSI_DF}, {FSI_LAM, FSI_U}, {FSI_U, FSI_LAM}, {FSI_LAM, FSI_DS}, {FSI_DS, FSI_LAM}, {FSI_DF, FSI_DS}};

static int problem_mesh(const config *c, fsi_problem *P) {
  mesh m;
  memset(&m, 0, sizeof m);
  int st = util_rank() == 0 ? fsi_case_build_mesh(c, &m) : UTIL_OK;
  if (!st && util_rank() == 0) st = mesh_check(&m);
  st = util_agree(st);
  const char *method = c->partition.method == CONFIG_PARTITION_BLOCK ? "block" : "metis";
  if (!st) st = dof_mesh_build(util_rank() == 0 ? &m : NULL, method, c->partition.imbalance, &P->dm);
  mesh_free(&m);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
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
  UTIL_CHECK(la_vec_create(P->mono.map, &P->X));
  for (int i = 0; i < FSI_NFIELDS; i++) {
    UTIL_CHECK(la_vec_create(P->field[i].owned, &P->own[i]));
    UTIL_CHECK(la_vec_create(P->field[i].overlap, &P->ovl[i]));
    UTIL_CHECK(la_vec_create(P->field[i].owned, &P->res[i]));
    UTIL_CHECK(la_vec_create(P->field[i].owned, &P->tmp[i]));
  }
  int nu = P->field[FSI_U].nowned, nd = P->field[FSI_DF].nowned, ns = P->field[FSI_DS].nowned;
  UTIL_CALLOC(P->u_n, nu + 1);
  UTIL_CALLOC(P->u_nm1, nu + 1);
  UTIL_CALLOC(P->df_n, nd + 1);
  UTIL_CALLOC(P->df_nm1, nd + 1);
  UTIL_CALLOC(P->ds_n, ns + 1);
  UTIL_CALLOC(P->ds_nm1, ns + 1);
  UTIL_CALLOC(P->vs_n, ns + 1);
  UTIL_CALLOC(P->vs_nm1, ns + 1);
  UTIL_CHECK(la_vec_create(P->field[FSI_U].overlap, &P->uhist_o));
  UTIL_CHECK(la_vec_create(P->field[FSI_DF].overlap, &P->dhist_o));
  UTIL_CHECK(la_vec_create(P->field[FSI_DS].overlap, &P->ahist_o));
  UTIL_CHECK(la_vec_create(P->field[FSI_DS].overlap, &P->vhist_o));
  return UTIL_OK;
}

/* Owned DoFs (gid and owned lid) of the nodes of field f whose flags match mask. */
static int problem_dirichlet(const fsi_problem *P, int f, int mask, int *n, int64_t **gid, int **lid) {
  const dof_field *fd = &P->field[f];
  UTIL_ALLOC(*gid, fd->nowned + 1);
  UTIL_ALLOC(*lid, fd->nowned + 1);
  *n = 0;
  for (int i = 0; i < fd->nowned_nodes; i++) {
    int l = fd->owned_lnode[i];
    if (!(P->dm.node_flags[l] & mask)) continue;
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
  UTIL_CHECK(util_agree(fsi_case_inlet_init(c, &P->inlet)));
  UTIL_CHECK(problem_dirichlet(P, FSI_U, DOF_NODE_RING, &P->n_dir_u, &P->dir_u_gid, &P->dir_u_lid));
  UTIL_CHECK(problem_dirichlet(P, FSI_DS, DOF_NODE_FACE(MESH_FACE_WALL_INLET) | DOF_NODE_FACE(MESH_FACE_WALL_OUTLET),
                               &P->n_dir_s, &P->dir_s_gid, &P->dir_s_lid));
  UTIL_CHECK(problem_blocks(P));
  UTIL_CHECK(fsi_assemble_geometry(P));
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
static int history_combo(fsi_problem *P, int f, const double *yn, const double *ynm1, la_vec out) {
  double *t = la_vec_data(P->tmp[f]);
  for (int i = 0; i < P->field[f].nowned; i++) t[i] = P->bdf.a[1] * yn[i] + P->bdf.a[2] * ynm1[i];
  UTIL_CHECK(la_vec_import(out, P->tmp[f], P->field[f].import));
  return UTIL_OK;
}

int fsi_problem_update_history(fsi_problem *P) {
  UTIL_CHECK(history_combo(P, FSI_U, P->u_n, P->u_nm1, P->uhist_o));
  UTIL_CHECK(history_combo(P, FSI_DF, P->df_n, P->df_nm1, P->dhist_o));
  size_t ns = (size_t)P->field[FSI_DS].nowned;
  double *t = la_vec_data(P->tmp[FSI_DS]);
  timeint_accel_history(&P->bdf, ns, P->ds_n, P->ds_nm1, P->vs_n, P->vs_nm1, t);
  UTIL_CHECK(la_vec_import(P->ahist_o, P->tmp[FSI_DS], P->field[FSI_DS].import));
  timeint_velocity_history(&P->bdf, ns, P->ds_n, P->ds_nm1, t);
  UTIL_CHECK(la_vec_import(P->vhist_o, P->tmp[FSI_DS], P->field[FSI_DS].import));
  return UTIL_OK;
}

int64_t fsi_problem_ndof(const fsi_problem *P, int f) { return P->field[f].nglobal; }

void fsi_problem_free(fsi_problem *P) {
  if (P->direct) la_direct_destroy(&P->direct);
  if (P->J) la_mat_destroy(&P->J);
  if (P->mono_graph) la_graph_destroy(&P->mono_graph);
  for (int b = 0; b < FSI_NBLOCKS; b++) {
    if (P->blk[b].mat) la_mat_destroy(&P->blk[b].mat);
    if (P->blk[b].graph) la_graph_destroy(&P->blk[b].graph);
  }
  la_vec *v[] = {&P->X, &P->uhist_o, &P->dhist_o, &P->ahist_o, &P->vhist_o};
  for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
    if (*v[i]) la_vec_destroy(v[i]);
  for (int i = 0; i < FSI_NFIELDS; i++) {
    if (P->own[i]) la_vec_destroy(&P->own[i]);
    if (P->ovl[i]) la_vec_destroy(&P->ovl[i]);
    if (P->res[i]) la_vec_destroy(&P->res[i]);
    if (P->tmp[i]) la_vec_destroy(&P->tmp[i]);
  }
  free(P->u_n), free(P->u_nm1), free(P->df_n), free(P->df_nm1);
  free(P->ds_n), free(P->ds_nm1), free(P->vs_n), free(P->vs_nm1);
  free(P->dir_u_gid), free(P->dir_u_lid), free(P->dir_s_gid), free(P->dir_s_lid);
  free(P->membrane_tri);
  fsi_case_inlet_free(&P->inlet);
  dof_mono_free(&P->mono);
  for (int i = 0; i < FSI_NFIELDS; i++) dof_field_free(&P->field[i]);
  dof_mesh_free(&P->dm);
  memset(P, 0, sizeof *P);
}
