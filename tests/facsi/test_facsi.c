/* FaCSI tests (docs/facsi.md):
 *   1. exactness: exact S, G (direct solver, then CHOLMOD Cholesky) and fluid saddle-point sub-solves ->
 *      J P^-1 x = x on every block row but the wall row (whose residual is the dropped C1s_t y_lambda);
 *   2. facsi_block_apply equals the monolithic J (solver_jacobian_monolithic) times x;
 *   3. GMRES + FaCSI (ML blocks) on the first time step J dX = -R of a small tube, compared with the
 *      direct solve of J; GMRES iterations written to a file, compared between 1 and 2 ranks by the
 *      `compare` mode (within +-2).
 *   4. fluid preconditioner reuse: kept within reuse_factor (iterations per decade), kept after a tighter
 *      solve, rebuilt after the Jacobian moved (facsi_stats rebuilds).
 * Usage: test_facsi run <iterations-file> | test_facsi compare <file1> <file2> */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facsi.h"
#include "fsi.h"
#include "solver/solver.h"
#include "util/util.h"
#include "test_must.h"
#include "test_vec.h"

static int failures = 0;
#define EXPECT(cond, ...)                                                              \
  do {                                                                                 \
    if (!(cond)) {                                                                     \
      failures++;                                                                      \
      if (util_rank() == 0) {                                                          \
        fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                \
        fprintf(stderr, __VA_ARGS__);                                                  \
        fprintf(stderr, "\n");                                                         \
      }                                                                                \
    }                                                                                  \
  } while (0)
#define CHECK(call)                                                                    \
  do {                                                                                 \
    int s_ = (call);                                                                   \
    if (s_) {                                                                          \
      util_report_failure(s_);                                                         \
      util_finalize();                                                                 \
      exit(1);                                                                         \
    }                                                                                  \
  } while (0)

/* The state, solver and FaCSI view of the problem under test. */
static fsi_state S;
static solver SV;
static facsi_system SYS;
static int *SYS_LID;
static int64_t *SYS_GID;

static const char *FIELD[FSI_NFIELDS] = {"u", "p", "d_s", "lambda", "d_f"};

/* X with per-field scales, indexed by field gid (deterministic; the field numbering, hence the data,
 * depends on the partition). */
static void fill_random(const fsi_problem *P, la_vec X, const double scale[FSI_NFIELDS], uint64_t seed) {
  double *x = la_vec_data(X);
  for (int f = 0; f < FSI_NFIELDS; f++) {
    int64_t first = la_map_min_gid(P->field[f].owned);
    for (int i = 0; i < P->field[f].nowned; i++)
      x[P->mono.offset[f] + i] = scale[f] * test_hash01((uint64_t)(first + i) * 8 + (uint64_t)f, seed);
  }
}

/* Per-field 2-norms of a monolithic vector (collective). */
static void field_norms(const fsi_problem *P, la_vec X, double n[FSI_NFIELDS]) {
  const double *x = la_vec_data(X);
  for (int f = 0; f < FSI_NFIELDS; f++) {
    n[f] = 0;
    for (int i = 0; i < P->field[f].nowned; i++) n[f] += x[P->mono.offset[f] + i] * x[P->mono.offset[f] + i];
  }
  TEST_MUST(util_allreduce_sum_double(n, FSI_NFIELDS));
  for (int f = 0; f < FSI_NFIELDS; f++) n[f] = sqrt(n[f]);
}

static double rel_diff(la_vec a, la_vec b, la_vec tmp) {
  double nd, nb;
  TEST_MUST(la_vec_copy(tmp, a));
  TEST_MUST(la_vec_axpby(tmp, -1.0, b, 1.0));
  TEST_MUST(la_vec_norm2(tmp, &nd));
  TEST_MUST(la_vec_norm2(b, &nb));
  return nd / (nb > 0 ? nb : 1.0);
}

