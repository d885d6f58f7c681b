/* gmres_cost: the cost of one FaCSI-GMRES iteration on the first-step system of a case, measured and
 * against a memory-bandwidth bound (docs/facsi.md "Cost of one GMRES iteration"; issue 11 item 4).
 *
 * The case is set up as `lamina run` sets up its first Newton correction (apps/cmd_run.c, solver/newton.c
 * solver_step_dt and newton_correction, solver/linsys.c): fsi_problem_create, a zero state, BDF1 at
 * t = time.dt, the history terms, the residual and the Jacobian blocks at X = X^0, the block-system view,
 * facsi_create and facsi_update. The monolithic J is also copied from the blocks (solver_jacobian_monolithic)
 * to count its non-zeros and to time one CSR product. Then, each the median of --reps repetitions:
 *   (a) y = J x by facsi_block_apply (the operator GMRES applies: 12 block products), and y = J x with
 *       the monolithic copy;
 *   (b) y = P^-1 r by facsi_apply;
 *   (c) the orthogonalisation of one GMRES iteration at Krylov depth k (--depth, default 15): two passes of
 *       classical Gram-Schmidt (AztecOO's default AZ_orthog = AZ_classic), normalisation;
 *   (d) a + b + c.
 * The bandwidth bound: a STREAM triad a = b + s c over three arrays of --stream-mb MB (default 64) per rank,
 * all ranks at once, median of 10, and the bytes each operation must move at least (CSR pass: 12 bytes per
 * stored non-zero + 8 per entry of the vector read and of the vector written; Cholesky: 12 bytes per nnz(L)
 * per triangular solve + the right-hand sides; orthogonalisation: 8 bytes per vector entry read or written);
 * bound = bytes / bandwidth. The pass counts of one FaCSI application are derived from precond/facsi.c and
 * printed with the source line (file:line found at run time in the source tree) they come from.
 *
 * Usage: gmres_cost CASE.ini [-s section.key=value ...] [--reps N] [--depth K] [--stream-mb MB]
 * Output (rank 0, stdout): markdown tables, then one line "CSV_HEADER,..." and one "CSV_ROW,..." for
 * bench/gmres_cost.sh. Nothing is asserted here: tests/bench/check_gmres_cost.py checks the output. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver/solver.h"
#include "la/la_chol.h"
#include "util/util.h"
#include "test_must.h"
#include "test_vec.h"

#ifndef GC_SOURCE_DIR
#define GC_SOURCE_DIR "."
#endif

#define GC_MAX_SETS 64
#define GC_MAX_REPS 1001
#define GC_MAX_PASSES 32
#define GC_MAX_DEPTH 200
#define GC_STREAM_REPS 10

typedef struct {
  const char *path;
  const char *sets[GC_MAX_SETS];
  int nsets, reps, depth;
  double stream_mb;
} gc_args;

/* The first-step system and its preconditioner. */
typedef struct {
  config c;
  fsi_problem *P;
  fsi_state S;
  solver s;
  facsi_system sys;
  int *cpl_lid;
  int64_t *cpl_gid;
  facsi_params prm;
  facsi *fc;
  int have_state, have_solver;
} gc_case;

/* One row of the pass table: `passes` sweeps of a matrix (or a factor) per application. */
typedef struct {
  char what[64];      /* matrix name */
  int64_t nnz, rows;  /* global non-zeros (factor: nnz(L)) and rows */
  double passes;      /* sweeps per application */
  double bytes;       /* bytes per application (lower bound), 0 = not counted */
  int serial;         /* 1: done on rank 0 alone (gathered Cholesky on more than one rank) */
  char note[160];
  const char *file, *context, *fragment; /* source of the count */
} gc_pass;

typedef struct {
  gc_pass p[GC_MAX_PASSES];
  int n;
} gc_passes;

/* Timing and bound of one operation. */
typedef struct {
  double med, min, max; /* seconds (max over ranks of each repetition) */
  double bytes, bytes_serial, bound;
  double working_set; /* bytes of one pass over each matrix and vector it touches (cache-residence test) */
} gc_time;

/* ---- source lines of the pass counts -------------------------------------------------------------- */
/* Line number of the first line containing `fragment` at or after the first line containing `context` in
 * GC_SOURCE_DIR/file; 0 if not found. */
static int gc_source_line(const char *file, const char *context, const char *fragment) {
  char path[1024], line[1024];
  snprintf(path, sizeof path, "%s/%s", GC_SOURCE_DIR, file);
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  int n = 0, in = context == NULL, found = 0;
  while (!found && fgets(line, sizeof line, f)) {
    n++;
    if (!in && strstr(line, context)) in = 1;
    if (in && strstr(line, fragment)) found = n;
  }
  fclose(f);
  return found;
}

