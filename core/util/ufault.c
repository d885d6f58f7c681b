/* ufault: the I/O fault-injection hook for tests (util.h "fault injection"; docs/running.md "I/O errors").
 *
 * LAMINA_FAULT_IO=KIND:N[:RANK] makes the N-th write of KIND (1-based, counted on each rank that makes
 * such writes) report ENOSPC, on rank RANK only or, without RANK, on every rank. The write itself has
 * happened (a collective HDF5 call has been made by every rank), only its result is replaced, so the
 * ranks stay in step and the error path that follows is the one a real full disk takes. The variable is
 * read once; an unparsable value is ignored with a warning on stderr. */
#define _POSIX_C_SOURCE 200809L
#include "util/util.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/statvfs.h>

#define UFAULT_KIND_MAX 32

static struct {
  int parsed, active;
  char kind[UFAULT_KIND_MAX];
  long nth, count;
  int rank; /* -1: every rank */
} ufault;

/* Parse LAMINA_FAULT_IO once into ufault (inactive if unset or malformed). */
static void util_fault_parse(void) {
  ufault.parsed = 1;
  const char *v = getenv("LAMINA_FAULT_IO");
  if (!v || !*v) return;
  char kind[UFAULT_KIND_MAX];
  long nth = 0, rank = -1;
  int n = sscanf(v, "%31[a-z_]:%ld:%ld", kind, &nth, &rank);
  if (n < 2 || nth < 1 || (n == 3 && rank < 0)) {
    fprintf(stderr, "lamina: warning: LAMINA_FAULT_IO=%s ignored; allowed: KIND:N[:RANK] with N >= 1\n", v);
    return;
  }
  snprintf(ufault.kind, sizeof ufault.kind, "%s", kind);
  ufault.nth = nth;
  ufault.rank = n == 3 ? (int)rank : -1;
  ufault.active = 1;
}

int util_fault_io(const char *kind) {
  if (!ufault.parsed) util_fault_parse();
  if (!ufault.active || !kind || strcmp(kind, ufault.kind)) return 0;
  if (ufault.rank >= 0 && ufault.rank != util_rank()) return 0;
  return ++ufault.count == ufault.nth ? ENOSPC : 0;
}

/* The errno of a failed write to path (util.h): libraries that lose errno (HDF5 over MPI-IO reports
 * "file write failed") get ENOSPC when the file system holding path has fewer than need + 1 MiB free
 * for unprivileged users, else EIO. */
int util_io_errno(const char *path, int err, int64_t need) {
  if (err) return err;
  char dir[4096];
  snprintf(dir, sizeof dir, "%s", path ? path : ".");
  char *slash = strrchr(dir, '/');
  if (!slash) snprintf(dir, sizeof dir, ".");
  else if (slash == dir) dir[1] = 0;
  else *slash = 0;
  struct statvfs sv;
  if (statvfs(dir, &sv)) return EIO;
  double avail = (double)sv.f_bavail * (double)sv.f_frsize;
  return avail < (double)(need > 0 ? need : 0) + 1048576.0 ? ENOSPC : EIO;
}
