/* lamina: the command-line program. Commands: mesh (generate or read, partition, write the mesh);
 * run (the FSI simulation); partition (a partition report for N parts, or the offline parts of a run on N
 * ranks with --write). Every command takes a data
 * file and -s section.key=value overrides.
 * Exit status (util/util.h UTIL_EXIT_*, docs/running.md "Exit status"): 0 success, 1 failure (all
 * ranks stop together), 2 usage or input error (command line, data file, -s override), 3 stopped by a
 * signal after writing a checkpoint, 4 a second SIGTERM/SIGINT before the first was handled. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apps/lamina_cmd.h"
#include "util/usignal.h"
#include "util/util.h"

typedef struct lamina_command {
  const char *name;
  int (*run)(int argc, char **argv);
  void (*usage)(FILE *f);
} lamina_command;

static const lamina_command lamina_commands[] = {
    {"mesh", lamina_cmd_mesh, lamina_cmd_mesh_usage},
    {"run", lamina_cmd_run, lamina_cmd_run_usage},
    {"partition", lamina_cmd_partition, lamina_cmd_partition_usage},
};

/* "lamina <version> (git <commit>)". */
static void lamina_print_version(void) { printf("lamina %s (git %s)\n", util_version(), util_git_commit()); }

/* The exit statuses, shared by the usage texts of the program and of its commands. */
static void lamina_print_exit_status(FILE *f) {
  fprintf(f,
          "exit status:\n"
          "  0  success\n"
          "  1  failure (mesh, solver, I/O, ...); every rank stops, the message names the cause\n"
          "  2  usage or input error: command line, data file, -s override\n"
          "  3  stopped by SIGTERM, SIGINT or SIGUSR1 after writing a checkpoint (lamina run)\n"
          "  4  a second SIGTERM/SIGINT before the first was handled: immediate exit, no checkpoint\n");
}

static void lamina_print_usage(FILE *f) {
  fprintf(f,
          "usage: lamina [--version] [--help] <command> [<args>]\n"
          "\n"
          "Fluid-structure interaction between blood flow and a composite arterial wall (a thin elastic\n"
          "membrane on a thick elastic layer): ALE Navier-Stokes (P2-P1), P2 elastic wall, interface\n"
          "multipliers and a harmonic mesh extension, solved fully monolithically with BDF2 in time and\n"
          "Newton on all fields at once. Each Newton correction is solved by GMRES preconditioned with\n"
          "FaCSI (solver.type = facsi, the default) or by a direct factorisation (solver.type = direct:\n"
          "UMFPACK on 1 rank, MUMPS on more). Parallel with MPI: mpiexec -n N lamina ...\n"
          "\n"
          "commands:\n"
          "  mesh CASE.ini [-s section.key=value ...]\n"
          "        build or read the mesh of a case, partition it over the MPI ranks and write it to\n"
          "        XDMF/HDF5 (mesh.xdmf, boundary.xdmf) with run.ini and run.json\n"
          "  run CASE.ini [--restart PATH|latest] [-s section.key=value ...]\n"
          "        run the simulation; writes steps.csv, newton.csv, probe_theta<deg>.csv, XDMF results,\n"
          "        checkpoints ([checkpoint]) and the provenance files run.ini and run.json\n"
          "  partition CASE.ini --parts N[,N2,...] [--write DIR] [-s section.key=value ...]\n"
          "        partition report for N parts without N ranks (tets, DoFs, halos per part); with\n"
          "        --write DIR the N parts themselves, read by a run on N ranks with mesh.type =\n"
          "        partitioned and mesh.file = DIR (no rank builds the whole mesh)\n"
          "\n"
          "Run 'lamina <command> --help' (or 'lamina help <command>') for the options of a command.\n"
          "Data-file keys: docs/data-file.md; running, outputs, signals: docs/running.md.\n"
          "\n");
  lamina_print_exit_status(f);
}

/* The command named name, NULL if there is none. */
static const lamina_command *lamina_find_command(const char *name) {
  for (size_t i = 0; i < sizeof lamina_commands / sizeof *lamina_commands; i++)
    if (!strcmp(lamina_commands[i].name, name)) return &lamina_commands[i];
  return NULL;
}

/* 1 if -h or --help is among the arguments of the command. */
static int lamina_wants_help(int argc, char **argv) {
  for (int i = 2; i < argc; i++)
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return 1;
  return 0;
}

/* The exit status for the agreed status st of a command (same on every rank): usage/input errors
 * (lamina_usage_error set on any rank) give 2, other failures 1, a stop by signal 3. */
static int lamina_exit_status(int st) {
  int64_t usage = lamina_usage_error ? 1 : 0;
  if (util_allreduce_max_int64(&usage, 1)) usage = lamina_usage_error ? 1 : 0;
  if (st) return usage ? UTIL_EXIT_USAGE : UTIL_EXIT_FAILURE;
  return util_signal_stopped() ? UTIL_EXIT_SIGNAL : UTIL_EXIT_OK;
}

/* Start MPI, run the command on every rank, report a failure on rank 0, stop MPI. */
static int lamina_run_command(const lamina_command *cmd, int argc, char **argv) {
  /* lamina run records SIGTERM/SIGINT/SIGUSR1 from the start, MPI_Init included (docs/running.md "Signals") */
  int st = cmd->run == lamina_cmd_run ? util_signal_install() : UTIL_OK;
  if (!st) st = util_init(&argc, &argv);
  if (st) {
    util_report_failure(st);
    return UTIL_EXIT_FAILURE;
  }
  st = util_agree(cmd->run(argc - 2, argv + 2));
  int code = lamina_exit_status(st);
  util_report_failure(st);
  util_finalize();
  return code;
}

/* lamina --help | -h | help [command]. */
static int lamina_help(int argc, char **argv) {
  const lamina_command *cmd = argc > 2 && !strcmp(argv[1], "help") ? lamina_find_command(argv[2]) : NULL;
  if (cmd) cmd->usage(stdout);
  else lamina_print_usage(stdout);
  return UTIL_EXIT_OK;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    lamina_print_usage(stderr);
    return UTIL_EXIT_USAGE;
  }
  if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "-V")) {
    lamina_print_version();
    return UTIL_EXIT_OK;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) return lamina_help(argc, argv);
  const lamina_command *cmd = lamina_find_command(argv[1]);
  if (!cmd) {
    fprintf(stderr, "lamina: unknown command '%s'\n\n", argv[1]);
    lamina_print_usage(stderr);
    return UTIL_EXIT_USAGE;
  }
  if (lamina_wants_help(argc, argv)) {
    cmd->usage(stdout);
    return UTIL_EXIT_OK;
  }
  return lamina_run_command(cmd, argc, argv);
}
