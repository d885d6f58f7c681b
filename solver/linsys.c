/* solver linsys: FaCSI's block-system view of an fsi_problem (precond/facsi.h facsi_system;
 * docs/architecture.md "Block system") and the FaCSI parameters from [facsi] (docs/facsi.md). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver.h"
#include "util/util.h"

/* FaCSI block b <- fsi block (the two tables name the same blocks; matched by name, not by number). */
static int block_of(const fsi_problem *P, int b) {
  for (int k = 0; k < FSI_NBLOCKS; k++)
    if (!strcmp(P->blk[k].name, facsi_block_name(b))) return k;
  return -1;
}

/* The u DoF of lambda owned DoF 3i+c is dof_field_gid(u, lambda.owned_lnode[i], c): the column of C1's
 * row (fsi/coupling.c). Both live on this rank (dof.h ownership rule). */
static int coupled_rows(const fsi_problem *P, int *n, int **lid, int64_t **gid) {
  const dof_field *lam = &P->field[FSI_LAM], *fu = &P->field[FSI_U];
  int64_t first = la_map_min_gid(fu->owned);
  *n = lam->nowned;
  UTIL_ALLOC(*lid, *n + 1);
  UTIL_ALLOC(*gid, *n + 1);
  for (int i = 0; i < lam->nowned_nodes; i++)
    for (int c = 0; c < 3; c++) {
      int64_t g = dof_field_gid(fu, lam->owned_lnode[i], c), l = g - first;
      if (g < 0 || l < 0 || l >= fu->nowned)
        return UTIL_ERROR(UTIL_ERR_INTERNAL, "block system: lambda node %d (comp %d) has u gid %lld not owned here", i,
                          c, (long long)g);
      (*lid)[3 * i + c] = (int)l;
      (*gid)[3 * i + c] = g;
    }
  return UTIL_OK;
}

int solver_block_system(const fsi_problem *P, facsi_system *sys, int **lid, int64_t **gid) {
  memset(sys, 0, sizeof *sys);
  *lid = NULL, *gid = NULL;
  static const int field_of[FACSI_NFIELDS] = {FSI_U, FSI_P, FSI_DS, FSI_LAM, FSI_DF};
  sys->mono_map = P->mono.map;
  for (int f = 0; f < FACSI_NFIELDS; f++) {
    sys->field_map[f] = P->field[field_of[f]].owned;
    sys->field_offset[f] = (int)P->mono.offset[field_of[f]];
    sys->field_nlocal[f] = P->field[field_of[f]].nowned;
  }
  for (int b = 0; b < FACSI_NBLOCKS; b++) {
    int k = block_of(P, b);
    if (k < 0 || field_of[facsi_block_row(b)] != P->blk[k].row || field_of[facsi_block_col(b)] != P->blk[k].col)
      return UTIL_ERROR(UTIL_ERR_INTERNAL, "block system: FaCSI block %s has no matching FSI block", facsi_block_name(b));
    sys->block[b] = P->blk[k].mat;
  }
  UTIL_CHECK(coupled_rows(P, &sys->ncoupled, lid, gid));
  sys->coupled_u_lid = *lid;
  sys->coupled_u_gid = *gid;
  sys->structure_coords = dof_field_owned_xyz(&P->field[FSI_DS]);
  sys->shape_derivatives = P->shape_derivatives;
  sys->nranks = P->mono.nranks;
  sys->u_first = P->mono.field_first + (size_t)FSI_U * (size_t)(P->mono.nranks + 1);
  sys->p_first = P->mono.field_first + (size_t)FSI_P * (size_t)(P->mono.nranks + 1);
  return UTIL_OK;
}

static void ml_from_config(const config_facsi_block *b, facsi_block_params *out) {
  static const char *const smoothers[] = {"symmetric Gauss-Seidel", "Gauss-Seidel", "Jacobi", "Chebyshev", "ILU"};
  static const char *const aggregations[] = {"Uncoupled", "MIS", "Uncoupled-MIS"};
  out->solver = b->solver == CONFIG_BLOCK_EXACT      ? FACSI_SOLVER_EXACT
                : b->solver == CONFIG_BLOCK_CHOLESKY ? FACSI_SOLVER_CHOLESKY
                : b->solver == CONFIG_BLOCK_CHOLESKY_LOCAL ? FACSI_SOLVER_CHOLESKY_LOCAL
                : b->solver == CONFIG_BLOCK_CHOLESKY_SCHUR ? FACSI_SOLVER_CHOLESKY_SCHUR
                                                      : FACSI_SOLVER_ML;
  snprintf(out->ml.type, sizeof out->ml.type, "%s", b->type == CONFIG_ML_NSSA ? "NSSA" : "SA");
  snprintf(out->ml.smoother, sizeof out->ml.smoother, "%s", smoothers[b->smoother]);
  snprintf(out->ml.aggregation, sizeof out->ml.aggregation, "%s", aggregations[b->aggregation]);
  out->ml.cycles = b->cycles;
  out->ml.sweeps = b->sweeps;
  out->ml.max_levels = b->max_levels;
  out->ml.threshold = b->threshold;
}

/* pde_equations and null spaces stay those of facsi_params_default. */
void solver_facsi_params(const config *c, facsi_params *p) {
  facsi_params_default(p);
  p->variant = c->facsi.variant;
  p->fluid = c->facsi.fluid;
  p->shape_derivatives = c->facsi.shape_derivatives;
  p->reuse = c->facsi.reuse;
  p->reuse_factor = c->facsi.reuse_factor;
  ml_from_config(&c->facsi.structure, &p->structure);
  ml_from_config(&c->facsi.geometry, &p->geometry);
  ml_from_config(&c->facsi.momentum, &p->momentum);
  ml_from_config(&c->facsi.schur, &p->schur);
}
