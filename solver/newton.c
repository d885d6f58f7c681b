/* solver Newton: the monolithic Jacobian copied from the named blocks into one matrix for the direct
 * solver (graph built once), and Newton's iteration X <- X + dX, J dX = -R, stopped when the scaled
 * residual rho_k = max_f |R_f|inf / s_f satisfies rho_k <= max(abstol + reltol rho_0, C eps), with s_f
 * the size of the terms that make up the rows of field f (docs/running.md "Newton" and "Robust
 * solves"). The residual is assembled first and
 * the Jacobian only when a correction follows (docs/architecture.md "One time step"). With
 * solver.type = facsi the correction is computed by right-preconditioned GMRES on the named blocks
 * with the FaCSI preconditioner (precond/facsi.h, docs/facsi.md), with a fixed tolerance or the
 * Eisenstat-Walker forcing term (Eisenstat & Walker, SIAM J. Sci. Comput. 17 (1996), choice 2). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver.h"
#include "util/util.h"

/* Visit the owned rows of block b in monolithic numbering: insert into the graph or sum into J. */
static int block_to_mono(solver *s, int b, int insert) {
  fsi_problem *P = s->P;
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
    if (insert) st = la_graph_insert(s->mono_graph, 1, &r, n, mc + rowptr[i]);
    else st = la_mat_sum_block(s->J, 1, &r, n, mc + rowptr[i], vals + rowptr[i]);
  }
  free(mc), free(rg), free(rowptr), free(cg), free(vals);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int solver_jacobian_monolithic(solver *s) {
  fsi_problem *P = s->P;
  if (!s->mono_graph) {
    UTIL_CHECK(la_graph_create(P->mono.map, 200, &s->mono_graph));
    for (int b = 0; b < FSI_NBLOCKS; b++) UTIL_CHECK(block_to_mono(s, b, 1));
    UTIL_CHECK(la_graph_finalize(s->mono_graph, P->mono.map, P->mono.map));
    UTIL_CHECK(la_mat_create(s->mono_graph, &s->J));
    int64_t nnz[FSI_NBLOCKS + 1];
    for (int b = 0; b < FSI_NBLOCKS; b++) nnz[b] = la_mat_num_global_nonzeros(P->blk[b].mat);
    nnz[FSI_NBLOCKS] = la_mat_num_global_nonzeros(s->J);
    util_log(UTIL_LOG_DEBUG, "Jacobian nonzeros: F %lld Bt %lld B %lld SDu %lld SDp %lld S %lld G %lld, monolithic %lld",
             (long long)nnz[0], (long long)nnz[1], (long long)nnz[2], (long long)nnz[3], (long long)nnz[4],
             (long long)nnz[5], (long long)nnz[6], (long long)nnz[FSI_NBLOCKS]);
  }
  UTIL_CHECK(la_mat_zero(s->J));
  for (int b = 0; b < FSI_NBLOCKS; b++) UTIL_CHECK(block_to_mono(s, b, 0));
  UTIL_CHECK(la_mat_assemble(s->J));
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

/* The 0D outlets' rank-k term U A U^T of the Jacobian (fsi/outlets.h) with the exact factorisation of J
 * (Woodbury, precond/facsi.h facsi_woodbury_coeffs): dX <- dX - Z c, Z_j = J^-1 [v_j; 0...]. */
static int direct_lowrank(solver *s, la_vec dX) {
  fsi_problem *P = s->P;
  int k = P->zd.n;
  if (!k) return UTIL_OK;
  _Static_assert(FSI_OUTLETS_MAX <= FACSI_LOWRANK_MAX, "fsi_outlets_create bounds the outlets");
  la_vec Z[FACSI_LOWRANK_MAX] = {NULL}, U = NULL;
  double W[FACSI_LOWRANK_MAX * FACSI_LOWRANK_MAX], w[FACSI_LOWRANK_MAX], c[FACSI_LOWRANK_MAX];
  int st = la_vec_create(P->mono.map, &U);
  for (int j = 0; !st && j < k; j++) {
    st = la_vec_create(P->mono.map, &Z[j]);
    if (!st) st = la_vec_set(U, 0.0);
    if (!st) memcpy(fsi_state_field(P, U, FSI_U), la_vec_data(P->zd.v[j]), sizeof(double) * (size_t)P->field[FSI_U].nowned);
    if (!st) st = la_direct_solve(s->direct, U, Z[j]);
    if (!st) st = fsi_outlets_flow(P, fsi_state_field(P, Z[j], FSI_U), w);
    for (int i = 0; !st && i < k; i++) W[i * k + j] = w[i];
  }
  if (!st) st = fsi_outlets_flow(P, fsi_state_field(P, dX, FSI_U), w);
  if (!st) st = facsi_woodbury_coeffs(k, P->zd.alpha, W, w, c);
  for (int j = 0; !st && j < k; j++) st = la_vec_axpby(dX, -c[j], Z[j], 1.0);
  for (int j = 0; j < k; j++)
    if (Z[j]) la_vec_destroy(&Z[j]);
  if (U) la_vec_destroy(&U);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Factorise J (symbolic once per run, numeric refactorisation afterwards) and solve J dX = -R (with the 0D
 * outlets' low-rank term, direct_lowrank). */
static int newton_linear_solve(solver *s, la_vec R, la_vec dX) {
  if (!s->direct) {
    snprintf(s->direct_kind, sizeof s->direct_kind, "%s", direct_kind(s->P));
    UTIL_CHECK(la_direct_create(s->J, s->direct_kind, &s->direct));
  } else {
    UTIL_CHECK(la_direct_refactor(s->direct));
  }
  double t0 = util_wtime();
  UTIL_CHECK(la_vec_scale(R, -1.0));
  UTIL_CHECK(la_direct_solve(s->direct, R, dX));
  UTIL_CHECK(direct_lowrank(s, dX));
  util_log(UTIL_LOG_DEBUG, "direct solve (%s): %.3f s after the factorisation", s->direct_kind, util_wtime() - t0);
  return UTIL_OK;
}

/* ---- robustness settings (docs/running.md "Robust solves") ---------------------------------------------- */
/* Round-off floor of the scaled residual, rho_floor = newton.floor_factor eps. */
static double newton_floor(const config *c) { return c->newton.floor_factor * DBL_EPSILON; }
/* A GMRES breakdown with rho_k <= newton.breakdown_floor times the floor accepts X as converged. */
static double newton_breakdown_floor_factor(const config *c) { return c->newton.breakdown_floor; }
/* ---- FaCSI-GMRES ----------------------------------------------------------------------------------- */
/* Create FaCSI once (structure and geometry preconditioners) and rebuild the structure block when the
 * BDF coefficients changed since (the BDF set-up rebuilt S). */
static int facsi_prepare(solver *s, double *setup_seconds) {
  const fsi_problem *P = s->P;
  double t0 = util_wtime();
  if (!s->fc) {
    facsi_params prm;
    UTIL_CHECK(solver_facsi_params(&P->cfg, &prm));
    UTIL_CHECK(solver_block_system(P, &s->sys, &s->cpl_u_lid, &s->cpl_u_gid));
    UTIL_CHECK(facsi_create(&s->sys, &prm, &s->fc));
  } else if (s->fc_bdf_order != P->bdf.order || s->fc_bdf_dt != P->bdf.dt || s->fc_bdf_a0 != P->bdf.a[0]) {
    UTIL_CHECK(facsi_update_structure(s->fc));
  }
  s->fc_bdf_order = P->bdf.order;
  s->fc_bdf_dt = P->bdf.dt;
  s->fc_bdf_a0 = P->bdf.a[0];
  *setup_seconds += util_wtime() - t0;
  return UTIL_OK;
}

void solver_reset_preconditioner(solver *s) {
  facsi_destroy(&s->fc);
  free(s->cpl_u_lid), free(s->cpl_u_gid);
  s->cpl_u_lid = NULL, s->cpl_u_gid = NULL;
  memset(&s->sys, 0, sizeof s->sys);
}

int solver_create(fsi_problem *P, solver *s) {
  memset(s, 0, sizeof *s);
  s->P = P;
  return UTIL_OK;
}

void solver_free(solver *s) {
  solver_reset_preconditioner(s);
  if (s->direct) la_direct_destroy(&s->direct);
  if (s->J) la_mat_destroy(&s->J);
  if (s->mono_graph) la_graph_destroy(&s->mono_graph);
  for (int f = 0; f < FSI_NFIELDS; f++) {
    if (s->wx[f]) la_vec_destroy(&s->wx[f]);
    if (s->wy[f]) la_vec_destroy(&s->wy[f]);
    if (s->wt[f]) la_vec_destroy(&s->wt[f]);
    if (s->wa[f]) la_vec_destroy(&s->wa[f]);
  }
  memset(s, 0, sizeof *s);
}

const char *solver_field_name(int f) {
  static const char *const n[FSI_NFIELDS] = {"u", "p", "d_s", "lambda", "d_f"};
  return f >= 0 && f < FSI_NFIELDS ? n[f] : "?";
}

const char *solver_field_rows(int f) {
  static const char *const n[FSI_NFIELDS] = {"fluid momentum", "fluid continuity", "wall momentum",
                                             "kinematic coupling", "fluid-mesh extension"};
  return f >= 0 && f < FSI_NFIELDS ? n[f] : "?";
}

/* Eisenstat-Walker choice 2: eta_k = gamma (|R_k|/|R_k-1|)^alpha, gamma = 0.9, alpha = 2, with the
 * safeguard eta_k = max(eta_k, gamma eta_k-1^alpha) when gamma eta_k-1^alpha > 0.1; eta_0 = 0.1. Norms: 2-norm
 * of the monolithic residual (the norm GMRES reduces). Then the oversolving safeguard of Kelley (Iterative
 * Methods for Linear and Nonlinear Equations, SIAM 1995, eq. 6.20), eta_k = max(eta_k, 0.5 rho_target /
 * rho_k): a correction need not reduce the residual further than to half the Newton target (rho: the scaled
 * residual of the convergence test, docs/running.md "Newton"). Limited to [rtol, 0.1]. `fixed` (a retried
 * step, solver.fixed_forcing) uses solver.rtol throughout. */
static double forcing_term(const config_solver *s, int fixed, int k, double r2, double r2_prev, double eta_prev,
                           double rho, double rho_target) {
  const double gamma = 0.9, alpha = 2.0, eta_max = 0.1;
  if (!s->eisenstat_walker || fixed) return s->rtol;
  double eta = eta_max;
  if (k > 0 && r2_prev > 0) {
    eta = gamma * pow(r2 / r2_prev, alpha);
    double safe = gamma * pow(eta_prev, alpha);
    if (safe > 0.1 && safe > eta) eta = safe;
  }
  if (rho > 0 && 0.5 * rho_target / rho > eta) eta = 0.5 * rho_target / rho;
  if (eta > eta_max) eta = eta_max;
  if (eta < s->rtol) eta = s->rtol;
  return eta;
}

/* ---- scaled residual norms ------------------------------------------------------------------------- */
/* Field views of X and R, products A_b x and absolute row sums (allocated at the first use). */
static int newton_workspace(solver *s) {
  const fsi_problem *P = s->P;
  for (int f = 0; f < FSI_NFIELDS; f++) {
    if (s->wx[f]) continue;
    UTIL_CHECK(la_vec_create(P->field[f].owned, &s->wx[f]));
    UTIL_CHECK(la_vec_create(P->field[f].owned, &s->wy[f]));
    UTIL_CHECK(la_vec_create(P->field[f].owned, &s->wt[f]));
    UTIL_CHECK(la_vec_create(P->field[f].owned, &s->wa[f]));
  }
  return UTIL_OK;
}

static double local_absmax(la_vec v) {
  const double *d = la_vec_data(v);
  double m = 0;
  for (int i = 0, n = la_vec_local_size(v); i < n; i++)
    if (fabs(d[i]) > m) m = fabs(d[i]);
  return m;
}

/* Per field f (rows of f): r_f = |R_f|inf and the scale of the terms that make up R_f,
 *     s_f = sum over the blocks b of row f of |A_b|inf |X_col(b)|inf + |l_f|inf,   l_f = R_f - sum_b A_b X_col(b)
 * (l_f: the loads and BDF history terms, the part of R_f that is not block x unknown; the blocks hold the
 * Jacobian of the last assembly, which for the nonlinear fluid rows bounds the size of the terms as well).
 * By the triangle inequality r_f <= s_f, so rho_f = r_f / s_f is in [0, 1] and dimensionless: evaluating
 * R_f in floating point cannot give less than about eps s_f. rho_f uses max(s_f, s_ref_f): the largest
 * s_f of the converged steps so far (solver.h), so a field whose terms vanish (B u at rest) is not asked
 * for a relative accuracy its unknowns cannot have. One allreduce. */
static int newton_scaled(solver *s, la_vec X, la_vec R, double rho[FSI_NFIELDS], double scale[FSI_NFIELDS]) {
  fsi_problem *P = s->P;
  double loc[3 * FSI_NFIELDS + FSI_NBLOCKS]; /* r_f, |X_f|, |l_f|, |A_b| */
  double *rn = loc, *xn = loc + FSI_NFIELDS, *ln = loc + 2 * FSI_NFIELDS, *an = loc + 3 * FSI_NFIELDS;
  for (int f = 0; f < FSI_NFIELDS; f++) {
    UTIL_CHECK(fsi_mono_get(P, X, f, s->wx[f]));
    UTIL_CHECK(fsi_mono_get(P, R, f, s->wy[f]));
    rn[f] = local_absmax(s->wy[f]);
    xn[f] = local_absmax(s->wx[f]);
  }
  for (int b = 0; b < FSI_NBLOCKS; b++) {
    const fsi_block *B = &P->blk[b];
    UTIL_CHECK(la_mat_apply(B->mat, s->wx[B->col], s->wt[B->row]));
    UTIL_CHECK(la_vec_axpby(s->wy[B->row], -1.0, s->wt[B->row], 1.0));
    UTIL_CHECK(la_mat_get_abs_row_sum(B->mat, s->wa[B->row]));
    an[b] = local_absmax(s->wa[B->row]);
  }
  for (int f = 0; f < FSI_NFIELDS; f++) ln[f] = local_absmax(s->wy[f]);
  UTIL_CHECK(util_allreduce_max_double(loc, 3 * FSI_NFIELDS + FSI_NBLOCKS));
  for (int f = 0; f < FSI_NFIELDS; f++) scale[f] = ln[f];
  for (int b = 0; b < FSI_NBLOCKS; b++) scale[P->blk[b].row] += an[b] * xn[P->blk[b].col];
  for (int f = 0; f < FSI_NFIELDS; f++) {
    double sf = fmax(scale[f], s->s_ref[f]);
    rho[f] = rn[f] == 0 ? 0.0 : (sf > 0 ? fmin(rn[f] / sf, 1.0) : 1.0);
  }
  return UTIL_OK;
}

/* Field, component and coordinates of the largest |R_f| entry of field f over all ranks (for messages). */
static int newton_worst_location(solver *s, la_vec R, int f, solver_newton_result *res) {
  const fsi_problem *P = s->P;
  const dof_field *fd = &P->field[f];
  const double *r = fsi_state_field(P, R, f);
  int imax = -1;
  double m[1] = {-1}, mine;
  for (int i = 0; i < fd->nowned; i++)
    if (fabs(r[i]) > m[0]) m[0] = fabs(r[i]), imax = i;
  mine = m[0];
  UTIL_CHECK(util_allreduce_max_double(m, 1));
  double who[1] = {imax >= 0 && mine == m[0] ? (double)util_rank() : -1.0};
  UTIL_CHECK(util_allreduce_max_double(who, 1));
  double v[4] = {0, 0, 0, 0};
  if ((int)who[0] == util_rank() && imax >= 0) {
    int node = imax / fd->ncomp;
    for (int d = 0; d < 3; d++) v[d] = fd->owned_xyz[3 * node + d];
    v[3] = imax % fd->ncomp;
  }
  UTIL_CHECK(util_allreduce_sum_double(v, 4));
  res->worst_field = f;
  res->worst_comp = (int)v[3];
  for (int d = 0; d < 3; d++) res->worst_xyz[d] = v[d];
  return UTIL_OK;
}

/* ---- one Newton iteration ---------------------------------------------------------------------------- */
/* Residual R(X) (no Jacobian), its max norm and its scaled norm; records the history. */
static int newton_residual(solver *s, int k, la_vec X, la_vec R, solver_newton_result *res) {
  fsi_problem *P = s->P;
  double t0 = util_wtime(), norm = 0, rho[FSI_NFIELDS] = {0}, scale[FSI_NFIELDS] = {0};
  int ast = fsi_assemble(P, X, R, 0);
  if (ast) { /* e.g. an inverted ALE map: iteration k is recorded with a residual that was not evaluated */
    if (k < SOLVER_NEWTON_HIST) res->hist[k] = res->rho[k] = NAN;
    res->iterations = k;
    res->assembly_seconds += util_wtime() - t0;
    return util_error_trace(ast, __func__, __FILE__, __LINE__);
  }
  UTIL_CHECK(la_vec_norminf(R, &norm));
  if (!isfinite(norm)) {
    if (k < SOLVER_NEWTON_HIST) res->hist[k] = norm, res->rho[k] = 1.0;
    res->iterations = k;
    res->rfinal = res->worst_rho = norm;
    res->failure = SOLVER_FAIL_NONFINITE;
    res->assembly_seconds += util_wtime() - t0;
    return UTIL_ERROR(UTIL_ERR_SOLVER, "Newton at t = %g s (step %lld): residual is not finite at iteration %d",
                      P->time, (long long)s->step, k);
  }
  UTIL_CHECK(newton_scaled(s, X, R, rho, scale));
  res->assembly_seconds += util_wtime() - t0;
  int fmax = 0;
  for (int f = 1; f < FSI_NFIELDS; f++)
    if (rho[f] > rho[fmax]) fmax = f;
  if (k == 0) res->r0 = norm;
  if (k < SOLVER_NEWTON_HIST) res->hist[k] = norm, res->rho[k] = rho[fmax], res->rho_field[k] = fmax;
  res->rfinal = norm;
  res->worst_rho = rho[fmax];
  res->iterations = k;
  memcpy(res->scale, scale, sizeof res->scale);
  UTIL_CHECK(newton_worst_location(s, R, fmax, res));
  if (util_log_level() >= UTIL_LOG_DEBUG)
    util_log(UTIL_LOG_DEBUG,
             "Newton %d: |R|inf %.3e; scaled |R_f|/s_f: u %.2e p %.2e d_s %.2e lambda %.2e d_f %.2e (s_f %.2e %.2e %.2e "
             "%.2e %.2e)",
             k, norm, rho[0], rho[1], rho[2], rho[3], rho[4], scale[0], scale[1], scale[2], scale[3], scale[4]);
  return UTIL_OK;
}

/* rho_k at iteration k (the last one recorded beyond the history). */
static double rho_at(const solver_newton_result *res, int k) {
  return k < SOLVER_NEWTON_HIST ? res->rho[k] : res->worst_rho;
}

/* The GMRES message tail: why AztecOO stopped, with the iterations and the achieved residual. */
static void gmres_describe(const la_gmres_result *gr, char *buf, size_t n) {
  snprintf(buf, n, "AztecOO stopped after %d iterations: %s, relative residual %.3e", gr->iterations, gr->why,
           gr->residual);
}

/* GMRES broke down (breakdown, ill-conditioned Hessenberg, loss of precision): restart once from its last
 * iterate dX with the tolerance that gives the same final residual; *gr is the restart's result. */
static int gmres_restart(solver *s, int k, la_vec R, la_vec dX, la_gmres_params *gp, la_gmres_result *gr,
                         solver_newton_result *res) {
  char why[160];
  gmres_describe(gr, why, sizeof why);
  util_log(UTIL_LOG_WARN, "GMRES (FaCSI) at t = %g s (step %lld), Newton iteration %d: %s; restarting once from "
           "its last iterate", s->P->time, (long long)s->step, k, why);
  int its = gr->iterations;
  double r1 = gr->residual;
  gp->rtol = r1 > gp->rtol && r1 < 1 ? gp->rtol / r1 : gp->rtol;
  res->gmres_restarts++;
  UTIL_CHECK(facsi_solve(s->fc, R, dX, gp, gr));
  gr->iterations += its;
  gr->residual *= r1 < 1 ? r1 : 1;
  return UTIL_OK;
}

/* After GMRES failed with a breakdown (even after its restart): accept X at the round-off floor (*accept)
 * or fail with the cause. */
static int gmres_breakdown(solver *s, int k, const la_gmres_result *gr, solver_newton_result *res, int *accept) {
  const fsi_problem *P = s->P;
  double rho = rho_at(res, k), near = newton_breakdown_floor_factor(&P->cfg) * res->rho_floor;
  char why[160];
  gmres_describe(gr, why, sizeof why);
  if (rho <= near) {
    util_log(UTIL_LOG_INFO, "GMRES (FaCSI) at t = %g s (step %lld), Newton iteration %d: %s with the scaled residual "
             "%.3e at the round-off floor (<= %.3e): converged", P->time, (long long)s->step, k, why, rho, near);
    res->floor_accept = 1;
    *accept = 1;
    return UTIL_OK;
  }
  res->failure = SOLVER_FAIL_BREAKDOWN;
  return UTIL_ERROR(UTIL_ERR_SOLVER,
                    "GMRES (FaCSI) broke down at t = %g s (step %lld), Newton iteration %d: %s, also after a restart "
                    "from its last iterate (scaled Newton residual %.3e, worst in the %s rows); the preconditioned "
                    "Jacobian is numerically singular or very ill-conditioned (solver_run adds the hint that fits "
                    "its diagnosis, docs/running.md \"Failure diagnosis\")",
                    P->time, (long long)s->step, k, why, rho, solver_field_rows(res->worst_field));
}

/* Record GMRES solve k in the result. */
static void gmres_record(solver_newton_result *res, int k, const la_gmres_result *gr, double rtol, double setup,
                         double tg) {
  if (k < SOLVER_NEWTON_HIST) {
    res->gmres_its[k] = gr->iterations, res->gmres_res[k] = gr->residual, res->gmres_rtol[k] = rtol;
    res->prec_setup[k] = setup, res->gmres_sec[k] = tg, res->gmres_status[k] = gr->status;
  }
  res->linear_iterations += gr->iterations;
  res->prec_setup_seconds += setup;
  res->gmres_seconds += tg;
}

/* GMRES reached solver.max_iterations: an error (on_failure = error) or a warning. */
static int gmres_maxits(solver *s, int k, const la_gmres_result *gr, double rtol, int max_iters,
                        solver_newton_result *res) {
  const fsi_problem *P = s->P;
  if (P->cfg.solver.on_failure == CONFIG_ON_FAILURE_ERROR) {
    res->failure = SOLVER_FAIL_GMRES;
    return UTIL_ERROR(UTIL_ERR_SOLVER,
                      "GMRES (FaCSI) did not converge at t = %g s (step %lld), Newton iteration %d: relative residual "
                      "%.3e after %d iterations (target solver.rtol %.3e, solver.max_iterations %d); raise "
                      "solver.max_iterations or set solver.on_failure = continue",
                      P->time, (long long)s->step, k, gr->residual, gr->iterations, rtol, max_iters);
  }
  util_log(UTIL_LOG_WARN,
           "GMRES (FaCSI) did not converge at t = %g s, Newton iteration %d: relative residual %.3e after %d "
           "iterations (target %.3e); continuing (solver.on_failure = continue)",
           P->time, k, gr->residual, gr->iterations, rtol);
  return UTIL_OK;
}

/* FaCSI-GMRES correction J dX = -R (dX = 0 initial guess); the Jacobian blocks were assembled at X.
 * A breakdown restarts GMRES once; then *accept = 1 at the round-off floor, else an error. */
static int facsi_correction(solver *s, int k, double rtol, la_vec R, la_vec dX, solver_newton_result *res,
                            int *accept) {
  const fsi_problem *P = s->P;
  double setup = 0;
  UTIL_CHECK(facsi_prepare(s, &setup));
  double t0 = util_wtime();
  UTIL_CHECK(facsi_update(s->fc));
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
  UTIL_CHECK(facsi_solve(s->fc, R, dX, &gp, &gr));
  int broke = gr.status != LA_GMRES_CONVERGED && gr.status != LA_GMRES_MAXITS;
  if (broke && rho_at(res, k) > newton_breakdown_floor_factor(&P->cfg) * res->rho_floor) {
    UTIL_CHECK(gmres_restart(s, k, R, dX, &gp, &gr, res));
    broke = gr.status != LA_GMRES_CONVERGED && gr.status != LA_GMRES_MAXITS;
  }
  gmres_record(res, k, &gr, rtol, setup, util_wtime() - t0);
  if (!gr.converged) res->gmres_unconverged++;
  if (broke) UTIL_CHECK(gmres_breakdown(s, k, &gr, res, accept));
  else if (!gr.converged) UTIL_CHECK(gmres_maxits(s, k, &gr, rtol, P->cfg.solver.max_iterations, res));
  return UTIL_OK;
}

/* Jacobian blocks at X (the residual was assembled there already) and the correction dX; X += dX unless
 * X was accepted at the round-off floor (*accept). */
/* newton.chord_last: correction k reuses the Jacobian assembled at X_k-1 (a chord step) when it is predicted
 * to be the last. With quadratic convergence rho_k ~ C rho_k-1^2, a chord step from X_k leaves
 * ~ C rho_k-1 rho_k = q_k rho_k (q_k = rho_k / rho_k-1, the last contraction), so it suffices when
 * q_k <= 0.5 rho_target / rho_k; the forcing term keeps the linear error below the other half. Only right after
 * an assembled correction, not in a retried step (solver.fixed_forcing); a chord step that falls short is
 * followed by an assembled one (docs/running.md "Newton"). */
static int newton_chord(const solver *s, int k, const solver_newton_result *res, int assembled_prev) {
  const fsi_problem *P = s->P;
  if (!P->cfg.newton.chord_last || P->cfg.solver.type != CONFIG_SOLVER_FACSI || s->fixed_forcing) return 0;
  if (k < 1 || k >= SOLVER_NEWTON_HIST || !assembled_prev || !(res->rho[k - 1] > 0)) return 0;
  double rho = res->rho[k], target = fmax(res->rho_target, res->rho_floor);
  return rho / res->rho[k - 1] <= 0.5 * target / rho;
}

static int newton_correction(solver *s, int k, la_vec X, la_vec R, la_vec dX, double *eta, double *r2_prev,
                             solver_newton_result *res, int *accept, int *assembled) {
  fsi_problem *P = s->P;
  double t0 = util_wtime();
  if (newton_chord(s, k, res, *assembled)) {
    *assembled = 0; /* a chord step: iterations - jacobians counts them */
    util_log(UTIL_LOG_DEBUG, "Newton %d: chord step (Jacobian of iteration %d reused)", k, k - 1);
  } else {
    UTIL_CHECK(fsi_assemble(P, X, NULL, 1));
    res->jacobians++, *assembled = 1;
  }
  if (P->cfg.solver.type == CONFIG_SOLVER_DIRECT) UTIL_CHECK(solver_jacobian_monolithic(s));
  res->assembly_seconds += util_wtime() - t0;
  t0 = util_wtime();
  if (P->cfg.solver.type == CONFIG_SOLVER_FACSI) {
    double r2 = 0;
    UTIL_CHECK(la_vec_norm2(R, &r2));
    *eta = forcing_term(&P->cfg.solver, s->fixed_forcing, k, r2, *r2_prev, *eta, rho_at(res, k),
                        fmax(res->rho_target, res->rho_floor));
    *r2_prev = r2;
    int st = facsi_correction(s, k, *eta, R, dX, res, accept);
    res->solve_seconds += util_wtime() - t0;
    UTIL_CHECK(st);
  } else {
    UTIL_CHECK(newton_linear_solve(s, R, dX));
    res->solve_seconds += util_wtime() - t0;
  }
  if (!*accept) UTIL_CHECK(la_vec_axpby(X, 1.0, dX, 1.0));
  return UTIL_OK;
}

/* Newton stagnates: no decrease of rho over the last m = newton.stagnation iterations (k > m),
 * rho_k >= rho_{k-m} (default m = 3; m = 0: never). An exact Newton iteration that has not converged within a
 * few iterations and stopped making progress will not (the retry of solver_run cuts the time step instead of
 * spending the remaining iterations). */
static int newton_stagnates(const config *c, const solver_newton_result *res, int k) {
  int m = c->newton.stagnation;
  return m > 0 && k > m && k < SOLVER_NEWTON_HIST && res->rho[k] >= res->rho[k - m];
}

/* newton.max_iterations reached or stagnation: the message names the worst field and where. */
static int newton_fail(const solver *s, int k, solver_newton_result *res) {
  const fsi_problem *P = s->P;
  res->failure = SOLVER_FAIL_NEWTON;
  char what[96];
  if (res->stagnated) snprintf(what, sizeof what, "stagnates (no progress in %d iterations)", P->cfg.newton.stagnation);
  else snprintf(what, sizeof what, "did not converge");
  return UTIL_ERROR(UTIL_ERR_SOLVER,
                    "Newton %s at t = %g s (step %lld): scaled residual %.3e after %d iterations "
                    "(initial %.3e, target %.3e = newton.abstol + newton.reltol rho_0, round-off floor %.1e; |R|inf "
                    "%.3e), worst in the %s rows (%s component %d) at (%.4g, %.4g, %.4g) cm",
                    what, P->time,
                    (long long)s->step, rho_at(res, k), k, res->rho[0], res->rho_target, res->rho_floor,
                    res->rfinal, solver_field_rows(res->worst_field), solver_field_name(res->worst_field),
                    res->worst_comp, res->worst_xyz[0], res->worst_xyz[1], res->worst_xyz[2]);
}

/* Newton's loop on X with R and dX as work vectors. */
static int newton_loop(solver *s, la_vec X, la_vec R, la_vec dX, solver_newton_result *res) {
  fsi_problem *P = s->P;
  const config_newton *nc = &P->cfg.newton;
  double eta = P->cfg.solver.rtol, r2_prev = 0;
  int assembled = 0; /* the last correction assembled the Jacobian (newton_chord) */
  res->rho_floor = newton_floor(&P->cfg);
  for (int k = 0;; k++) {
    UTIL_CHECK(newton_residual(s, k, X, R, res));
    if (k == 0) res->rho_target = nc->abstol + nc->reltol * res->rho[0];
    if (rho_at(res, k) <= fmax(res->rho_target, res->rho_floor)) break;
    if (newton_stagnates(&P->cfg, res, k)) res->stagnated = 1;
    if (k >= nc->max_iterations || res->stagnated) UTIL_CHECK(newton_fail(s, k, res));
    int accept = 0;
    UTIL_CHECK(newton_correction(s, k, X, R, dX, &eta, &r2_prev, res, &accept, &assembled));
    if (accept) break;
  }
  res->converged = 1;
  return UTIL_OK;
}

int solver_newton(solver *s, la_vec X, solver_newton_result *res) {
  memset(res, 0, sizeof *res);
  fsi_problem *P = s->P;
  la_vec R = NULL, dX = NULL;
  UTIL_CHECK(newton_workspace(s));
  UTIL_CHECK(la_vec_create(P->mono.map, &R));
  UTIL_CHECK(la_vec_create(P->mono.map, &dX));
  int st = newton_loop(s, X, R, dX, res);
  if (st && !res->failure) res->failure = SOLVER_FAIL_OTHER;
  for (int f = 0; !st && f < FSI_NFIELDS; f++) s->s_ref[f] = fmax(s->s_ref[f], res->scale[f]);
  la_vec_destroy(&R);
  la_vec_destroy(&dX);
  s->t_assembly += res->assembly_seconds;
  s->t_solve += res->solve_seconds;
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ---- time step --------------------------------------------------------------------------------------- */
/* Set the BDF coefficients b: S and C2 are rebuilt when they changed (as fsi_problem_set_bdf, which
 * compares order and dt only: a variable-step BDF2 can change a0 at the same dt). */
static int solver_set_bdf(fsi_problem *P, const timeint_bdf *b) {
  if (P->bdf.order == b->order && P->bdf.dt == b->dt && !memcmp(P->bdf.a, b->a, sizeof b->a)) return UTIL_OK;
  P->bdf = *b;
  UTIL_CHECK(fsi_assemble_structure(P));
  UTIL_CHECK(fsi_coupling_set_c2(P, timeint_velocity_coeff(b)));
  return UTIL_OK;
}

/* Initial guess X = X^n + omega (X^n - X^{n-1}) (newton.extrapolate, with a level n-1) or X^n; X_prev <- X^n. */
static int solver_guess(const fsi_problem *P, fsi_state *S, int extrapolate, double omega) {
  if (!extrapolate) return la_vec_copy(S->X_prev, S->X);
  la_vec G = NULL;
  UTIL_CHECK(la_vec_create(P->mono.map, &G));
  int st = la_vec_copy(G, S->X);
  if (!st) st = la_vec_axpby(G, -omega, S->X_prev, 1.0 + omega); /* G = (1 + omega) X^n - omega X^{n-1} */
  if (!st) st = la_vec_copy(S->X_prev, S->X);                    /* X_prev = X^n until advance */
  if (!st) st = la_vec_copy(S->X, G);
  la_vec_destroy(&G);
  UTIL_CHECK(st);
  return UTIL_OK;
}

int solver_step_dt(solver *s, fsi_state *S, double dt, double t_new, solver_newton_result *res) {
  fsi_problem *P = s->P;
  const config *c = &P->cfg;
  double h_prev = s->h_prev > 0 ? s->h_prev : (S->step > 0 ? c->time.dt : 0.0);
  int have_prev = h_prev > 0;
  timeint_bdf b;
  if (c->time.scheme == CONFIG_TIME_BDF2 && have_prev) UTIL_CHECK(timeint_bdf_init_variable(dt, h_prev, &b));
  else UTIL_CHECK(timeint_bdf_init(1, dt, &b));
  s->step = S->step + 1;
  P->time = t_new;
  UTIL_CHECK(solver_set_bdf(P, &b));
  UTIL_CHECK(fsi_problem_update_history(P, S));
  UTIL_CHECK(solver_guess(P, S, c->newton.extrapolate && have_prev, have_prev ? dt / h_prev : 1.0));
  UTIL_CHECK(solver_newton(s, S->X, res));
  UTIL_CHECK(fsi_state_advance(P, S));
  s->h_prev = dt;
  return UTIL_OK;
}

int solver_step(solver *s, fsi_state *S, solver_newton_result *res) {
  const config *c = &s->P->cfg;
  return solver_step_dt(s, S, c->time.dt, (double)(S->step + 1) * c->time.dt, res);
}
