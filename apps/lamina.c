/* lamina: the command-line program. Commands: mesh (generate or read, partition, write the mesh);
 * run (the FSI simulation). Every command takes a data file and -s section.key=value overrides.
 * Exit status: 0 on success, 1 on any failure (all ranks stop together), 2 on a usage error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apps/lamina_cmd.h"
#include "util/util.h"

static void lamina_print_version(void) { printf("lamina %s\n", LAMINA_VERSION); }

static void lamina_print_usage(FILE *f) {
  fprintf(f,
          "usage: lamina [--version] [--help] <command> [<args>]\n"
          "\n"
          "Monolithic fluid-composite-structure interaction solver (FaCSI on Trilinos).\n"
          "\n"
          "commands:\n"
          "  mesh CASE.ini [-s section.key=value ...]   build or read the mesh of a case, partition it\n"
          "                                             over the MPI ranks and write it to XDMF/HDF5\n"
          "  run CASE.ini [-s section.key=value ...]    run the FSI simulation (BDF, Newton, direct solver)\n"
          "\n"
          "Run 'lamina <command> --help' for the options of a command; the data-file keys are\n"
          "documented in docs/data-file.md.\n");
}

int main(int argc, char **argv) {
  if (argc < 2) {
    lamina_print_usage(stderr);
    return 2;
  }
  if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "-V")) {
    lamina_print_version();
    return 0;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    if (argc > 2 && !strcmp(argv[1], "help")) {
      if (!strcmp(argv[2], "mesh")) {
        lamina_cmd_mesh_usage(stdout);
        return 0;
      }
      if (!strcmp(argv[2], "run")) {
        lamina_cmd_run_usage(stdout);
        return 0;
      }
    }
    lamina_print_usage(stdout);
    return 0;
  }
  int is_mesh = !strcmp(argv[1], "mesh"), is_run = !strcmp(argv[1], "run");
  if (is_mesh || is_run) {
    for (int i = 2; i < argc; i++)
      if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
        if (is_mesh) lamina_cmd_mesh_usage(stdout);
        else lamina_cmd_run_usage(stdout);
        return 0;
      }
    int st = util_init(&argc, &argv);
    if (st) return util_report_failure(st);
    st = util_agree(is_mesh ? lamina_cmd_mesh(argc - 2, argv + 2) : lamina_cmd_run(argc - 2, argv + 2));
    int code = util_report_failure(st);
    util_finalize();
    return code == 0 ? 0 : (st == UTIL_ERR_INPUT && lamina_usage_error ? 2 : 1);
  }
  fprintf(stderr, "lamina: unknown command '%s'\n\n", argv[1]);
  lamina_print_usage(stderr);
  return 2;
}
