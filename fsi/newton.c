/* fsi Newton: the monolithic Jacobian copied from the named blocks into one matrix for the direct
 * solver (graph built once), and Newton's iteration X <- X + dX, J dX = -R, stopped when
 * |R_k|inf <= abstol + reltol |R_0|inf (DESIGN.md section 2). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "util/util.h"

/* Visit the owned rows of block b in monolithic numbering: insert into the graph or sum into J. */
static int block_to_mono(fsi_problem *P, int b, int insert) {
  fsi_block *B = &P->blk[b];
  int nrows, *rowptr;
  int64_t *rg, *cg;
  double *vals;
  UTIL_CHECK(la_mat_extract_csr(B->mat, &nrows, &rg, &rowptr, &cg, &vals));
  int st = UTIL_OK;
  int64_t *mc = util_malloc((size_t)rowptr[nrows] + 1, sizeof *mc);
  if (!mc) st = UTIL_ERROR(UTIL_ERR_MEMORY, "block %s: no memory", B->name);
  for (int k = 0; !st && k < rowptr[nrows]; k++) mc[k] = dof_mono_gid(&P->mono, B->col, cg[k]);
  for (int i = 0; !st && i < nrows; i++) {
    int64_t r = dof_mono_gid(&P->mono, B->row, rg[i]);
    int n = rowptr[i + 1] - rowptr[i];
    if (n == 0) continue;
    if (insert) st = la_graph_insert(P->mono_graph, 1, &r, n, mc + rowptr[i]);
    else st = la_mat_sum_block(P->J, 1, &r, n, mc + rowptr[i], vals + rowptr[i]);
  }
  free(mc), free(rg), free(rowptr), free(cg), free(vals);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int fsi_jacobian_monolithic(fsi_problem *P) {
  if (!P->mono_graph) {
    UTIL_CHECK(la_graph_create(P->mono.map, 200, &P->mono_graph));
    for (int b = 0; b < FSI_NBLOCKS; b++) UTIL_CHECK(block_to_mono(P, b, 1));
    UTIL_CHECK(la_graph_finalize(P->mono_graph, P->mono.map, P->mono.map));
    UTIL_CHECK(la_mat_create(P->mono_graph, &P->J));
    int64_t nnz[FSI_NBLOCKS + 1];
    for (int b = 0; b < FSI_NBLOCKS; b++) nnz[b] = la_mat_num_global_nonzeros(P->blk[b].mat);
    nnz[FSI_NBLOCKS] = la_mat_num_global_nonzeros(P->J);
    util_log(UTIL_LOG_DEBUG, "Jacobian nonzeros: F %lld Bt %lld B %lld SDu %lld SDp %lld S %lld G %lld, monolithic %lld",
             (long long)nnz[0], (long long)nnz[1], (long long)nnz[2], (long long)nnz[3], (long long)nnz[4],
             (long long)nnz[5], (long long)nnz[6], (long long)nnz[FSI_NBLOCKS]);
  }
  UTIL_CHECK(la_mat_zero(P->J));
  for (int b = 0; b < FSI_NBLOCKS; b++) UTIL_CHECK(block_to_mono(P, b, 0));
  UTIL_CHECK(la_mat_assemble(P->J));
  return UTIL_OK;
}

static const char *direct_kind(const fsi_problem *P) {
  switch (P->cfg.solver.direct) {
  case CONFIG_DIRECT_UMFPACK: return "UMFPACK";
  case CONFIG_DIRECT_MUMPS: return "MUMPS";
  case CONFIG_DIRECT_KLU: return "KLU";
  default: return util_size() == 1 ? "UMFPACK" : "MUMPS";
  }
}

/* Factorise J (symbolic once per run, numeric refactorisation afterwards) and solve J dX = -R. */
static int newton_linear_solve(fsi_problem *P, la_vec R, la_vec dX) {
  if (!P->direct) {
    snprintf(P->direct_kind, sizeof P->direct_kind, "%s", direct_kind(P));
    UTIL_CHECK(la_direct_create(P->J, P->direct_kind, &P->direct));
  } else {
    UTIL_CHECK(la_direct_refactor(P->direct));
  }
  double t0 = util_wtime();
  UTIL_CHECK(la_vec_scale(R, -1.0));
  UTIL_CHECK(la_direct_solve(P->direct, R, dX));
  util_log(UTIL_LOG_DEBUG, "direct solve (%s): %.3f s after the factorisation", P->direct_kind, util_wtime() - t0);
  return UTIL_OK;
}

int fsi_newton_solve(fsi_problem *P, fsi_newton_result *res) {
  memset(res, 0, sizeof *res);
  la_vec R = NULL, dX = NULL;
  UTIL_CHECK(la_vec_create(P->mono.map, &R));
  UTIL_CHECK(la_vec_create(P->mono.map, &dX));
  const config_newton *nc = &P->cfg.newton;
  int st = UTIL_OK;
  for (int k = 0;; k++) {
    double t0 = util_wtime();
    st = fsi_assemble(P, P->X, R, 1);
    double norm = 0;
    if (!st) st = la_vec_norminf(R, &norm);
    res->assembly_seconds += util_wtime() - t0;
    if (st) break;
    if (!isfinite(norm)) {
      st = UTIL_ERROR(UTIL_ERR_SOLVER, "Newton at t = %g s: residual is not finite at iteration %d", P->time, k);
      break;
    }
    if (k == 0) res->r0 = norm;
    if (k < 64) res->hist[k] = norm;
    res->rfinal = norm;
    res->iterations = k;
    double target = nc->abstol + nc->reltol * res->r0;
    if (norm <= target) break;
    if (k >= nc->max_iterations) {
      st = UTIL_ERROR(UTIL_ERR_SOLVER,
                      "Newton did not converge at t = %g s: |R|inf = %.3e after %d iterations (initial %.3e, "
                      "target %.3e = newton.abstol + newton.reltol |R_0|); raise newton.max_iterations, reduce "
                      "time.dt or check the case",
                      P->time, norm, k, res->r0, target);
      break;
    }
    t0 = util_wtime();
    st = fsi_jacobian_monolithic(P);
    res->assembly_seconds += util_wtime() - t0;
    t0 = util_wtime();
    if (!st) st = newton_linear_solve(P, R, dX);
    if (!st) st = la_vec_axpby(P->X, 1.0, dX, 1.0);
    res->solve_seconds += util_wtime() - t0;
    if (st) break;
  }
  la_vec_destroy(&R);
  la_vec_destroy(&dX);
  P->t_assembly += res->assembly_seconds;
  P->t_solve += res->solve_seconds;
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
