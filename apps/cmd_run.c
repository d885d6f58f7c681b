/* lamina run: the monolithic FSI simulation of a case (docs/running.md). Builds the mesh on rank 0,
 * distributes it, sets up the five fields and the named Jacobian blocks (fsi_problem_create), and runs
 * the BDF time loop with Newton and FaCSI-GMRES (or a direct solver), checkpoints and --restart
 * (solver_run), writing steps.csv, newton.csv, probes, XDMF, run.ini and run.json to output.directory. */
#include <stdlib.h>
#include <string.h>

#include "apps/lamina_cmd.h"
#include "io/outlock.h"
#include "solver/solver.h"
#include "util/usignal.h"
#include "util/util.h"

void lamina_cmd_run_usage(FILE *f) {
  fprintf(f,
          "usage: lamina run CASE.ini [--restart PATH|latest] [--force] [-s section.key=value ...]\n"
          "\n"
          "Run the fluid-structure simulation of the case, fully monolithic: each time step (BDF2 with a\n"
          "BDF1 first step, [time]) is one Newton solve of the coupled residual of all five fields\n"
          "(velocity, pressure, wall displacement, interface multipliers, fluid-mesh displacement;\n"
          "[newton]). Each Newton correction is solved by GMRES preconditioned with FaCSI on the named\n"
          "Jacobian blocks (solver.type = facsi, the default; [facsi], docs/facsi.md) or by a direct\n"
          "factorisation of the monolithic Jacobian (solver.type = direct; solver.direct = umfpack on 1\n"
          "rank, mumps or klu; auto = UMFPACK on 1 rank, MUMPS on more). Inlet/outlet loads from\n"
          "[inlet]/[outlet]. A progress line per step is printed on rank 0.\n"
          "\n"
          "Results in <output.directory>/ (docs/running.md):\n"
          "  steps.csv              one row per step: Newton/GMRES iterations, residuals, timings, energy\n"
          "  newton.csv             one row per Newton correction (FaCSI only)\n"
          "  probe_theta<deg>.csv   interface displacement and wall velocity along each [probe] angle\n"
          "  fluid.xdmf, wall.xdmf, interface.xdmf   XDMF/HDF5 fields every output.every steps\n"
          "  checkpoints            every checkpoint.every steps and/or checkpoint.seconds of wall time,\n"
          "                         the newest checkpoint.keep kept ([checkpoint])\n"
          "  run.ini                the effective configuration (every key; a valid data file)\n"
          "  run.json               provenance: version, git commit, command line, ranks, hosts, DoFs,\n"
          "                         start/end time, status and exit status\n"
          "\n"
          "options:\n"
          "  --restart PATH|latest  continue from the checkpoint file PATH, or from the newest checkpoint\n"
          "                         in output.directory ('latest'), on any number of ranks; the mesh, the\n"
          "                         DoF counts, time.dt and time.scheme must match the checkpoint's run\n"
          "                         (time.end, output, solver, Newton, FaCSI, checkpoint keys may change)\n"
          "  --force                take over a stale lock of output.directory (its run was killed or\n"
          "                         crashed: its PID is gone from this host, or on another host its lock\n"
          "                         has had no heartbeat for 600 s); never the lock of a running process\n"
          "  -s section.key=value   override a data-file key (repeatable), e.g. -s mesh.refinement=2\n"
          "  -h, --help             this text\n"
          "\n"
          "output-directory lock: a run holds <output.directory>/lamina.lock (host, PID, start time,\n"
          "command) while it runs; a second run in the same directory is refused (exit status 2) naming\n"
          "the first, and so is a stale lock without --force (docs/running.md, \"Output-directory lock\").\n"
          "\n"
          "signals: SIGTERM, SIGINT or SIGUSR1 stop the run after the current time step with a checkpoint\n"
          "(exit status 3); a second SIGTERM/SIGINT exits at once (status 4). Under Open MPI's mpiexec send\n"
          "SIGUSR1 to mpiexec, which forwards it to every rank; SIGTERM/SIGINT (Ctrl-C) to mpiexec become\n"
          "SIGTERM to the ranks 1 s later and SIGKILL 1 s after that, too soon for a checkpoint\n"
          "(docs/running.md, \"Signals\").\n"
          "\n"
          "exit status: 0 success, 1 failure (Newton or GMRES divergence, inverted element, I/O, ...),\n"
          "2 usage or input error (command line, data file, -s override, output directory locked by another\n"
          "run), 3 stopped by a signal after\n"
          "writing a checkpoint, 4 second signal (no checkpoint).\n");
}

