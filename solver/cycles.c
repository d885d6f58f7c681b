/* solver cycles: cycle-to-cycle change of the run's signals (docs/running.md "Periodic state"). See cycles.h. */
#include "cycles.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

const char *solver_cycles_group_name(int g) {
  static const char *const names[SOLVER_CYCLES_NGROUPS] = {"flow", "pressure", "displacement"};
  return g >= 0 && g < SOLVER_CYCLES_NGROUPS ? names[g] : "?";
}

static void cycles_no_change(solver_cycles *cy) {
  for (int g = 0; g < SOLVER_CYCLES_NGROUPS; g++) cy->change[g] = -1;
  cy->change_max = -1;
}

int solver_cycles_create(int64_t cycle_steps, int nsig, const int *group, solver_cycles *cy) {
  memset(cy, 0, sizeof *cy);
  if (cycle_steps < 1 || nsig < 0 || (double)cycle_steps * (nsig + 1) > 1e9)
    return UTIL_ERROR(UTIL_ERR_INPUT, "periodic state: %lld steps per cycle x %d signals; allowed: >= 1 step and at "
                      "most 1e9 samples per cycle", (long long)cycle_steps, nsig);
  cy->cycle_steps = cycle_steps, cy->nsig = nsig;
  size_t n = (size_t)cycle_steps * (size_t)nsig + 1;
  cy->group = util_calloc((size_t)nsig + 1, sizeof *cy->group);
  cy->prev = util_calloc(n, sizeof *cy->prev);
  cy->cur = util_calloc(n, sizeof *cy->cur);
  if (!cy->group || !cy->prev || !cy->cur) {
    solver_cycles_free(cy);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "periodic state: no memory for 2 x %zu samples", n);
  }
  for (int s = 0; s < nsig; s++) {
    if (group[s] < 0 || group[s] >= SOLVER_CYCLES_NGROUPS) {
      solver_cycles_free(cy);
      return UTIL_ERROR(UTIL_ERR_INTERNAL, "periodic state: signal %d has group %d", s, group[s]);
    }
    cy->group[s] = group[s];
  }
  cycles_no_change(cy);
  return UTIL_OK;
}

void solver_cycles_free(solver_cycles *cy) {
  free(cy->group), free(cy->prev), free(cy->cur);
  memset(cy, 0, sizeof *cy);
}

/* change_g = max |cur - prev| / max |cur| over the cycle's samples of group g (cycles.h). */
static void cycles_compare(solver_cycles *cy) {
  double num[SOLVER_CYCLES_NGROUPS] = {0}, den[SOLVER_CYCLES_NGROUPS] = {0};
  int any[SOLVER_CYCLES_NGROUPS] = {0};
  for (int64_t j = 0; j < cy->cycle_steps; j++)
    for (int s = 0; s < cy->nsig; s++) {
      size_t k = (size_t)j * (size_t)cy->nsig + (size_t)s;
      int g = cy->group[s];
      num[g] = fmax(num[g], fabs(cy->cur[k] - cy->prev[k]));
      den[g] = fmax(den[g], fabs(cy->cur[k]));
      any[g] = 1;
    }
  cy->change_max = 0;
  for (int g = 0; g < SOLVER_CYCLES_NGROUPS; g++) {
    cy->change[g] = !any[g] ? -1 : den[g] > 0 ? num[g] / den[g] : (num[g] > 0 ? INFINITY : 0);
    if (cy->change[g] > cy->change_max) cy->change_max = cy->change[g];
  }
}

int solver_cycles_sample(solver_cycles *cy, int64_t step, const double *v, int *done) {
  *done = 0;
  if (step < 1) return UTIL_ERROR(UTIL_ERR_INTERNAL, "periodic state: sample of step %lld", (long long)step);
  int64_t j = (step - 1) % cy->cycle_steps; /* 0-based step within the cycle */
  int64_t cycle = (step - 1) / cy->cycle_steps; /* 0-based cycle of the step */
  if (cycle != cy->completed)
    return UTIL_ERROR(UTIL_ERR_INTERNAL, "periodic state: step %lld belongs to cycle %lld, expected cycle %lld",
                      (long long)step, (long long)cycle + 1, (long long)cy->completed + 1);
  memcpy(cy->cur + (size_t)j * (size_t)cy->nsig, v, (size_t)cy->nsig * sizeof *v);
  if (j != cy->cycle_steps - 1) return UTIL_OK;
  if (cy->have_prev) cycles_compare(cy);
  else cycles_no_change(cy);
  double *t = cy->prev;
  cy->prev = cy->cur, cy->cur = t;
  cy->have_prev = 1;
  cy->completed++;
  *done = 1;
  return UTIL_OK;
}