/* ---- pass model of one FaCSI application (precond/facsi.c) ----------------------------------------- */
static gc_pass *gc_add(gc_passes *t, const char *what, int64_t nnz, int64_t rows, double passes, const char *file,
                       const char *context, const char *fragment) {
  gc_pass *p = &t->p[t->n < GC_MAX_PASSES - 1 ? t->n++ : t->n];
  memset(p, 0, sizeof *p);
  snprintf(p->what, sizeof p->what, "%s", what);
  p->nnz = nnz, p->rows = rows, p->passes = passes;
  p->file = file, p->context = context, p->fragment = fragment;
  return p;
}

/* A CSR product y = A x: 12 bytes per stored entry + x read + y written (8 bytes per entry each). */
static double gc_csr_bytes(la_mat a) {
  return 12.0 * (double)la_mat_num_global_nonzeros(a) + 8.0 * (double)la_map_num_global(la_mat_domain_map(a)) +
         8.0 * (double)la_map_num_global(la_mat_row_map(a));
}

static void gc_add_block(gc_passes *t, const gc_case *g, int blk, const char *context, const char *fragment) {
  la_mat a = g->sys.block[blk];
  gc_pass *p = gc_add(t, facsi_block_name(blk), la_mat_num_global_nonzeros(a), la_map_num_global(la_mat_row_map(a)),
                      1, "precond/facsi.c", context, fragment);
  p->bytes = gc_csr_bytes(a);
  snprintf(p->note, sizeof p->note, "1 CSR product");
}

static void gc_add_matrix(gc_passes *t, const char *name, la_mat a, double passes, const char *file, const char *context,
                          const char *fragment) {
  gc_pass *p = gc_add(t, name, la_mat_num_global_nonzeros(a), la_map_num_global(la_mat_row_map(a)), passes, file,
                      context, fragment);
  p->bytes = passes * gc_csr_bytes(a);
  snprintf(p->note, sizeof p->note, "%g CSR product(s)", passes);
}

/* Matrix passes of one smoother application of `sweeps` sweeps: symmetric Gauss-Seidel sweeps the matrix
 * forward and backward, the other smoothers once per sweep (Chebyshev: one product per degree). */
static double gc_smoother_passes(const facsi_block_params *bp) {
  const facsi_sub_kind *k = facsi_sub_find("ml");
  return (strcmp(facsi_sub_opt_str(k, -1, &bp->opts, "smoother"), "symmetric_gauss_seidel") ? 1.0 : 2.0) *
         facsi_sub_opt_int(k, -1, &bp->opts, "sweeps");
}

/* ML sub-solver on matrix a (cycles V-cycles): per V-cycle, on every level but the coarsest (direct, not
 * counted), pre- and post-smoothing (2 x gc_smoother_passes) and one residual product; level matrices
 * summed through ML's operator complexity OC = sum_l nnz(A_l) / nnz(A_0) (fine-level vectors only, transfer
 * operators not counted); cycles > 1 adds one residual product with A_0 per extra cycle (la_trilinos.cpp
 * la_prec_apply_mv). Other kinds (exact, hypre): their factors or hierarchy are not counted here. */
static void gc_add_sub(gc_passes *t, const char *name, la_mat a, facsi_sub *sub, const facsi_block_params *bp,
                       const char *context, const char *fragment) {
  facsi_sub_stats ss;
  facsi_sub_get_stats(sub, &ss);
  const char *kind = facsi_sub_kind_of(sub) ? facsi_sub_kind_of(sub)->name : "?";
  int ml = !strcmp(kind, "ml"), levels = ss.levels;
  double oc = ss.complexity;
  int64_t nnz = la_mat_num_global_nonzeros(a), n = la_map_num_global(la_mat_row_map(a));
  if (!ml || levels <= 1) {
    gc_pass *p = gc_add(t, name, nnz, n, 0, "precond/facsi.c", context, fragment);
    if (!ml) snprintf(p->note, sizeof p->note, "sub-solver %s (%d level(s)): factors or hierarchy not counted", kind, levels);
    else snprintf(p->note, sizeof p->note, "ML with %d level(s): only the coarse direct solve (KLU), factors not counted", levels);
    return;
  }
  if (oc < 1) oc = 1; /* not reported by ML: count the fine level only */
  int cycles = facsi_sub_opt_int(facsi_sub_find("ml"), -1, &bp->opts, "cycles");
  double per_cycle = 2.0 * gc_smoother_passes(bp) + 1.0;
  double bytes_pass = 12.0 * (double)nnz * oc + 16.0 * (double)n;
  gc_pass *p = gc_add(t, name, nnz, n, cycles * per_cycle + (cycles - 1), "precond/facsi.c", context, fragment);
  p->bytes = cycles * per_cycle * bytes_pass + (cycles - 1) * gc_csr_bytes(a);
  snprintf(p->note, sizeof p->note, "ML %.8s: %d level(s), OC %.3f, %d x (%g pre + %g post + 1 residual) passes per level",
           facsi_sub_opt_str(facsi_sub_find("ml"), -1, &bp->opts, "type"), levels, oc, cycles, gc_smoother_passes(bp),
           gc_smoother_passes(bp));
}

