/* fsi tests (tests/fsi.cmake): the monolithic problem on a small tube.
 *   test_fsi fd [KEY=VAL [KEY=VAL]]  finite-difference check of the whole monolithic Jacobian and of every block
 *   test_fsi newton [KEY=VAL] Newton convergence (quadratic, <= 4 iterations) with and without shape derivatives
 *                            (KEY=VAL: one extra setting, e.g. geometry.extension=elastic)
 *   test_fsi norms OUT       3 steps, per-field norms written to OUT
 *   test_fsi compare A B     the norms of a 1-rank and a 2-rank run agree to 1e-8 relative
 *   test_fsi energy          energy after the inlet pulse never grows (beyond a small tolerance) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "solver/solver.h"
#include "util/util.h"
#include "lamina_test.h"
#include "fsi_fixture.h" /* begin, end, step: the time-stepping fixture */


static const char *FIELD[FSI_NFIELDS] = {"u", "p", "d_s", "lambda", "d_f"};

/* Extra settings from the command line (e.g. geometry.extension=elastic), applied to every config. */
static const char *EXTRA = NULL, *EXTRA2 = NULL, *EXTRA3 = NULL, *EXTRA4 = NULL;

/* Small tube: L = 1, 8 x 4 cells, one radial cell per region; 1 and 2 ranks. */
static void small_config3(config *c, const char *extra0, const char *extra1, const char *extra2) {
  const char *sets[] = {"mesh.length=1", "mesh.n_circ=8", "mesh.n_axial=4", "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "output.directory=out_fsi", "output.log_level=warn",
                        extra0 ? extra0 : "time.dt=5e-4", extra1 ? extra1 : "time.dt=5e-4",
                        extra2 ? extra2 : "time.dt=5e-4",
                        EXTRA ? EXTRA : "time.dt=5e-4", EXTRA2 ? EXTRA2 : "time.dt=5e-4",
                        EXTRA3 ? EXTRA3 : "time.dt=5e-4", EXTRA4 ? EXTRA4 : "time.dt=5e-4"};
  CHECK(config_init(NULL, 14, sets, c));
}
static void small_config(config *c, const char *extra0, const char *extra1) { small_config3(c, extra0, extra1, NULL); }

static double urand(void) { return 2.0 * rand() / RAND_MAX - 1.0; }

/* Field norms (2-norm) of the monolithic vector x, restricted to field f. */
static double field_norm(fsi_problem *P, la_vec x, int f) {
  double n = 0;
  CHECK(fsi_mono_get(P, x, f, P->tmp[f]));
  CHECK(la_vec_norm2(P->tmp[f], &n));
  return n;
}

/* ---- 1. finite differences ----------------------------------------------------------------------- */
static const double SCALE[FSI_NFIELDS] = {10.0, 100.0, 1e-3, 1.0, 1e-3};

static void random_field(fsi_problem *P, la_vec v, int only) {
  double *x = la_vec_data(v);
  for (int f = 0; f < FSI_NFIELDS; f++)
    for (int i = P->mono.offset[f]; i < P->mono.offset[f + 1]; i++)
      x[i] = (only < 0 || only == f) ? SCALE[f] * urand() : 0.0;
}