/* Split "--restart PATH" (or --restart=PATH) and --force off the arguments; the rest goes to
 * lamina_cmd_load_config (docs/running.md "Checkpoint and restart", "Output-directory lock"). */
static int run_split_args(int argc, char **argv, char **rest, int *nrest, const char **restart, int *force) {
  *nrest = 0;
  *restart = NULL;
  *force = 0;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--force")) {
      *force = 1;
    } else if (!strcmp(argv[i], "--restart")) {
      if (i + 1 >= argc) {
        lamina_usage_error = 1;
        return UTIL_ERROR(UTIL_ERR_INPUT, "option --restart needs an argument: a checkpoint file or 'latest'");
      }
      *restart = argv[++i];
    } else if (!strncmp(argv[i], "--restart=", 10)) {
      *restart = argv[i] + 10;
    } else {
      rest[(*nrest)++] = argv[i];
    }
  }
  if (*restart && !**restart) {
    lamina_usage_error = 1;
    return UTIL_ERROR(UTIL_ERR_INPUT, "option --restart needs a non-empty argument: a checkpoint file or 'latest'");
  }
  return UTIL_OK;
}

/* The problem and the time loop of a loaded, checked configuration whose output directory is locked. */
static int run_simulation(config *c, const char *restart) {
  double t0 = util_wtime();
  fsi_problem *P = util_calloc(1, sizeof *P);
  if (!P) return UTIL_ERROR(UTIL_ERR_MEMORY, "no memory for the problem");
  int st = fsi_problem_create(c, P);
  if (!st) util_log(UTIL_LOG_INFO, "set-up: %.2f s", util_wtime() - t0);
  solver_run_options opt = {.quiet = 0, .write_xdmf = 1, .max_steps = 0, .restart = restart, .argc = 0, .argv = NULL};
  if (!st) st = solver_run(P, &opt);
  fsi_problem_free(P);
  free(P);
  if (!st) util_log(UTIL_LOG_INFO, "total %.2f s", util_wtime() - t0);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int lamina_cmd_run(int argc, char **argv) {
  /* the handlers first: a SIGTERM during set-up is then recorded and handled after the first step, and a
   * second one exits with status 4 (docs/running.md "Signals"), instead of the default action */
  UTIL_CHECK(util_signal_install());
  char **rest = util_malloc((size_t)argc + 1, sizeof *rest);
  if (!rest) return UTIL_ERROR(UTIL_ERR_MEMORY, "no memory for the argument list");
  int nrest = 0, force = 0;
  const char *restart = NULL;
  config c;
  int st = run_split_args(argc, argv, rest, &nrest, &restart, &force);
  if (!st) st = lamina_cmd_load_config(nrest, rest, &c);
  free(rest);
  UTIL_CHECK(st);
  if (c.solver.type == CONFIG_SOLVER_FACSI) { /* sub-solver names and options before the mesh is built */
    st = solver_facsi_check(&c);
    if (st) {
      lamina_usage_error = 1;
      return util_error_trace(st, __func__, __FILE__, __LINE__);
    }
  }
  io_lock *lock = NULL; /* one run per output directory (docs/running.md "Output-directory lock") */
  st = io_lock_acquire(c.output.directory, force, &lock);
  if (!st) st = run_simulation(&c, restart);
  io_lock_release(&lock);
  if (st == UTIL_ERR_INPUT) lamina_usage_error = 1; /* a refused lock, a refused checkpoint, ...: exit status 2 */
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