/* 1. Exactness of FaCSI with exact sub-solves: S and G by the direct solver (sg = "exact") or by their
 * Cholesky factors ("cholesky", "cholesky_schur", and "cholesky_local" on 1 rank, where the owned block is
 * the whole block), the fluid saddle point exact. On more ranks "cholesky_local" is block Jacobi:
 * test_local_not_exact checks that it is not exact there (the local path is taken). */
static const char *sg_name(const char *sg) {
  return !strcmp(sg, "cholesky") ? "Cholesky (CHOLMOD)"
         : !strcmp(sg, "cholesky_local") ? "Cholesky of the owned blocks (CHOLMOD)"
         : !strcmp(sg, "cholesky_schur") ? "substructured Cholesky (CHOLMOD)"
                                          : "the direct solver";
}
static void set_kind(facsi_block_params *b, const char *kind) {
  memset(b, 0, sizeof *b);
  snprintf(b->kind, sizeof b->kind, "%s", kind);
}
/* FaCSI with S and G by sg and the fluid saddle point exact, applied to a random x: r = J P^-1 x - x, its
 * field norms nr and |x|; returns the preconditioner (the caller destroys it). */
static facsi *exactness_residual(fsi_problem *P, la_vec x, la_vec y, la_vec r, const char *sg, double nr[FSI_NFIELDS],
                                 double *nx) {
  facsi_params prm;
  facsi_params_default(&prm);
  set_kind(&prm.structure, sg);
  set_kind(&prm.geometry, sg);
  prm.fluid = FACSI_FLUID_EXACT;
  facsi *fc;
  CHECK(facsi_create(&SYS, &prm, &fc));
  CHECK(facsi_update(fc));
  const double one[FSI_NFIELDS] = {1, 1, 1, 1, 1};
  fill_random(P, x, one, 7);
  CHECK(facsi_apply(fc, x, y));
  CHECK(facsi_block_apply(fc, y, r));
  CHECK(la_vec_axpby(r, -1.0, x, 1.0)); /* r = J P^-1 x - x */
  field_norms(P, r, nr);
  TEST_MUST(la_vec_norm2(x, nx));
  return fc;
}
static void test_local_not_exact(fsi_problem *P, la_vec x, la_vec y, la_vec r) {
  double nr[FSI_NFIELDS], nx;
  facsi *fc = exactness_residual(P, x, y, r, "cholesky_local", nr, &nx);
  util_log(UTIL_LOG_INFO, "block Jacobi Cholesky on %d ranks: |r_d_f| / |x| = %.3e (not exact)", util_size(),
           nr[FSI_DF] / nx);
  EXPECT(nr[FSI_DF] / nx > 1e-8, "cholesky_local on %d ranks is exact on the d_f rows (%.3e): not block Jacobi",
         util_size(), nr[FSI_DF] / nx);
  facsi_destroy(&fc);
}
static void test_exactness(fsi_problem *P, la_vec x, la_vec y, la_vec r, const char *sg) {
  util_log(UTIL_LOG_INFO, "exactness with S and G by %s", sg_name(sg));
  double nr[FSI_NFIELDS], nx;
  facsi *fc = exactness_residual(P, x, y, r, sg, nr, &nx);
  for (int f = 0; f < FSI_NFIELDS; f++) {
    util_log(UTIL_LOG_INFO, "exactness: |r_%s| / |x| = %.3e%s", FIELD[f], nr[f] / nx,
             f == FSI_DS ? "  (wall row: the dropped C1s_t block)" : "");
    if (f != FSI_DS) EXPECT(nr[f] / nx <= 1e-10, "row %s: %.3e", FIELD[f], nr[f] / nx);
  }
  EXPECT(nr[FSI_DS] / nx > 1e-8, "wall row residual %.3e should be the non-zero C1s_t y_lambda", nr[FSI_DS] / nx);
  /* the wall residual is exactly the dropped block times the multiplier: r_s = C1s_t y_lambda */
  CHECK(fsi_mono_get(P, y, FSI_LAM, P->tmp[FSI_LAM]));
  CHECK(la_mat_apply(P->blk[FSI_BLK_C1ST].mat, P->tmp[FSI_LAM], P->tmp[FSI_DS]));
  CHECK(fsi_mono_get(P, r, FSI_DS, P->res[FSI_DS]));
  double nc;
  CHECK(la_vec_norm2(P->tmp[FSI_DS], &nc));
  CHECK(la_vec_axpby(P->res[FSI_DS], -1.0, P->tmp[FSI_DS], 1.0));
  double nd;
  CHECK(la_vec_norm2(P->res[FSI_DS], &nd));
  util_log(UTIL_LOG_INFO, "exactness: |r_d_s - C1s_t y_lambda| / |C1s_t y_lambda| = %.3e", nd / nc);
  EXPECT(nd <= 1e-10 * nc, "wall row residual is not C1s_t y_lambda: %.3e", nd / nc);
  facsi_stats s;
  facsi_get_stats(fc, &s);
  util_log(UTIL_LOG_INFO, "exact set-up: structure %.3f s, geometry %.3f s, fluid saddle point %.3f s",
           s.setup_structure, s.setup_geometry, s.setup_fluid);
  facsi_destroy(&fc);
}

