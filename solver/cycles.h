/* solver cycles: the periodic state of a run of cardiac cycles (docs/running.md "Periodic state").
 *
 * With [time] cycles = N > 0 and the period T = output.cycle, a run goes on cycle by cycle; at the end of
 * cycle c >= 2 the cycle-to-cycle change of each signal group g (flow rates Q_k, section pressures p_k of the
 * fluid face groups, radial displacements u_r of the probe lines) is
 *
 *   change_g(c) = max_{j, s in g} |s_c(t_j) - s_{c-1}(t_j)|  /  max_{j, s in g} |s_c(t_j)|
 *
 * over the cycle's steps j = 1 .. T/dt (the same time within the cycle), and change(c) = max_g change_g(c).
 * The run ends at the first cycle whose change is <= time.periodicity (0: never early), at the latest after
 * N cycles. Each signal group is normalised as a whole, so a section with a near-zero flow or a probe node
 * near a clamp does not dominate.
 *
 * This module holds the samples of the previous and the current cycle (replicated: the caller passes the same
 * values on every rank) and computes the changes; no MPI and no fsi dependency (the unit test drives it with
 * synthetic signals). The solver stores it in the checkpoint (solver_cycles_checkpoint_write/read) so a restart
 * keeps the cycle accounting. */
#ifndef LAMINA_SOLVER_CYCLES_H
#define LAMINA_SOLVER_CYCLES_H

#include <stdint.h>

#include "io/checkpoint.h"

enum { SOLVER_CYCLES_FLOW, SOLVER_CYCLES_PRESSURE, SOLVER_CYCLES_DISPLACEMENT, SOLVER_CYCLES_NGROUPS };

typedef struct solver_cycles {
  int64_t cycle_steps;  /* T / dt */
  int nsig;             /* signals per step */
  int *group;           /* SOLVER_CYCLES_* of each signal */
  double *prev, *cur;   /* cycle_steps x nsig samples of the previous and the current cycle */
  int have_prev;        /* prev holds a whole cycle */
  int64_t completed;    /* cycles completed */
  double change[SOLVER_CYCLES_NGROUPS]; /* of the last completed cycle (-1: no previous cycle to compare) */
  double change_max;    /* max over the groups (-1 as above) */
} solver_cycles;

/* The names of the groups: "flow", "pressure", "displacement". */
const char *solver_cycles_group_name(int g);
/* A tracker for cycles of cycle_steps >= 1 steps and nsig signals of the given groups (copied). */
int solver_cycles_create(int64_t cycle_steps, int nsig, const int *group, solver_cycles *cy)
    __attribute__((warn_unused_result));
void solver_cycles_free(solver_cycles *cy);
/* The samples v[0 .. nsig) after step `step` (>= 1; step j of a cycle is (step - 1) % cycle_steps + 1). *done = 1
 * when this step completes a cycle: then cy->completed, cy->change and cy->change_max describe it. A step out of
 * order (not the successor of the last sampled one within the cycle) is UTIL_ERR_INTERNAL. */
int solver_cycles_sample(solver_cycles *cy, int64_t step, const double *v, int *done)
    __attribute__((warn_unused_result));
/* Whether cycle cy->completed makes the state periodic: a previous cycle to compare and change_max <= tol
 * (tol > 0). */
int solver_cycles_periodic(const solver_cycles *cy, double tol);
/* [collective] The tracker in checkpoint c: cycles.nsig, cycles.completed, cycles.have_prev, cycles.change and the
 * samples cycles.prev, cycles.cur (docs/checkpoint-format.md). */
int solver_cycles_checkpoint_write(const solver_cycles *cy, io_ckpt *c) __attribute__((warn_unused_result));
/* [collective] Read it back for the restart step `step`: a checkpoint without the tracker is accepted at a cycle
 * boundary (the accounting starts there, with no previous cycle) and refused inside a cycle; another signal
 * count (another mesh's face groups or probes) is refused. */
int solver_cycles_checkpoint_read(solver_cycles *cy, io_ckpt *c, int64_t step) __attribute__((warn_unused_result));

#endif
