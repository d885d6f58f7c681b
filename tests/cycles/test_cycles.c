/* The periodic-state tracker (solver/cycles.h, docs/running.md "Periodic state") on synthetic signals:
 *   change: signals s(t) = A sin(2 pi t / T) + a exp(-t / tau) per group; the change of cycle c is, by
 *           cycles.h, max_j |a e^{-t_j/tau} (1 - e^{T/tau})| / max_j |s(t_j)| over the steps t_j of cycle c:
 *           asserted to 1e-13 for every cycle, and the first periodic cycle is the first c >= 2 with that
 *           value <= tol;
 *   groups: a group whose signals are exactly periodic reports 0; one group's transient does not leak into
 *           another's change;
 *   order:  a sample of another cycle's step is refused (UTIL_ERR_INTERNAL);
 *   checkpoint: the tracker written mid-cycle and read back continues with the same changes bit for bit; a
 *           checkpoint without the tracker is accepted at a cycle boundary and refused inside a cycle. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "solver/cycles.h"
#include "io/checkpoint.h"
#include "lamina_test.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define NSTEP 25 /* steps per cycle */
#define NSIG 3

static const double T = 0.8, A = 2.0, AMP = 0.5, TAU = 0.6;

/* Signal s of group g at time t: flow and displacement decay to periodic, pressure is periodic. */
static double signal(int s, double t) {
  double per = A * sin(2 * M_PI * t / T + s);
  return s == 1 ? per + 3 : per + AMP * (s + 1) * exp(-t / TAU);
}

static void sample_step(solver_cycles *cy, int64_t step, int *done) {
  double v[NSIG], t = step * (T / NSTEP);
  for (int s = 0; s < NSIG; s++) v[s] = signal(s, t);
  EXPECT_OK(solver_cycles_sample(cy, step, v, done));
}

/* The change of group g (its one signal s) in cycle c (1-based) by the formula above. */
static double expected(int s, int c) {
  double num = 0, den = 0;
  for (int j = 1; j <= NSTEP; j++) {
    double t = ((c - 1) * NSTEP + j) * (T / NSTEP), tp = ((c - 2) * NSTEP + j) * (T / NSTEP); /* as sampled */
    num = fmax(num, fabs(signal(s, t) - signal(s, tp)));
    den = fmax(den, fabs(signal(s, t)));
  }
  return num / den;
}

static void test_change(void) {
  const int group[NSIG] = {SOLVER_CYCLES_FLOW, SOLVER_CYCLES_PRESSURE, SOLVER_CYCLES_DISPLACEMENT};
  solver_cycles cy;
  EXPECT_OK(solver_cycles_create(NSTEP, NSIG, group, &cy));
  const double tol = 0.01;
  int first_periodic = 0, want_periodic = 0;
  for (int c = 1; c <= 12; c++) {
    for (int j = 1; j <= NSTEP; j++) {
      int done = 0;
      sample_step(&cy, (int64_t)(c - 1) * NSTEP + j, &done);
      EXPECT(done == (j == NSTEP), "cycle %d step %d: done = %d", c, j, done);
    }
    EXPECT(cy.completed == c, "completed %lld, expected %d", (long long)cy.completed, c);
    if (c == 1) {
      EXPECT(cy.change_max == -1, "cycle 1: change %g, expected -1 (nothing to compare)", cy.change_max);
      continue;
    }
    double ef = expected(0, c), ed = expected(2, c);
    EXPECT(fabs(cy.change[SOLVER_CYCLES_FLOW] - ef) <= 1e-13 * ef, "cycle %d flow %.17g vs %.17g", c,
           cy.change[SOLVER_CYCLES_FLOW], ef);
    EXPECT(cy.change[SOLVER_CYCLES_PRESSURE] <= 1e-13, "cycle %d: periodic pressure changes by %g", c,
           cy.change[SOLVER_CYCLES_PRESSURE]);
    EXPECT(fabs(cy.change[SOLVER_CYCLES_DISPLACEMENT] - ed) <= 1e-13 * ed, "cycle %d displacement %.17g vs %.17g", c,
           cy.change[SOLVER_CYCLES_DISPLACEMENT], ed);
    EXPECT(cy.change_max == fmax(cy.change[0], fmax(cy.change[1], cy.change[2])), "cycle %d: max", c);
    if (!want_periodic && fmax(ef, ed) <= tol) want_periodic = c;
    if (!first_periodic && solver_cycles_periodic(&cy, tol)) first_periodic = c;
  }
  EXPECT(want_periodic >= 3 && first_periodic == want_periodic, "first periodic cycle %d, expected %d",
         first_periodic, want_periodic);
  EXPECT(!solver_cycles_periodic(&cy, 0), "tolerance 0 never ends the run");
  int done = 0;
  double v[NSIG] = {0};
  int st = solver_cycles_sample(&cy, 5, v, &done); /* a step of cycle 1 after 12 cycles */
  EXPECT(st == UTIL_ERR_INTERNAL, "an out-of-order step: status %d", st);
  util_error_clear();
  solver_cycles_free(&cy);
  if (util_rank() == 0) printf("change: first periodic cycle %d at tol %g\n", first_periodic, tol);
}