/* Cholesky sub-solver (la_chol): forward and backward triangular solve with L, k right-hand sides at once
 * (scalar path of G: k = 3), CHOLMOD's cholmod_l_solve2 (core/la/la_chol.c sys_solve). */
static void gc_add_chol(gc_passes *t, const char *name, la_chol *c, const char *context, const char *fragment) {
  la_chol_stats s;
  la_chol_get_stats(c, &s);
  int k = s.scalar_components > 1 ? s.scalar_components : 1;
  gc_pass *p = gc_add(t, name, s.nnz_l, s.n, 2, "precond/facsi.c", context, fragment);
  p->bytes = 2.0 * (12.0 * (double)s.nnz_l + 16.0 * (double)s.n * k);
  p->serial = util_size() > 1 && !s.local;
  snprintf(p->note, sizeof p->note, "CHOLMOD %s, %d rhs, 2 triangular solves%s", s.ordering, k,
           p->serial ? ", on rank 0" : "");
}

/* S^-1 or G^-1 through the block's sub-solver (facsi.c sg_solve). */
static void gc_add_sg(gc_passes *t, const gc_case *g, int which, const char *context, const char *fragment) {
  facsi_parts q;
  facsi_get_parts(g->fc, &q);
  const char *name = which ? "G^-1" : "S^-1";
  facsi_sub *sub = which ? q.pg : q.ps;
  if (!strncmp(facsi_sub_kind_of(sub)->name, "cholesky", 8)) gc_add_chol(t, name, facsi_sub_state(sub), context, fragment);
  else
    gc_add_sub(t, name, g->sys.block[which ? FACSI_BLK_G : FACSI_BLK_S], which ? q.pg : q.ps,
               which ? &g->prm.geometry : &g->prm.structure, context, fragment);
}

/* Steps 5-7 (facsi.c fluid_lambda_base; fluid_lambda adds the 0D outlets' Woodbury correction, not counted). */
static void gc_fluid_passes(gc_passes *t, const gc_case *g) {
  facsi_parts q;
  facsi_get_parts(g->fc, &q);
  const char *fl = "static int fluid_lambda_base(";
  if (g->prm.fluid == FACSI_FLUID_EXACT) {
    gc_pass *p = gc_add(t, "[F^ B^t; B 0]^-1", la_mat_num_global_nonzeros(q.Aup), la_map_num_global(la_mat_row_map(q.Aup)),
                        0, "precond/facsi.c", fl, "UTIL_CHECK(up_solve(fc));");
    snprintf(p->note, sizeof p->note, "3 direct solves (Amesos/UMFPACK): factors not counted");
    gc_add_matrix(t, "[F^ B^t; B 0]", q.Aup, 2, "precond/facsi.c", "static int up_solve(",
                  "la_mat_apply(fc->Aup, fc->up_x, fc->up_r)");
  } else {
    gc_add_sub(t, "F^^-1", q.Fh, q.pf, &g->prm.momentum, fl, "facsi_sub_apply(fc->pf, w, z)");
    gc_add_block(t, g, FACSI_BLK_B, fl, "la_mat_apply(s->block[FACSI_BLK_B], z, sp)");
    gc_add_sub(t, "S_p^-1", q.Sp, q.pschur, &g->prm.schur, fl, "facsi_sub_apply(fc->pschur, sp, yp)");
    gc_add_matrix(t, "B^t^ (coupled rows 0)", q.Bth, 1, "precond/facsi.c", fl, "la_mat_apply(fc->Bth, yp, s1)");
  }
  gc_add_block(t, g, FACSI_BLK_F, fl, "sub_apply(fc, FACSI_BLK_F, yu, zu, s2, s1)");
  gc_add_block(t, g, FACSI_BLK_BT, fl, "sub_apply(fc, FACSI_BLK_BT, yp, s1, s2, s1)");
  gc_add_block(t, g, FACSI_BLK_C1, fl, "la_mat_apply(s->block[FACSI_BLK_C1], s1, yl)");
}

/* The passes of one facsi_apply for the case's variant (facsi.c apply_facsi / apply_jacobi /
 * apply_gauss_seidel). */
