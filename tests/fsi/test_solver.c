/* Linear solver of the Newton loop (tests/solver.cmake): FaCSI-GMRES against the direct solver.
 *   test_solver same        one step of data/tube.ini (shortened): FaCSI-GMRES at rtol 1e-10 gives the
 *                           direct solver's Newton iterates (residual norms) and solution to 1e-6 relative
 *   test_solver run OUT     3 steps with FaCSI; per step and Newton iteration: GMRES iterations, and per
 *                           step the field norms of X, written to OUT
 *   test_solver compare A B 1 vs 2 ranks: same Newton counts, GMRES counts within +-2, norms to 1e-6 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "solver/solver.h"
#include "util/util.h"
#include "lamina_test.h"


/* data/tube.ini shortened to 2 cm (4 axial cells) so the direct reference stays quick. */
static void tube_config(config *c, const char *solver, const char *rtol, const char *newton_reltol) {
  const char *src = getenv("LAMINA_SOURCE_DIR");
  char path[4096];
  snprintf(path, sizeof path, "%s/data/tube.ini", src ? src : "..");
  char s0[64], s1[64], s2[64];
  snprintf(s0, sizeof s0, "solver.type=%s", solver);
  snprintf(s1, sizeof s1, "solver.rtol=%s", rtol);
  snprintf(s2, sizeof s2, "newton.reltol=%s", newton_reltol);
  /* a fixed GMRES tolerance (solver.rtol), not the Eisenstat-Walker forcing terms of the default; no
   * section stabilisation (the default backflow_gradient = 0.01 is turned off): with a section term (this
   * one or [inlet] backflow = 1) FaCSI's third Newton iterate stays at |R| ~ 1e-7 (direct: 3.5e-11) at the
   * same solver.rtol, so (a) below compares the Newton iterates without it (bench/results/backflow.md) */
  const char *sets[] = {"mesh.length=2", "mesh.n_axial=4", "output.directory=out_solver", "output.log_level=warn",
                        s0, s1, s2, "solver.eisenstat_walker=false", "boundary.inlet.backflow_gradient=0",
                        "boundary.outlet.backflow_gradient=0"};
  CHECK(config_init(path, 10, sets, c));
}

/* A problem with its state and solver. */
typedef struct tcase {
  fsi_problem P;
  fsi_state S;
  solver s;
} tcase;
static void tcase_create(const config *c, tcase *t) {
  CHECK(fsi_problem_create(c, &t->P));
  CHECK(fsi_state_create(&t->P, &t->S));
  CHECK(solver_create(&t->P, &t->s));
}
static void tcase_free(tcase *t) {
  solver_free(&t->s);
  fsi_state_free(&t->S);
  fsi_problem_free(&t->P);
}

static void step(tcase *t, int n, solver_newton_result *nr) {
  EXPECT(t->S.step == n - 1, "step %d after %lld", n, (long long)t->S.step);
  CHECK(solver_step(&t->s, &t->S, nr));
}

static double field_norm(tcase *t, int f) {
  fsi_problem *P = &t->P;
  double n = 0;
  CHECK(fsi_mono_get(P, t->S.X, f, P->tmp[f]));
  CHECK(la_vec_norm2(P->tmp[f], &n));
  return n;
}

/* ---- (a) same Newton iterates as the direct solver ------------------------------------------------ */
static void test_same(void) {
  static tcase D, F;
  config c;
  tube_config(&c, "direct", "1e-10", "1e-10");
  tcase_create(&c, &D);
  tube_config(&c, "facsi", "1e-10", "1e-10");
  tcase_create(&c, &F);
  solver_newton_result nd, nf;
  step(&D, 1, &nd);
  step(&F, 1, &nf);
  EXPECT(nd.iterations == nf.iterations, "Newton iterations: direct %d, FaCSI %d", nd.iterations, nf.iterations);
  /* the residual norms of every iterate but the converged one (that one is at round-off level) */
  for (int k = 0; k < nd.iterations && k < nf.iterations; k++) {
    double rel = fabs(nf.hist[k] - nd.hist[k]) / nd.hist[k];
    if (util_rank() == 0)
      printf("Newton %d: |R| direct %.10e FaCSI %.10e (rel diff %.2e), GMRES %d it (rel res %.2e)\n", k, nd.hist[k],
             nf.hist[k], rel, nf.gmres_its[k], nf.gmres_res[k]);
    EXPECT(rel <= 1e-6, "Newton iteration %d: |R| differs by %.3e", k, rel);
  }
  double tgt = c.newton.abstol + c.newton.reltol * nd.r0;
  EXPECT(nf.rfinal <= tgt, "FaCSI final residual %.3e above the Newton target %.3e", nf.rfinal, tgt);
  EXPECT(nf.linear_iterations > 0 && nd.linear_iterations == 0, "linear iterations: FaCSI %d, direct %d",
         nf.linear_iterations, nd.linear_iterations);
  for (int f = 0; f < FSI_NFIELDS; f++) {
    CHECK(fsi_mono_get(&D.P, D.S.X, f, D.P.tmp[f]));
    CHECK(fsi_mono_get(&F.P, F.S.X, f, F.P.tmp[f]));
    double nref = 0, ndiff = 0;
    CHECK(la_vec_norm2(D.P.tmp[f], &nref));
    CHECK(la_vec_axpby(F.P.tmp[f], -1.0, D.P.tmp[f], 1.0));
    CHECK(la_vec_norm2(F.P.tmp[f], &ndiff));
    double rel = ndiff / nref;
    if (util_rank() == 0) printf("field %d: |X_facsi - X_direct| / |X_direct| = %.3e\n", f, rel);
    EXPECT(rel <= 1e-6, "field %d: solution differs by %.3e", f, rel);
  }
  tcase_free(&D);
  tcase_free(&F);
}