int solver_cycles_periodic(const solver_cycles *cy, double tol) {
  return tol > 0 && cy->change_max >= 0 && cy->change_max <= tol;
}

int solver_cycles_checkpoint_write(const solver_cycles *cy, io_ckpt *c) {
  int n = (int)(cy->cycle_steps * cy->nsig);
  UTIL_CHECK(io_ckpt_put_int(c, "cycles.nsig", cy->nsig));
  UTIL_CHECK(io_ckpt_put_int(c, "cycles.steps", cy->cycle_steps));
  UTIL_CHECK(io_ckpt_put_int(c, "cycles.completed", cy->completed));
  UTIL_CHECK(io_ckpt_put_int(c, "cycles.have_prev", cy->have_prev));
  double ch[SOLVER_CYCLES_NGROUPS + 1];
  memcpy(ch, cy->change, sizeof cy->change);
  ch[SOLVER_CYCLES_NGROUPS] = cy->change_max;
  UTIL_CHECK(io_ckpt_put_doubles(c, "cycles.change", SOLVER_CYCLES_NGROUPS + 1, ch));
  if (n > 0) UTIL_CHECK(io_ckpt_put_doubles(c, "cycles.prev", n, cy->prev));
  if (n > 0) UTIL_CHECK(io_ckpt_put_doubles(c, "cycles.cur", n, cy->cur));
  return UTIL_OK;
}

int solver_cycles_checkpoint_read(solver_cycles *cy, io_ckpt *c, int64_t step) {
  cy->completed = step / cy->cycle_steps;
  cy->have_prev = 0;
  cycles_no_change(cy);
  if (!io_ckpt_has(c, "cycles.nsig")) {
    if (step % cy->cycle_steps == 0) return UTIL_OK; /* the accounting starts at this cycle boundary */
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' (step %lld) has no cycle accounting (written without "
                      "time.cycles) and lies inside a cycle of %lld steps; allowed: a restart with time.cycles from "
                      "a checkpoint at a cycle boundary (step %lld or %lld)", io_ckpt_file(c), (long long)step,
                      (long long)cy->cycle_steps, (long long)(step / cy->cycle_steps * cy->cycle_steps),
                      (long long)((step / cy->cycle_steps + 1) * cy->cycle_steps));
  }
  int64_t nsig = 0, steps = 0, completed = 0, have_prev = 0;
  UTIL_CHECK(io_ckpt_get_int(c, "cycles.nsig", &nsig));
  UTIL_CHECK(io_ckpt_get_int(c, "cycles.steps", &steps));
  if (nsig != cy->nsig || steps != cy->cycle_steps)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': its cycle accounting has %lld signals x %lld steps per "
                      "cycle, the case %d x %lld; allowed: the same face groups, probe lines, output.cycle and "
                      "time.dt", io_ckpt_file(c), (long long)nsig, (long long)steps, cy->nsig,
                      (long long)cy->cycle_steps);
  UTIL_CHECK(io_ckpt_get_int(c, "cycles.completed", &completed));
  UTIL_CHECK(io_ckpt_get_int(c, "cycles.have_prev", &have_prev));
  if (completed != cy->completed)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': %lld cycles completed at step %lld, expected %lld",
                      io_ckpt_file(c), (long long)completed, (long long)step, (long long)cy->completed);
  double ch[SOLVER_CYCLES_NGROUPS + 1];
  UTIL_CHECK(io_ckpt_get_doubles(c, "cycles.change", SOLVER_CYCLES_NGROUPS + 1, ch));
  memcpy(cy->change, ch, sizeof cy->change);
  cy->change_max = ch[SOLVER_CYCLES_NGROUPS];
  cy->have_prev = (int)have_prev;
  int n = (int)(cy->cycle_steps * cy->nsig);
  if (n > 0) UTIL_CHECK(io_ckpt_get_doubles(c, "cycles.prev", n, cy->prev));
  if (n > 0) UTIL_CHECK(io_ckpt_get_doubles(c, "cycles.cur", n, cy->cur));
  return UTIL_OK;
}