static void gc_facsi_passes(gc_passes *t, const gc_case *g) {
  t->n = 0;
  if (g->prm.variant == FACSI_VARIANT_BLOCK_JACOBI) {
    const char *cx = "static int apply_jacobi(";
    gc_add_sg(t, g, 0, cx, "sg_solve(fc, 0, x[FACSI_DS], y[FACSI_DS])");
    gc_add_sg(t, g, 1, cx, "sg_solve(fc, 1, x[FACSI_DF], y[FACSI_DF])");
    gc_fluid_passes(t, g);
  } else if (g->prm.variant == FACSI_VARIANT_BLOCK_GAUSS_SEIDEL) {
    const char *cx = "static int apply_gauss_seidel(";
    gc_fluid_passes(t, g);
    gc_add_block(t, g, FACSI_BLK_C1ST, cx, "sub_apply(fc, FACSI_BLK_C1ST,");
    gc_add_sg(t, g, 0, cx, "sg_solve(fc, 0, z[FACSI_DS], y[FACSI_DS])");
    gc_add_block(t, g, FACSI_BLK_C3, cx, "sub_apply(fc, FACSI_BLK_C3,");
    gc_add_sg(t, g, 1, cx, "sg_solve(fc, 1, z[FACSI_DF], y[FACSI_DF])");
  } else {
    const char *cx = "static int apply_facsi(";
    gc_add_sg(t, g, 0, cx, "sg_solve(fc, 0, x[FACSI_DS], y[FACSI_DS])");
    gc_add_block(t, g, FACSI_BLK_C3, cx, "sub_apply(fc, FACSI_BLK_C3,");
    gc_add_sg(t, g, 1, cx, "sg_solve(fc, 1, z[FACSI_DF], y[FACSI_DF])");
    gc_add_block(t, g, FACSI_BLK_C2, cx, "sub_apply(fc, FACSI_BLK_C2,");
    if (g->prm.shape_derivatives && g->sys.shape_derivatives) {
      gc_add_block(t, g, FACSI_BLK_SDU, cx, "sub_apply(fc, FACSI_BLK_SDU,");
      gc_add_block(t, g, FACSI_BLK_SDP, cx, "sub_apply(fc, FACSI_BLK_SDP,");
    }
    gc_fluid_passes(t, g);
  }
}

/* ---- set-up of the first-step system ---------------------------------------------------------------- */
/* As solver_step_dt for step 1 (BDF1, t = time.dt, X = X^0 = 0) and newton_correction at k = 0. */
static int gc_setup(const gc_args *a, gc_case *g) {
  UTIL_CHECK(config_init(a->path, a->nsets, a->sets, &g->c));
  util_log_set_level(UTIL_LOG_WARN);
  g->P = util_calloc(1, sizeof *g->P);
  if (!g->P) return UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory for the problem");
  UTIL_CHECK(fsi_problem_create(&g->c, g->P));
  fsi_problem *P = g->P;
  UTIL_CHECK(fsi_state_create(P, &g->S));
  g->have_state = 1;
  UTIL_CHECK(solver_create(P, &g->s));
  g->have_solver = 1;
  P->time = P->cfg.time.dt;
  UTIL_CHECK(fsi_problem_set_bdf(P, 1));
  UTIL_CHECK(fsi_problem_update_history(P, &g->S));
  UTIL_CHECK(la_vec_copy(g->S.X_prev, g->S.X));
  la_vec R = NULL;
  UTIL_CHECK(la_vec_create(P->mono.map, &R));
  int st = fsi_assemble(P, g->S.X, R, 0);
  la_vec_destroy(&R);
  UTIL_CHECK(st);
  UTIL_CHECK(fsi_assemble(P, g->S.X, NULL, 1));
  UTIL_CHECK(solver_jacobian_monolithic(&g->s));
  UTIL_CHECK(solver_facsi_params(&P->cfg, &g->prm));
  UTIL_CHECK(solver_block_system(P, &g->sys, &g->cpl_lid, &g->cpl_gid));
  UTIL_CHECK(facsi_create(&g->sys, &g->prm, &g->fc));
  UTIL_CHECK(facsi_update(g->fc));
  return UTIL_OK;
}

static void gc_free(gc_case *g) {
  facsi_destroy(&g->fc);
  free(g->cpl_lid), free(g->cpl_gid);
  if (g->have_solver) solver_free(&g->s);
  if (g->have_state) fsi_state_free(&g->S);
  if (g->P) fsi_problem_free(g->P);
  free(g->P);
}

/* ---- timing ---------------------------------------------------------------------------------------- */
static int gc_dcmp(const void *x, const void *y) {
  double a = *(const double *)x, b = *(const double *)y;
  return (a > b) - (a < b);
}