/* 2. Block operator equals the monolithic matrix. */
static void test_block_apply(fsi_problem *P, la_vec x, la_vec y, la_vec r) {
  facsi_params prm;
  facsi_params_default(&prm);
  facsi *fc;
  CHECK(facsi_create(&SYS, &prm, &fc));
  const double sc[FSI_NFIELDS] = {1, 100, 1e-2, 10, 1e-2};
  fill_random(P, x, sc, 11);
  CHECK(facsi_block_apply(fc, x, y));
  CHECK(solver_jacobian_monolithic(&SV));
  CHECK(la_mat_apply(SV.J, x, r));
  la_vec t;
  CHECK(la_vec_create(P->mono.map, &t));
  double d = rel_diff(y, r, t);
  util_log(UTIL_LOG_INFO, "block apply vs monolithic J: relative difference %.3e", d);
  EXPECT(d <= 1e-12, "block apply differs from J x: %.3e", d);
  la_vec_destroy(&t);
  facsi_destroy(&fc);
}

/* 3. GMRES + FaCSI (ML) on the first time step vs the direct solve. Returns the FaCSI iterations. */
static int test_gmres(fsi_problem *P, la_vec R, la_vec dx, la_vec ref) {
  CHECK(la_vec_set(S.X, 0.0));
  P->time = P->cfg.time.dt;
  CHECK(fsi_problem_update_history(P, &S));
  CHECK(fsi_assemble(P, S.X, R, 1));
  CHECK(la_vec_scale(R, -1.0));
  double nR;
  TEST_MUST(la_vec_norminf(R, &nR));
  EXPECT(nR > 0, "first-step residual is zero");
  /* reference: direct solve of the monolithic J */
  double ta = util_wtime();
  CHECK(solver_jacobian_monolithic(&SV));
  double tb = util_wtime();
  la_direct ds;
  CHECK(la_direct_create(SV.J, util_size() == 1 ? "UMFPACK" : "MUMPS", &ds));
  CHECK(la_direct_solve(ds, R, ref));
  la_direct_destroy(&ds);
  util_log(UTIL_LOG_INFO, "first step: assembly + monolithic J %.2f s, direct reference %.2f s", tb - ta,
           util_wtime() - tb);
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = 1e-8;
  gp.krylov = 200;
  gp.max_iters = 400;
  const char *names[] = {"FaCSI SIMPLE", "FaCSI SIMPLEC", "block Jacobi", "block Gauss-Seidel",
                         "FaCSI SIMPLE exact"};
  int iters = -1;
  la_vec t;
  CHECK(la_vec_create(P->mono.map, &t));
  for (int v = 0; v < (util_size() == 1 ? 5 : 1); v++) { /* variants: 1 rank only (time) */
    facsi_params prm;
    facsi_params_default(&prm);
    if (v == 1) prm.fluid = FACSI_FLUID_SIMPLEC;
    if (v == 2) prm.variant = FACSI_VARIANT_BLOCK_JACOBI;
    if (v == 3) prm.variant = FACSI_VARIANT_BLOCK_GAUSS_SEIDEL;
    if (v == 4) /* SIMPLE with exact S, G, F^ and S_p: only the SIMPLE error remains */
      set_kind(&prm.structure, "exact"), set_kind(&prm.geometry, "exact"), set_kind(&prm.momentum, "exact"),
          set_kind(&prm.schur, "exact");
    facsi *fc;
    CHECK(facsi_create(&SYS, &prm, &fc));
    CHECK(facsi_update(fc));
    CHECK(la_vec_set(dx, 0.0));
    la_gmres_result res;
    CHECK(facsi_solve(fc, R, dx, &gp, &res));
    double d = rel_diff(dx, ref, t);
    facsi_stats s;
    facsi_get_stats(fc, &s);
    util_log(UTIL_LOG_INFO,
             "%-20s GMRES %3d iterations (converged %d, residual %.2e), |dx - dx_direct|/|dx_direct| = %.2e; "
             "set-up S %.3f s G %.3f s fluid %.3f s; %ld applies %.3f s (%.2f ms each); GMRES %.3f s",
             names[v], res.iterations, res.converged, res.residual, d, s.setup_structure, s.setup_geometry,
             s.setup_fluid, s.applies, s.apply_seconds, 1e3 * s.apply_seconds / (s.applies ? s.applies : 1),
             res.seconds);
    if (v == 0) {
      EXPECT(res.converged, "FaCSI GMRES did not converge (%d iterations, residual %.2e)", res.iterations,
             res.residual);
      EXPECT(d <= 1e-6, "FaCSI GMRES solution differs from the direct solve: %.3e", d);
      EXPECT(s.applies >= res.iterations, "apply count %ld < iterations %d", s.applies, res.iterations);
      iters = res.iterations;
    }
    facsi_destroy(&fc);
  }
  la_vec_destroy(&t);
  return iters;
}