static void test_fd(void) {
  config c;
  small_config(&c, "membrane.thickness=0.02", "wall.robin_stiffness=1e5");
  c.wall.robin_damping = 50;
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  fsi_state S;
  solver sv;
  CHECK(fsi_state_create(&P, &S));
  CHECK(solver_create(&P, &sv));
  srand(17 + util_rank());
  P.time = 1e-3;
  CHECK(fsi_problem_set_bdf(&P, 2));
  double *h[8];
  for (int k = 0; k < 8; k++) h[k] = la_vec_data(S.h[k / 2][k % 2]);
  int hn[] = {P.field[FSI_U].nowned, P.field[FSI_U].nowned, P.field[FSI_DF].nowned, P.field[FSI_DF].nowned,
              P.field[FSI_DS].nowned, P.field[FSI_DS].nowned, P.field[FSI_DS].nowned, P.field[FSI_DS].nowned};
  double hs[] = {10, 10, 1e-3, 1e-3, 1e-3, 1e-3, 1, 1};
  for (int k = 0; k < 8; k++)
    for (int i = 0; i < hn[k]; i++) h[k][i] = hs[k] * urand();
  CHECK(fsi_problem_update_history(&P, &S));
  random_field(&P, S.X, -1);
  la_vec X0, v, Jv, Rp, Rm, Xe;
  CHECK(la_vec_create(P.mono.map, &X0));
  CHECK(la_vec_create(P.mono.map, &v));
  CHECK(la_vec_create(P.mono.map, &Jv));
  CHECK(la_vec_create(P.mono.map, &Rp));
  CHECK(la_vec_create(P.mono.map, &Rm));
  CHECK(la_vec_create(P.mono.map, &Xe));
  CHECK(la_vec_copy(X0, S.X));
  CHECK(fsi_assemble(&P, X0, NULL, 1));
  CHECK(solver_jacobian_monolithic(&sv));
  const double eps = 1e-5;
  double worst = 0;
  for (int only = -1; only < FSI_NFIELDS; only++) {
    random_field(&P, v, only);
    CHECK(la_mat_apply(sv.J, v, Jv));
    CHECK(la_vec_copy(Xe, X0));
    CHECK(la_vec_axpby(Xe, eps, v, 1.0));
    CHECK(fsi_assemble(&P, Xe, Rp, 0));
    CHECK(la_vec_copy(Xe, X0));
    CHECK(la_vec_axpby(Xe, -eps, v, 1.0));
    CHECK(fsi_assemble(&P, Xe, Rm, 0));
    CHECK(la_vec_axpby(Rp, -1.0 / (2 * eps), Rm, 1.0 / (2 * eps))); /* Rp = FD */
    double njv = 0, nfd = 0;
    CHECK(la_vec_norm2(Jv, &njv));
    /* per row field: this is the block (row, only) */
    double rowerr[FSI_NFIELDS], rowjv[FSI_NFIELDS], rowfd[FSI_NFIELDS];
    for (int r = 0; r < FSI_NFIELDS; r++) {
      rowjv[r] = field_norm(&P, Jv, r);
      rowfd[r] = field_norm(&P, Rp, r);
    }
    CHECK(la_vec_axpby(Rp, -1.0, Jv, 1.0)); /* Rp = FD - Jv */
    CHECK(la_vec_norm2(Rp, &nfd));
    for (int r = 0; r < FSI_NFIELDS; r++) rowerr[r] = field_norm(&P, Rp, r);
    double rel = nfd / njv;
    if (util_rank() == 0) {
      printf("FD direction %-7s: |Jv - FD| / |Jv| = %.3e\n", only < 0 ? "all" : FIELD[only], rel);
      for (int r = 0; r < FSI_NFIELDS && only >= 0; r++)
        printf("   block (%s, %s): |Jv| %.3e |FD| %.3e rel err %.3e\n", FIELD[r], FIELD[only], rowjv[r], rowfd[r],
               rowjv[r] > 0 ? rowerr[r] / rowjv[r] : rowerr[r]);
    }
    EXPECT(rel <= 1e-6, "direction %d: relative FD error %.3e", only, rel);
    for (int r = 0; r < FSI_NFIELDS && only >= 0; r++) {
      double e = rowjv[r] > 1e-12 * njv ? rowerr[r] / rowjv[r] : rowerr[r] / njv;
      EXPECT(e <= 1e-6, "block (%s, %s): relative FD error %.3e", FIELD[r], FIELD[only], e);
      if (e > worst) worst = e;
    }
  }
  if (util_rank() == 0) printf("FD worst block error %.3e\n", worst);
  la_vec *vs[] = {&X0, &v, &Jv, &Rp, &Rm, &Xe};
  for (int k = 0; k < 6; k++) la_vec_destroy(vs[k]);
  solver_free(&sv);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

/* ---- 2. Newton ---------------------------------------------------------------------------------- */
static void test_newton(void) {
  int its[2][3];
  for (int sd = 1; sd >= 0; sd--) {
    config c;
    /* fixed GMRES tolerance and a Jacobian at every iterate: quadratic convergence needs accurate
     * corrections (the forcing term's oversolving safeguard and the chord step stop the last correction at
     * half the Newton target, solver/newton.c) */
    small_config3(&c, sd ? "newton.shape_derivatives=true" : "newton.shape_derivatives=false",
                  "solver.eisenstat_walker=false", "newton.chord_last=false");
    static fsi_problem P;
    CHECK(fsi_problem_create(&c, &P));
    begin(&P);
    for (int n = 1; n <= 3; n++) {
      solver_newton_result nr;
      step(&P, n, &nr);
      its[sd][n - 1] = nr.iterations;
      if (util_rank() == 0) {
        printf("shape derivatives %s, step %d: %d iterations, |R|:", sd ? "on " : "off", n, nr.iterations);
        for (int k = 0; k <= nr.iterations; k++) printf(" %.3e", nr.hist[k]);
        printf("\n");
      }
      if (!sd) continue;
      EXPECT(nr.iterations <= 4, "step %d: %d Newton iterations > 4", n, nr.iterations);
      /* quadratic convergence: the reduction factor r_{k+1}/r_k shrinks, and is at most ~ C r_k/r_0 */
      for (int k = 1; k < nr.iterations; k++) {
        double q1 = nr.hist[k] / nr.hist[k - 1], q2 = nr.hist[k + 1] / nr.hist[k];
        if (nr.hist[k + 1] < 1e-13 * nr.hist[0]) continue; /* round-off floor */
        EXPECT(q2 < q1, "step %d: reduction does not accelerate: %.3e then %.3e", n, q1, q2);
        double Cq = (nr.hist[k + 1] / nr.hist[0]) / pow(nr.hist[k] / nr.hist[0], 2);
        if (util_rank() == 0) printf("   k = %d: (r_{k+1}/r0) / (r_k/r0)^2 = %.3e\n", k, Cq);
        EXPECT(Cq < 1e3, "step %d: not quadratic: C = %.3e", n, Cq);
      }
    }
    end(&P);
  }
  if (util_rank() == 0)
    printf("Newton iterations per step: with shape derivatives %d %d %d, without %d %d %d\n", its[1][0], its[1][1],
           its[1][2], its[0][0], its[0][1], its[0][2]);
}

/* ---- 3. 1 vs 2 ranks ---------------------------------------------------------------------------- */
static void test_norms(const char *out) {
  config c;
  /* fixed GMRES tolerance, a Jacobian at every iterate: the comparison below (1e-8) is of the parallel
   * assembly and solve, tighter than the Newton tolerance the adaptive forcing term and the chord step
   * stop at (they leave 1 vs 2 ranks 4.4e-7 apart in u, within newton.reltol = 1e-6) */
  small_config(&c, "solver.eisenstat_walker=false", "newton.chord_last=false");
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  for (int n = 1; n <= 3; n++) {
    solver_newton_result nr;
    step(&P, n, &nr);
  }
  double nv[FSI_NFIELDS];
  for (int f = 0; f < FSI_NFIELDS; f++) nv[f] = field_norm(&P, S.X, f);
  if (util_rank() == 0) {
    FILE *f = fopen(out, "w");
    EXPECT(f != NULL, "cannot write %s", out);
    for (int k = 0; f && k < FSI_NFIELDS; k++) {
      fprintf(f, "%.17g\n", nv[k]);
      printf("%d rank(s): |%s| = %.12e\n", util_size(), FIELD[k], nv[k]);
    }
    if (f) fclose(f);
  }
  end(&P);
}

static void test_compare(const char *a, const char *b) {
  FILE *fa = fopen(a, "r"), *fb = fopen(b, "r");
  EXPECT(fa && fb, "cannot read %s or %s", a, b);
  for (int k = 0; fa && fb && k < FSI_NFIELDS; k++) {
    double x = 0, y = 0;
    EXPECT(fscanf(fa, "%lf", &x) == 1 && fscanf(fb, "%lf", &y) == 1, "short file");
    double rel = fabs(x - y) / fmax(fabs(x), 1e-300);
    printf("1 vs 2 ranks: |%s| %.12e vs %.12e, relative difference %.3e\n", FIELD[k], x, y, rel);
    EXPECT(rel <= 1e-8, "field %s differs by %.3e", FIELD[k], rel);
  }
  if (fa) fclose(fa);
  if (fb) fclose(fb);
}

/* ---- 4. energy -------------------------------------------------------------------------------- */
static void test_energy(void) {
  config c;
  small_config(&c, "inlet.duration=1e-3", NULL); /* pulse on steps 1 and 2: [0, 0.5] and [0.5, 1] ms (step load) */
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  double prev = 0, worst = -1e300, e_first = 0;
  const int N = 10;
  for (int n = 1; n <= N; n++) {
    solver_newton_result nr;
    step(&P, n, &nr);
    double e[5];
    CHECK(fsi_energy(&P, &S, e));
    double pin = fsi_problem_inlet_pressure(&P, P.time);
    double growth = n > 1 ? (e[4] - prev) / prev : 0;
    if (util_rank() == 0)
      printf("step %2d t = %.4e p_in = %.3g: E = %.6e (fluid kin %.3e, wall kin %.3e, elastic %.3e) growth %+.3e\n", n,
             P.time, pin, e[4], e[0], e[1], e[2], growth);
    /* After the pulse (step 3 is the first unloaded step). The plain energy (25) is not a Lyapunov
     * function of BDF2 (the G-norm is) and the open inlet/outlet let kinetic energy flux through, so
     * a small per-step growth is tolerated (measured: at most ~1% on this mesh), and the energy must
     * decay overall. */
    if (n == 3) e_first = e[4];
    if (n > 3 && pin == 0) {
      if (growth > worst) worst = growth;
      EXPECT(growth <= 2e-2, "step %d: energy grows by %.3e after the pulse", n, growth);
    }
    if (n == N) EXPECT(e[4] < e_first, "energy %.6e at the end exceeds %.6e at the end of the pulse", e[4], e_first);
    prev = e[4];
  }
  if (util_rank() == 0) printf("largest relative energy growth after the pulse: %.3e\n", worst);
  end(&P);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "fd";
  if ((!strcmp(mode, "fd") || !strcmp(mode, "newton")) && argc > 2) EXTRA = argv[2]; /* e.g. geometry.extension=elastic */
  if ((!strcmp(mode, "fd") || !strcmp(mode, "newton")) && argc > 3) EXTRA2 = argv[3];
  if ((!strcmp(mode, "fd") || !strcmp(mode, "newton")) && argc > 4) EXTRA3 = argv[4];
  if ((!strcmp(mode, "fd") || !strcmp(mode, "newton")) && argc > 5) EXTRA4 = argv[5];
  if (!strcmp(mode, "fd")) test_fd();
  else if (!strcmp(mode, "newton")) test_newton();
  else if (!strcmp(mode, "norms") && argc > 2) test_norms(argv[2]);
  else if (!strcmp(mode, "compare") && argc > 3) test_compare(argv[2], argv[3]);
  else if (!strcmp(mode, "energy")) test_energy();
  else {
    fprintf(stderr, "usage: test_fsi fd [KEY=VAL]|newton [KEY=VAL]|energy|norms OUT|compare A B\n");
    fails++;
  }
  int total = fails;
  util_finalize();
  if (!total) printf("test_fsi %s: passed\n", mode);
  return total ? 1 : 0;
}
