/* lamina run: the monolithic FSI simulation of a case (docs/running.md). Builds the mesh on rank 0,
 * distributes it, sets up the five fields and the named Jacobian blocks, and runs the BDF time loop
 * with Newton and the direct solver, writing steps.csv, probe_theta<deg>.csv and XDMF results to
 * output.directory. */
#include <stdlib.h>
#include <string.h>

#include "apps/lamina_cmd.h"
#include "fsi/fsi.h"
#include "util/util.h"

void lamina_cmd_run_usage(FILE *f) {
  fprintf(f,
          "usage: lamina run CASE.ini [-s section.key=value ...]\n"
          "\n"
          "Run the fluid-structure simulation of the case: BDF time stepping ([time]) with Newton on the\n"
          "monolithic residual ([newton]) and a direct linear solver ([solver]); inlet/outlet pressures\n"
          "from [inlet]/[outlet]. A progress line per step is printed on rank 0. Results in\n"
          "<output.directory>/: steps.csv, probe_theta<deg>.csv ([probe] angles), and XDMF/HDF5 files\n"
          "fluid.xdmf, wall.xdmf, interface.xdmf every output.every steps (docs/running.md).\n"
          "\n"
          "options:\n"
          "  -s section.key=value   override a data-file key (repeatable), e.g. -s mesh.refinement=2\n"
          "  -h, --help             this text\n");
}

int lamina_cmd_run(int argc, char **argv) {
  config c;
  UTIL_CHECK(lamina_cmd_load_config(argc, argv, &c));
  double t0 = util_wtime();
  fsi_problem *P = util_calloc(1, sizeof *P);
  if (!P) return UTIL_ERROR(UTIL_ERR_MEMORY, "no memory for the problem");
  int st = fsi_problem_create(&c, P);
  if (!st) util_log(UTIL_LOG_INFO, "set-up: %.2f s", util_wtime() - t0);
  fsi_run_options opt = {0, 1, 0};
  if (!st) st = fsi_run(P, &opt);
  fsi_problem_free(P);
  free(P);
  if (!st) util_log(UTIL_LOG_INFO, "total %.2f s", util_wtime() - t0);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