/* Run cycles 1 .. `upto` steps into tracker cy (fresh). */
static void run_to(solver_cycles *cy, int64_t from, int64_t upto) {
  for (int64_t k = from; k <= upto; k++) {
    int done;
    sample_step(cy, k, &done);
  }
}

static void test_checkpoint(void) {
  const int group[NSIG] = {SOLVER_CYCLES_FLOW, SOLVER_CYCLES_PRESSURE, SOLVER_CYCLES_DISPLACEMENT};
  solver_cycles a, b, full;
  const int64_t mid = 2 * NSTEP + 7, end = 5 * NSTEP;
  EXPECT_OK(solver_cycles_create(NSTEP, NSIG, group, &a));
  EXPECT_OK(solver_cycles_create(NSTEP, NSIG, group, &b));
  EXPECT_OK(solver_cycles_create(NSTEP, NSIG, group, &full));
  run_to(&a, 1, mid);
  run_to(&full, 1, end);
  const char *path = "test_cycles_ckpt.h5";
  io_ckpt *c = NULL;
  CHECK(io_ckpt_create(path, &c));
  CHECK(solver_cycles_checkpoint_write(&a, c));
  CHECK(io_ckpt_commit(&c));
  CHECK(io_ckpt_open(path, &c));
  CHECK(solver_cycles_checkpoint_read(&b, c, mid));
  io_ckpt_close(&c);
  run_to(&b, mid + 1, end);
  EXPECT(b.completed == full.completed && !memcmp(b.change, full.change, sizeof b.change) &&
             b.change_max == full.change_max,
         "restarted at step %lld: cycle %lld change %.17g, uninterrupted %lld %.17g", (long long)mid,
         (long long)b.completed, b.change_max, (long long)full.completed, full.change_max);
  /* a checkpoint without the tracker: accepted at a cycle boundary, refused inside a cycle */
  CHECK(io_ckpt_create(path, &c));
  CHECK(io_ckpt_put_int(c, "step", 2 * NSTEP));
  CHECK(io_ckpt_commit(&c));
  CHECK(io_ckpt_open(path, &c));
  solver_cycles_free(&b);
  EXPECT_OK(solver_cycles_create(NSTEP, NSIG, group, &b));
  EXPECT_OK(solver_cycles_checkpoint_read(&b, c, 2 * NSTEP));
  EXPECT(b.completed == 2 && !b.have_prev, "at a boundary: completed %lld have_prev %d", (long long)b.completed,
         b.have_prev);
  int st = solver_cycles_checkpoint_read(&b, c, 2 * NSTEP + 3);
  EXPECT(st == UTIL_ERR_INPUT && strstr(util_error_cause(), "inside a cycle"), "inside a cycle: status %d (%s)", st,
         util_error_cause());
  util_error_clear();
  io_ckpt_close(&c);
  if (util_rank() == 0) unlink(path);
  solver_cycles_free(&a), solver_cycles_free(&b), solver_cycles_free(&full);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  test_change();
  test_checkpoint();
  if (util_rank() == 0) printf("%s: %d failure(s)\n", argv[0], fails);
  util_finalize();
  return fails ? 1 : 0;
}
