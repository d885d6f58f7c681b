/* fsi Newton: the monolithic Jacobian copied from the named blocks into one matrix for the direct
 * solver (graph built once), and Newton's iteration X <- X + dX, J dX = -R, stopped when
 * |R_k|inf <= abstol + reltol |R_0|inf (DESIGN.md section 2). With solver.type = facsi the correction
 * is computed by right-preconditioned GMRES on the named blocks with the FaCSI preconditioner
 * (precond/facsi.h, docs/facsi.md "How the Newton loop should call it"), with a fixed tolerance or the
 * Eisenstat-Walker forcing term (Eisenstat & Walker, SIAM J. Sci. Comput. 17 (1996), choice 2). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facsi.h"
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

/* ---- FaCSI-GMRES ----------------------------------------------------------------------------------- */
static void ml_from_config(const config_facsi_block *b, facsi_block_params *out) {
  static const char *const smoothers[] = {"symmetric Gauss-Seidel", "Gauss-Seidel", "Jacobi", "Chebyshev", "ILU"};
  static const char *const aggregations[] = {"Uncoupled", "MIS", "Uncoupled-MIS"};
  out->solver = b->solver == CONFIG_BLOCK_EXACT ? FACSI_SOLVER_EXACT : FACSI_SOLVER_ML;
  snprintf(out->ml.type, sizeof out->ml.type, "%s", b->type == CONFIG_ML_NSSA ? "NSSA" : "SA");
  snprintf(out->ml.smoother, sizeof out->ml.smoother, "%s", smoothers[b->smoother]);
  snprintf(out->ml.aggregation, sizeof out->ml.aggregation, "%s", aggregations[b->aggregation]);
  out->ml.cycles = b->cycles;
  out->ml.sweeps = b->sweeps;
  out->ml.max_levels = b->max_levels;
  out->ml.threshold = b->threshold;
}

/* FaCSI parameters from [facsi] (pde_equations and null spaces stay those of facsi_params_default). */
static void facsi_params_from_config(const config *c, facsi_params *p) {
  facsi_params_default(p);
  p->variant = c->facsi.variant;
  p->fluid = c->facsi.fluid;
  p->shape_derivatives = c->facsi.shape_derivatives;
  ml_from_config(&c->facsi.structure, &p->structure);
  ml_from_config(&c->facsi.geometry, &p->geometry);
  ml_from_config(&c->facsi.momentum, &p->momentum);
  ml_from_config(&c->facsi.schur, &p->schur);
}

/* Create FaCSI once (structure and geometry preconditioners) and rebuild the structure block when the
 * BDF coefficients changed since (fsi_problem_set_bdf rebuilt S). */
static int facsi_prepare(fsi_problem *P, double *setup_seconds) {
  double t0 = util_wtime();
  if (!P->facsi) {
    facsi_params prm;
    facsi_params_from_config(&P->cfg, &prm);
    facsi *fc = NULL;
    UTIL_CHECK(facsi_create(P, &prm, &fc));
    P->facsi = fc;
  } else if (P->facsi_bdf_order != P->bdf.order || P->facsi_bdf_dt != P->bdf.dt) {
    UTIL_CHECK(facsi_update_structure((facsi *)P->facsi));
  }
  P->facsi_bdf_order = P->bdf.order;
  P->facsi_bdf_dt = P->bdf.dt;
  *setup_seconds += util_wtime() - t0;
  return UTIL_OK;
}

void fsi_newton_free(fsi_problem *P) {
  facsi *fc = (facsi *)P->facsi;
  facsi_destroy(&fc);
  P->facsi = NULL;
}

/* Eisenstat-Walker choice 2: eta_k = gamma (|R_k|/|R_k-1|)^alpha, gamma = 0.9, alpha = 2, with the
 * safeguard eta_k = max(eta_k, gamma eta_k-1^alpha) when gamma eta_k-1^alpha > 0.1, limited to
 * [rtol, 0.1]; eta_0 = 0.1. Norms: 2-norm of the monolithic residual (the norm GMRES reduces). */