/* ---- (b) 1 vs 2 ranks ----------------------------------------------------------------------------- */
#define NSTEP 3
static void test_run(const char *out) {
  static tcase P;
  config c;
  tube_config(&c, "facsi", "1e-8", "1e-8");
  tcase_create(&c, &P);
  FILE *f = util_rank() == 0 ? fopen(out, "w") : NULL;
  if (util_rank() == 0 && !f) EXPECT(0, "cannot write %s", out);
  for (int n = 1; n <= NSTEP; n++) {
    solver_newton_result nr;
    step(&P, n, &nr);
    double nrm[FSI_NFIELDS];
    for (int k = 0; k < FSI_NFIELDS; k++) nrm[k] = field_norm(&P, k);
    if (f) {
      fprintf(f, "%d %d", n, nr.iterations);
      for (int k = 0; k < nr.iterations; k++) fprintf(f, " %d", nr.gmres_its[k]);
      for (int k = 0; k < FSI_NFIELDS; k++) fprintf(f, " %.17g", nrm[k]);
      fprintf(f, "\n");
    }
  }
  if (f) fclose(f);
  tcase_free(&P);
}

static int read_row(FILE *f, int *n, int *nit, int *its, double *nrm) {
  if (fscanf(f, "%d %d", n, nit) != 2 || *nit < 0 || *nit > 64) return 0;
  for (int k = 0; k < *nit; k++)
    if (fscanf(f, "%d", &its[k]) != 1) return 0;
  for (int k = 0; k < FSI_NFIELDS; k++)
    if (fscanf(f, "%lf", &nrm[k]) != 1) return 0;
  return 1;
}

static void test_compare(const char *a, const char *b) {
  FILE *fa = fopen(a, "r"), *fb = fopen(b, "r");
  EXPECT(fa && fb, "cannot read %s or %s", a, b);
  if (!fa || !fb) return;
  int rows = 0;
  for (;;) {
    int na, nb, ia, ib, ita[64], itb[64];
    double xa[FSI_NFIELDS], xb[FSI_NFIELDS];
    int ra = read_row(fa, &na, &ia, ita, xa), rb = read_row(fb, &nb, &ib, itb, xb);
    if (!ra || !rb) break;
    rows++;
    EXPECT(na == nb && ia == ib, "step %d/%d: Newton iterations %d (1 rank) vs %d (2 ranks)", na, nb, ia, ib);
    for (int k = 0; k < ia && k < ib; k++) {
      printf("step %d Newton %d: GMRES %d (1 rank) %d (2 ranks)\n", na, k, ita[k], itb[k]);
      EXPECT(abs(ita[k] - itb[k]) <= 2, "step %d Newton %d: GMRES %d vs %d", na, k, ita[k], itb[k]);
    }
    for (int k = 0; k < FSI_NFIELDS; k++) {
      double rel = fabs(xa[k] - xb[k]) / (fabs(xa[k]) + 1e-300);
      printf("step %d field %d: |X| %.12e vs %.12e (rel %.2e)\n", na, k, xa[k], xb[k], rel);
      EXPECT(rel <= 1e-6, "step %d field %d: norms differ by %.3e", na, k, rel);
    }
  }
  EXPECT(rows == NSTEP, "%d rows compared, expected %d", rows, NSTEP);
  fclose(fa), fclose(fb);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "same";
  if (!strcmp(mode, "same")) test_same();
  else if (!strcmp(mode, "run") && argc > 2) test_run(argv[2]);
  else if (!strcmp(mode, "compare") && argc > 3) test_compare(argv[2], argv[3]);
  else {
    fprintf(stderr, "usage: test_solver same|run OUT|compare A B\n");
    fails++;
  }
  int total = fails;
  util_finalize();
  if (!total) printf("test_solver %s: passed\n", mode);
  return total ? 1 : 0;
}
