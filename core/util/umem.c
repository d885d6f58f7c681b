/* umem: the machine's physical memory and the ranks sharing a node, for the memory estimate of a case
 * (util.h "memory"; docs/running.md "Memory check"). */
#define _DEFAULT_SOURCE
#include "util/util.h"

#include <errno.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int umem_node_ranks = 1; /* most ranks of this run on one node (set by util_node_ranks_init) */

int util_node_ranks_init(void) {
  MPI_Comm local;
  int n = 1;
  if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &local) != MPI_SUCCESS)
    return UTIL_ERROR(UTIL_ERR_MPI, "MPI_Comm_split_type(MPI_COMM_TYPE_SHARED) failed");
  int ok = MPI_Comm_size(local, &n) == MPI_SUCCESS;
  MPI_Comm_free(&local);
  if (!ok || MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD) != MPI_SUCCESS)
    return UTIL_ERROR(UTIL_ERR_MPI, "cannot count the ranks per node");
  umem_node_ranks = n > 0 ? n : 1;
  return UTIL_OK;
}

int util_node_ranks(void) { return umem_node_ranks; }

int64_t util_phys_memory(void) {
  const char *env = getenv("LAMINA_PHYS_MEMORY");
  if (env && *env) {
    char *end;
    errno = 0;
    long long v = strtoll(env, &end, 10);
    if (!errno && *end == '\0' && v > 0) return (int64_t)v;
  }
  long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? (int64_t)pages * (int64_t)page : 0;
}

/* VmRSS and VmHWM of /proc/self/status (kB lines), in bytes; 0 where unknown (no /proc). */
void util_rss(int64_t *rss, int64_t *peak) {
  *rss = 0, *peak = 0;
  FILE *f = fopen("/proc/self/status", "r");
  if (!f) return;
  char line[256];
  long long kb;
  while (fgets(line, sizeof line, f)) {
    if (sscanf(line, "VmRSS: %lld kB", &kb) == 1) *rss = (int64_t)kb * 1024;
    else if (sscanf(line, "VmHWM: %lld kB", &kb) == 1) *peak = (int64_t)kb * 1024;
  }
  fclose(f);
}

int util_rss_summary(util_rss_stats *m) {
  int64_t rss, peak;
  util_rss(&rss, &peak);
  int64_t mx[2] = {rss, peak}, sm[2] = {rss, peak};
  UTIL_CHECK(util_allreduce_max_int64(mx, 2));
  UTIL_CHECK(util_allreduce_sum_int64(sm, 2));
  m->rss_max = mx[0], m->peak_max = mx[1], m->rss_sum = sm[0], m->peak_sum = sm[1];
  return UTIL_OK;
}