/* 4. Fluid preconditioner reuse (docs/facsi.md "Reuse"): with reuse = 1 and reuse_factor = 1.5 the test
 * compares GMRES iterations per decade of residual reduction (facsi_gmres_rate).
 *   - a solve to a tighter tolerance with the kept preconditioner needs more iterations (> 1.5x) but not
 *     more per decade: the next update keeps it (a raw-count rule would rebuild), and that solve still
 *     reaches the direct solution;
 *   - after the Jacobian is re-assembled at a state with velocities `faster` times larger (convection
 *     dominates the momentum block), the kept preconditioner needs more than 1.5x the iterations per
 *     decade: the next update rebuilds, and the rebuilt one needs fewer iterations on the same system.
 * R, ref from test_gmres (the first-step system and its direct solution). X is the state of run(). */
static void test_reuse(fsi_problem *P, la_vec X, la_vec R, la_vec dx, la_vec ref) {
  facsi_params prm;
  facsi_params_default(&prm);
  prm.reuse = 1;
  prm.reuse_factor = 1.5;
  /* S and G by ML, as when this test was written (the library default was ML then): with exact S and G the
   * fresh hierarchy of the 20x faster Jacobian needs more iterations than the stale one on this coarse tube */
  set_kind(&prm.structure, "ml"), set_kind(&prm.geometry, "ml");
  set_kind(&prm.momentum, "ml"), set_kind(&prm.schur, "ml");
  const char *old_s[][2] = {{"cycles", "1"}, {"sweeps", "2"}, {"threshold", "0"}}; /* the library's ML of then */
  for (int k = 0; k < 3; k++) {
    snprintf(prm.structure.opts.name[k], sizeof prm.structure.opts.name[k], "%s", old_s[k][0]);
    snprintf(prm.structure.opts.value[k], sizeof prm.structure.opts.value[k], "%s", old_s[k][1]);
  }
  prm.structure.opts.n = 3;
  facsi *fc;
  CHECK(facsi_create(&SYS, &prm, &fc));
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.krylov = 200, gp.max_iters = 400;
  la_gmres_result r1, r2, r3, r4;
  facsi_stats s;
  CHECK(facsi_update(fc)); /* fresh build: rebuilds = 1 */
  gp.rtol = 1e-3;
  CHECK(la_vec_set(dx, 0.0));
  CHECK(facsi_solve(fc, R, dx, &gp, &r1)); /* reference rate of this build */
  CHECK(facsi_update(fc));                 /* the same rate: kept */
  facsi_get_stats(fc, &s);
  EXPECT(s.rebuilds == 1 && s.updates == 2, "after a solve at the reference rate: %d rebuilds in %d updates",
         s.rebuilds, s.updates);
  gp.rtol = 1e-9;
  CHECK(la_vec_set(dx, 0.0));
  CHECK(facsi_solve(fc, R, dx, &gp, &r2)); /* the kept preconditioner, tight tolerance: many more iterations */
  la_vec t;
  CHECK(la_vec_create(P->mono.map, &t));
  double d = rel_diff(dx, ref, t);
  la_vec_destroy(&t);
  EXPECT(r2.converged && d <= 1e-6, "solve with the kept preconditioner: converged %d, |dx - dx_direct| %.3e",
         r2.converged, d);
  EXPECT(r2.iterations > 1.5 * r1.iterations, "test needs %d > 1.5 x %d iterations", r2.iterations, r1.iterations);
  CHECK(facsi_update(fc)); /* more iterations, not more per decade: kept */
  facsi_get_stats(fc, &s);
  EXPECT(s.rebuilds == 1 && s.updates == 3, "after a tighter solve at the same rate (%.2f vs %.2f per decade): %d "
         "rebuilds in %d updates", facsi_gmres_rate(&r2), facsi_gmres_rate(&r1), s.rebuilds, s.updates);
  /* a Jacobian the kept preconditioner was not built for */
  const double faster = 20.0, sc[FSI_NFIELDS] = {5.0 * faster, 200.0, 2e-3, 50.0, 2e-3};
  fill_random(P, X, sc, 3);
  CHECK(fsi_assemble(P, X, NULL, 1));
  gp.rtol = 1e-3;
  CHECK(la_vec_set(dx, 0.0));
  CHECK(facsi_solve(fc, R, dx, &gp, &r3)); /* stale preconditioner */
  CHECK(facsi_update(fc));                 /* beyond the factor: rebuilt */
  facsi_get_stats(fc, &s);
  EXPECT(r3.converged && facsi_gmres_rate(&r3) > 1.5 * facsi_gmres_rate(&r1) && s.rebuilds == 2 && s.updates == 4,
         "after a solve with a stale preconditioner (converged %d, %.2f vs %.2f per decade): %d rebuilds in %d updates",
         r3.converged, facsi_gmres_rate(&r3), facsi_gmres_rate(&r1), s.rebuilds, s.updates);
  CHECK(la_vec_set(dx, 0.0));
  CHECK(facsi_solve(fc, R, dx, &gp, &r4)); /* rebuilt for this Jacobian */
  EXPECT(r4.converged && r4.iterations < r3.iterations, "the rebuilt preconditioner: %d iterations, stale %d",
         r4.iterations, r3.iterations);
  util_log(UTIL_LOG_INFO, "reuse: GMRES %d (rtol 1e-3, fresh, %.2f per decade), %d (rtol 1e-9, kept, %.2f per decade; "
           "|dx - dx_direct| %.2e), %d (Jacobian at %gx the velocities, stale: %.2f per decade), %d (rebuilt); "
           "%d rebuilds in %d updates", r1.iterations, facsi_gmres_rate(&r1), r2.iterations, facsi_gmres_rate(&r2), d,
           r3.iterations, faster, facsi_gmres_rate(&r3), r4.iterations, s.rebuilds, s.updates);
  facsi_destroy(&fc);
}