/* Median, min, max of t[0..n) (sorted in place). */
static void gc_stats(double *t, int n, gc_time *r) {
  qsort(t, (size_t)n, sizeof *t, gc_dcmp);
  r->min = t[0], r->max = t[n - 1];
  r->med = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

typedef int (*gc_op)(void *ctx, la_vec x, la_vec y);
static int gc_mat_op(void *ctx, la_vec x, la_vec y) { return la_mat_apply((la_mat)ctx, x, y); }

/* reps timed calls y = op(x) after one untimed warm-up; all ranks start together, the time of a call is
 * the slowest rank's. */
static int gc_time_op(gc_op op, void *ctx, la_map m, int reps, gc_time *r) {
  la_vec x = NULL, y = NULL;
  double *t = util_calloc((size_t)reps, sizeof *t);
  if (!t) return UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory");
  int st = la_vec_create(m, &x);
  if (!st) st = la_vec_create(m, &y);
  if (!st) test_fill(x, m, 7), st = op(ctx, x, y);
  for (int k = 0; !st && k < reps; k++) {
    st = util_barrier();
    double t0 = util_wtime();
    if (!st) st = op(ctx, x, y);
    t[k] = util_wtime() - t0;
    if (!st) st = util_allreduce_max_double(&t[k], 1);
  }
  if (!st) gc_stats(t, reps, r);
  free(t);
  if (x) la_vec_destroy(&x);
  if (y) la_vec_destroy(&y);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* (c) Orthogonalisation of w against k basis vectors of local length n, as AztecOO's GMRES with
 * AZ_orthog = AZ_classic: two passes of classical Gram-Schmidt h = V^T w (one allreduce of k values),
 * w -= V h, then |w| (one allreduce) and v_{k+1} = w / |w|. Bytes: per pass (k + 1) vectors read for the
 * dot products, (k + 1) read and one written for the update; the norm reads w, the scaling reads w and
 * writes v_{k+1}: 8 n (4 k + 9) in total. */
static int gc_orth_once(double **V, double *w, double *h, int k, int n) {
  for (int pass = 0; pass < 2; pass++) {
    for (int i = 0; i < k; i++) h[i] = 0;
    for (int j = 0; j < n; j++) {
      double wj = w[j];
      for (int i = 0; i < k; i++) h[i] += V[i][j] * wj;
    }
    UTIL_CHECK(util_allreduce_sum_double(h, k));
    for (int j = 0; j < n; j++) {
      double s = 0;
      for (int i = 0; i < k; i++) s += h[i] * V[i][j];
      w[j] -= s;
    }
  }
  double nrm = 0;
  for (int j = 0; j < n; j++) nrm += w[j] * w[j];
  UTIL_CHECK(util_allreduce_sum_double(&nrm, 1));
  double inv = nrm > 0 ? 1.0 / sqrt(nrm) : 0.0;
  for (int j = 0; j < n; j++) V[k][j] = w[j] * inv;
  return UTIL_OK;
}

/* Fill the basis and w, then time reps orthogonalisations (w refilled before each, untimed). */
static int gc_time_orth(int n, int k, int reps, gc_time *r) {
  double **V = util_calloc((size_t)k + 1, sizeof *V), *w = util_calloc((size_t)n + 1, sizeof *w);
  double *h = util_calloc((size_t)k + 1, sizeof *h), *t = util_calloc((size_t)reps, sizeof *t);
  int st = V && w && h && t ? UTIL_OK : UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory for %d vectors", k + 1);
  for (int i = 0; !st && i <= k; i++) {
    V[i] = util_malloc((size_t)n + 1, sizeof **V);
    if (!V[i]) st = UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory for the basis");
    for (int j = 0; !st && j < n; j++) V[i][j] = test_hash01((uint64_t)j, 100 + (uint64_t)i);
  }
  for (int rep = -1; !st && rep < reps; rep++) { /* rep -1: warm-up */
    for (int j = 0; j < n; j++) w[j] = test_hash01((uint64_t)j, 99);
    st = util_barrier();
    double t0 = util_wtime();
    if (!st) st = gc_orth_once(V, w, h, k, n);
    double dt = util_wtime() - t0;
    if (!st) st = util_allreduce_max_double(&dt, 1);
    if (rep >= 0) t[rep] = dt;
  }
  if (!st) gc_stats(t, reps, r);
  for (int i = 0; V && i <= k; i++) free(V[i]);
  free(V), free(w), free(h), free(t);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* STREAM triad a = b + s c over three arrays of mb MB on every rank at once; median of GC_STREAM_REPS
 * (after a first-touch pass). Counted bytes: 24 per element (b, c read, a written; STREAM's convention).
 * bw[r] = bytes/s of rank r from the median (all ranks filled); *bw_best the sum over ranks from the minimum. */
static int gc_stream(double mb, double *bw, double *bw_best) {
  size_t n = (size_t)(mb * 1048576.0 / 8.0);
  double *a = util_malloc(n, sizeof *a), *b = util_malloc(n, sizeof *b), *c = util_malloc(n, sizeof *c);
  if (!a || !b || !c) {
    free(a), free(b), free(c);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory for the STREAM arrays (3 x %g MB)", mb);
  }
  for (size_t i = 0; i < n; i++) a[i] = 0, b[i] = 1.0 + 1e-9 * (double)i, c[i] = 2.0;
  double t[GC_STREAM_REPS], s = 3.0;
  int st = UTIL_OK;
  for (int k = 0; !st && k < GC_STREAM_REPS; k++) {
    st = util_barrier();
    double t0 = util_wtime();
    for (size_t i = 0; i < n; i++) a[i] = b[i] + s * c[i];
    t[k] = util_wtime() - t0;
    b[k] += a[n / 2] * 1e-30; /* a is used: the loop cannot be dropped */
  }
  gc_time r;
  gc_stats(t, GC_STREAM_REPS, &r);
  free(a), free(b), free(c);
  UTIL_CHECK(st);
  int nr = util_size();
  for (int i = 0; i < nr; i++) bw[i] = 0;
  bw[util_rank()] = 24.0 * (double)n / r.med;
  UTIL_CHECK(util_allreduce_sum_double(bw, nr));
  *bw_best = 24.0 * (double)n / r.min; /* STREAM's own "best rate" (sum over ranks) */
  UTIL_CHECK(util_allreduce_sum_double(bw_best, 1));
  return UTIL_OK;
}

/* Size of the largest cache level of cpu0 (/sys/devices/system/cpu/cpu0/cache/index<i>/size); 0 if unknown. */
static double gc_llc_bytes(void) {
  double best = 0;
  for (int i = 0; i < 8; i++) {
    char path[96], unit = 0;
    snprintf(path, sizeof path, "/sys/devices/system/cpu/cpu0/cache/index%d/size", i);
    FILE *f = fopen(path, "r");
    if (!f) continue;
    double v = 0;
    if (fscanf(f, "%lf%c", &v, &unit) >= 1) {
      v *= unit == 'K' ? 1024.0 : unit == 'M' ? 1048576.0 : 1.0;
      if (v > best) best = v;
    }
    fclose(f);
  }
  return best;
}

/* ---- report ---------------------------------------------------------------------------------------- */
static void gc_print_blocks(const gc_case *g, int64_t *sum) {
  printf("\n## Non-zeros of the monolithic Jacobian (first Newton correction of step 1)\n\n");
  printf("| block | rows (field) | columns (field) | rows | nnz |\n|---|---|---|---|---|\n");
  static const char *const fields[FACSI_NFIELDS] = {"u", "p", "d_s", "lambda", "d_f"};
  *sum = 0;
  for (int b = 0; b < FACSI_NBLOCKS; b++) {
    la_mat a = g->sys.block[b];
    int64_t nnz = la_mat_num_global_nonzeros(a);
    *sum += nnz;
    printf("| %s | %s | %s | %lld | %lld |\n", facsi_block_name(b), fields[facsi_block_row(b)], fields[facsi_block_col(b)],
           (long long)la_map_num_global(la_mat_row_map(a)), (long long)nnz);
  }
  printf("| sum of the blocks | | | %lld | %lld |\n", (long long)la_map_num_global(g->sys.mono_map), (long long)*sum);
  printf("| monolithic J | | | %lld | %lld |\n", (long long)la_map_num_global(la_mat_row_map(g->s.J)),
         (long long)la_mat_num_global_nonzeros(g->s.J));
}

static void gc_print_passes(const gc_passes *t) {
  printf("\n## Matrices of one FaCSI application and their passes\n\n");
  printf("| matrix | rows | nnz (factor: nnz(L)) | passes | MB moved (bound) | how | source |\n"
         "|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < t->n; i++) {
    const gc_pass *p = &t->p[i];
    int line = gc_source_line(p->file, p->context, p->fragment);
    char src[64];
    if (line > 0) snprintf(src, sizeof src, "%s:%d", p->file, line);
    else snprintf(src, sizeof src, "%s:NOT-FOUND", p->file);
    printf("| %s | %lld | %lld | %g | %.3f | %s | %s `%s` |\n", p->what, (long long)p->rows, (long long)p->nnz, p->passes,
           p->bytes / 1e6, p->note, src, p->fragment);
  }
}

static void gc_print_time(const char *what, const gc_time *r, double llc) {
  const char *fits = llc <= 0 ? "?" : (r->working_set <= llc ? "yes" : "no");
  printf("| %s | %.4g | %.4g | %.4g | %.3f | %.3f | %s | %.4g | %.2f |\n", what, r->med, r->min, r->max,
         (r->bytes + r->bytes_serial) / 1e6, r->working_set / 1e6, fits, r->bound, r->bound > 0 ? r->med / r->bound : 0.0);
}

/* ---- main steps ------------------------------------------------------------------------------------- */
typedef struct {
  gc_time op, mono, prec, orth, total;
  double bw_sum, bw_min, bw_rank0, bw_best;
  double llc;              /* last-level cache bytes (sysfs; 0 = unknown) */
  int64_t n, nnz_J, nnz_sum;
} gc_result;

/* Bound of an operation: distributed bytes at the sum of the ranks' bandwidths, serial bytes (rank 0
 * alone) at rank 0's. */
static void gc_bound(gc_time *t, const gc_result *r) {
  t->bound = t->bytes / r->bw_sum + t->bytes_serial / r->bw_rank0;
}

static int gc_measure(const gc_args *a, gc_case *g, const gc_passes *t, gc_result *r) {
  int nr = util_size();
  double *bw = util_calloc((size_t)nr, sizeof *bw);
  if (!bw) return UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory");
  int st = gc_stream(a->stream_mb, bw, &r->bw_best);
  r->bw_sum = 0, r->bw_min = bw[0], r->bw_rank0 = bw[0];
  for (int i = 0; i < nr; i++) r->bw_sum += bw[i], r->bw_min = fmin(r->bw_min, bw[i]);
  free(bw);
  UTIL_CHECK(st);
  la_map m = g->sys.mono_map;
  r->n = la_map_num_global(m);
  r->nnz_J = la_mat_num_global_nonzeros(g->s.J);
  UTIL_CHECK(gc_time_op(facsi_block_apply, g->fc, m, a->reps, &r->op));
  UTIL_CHECK(gc_time_op(gc_mat_op, g->s.J, m, a->reps, &r->mono));
  UTIL_CHECK(gc_time_op(facsi_apply, g->fc, m, a->reps, &r->prec));
  UTIL_CHECK(gc_time_orth(la_map_num_local(m), a->depth, a->reps, &r->orth));
  r->op.bytes = r->mono.bytes = 12.0 * (double)r->nnz_J + 16.0 * (double)r->n;
  r->prec.bytes = r->prec.bytes_serial = 0;
  for (int i = 0; i < t->n; i++) {
    if (t->p[i].serial) r->prec.bytes_serial += t->p[i].bytes;
    else r->prec.bytes += t->p[i].bytes;
  }
  r->orth.bytes = 8.0 * (double)r->n * (4.0 * a->depth + 9.0);
  r->op.working_set = r->mono.working_set = r->op.bytes;
  for (int i = 0; i < t->n; i++)
    if (t->p[i].passes > 0) r->prec.working_set += t->p[i].bytes / t->p[i].passes;
  r->orth.working_set = 8.0 * (double)r->n * (a->depth + 2.0);
  r->total.working_set = r->op.working_set + r->prec.working_set + r->orth.working_set;
  r->llc = gc_llc_bytes();
  gc_bound(&r->op, r), gc_bound(&r->mono, r), gc_bound(&r->prec, r), gc_bound(&r->orth, r);
  r->total.med = r->op.med + r->prec.med + r->orth.med;
  r->total.min = r->op.min + r->prec.min + r->orth.min;
  r->total.max = r->op.max + r->prec.max + r->orth.max;
  r->total.bytes = r->op.bytes + r->prec.bytes + r->orth.bytes;
  r->total.bytes_serial = r->prec.bytes_serial;
  r->total.bound = r->op.bound + r->prec.bound + r->orth.bound;
  return UTIL_OK;
}

static void gc_print_results(const gc_args *a, const gc_case *g, const gc_result *r) {
  printf("\n## Memory bandwidth (STREAM triad, 3 x %g MB per rank, all %d rank(s) at once, median of %d)\n\n",
         a->stream_mb, util_size(), GC_STREAM_REPS);
  printf("sum over ranks %.2f GB/s (from the median; STREAM's best rate %.2f GB/s), slowest rank %.2f GB/s, "
         "rank 0 %.2f GB/s\n", r->bw_sum / 1e9, r->bw_best / 1e9, r->bw_min / 1e9, r->bw_rank0 / 1e9);
  printf("largest cache (cpu0, sysfs): %.1f MB; an operation whose working set fits in it (all ranks together) "
         "runs from cache and can beat the memory bound (measured/bound < 1)\n", r->llc / 1048576.0);
  printf("\n## One GMRES iteration (median of %d; seconds are the slowest rank's)\n\n", a->reps);
  printf("| operation | median s | min s | max s | MB moved (bound) | working set MB | fits in cache | bound s | "
         "measured/bound |\n|---|---|---|---|---|---|---|---|---|\n");
  gc_print_time("(a) J x, block operator (facsi_block_apply, what GMRES applies)", &r->op, r->llc);
  gc_print_time("(a') J x, monolithic CSR copy (la_mat_apply)", &r->mono, r->llc);
  gc_print_time("(b) P^-1 r, FaCSI (facsi_apply)", &r->prec, r->llc);
  char orth[96];
  snprintf(orth, sizeof orth, "(c) orthogonalisation, CGS2 at depth %d", a->depth);
  gc_print_time(orth, &r->orth, r->llc);
  gc_print_time("(d) total a + b + c", &r->total, r->llc);
  printf("\nCSV_HEADER,case,ranks,refinement,rows,nnz_J,nnz_blocks,bw_GBs,depth,reps,"
         "llc_MB,J_MB,a_s,a_bound_s,a_ratio,a_mono_s,a_mono_ratio,b_s,b_bound_s,b_ratio,c_s,c_bound_s,c_ratio,d_s,d_bound_s,d_ratio\n");
  printf("CSV_ROW,%s,%d,%d,%lld,%lld,%lld,%.3f,%d,%d,%.1f,%.3f,%.5g,%.5g,%.3f,%.5g,%.3f,%.5g,%.5g,%.3f,%.5g,%.5g,%.3f,%.5g,%.5g,%.3f\n",
         a->path, util_size(), g->c.mesh.refinement, (long long)r->n, (long long)r->nnz_J, (long long)r->nnz_sum,
         r->bw_sum / 1e9, a->depth, a->reps, r->llc / 1048576.0, r->op.working_set / 1e6, r->op.med, r->op.bound, r->op.med / r->op.bound, r->mono.med,
         r->mono.med / r->mono.bound, r->prec.med, r->prec.bound, r->prec.med / r->prec.bound, r->orth.med,
         r->orth.bound, r->orth.med / r->orth.bound, r->total.med, r->total.bound, r->total.med / r->total.bound);
}

static int gc_run(const gc_args *a) {
  gc_case *g = util_calloc(1, sizeof *g);
  gc_passes *t = util_calloc(1, sizeof *t);
  if (!g || !t) {
    free(g), free(t);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "gmres_cost: no memory");
  }
  int st = gc_setup(a, g);
  gc_result r;
  memset(&r, 0, sizeof r);
  if (!st) {
    gc_facsi_passes(t, g);
    if (util_rank() == 0) {
      printf("# gmres_cost: %s, %d rank(s), %lld monolithic rows\n", a->path, util_size(),
             (long long)la_map_num_global(g->sys.mono_map));
      gc_print_blocks(g, &r.nnz_sum);
      gc_print_passes(t);
      fflush(stdout);
    }
    st = gc_measure(a, g, t, &r);
  }
  if (!st && util_rank() == 0) gc_print_results(a, g, &r), fflush(stdout);
  gc_free(g);
  free(g), free(t);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static int gc_parse(int argc, char **argv, gc_args *a) {
  memset(a, 0, sizeof *a);
  a->reps = 20, a->depth = 15, a->stream_mb = 64;
  for (int i = 1; i < argc; i++) {
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(argv[i], "-s") && v && a->nsets < GC_MAX_SETS) a->sets[a->nsets++] = v, i++;
    else if (!strcmp(argv[i], "--reps") && v) a->reps = atoi(v), i++;
    else if (!strcmp(argv[i], "--depth") && v) a->depth = atoi(v), i++;
    else if (!strcmp(argv[i], "--stream-mb") && v) a->stream_mb = atof(v), i++;
    else if (!a->path && argv[i][0] != '-') a->path = argv[i];
    else return UTIL_ERROR(UTIL_ERR_INPUT, "gmres_cost: unknown or incomplete argument '%s'", argv[i]);
  }
  if (!a->path || a->reps < 1 || a->reps > GC_MAX_REPS || a->depth < 1 || a->depth > GC_MAX_DEPTH ||
      !(a->stream_mb >= 1 && a->stream_mb <= 4096))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "usage: gmres_cost CASE.ini [-s section.key=value ...] [--reps 1..%d] [--depth 1..%d] "
                      "[--stream-mb 1..4096]",
                      GC_MAX_REPS, GC_MAX_DEPTH);
  return UTIL_OK;
}

int main(int argc, char **argv) {
  int st = util_init(&argc, &argv);
  gc_args a;
  if (!st) st = gc_parse(argc, argv, &a);
  if (!st) st = gc_run(&a);
  int code = st ? util_report_failure(st) : 0;
  util_finalize();
  return code;
}
