/* fsi coupling blocks at the coupled interface nodes (docs/architecture.md "Block system"):
 *   C1(lambda,u) = +1, C1t(u,lambda) = +1, C2(lambda,d_s) = -c_v, C1s_t(d_s,lambda) = -1,
 *   C3(d_f,d_s) = -1. All four fields of a coupled node are owned by one rank (dof.h), so every
 *   entry is local. */
#include <string.h>

#include "fsi.h"
#include "util/util.h"

/* The (row field, col field) gids of component c of owned lambda node i. */
static void coupled_gids(const fsi_problem *P, int i, int c, int64_t g[FSI_NFIELDS]) {
  int l = P->field[FSI_LAM].owned_lnode[i];
  for (int f = 0; f < FSI_NFIELDS; f++) g[f] = f == FSI_P ? -1 : dof_field_gid(&P->field[f], l, c);
}

static int coupling_graph(fsi_problem *P, int b) {
  fsi_block *B = &P->blk[b];
  UTIL_CHECK(la_graph_create(P->field[B->row].owned, 1, &B->graph));
  const dof_field *lam = &P->field[FSI_LAM];
  for (int i = 0; i < lam->nowned_nodes; i++)
    for (int c = 0; c < 3; c++) {
      int64_t g[FSI_NFIELDS];
      coupled_gids(P, i, c, g);
      UTIL_CHECK(la_graph_insert(B->graph, 1, &g[B->row], 1, &g[B->col]));
    }
  UTIL_CHECK(la_graph_finalize(B->graph, P->field[B->col].owned, P->field[B->row].owned));
  UTIL_CHECK(la_mat_create(B->graph, &B->mat));
  return UTIL_OK;
}

static int coupling_fill(fsi_problem *P, int b, double value) {
  fsi_block *B = &P->blk[b];
  UTIL_CHECK(la_mat_zero(B->mat));
  const dof_field *lam = &P->field[FSI_LAM];
  for (int i = 0; i < lam->nowned_nodes; i++)
    for (int c = 0; c < 3; c++) {
      int64_t g[FSI_NFIELDS];
      coupled_gids(P, i, c, g);
      UTIL_CHECK(la_mat_sum_block(B->mat, 1, &g[B->row], 1, &g[B->col], &value));
    }
  UTIL_CHECK(la_mat_assemble(B->mat));
  return UTIL_OK;
}

int fsi_coupling_create(fsi_problem *P) {
  const int blocks[] = {FSI_BLK_C1, FSI_BLK_C1T, FSI_BLK_C2, FSI_BLK_C1ST, FSI_BLK_C3};
  for (int k = 0; k < 5; k++) UTIL_CHECK(coupling_graph(P, blocks[k]));
  UTIL_CHECK(coupling_fill(P, FSI_BLK_C1, 1.0));
  UTIL_CHECK(coupling_fill(P, FSI_BLK_C1T, 1.0));
  UTIL_CHECK(coupling_fill(P, FSI_BLK_C1ST, -1.0));
  UTIL_CHECK(coupling_fill(P, FSI_BLK_C3, -1.0));
  return UTIL_OK;
}

int fsi_coupling_set_c2(fsi_problem *P, double c_v) {
  UTIL_CHECK(coupling_fill(P, FSI_BLK_C2, -c_v));
  return UTIL_OK;
}