static int run(const char *out) {
  const char *sets[] = {"mesh.n_circ=8", "mesh.n_axial=3", "mesh.n_radial_lumen=1", "mesh.n_radial_layer=1",
                        "mesh.length=1.5", "time.scheme=bdf1", "output.log_level=warn"};
  double tstart = util_wtime();
  config c;
  CHECK(config_init(NULL, (int)(sizeof sets / sizeof sets[0]), sets, &c));
  fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  CHECK(fsi_state_create(&P, &S));
  CHECK(solver_create(&P, &SV));
  CHECK(solver_block_system(&P, &SYS, &SYS_LID, &SYS_GID));
  util_log(UTIL_LOG_INFO, "tube: %lld u, %lld p, %lld d_s, %lld lambda, %lld d_f DoFs on %d rank(s)",
           (long long)fsi_problem_ndof(&P, FSI_U), (long long)fsi_problem_ndof(&P, FSI_P),
           (long long)fsi_problem_ndof(&P, FSI_DS), (long long)fsi_problem_ndof(&P, FSI_LAM),
           (long long)fsi_problem_ndof(&P, FSI_DF), util_size());
  /* a non-zero state: moderate velocities, pressures, displacements (small enough to keep J > 0) */
  P.time = c.time.dt;
  CHECK(fsi_problem_update_history(&P, &S));
  const double sc[FSI_NFIELDS] = {5.0, 200.0, 2e-3, 50.0, 2e-3};
  fill_random(&P, S.X, sc, 3);
  la_vec R, x, y, r;
  CHECK(la_vec_create(P.mono.map, &R));
  CHECK(la_vec_create(P.mono.map, &x));
  CHECK(la_vec_create(P.mono.map, &y));
  CHECK(la_vec_create(P.mono.map, &r));
  CHECK(fsi_assemble(&P, S.X, NULL, 1));
  double t0 = util_wtime();
  test_exactness(&P, x, y, r, "exact");
  test_exactness(&P, x, y, r, "cholesky");
  test_exactness(&P, x, y, r, "cholesky_schur");
  if (util_size() == 1) test_exactness(&P, x, y, r, "cholesky_local");
  else test_local_not_exact(&P, x, y, r);
  double t1 = util_wtime();
  test_block_apply(&P, x, y, r);
  double t2 = util_wtime();
  int it = test_gmres(&P, R, x, y);
  test_reuse(&P, S.X, R, x, y); /* last: it re-assembles the Jacobian at another state */
  util_log(UTIL_LOG_INFO, "test seconds: set-up %.2f, exactness %.2f, block apply %.2f, GMRES %.2f", t0 - tstart,
           t1 - t0, t2 - t1, util_wtime() - t2);
  if (util_rank() == 0 && out) {
    FILE *f = fopen(out, "w");
    if (f) fprintf(f, "%d", it), fclose(f);
    else EXPECT(0, "cannot write %s", out);
  }
  la_vec_destroy(&R), la_vec_destroy(&x), la_vec_destroy(&y), la_vec_destroy(&r);
  free(SYS_LID), free(SYS_GID);
  solver_free(&SV);
  fsi_state_free(&S);
  fsi_problem_free(&P);
  return 0;
}

static int compare(const char *a, const char *b) {
  FILE *fa = fopen(a, "r"), *fb = fopen(b, "r");
  int ia = -1, ib = -1;
  if (fa) { if (fscanf(fa, "%d", &ia) != 1) ia = -1; fclose(fa); }
  if (fb) { if (fscanf(fb, "%d", &ib) != 1) ib = -1; fclose(fb); }
  EXPECT(ia > 0 && ib > 0, "iteration files %s (%d) and %s (%d) unreadable", a, ia, b, ib);
  printf("GMRES + FaCSI iterations: %s %d, %s %d", a, ia, b, ib);
  EXPECT(abs(ia - ib) <= 2, "iterations differ by more than 2: %d vs %d", ia, ib);
  return 0;
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  util_log_set_level(UTIL_LOG_INFO);
  if (argc >= 4 && !strcmp(argv[1], "compare")) compare(argv[2], argv[3]);
  else run(argc >= 3 ? argv[2] : NULL);
  int nf = failures;
  if (util_rank() == 0) printf("%s: %d failure(s)", nf ? "FAILED" : "OK", nf);
  util_finalize();
  return nf ? 1 : 0;
}