static double forcing_term(const config_solver *s, int k, double r2, double r2_prev, double eta_prev) {
  const double gamma = 0.9, alpha = 2.0, eta_max = 0.1;
  if (!s->eisenstat_walker) return s->rtol;
  double eta = eta_max;
  if (k > 0 && r2_prev > 0) {
    eta = gamma * pow(r2 / r2_prev, alpha);
    double safe = gamma * pow(eta_prev, alpha);
    if (safe > 0.1 && safe > eta) eta = safe;
  }
  if (eta > eta_max) eta = eta_max;
  if (eta < s->rtol) eta = s->rtol;
  return eta;
}

/* FaCSI-GMRES correction J dX = -R (dX = 0 initial guess); the Jacobian blocks were assembled at X. */
static int facsi_correction(fsi_problem *P, int k, double rtol, la_vec R, la_vec dX, fsi_newton_result *res) {
  double setup = 0;
  UTIL_CHECK(facsi_prepare(P, &setup));
  double t0 = util_wtime();
  UTIL_CHECK(facsi_update((facsi *)P->facsi));
  setup += util_wtime() - t0;
  UTIL_CHECK(la_vec_scale(R, -1.0));
  UTIL_CHECK(la_vec_set(dX, 0.0));
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = rtol;
  gp.krylov = P->cfg.solver.krylov;
  gp.max_iters = P->cfg.solver.max_iterations;
  la_gmres_result gr;
  t0 = util_wtime();
  UTIL_CHECK(facsi_solve((facsi *)P->facsi, R, dX, &gp, &gr));
  double tg = util_wtime() - t0;
  if (k < 64) {
    res->gmres_its[k] = gr.iterations, res->gmres_res[k] = gr.residual, res->gmres_rtol[k] = rtol;
    res->prec_setup[k] = setup, res->gmres_sec[k] = tg;
  }
  res->linear_iterations += gr.iterations;
  res->prec_setup_seconds += setup;
  res->gmres_seconds += tg;
  if (!gr.converged) {
    if (P->cfg.solver.on_failure == CONFIG_ON_FAILURE_ERROR)
      return UTIL_ERROR(UTIL_ERR_SOLVER,
                        "GMRES (FaCSI) did not converge at t = %g s, Newton iteration %d: relative residual "
                        "%.3e after %d iterations (target solver.rtol %.3e, solver.max_iterations %d); raise "
                        "solver.max_iterations or set solver.on_failure = continue",
                        P->time, k, gr.residual, gr.iterations, rtol, gp.max_iters);
    util_log(UTIL_LOG_WARN,
             "GMRES (FaCSI) did not converge at t = %g s, Newton iteration %d: relative residual %.3e after %d "
             "iterations (target %.3e); continuing (solver.on_failure = continue)",
             P->time, k, gr.residual, gr.iterations, rtol);
  }
  return UTIL_OK;
}

int fsi_newton_solve(fsi_problem *P, fsi_newton_result *res) {
  memset(res, 0, sizeof *res);
  la_vec R = NULL, dX = NULL;
  UTIL_CHECK(la_vec_create(P->mono.map, &R));
  UTIL_CHECK(la_vec_create(P->mono.map, &dX));
  const config_newton *nc = &P->cfg.newton;
  int st = UTIL_OK;
  double eta = P->cfg.solver.rtol, r2_prev = 0;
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
    if (P->cfg.solver.type == CONFIG_SOLVER_FACSI) {
      double r2 = 0;
      st = la_vec_norm2(R, &r2);
      eta = forcing_term(&P->cfg.solver, k, r2, r2_prev, eta);
      r2_prev = r2;
      t0 = util_wtime();
      if (!st) st = facsi_correction(P, k, eta, R, dX, res);
    } else {
      t0 = util_wtime();
      st = fsi_jacobian_monolithic(P);
      res->assembly_seconds += util_wtime() - t0;
      t0 = util_wtime();
      if (!st) st = newton_linear_solve(P, R, dX);
    }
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
