/* util: status codes with messages, rank-0 logging, named phase timers, collective failure checks,
 * checked allocation, process exit statuses, version. Every lamina function returns an int status
 * (UTIL_OK = 0) and, on failure, records a message with the function, file and line of the cause;
 * callers add their own frame with UTIL_CHECK, so the stored message reads like a stack trace (PETSc
 * style). Programs print only the cause (util_report_failure); the frames only at log level debug. */
#ifndef LAMINA_UTIL_H
#define LAMINA_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* Status codes (0 = ok). The code names the kind of failure; the message names the cause. */
enum {
  UTIL_OK = 0,
  UTIL_ERR_INPUT = 1,    /* bad data file, key, value, command line */
  UTIL_ERR_IO = 2,       /* file cannot be opened, read or written */
  UTIL_ERR_MESH = 3,     /* broken or inverted mesh */
  UTIL_ERR_SOLVER = 4,   /* Newton or Krylov divergence, singular factorisation */
  UTIL_ERR_MEMORY = 5,   /* allocation failed */
  UTIL_ERR_MPI = 6,      /* another rank failed, communication error */
  UTIL_ERR_INTERNAL = 7, /* a bug: violated invariant */
  UTIL_ERR_LIBRARY = 8   /* an error reported by a third-party library (Trilinos, HDF5, METIS, UMFPACK) */
};

/* Exit statuses of the lamina program (documented in docs/running.md, "Exit status"). */
enum {
  UTIL_EXIT_OK = 0,         /* success */
  UTIL_EXIT_FAILURE = 1,    /* any failure after the input was accepted (mesh, solver, I/O, ...) */
  UTIL_EXIT_USAGE = 2,      /* usage or input error: command line, data file, -s override */
  UTIL_EXIT_SIGNAL = 3,     /* stopped by SIGTERM/SIGINT/SIGUSR1 after writing a checkpoint */
  UTIL_EXIT_SIGNAL_HARD = 4 /* a second SIGTERM/SIGINT arrived before the first was handled: _exit */
};

/* Record a new error (clears the previous message) and return code. printf-style cause. */
int util_error(int code, const char *func, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
/* Append a "from func (file:line)" frame to the current message and return code unchanged. */
int util_error_trace(int code, const char *func, const char *file, int line);
/* The current message ("" if none), with its "in"/"from" frames, and a name for a code. */
const char *util_error_message(void);
/* The current message without the frames: the cause only ("" if none). Valid until the next error. */
const char *util_error_cause(void);
/* Replace the current message verbatim (e.g. to restore a copy of util_error_message()). */
void util_error_set_message(const char *msg);
const char *util_error_name(int code);
void util_error_clear(void);

#define UTIL_ERROR(code, ...) util_error((code), __func__, __FILE__, __LINE__, __VA_ARGS__)
/* Evaluate a call returning a status; on failure add this frame and return the status. */
#define UTIL_CHECK(call)                                                  \
  do {                                                                    \
    int util_status_ = (call);                                            \
    if (util_status_) return util_error_trace(util_status_, __func__, __FILE__, __LINE__); \
  } while (0)
/* Same, but jump to a cleanup label with the status stored in variable st. */
#define UTIL_CHECK_GOTO(st, call, label)                                  \
  do {                                                                    \
    (st) = (call);                                                        \
    if (st) { util_error_trace((st), __func__, __FILE__, __LINE__); goto label; } \
  } while (0)

/* Checked allocation: on failure they record UTIL_ERR_MEMORY and return NULL.
 * util_calloc zero-fills. Sizes are element counts times element size, overflow-checked. */
void *util_malloc(size_t n, size_t size);
void *util_calloc(size_t n, size_t size);
void *util_realloc(void *p, size_t n, size_t size);
#define UTIL_ALLOC(ptr, n)                                                                       \
  do {                                                                                           \
    (ptr) = util_malloc((size_t)(n), sizeof(*(ptr)));                                            \
    if (!(ptr) && (n) > 0) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__); \
  } while (0)
#define UTIL_CALLOC(ptr, n)                                                                      \
  do {                                                                                           \
    (ptr) = util_calloc((size_t)(n), sizeof(*(ptr)));                                            \
    if (!(ptr) && (n) > 0) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__); \
  } while (0)

/* ---- parallel context -------------------------------------------------------------------
 * util_init starts MPI (if not started) and records rank/size; util_finalize stops it if util
 * started it. Physics code asks util_rank()/util_size() and never calls MPI itself. */
__attribute__((warn_unused_result)) int util_init(int *argc, char ***argv);
/* The command line given to util_init (argc 0 and NULL before util_init). */
int util_argc(void);
char **util_argv(void);
void util_finalize(void);
int util_rank(void);
int util_size(void);
void *util_comm(void); /* pointer to the MPI_Comm (MPI_COMM_WORLD) for core modules */

/* Collective: every rank passes its local status; returns the first non-zero code of the lowest
 * failing rank on every rank (0 if all succeeded). On ranks that did not fail, the message becomes
 * "rank R failed: <that rank's message>" so every rank can report the same cause. */
__attribute__((warn_unused_result)) int util_agree(int local_status);
/* Abort-free exit helper for programs: for a non-zero status prints "lamina: error: <cause>" on rank 0
 * (rank 0 holds the cause of the lowest failing rank after util_agree) and, at log level debug, the
 * kind of error and the frames of the trace too. Returns the exit status: UTIL_EXIT_OK for status 0,
 * else UTIL_EXIT_FAILURE (the program maps input errors to UTIL_EXIT_USAGE itself). */
int util_report_failure(int status);

/* Collective reductions used by core modules (sum/max over ranks). */
__attribute__((warn_unused_result)) int util_allreduce_sum_double(double *vals, int n);
__attribute__((warn_unused_result)) int util_allreduce_max_double(double *vals, int n);
__attribute__((warn_unused_result)) int util_allreduce_sum_int64(int64_t *vals, int n);
__attribute__((warn_unused_result)) int util_allreduce_max_int64(int64_t *vals, int n);
__attribute__((warn_unused_result)) int util_barrier(void);

/* ---- logging (rank 0 unless util_log_all) ---------------------------------------------- */
enum { UTIL_LOG_ERROR = 0, UTIL_LOG_WARN = 1, UTIL_LOG_INFO = 2, UTIL_LOG_DEBUG = 3 };
void util_log_set_level(int level);
int util_log_level(void);
/* Parse "error|warn|info|debug"; returns -1 if unknown. */
int util_log_level_from_name(const char *name);
void util_log(int level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void util_log_all(int level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* ---- timers ---------------------------------------------------------------------------------
 * Named phases accumulate wall-clock seconds across start/stop pairs. util_timer_report prints
 * the table (max over ranks) on rank 0. */
double util_wtime(void);
void util_timer_start(const char *name);
void util_timer_stop(const char *name);
double util_timer_seconds(const char *name); /* accumulated seconds on this rank; 0 if unknown */
long util_timer_count(const char *name);
void util_timer_reset_all(void);
void util_timer_report(void); /* collective */

/* ---- version ------------------------------------------------------------------------------
 * The project version (CMake project(VERSION)) and the git commit of the source tree when it was
 * configured: 12 hex digits, "-dirty" appended if tracked files differed from HEAD, "unknown" if the
 * tree was not a git checkout (LAMINA_GIT_COMMIT, top-level CMakeLists.txt; re-run cmake to refresh). */
const char *util_version(void);
const char *util_git_commit(void);

/* ---- small helpers ------------------------------------------------------------------------- */
/* Sort int64 keys ascending (in place). */
void util_sort_int64(int64_t *a, size_t n);
/* Binary search in a sorted array; index or -1. */
ptrdiff_t util_search_int64(const int64_t *a, size_t n, int64_t key);
/* Stable LSD radix sort of (key, val) pairs by key, 16-bit digits, digits equal for all keys skipped:
 * O(n) per pass (the rank-0 mesh preprocessing hot spot). UTIL_ERR_MEMORY if scratch cannot be had. */
__attribute__((warn_unused_result)) int util_sort_kv_uint64(uint64_t *key, int64_t *val, size_t n);
/* Sort three int64 values ascending in place. */
void util_sort3_int64(int64_t *v);
/* Make a directory and its parents (like mkdir -p); ok if it exists. */
__attribute__((warn_unused_result)) int util_mkdir_p(const char *path);

/* ---- input files (ufile.c; docs/running.md "Input limits") --------------------------------------
 * util_open_regular opens path for reading if it is a regular file of at most max_bytes bytes
 * (max_bytes <= 0: no limit); a missing or unreadable file, a directory, a device (/dev/zero), a FIFO
 * or a socket, or a file above the limit is refused with UTIL_ERR_INPUT and a message naming `what`
 * (e.g. "data file"), the path and the cause. *size (may be NULL) gets the file size. util_open_text
 * also refuses a file containing a NUL byte, naming file:line. The limits per kind of file: */
#define UTIL_LIMIT_DATA_FILE (INT64_C(16) << 20)  /* data file (INI): 16 MiB */
#define UTIL_LIMIT_CSV_FILE (INT64_C(256) << 20)  /* CSV input (waveforms): 256 MiB */
/* (mesh files: no size limit, but they must be regular files) */
__attribute__((warn_unused_result)) int util_open_regular(const char *path, int64_t max_bytes, const char *what,
                                                          FILE **f, int64_t *size);
__attribute__((warn_unused_result)) int util_open_text(const char *path, int64_t max_bytes, const char *what,
                                                       FILE **f, int64_t *size);

/* ---- memory (umem.c; docs/running.md "Memory check") -----------------------------------------------
 * util_phys_memory: the machine's physical memory in bytes (sysconf(_SC_PHYS_PAGES) x page size; 0 if
 * unknown), or the value of the environment variable LAMINA_PHYS_MEMORY (bytes) if set: a fake limit
 * for tests. util_node_ranks: the largest number of this run's ranks on one node (computed by
 * util_init; 1 before). */
int64_t util_phys_memory(void);
int util_node_ranks(void);
/* util_rss: this process's resident set size and its peak (VmRSS, VmHWM of /proc/self/status) in bytes,
 * 0 where unknown. util_rss_summary (collective): their maximum and sum over the ranks. */
typedef struct {
  int64_t rss_max, rss_sum, peak_max, peak_sum;
} util_rss_stats;
void util_rss(int64_t *rss, int64_t *peak);
__attribute__((warn_unused_result)) int util_rss_summary(util_rss_stats *m);
__attribute__((warn_unused_result)) int util_node_ranks_init(void); /* collective; called by util_init */

/* ---- fault injection for tests (ufault.c; docs/running.md "I/O errors") --------------------------
 * util_fault_io(kind): ENOSPC if the environment variable LAMINA_FAULT_IO=KIND:N[:RANK] names kind and
 * this is the N-th call of util_fault_io(kind) on this rank (on rank RANK only if given), else 0. The
 * write sites call it after the real write and treat a non-zero result as that write's errno. Kinds:
 * xdmf (a dataset of an XDMF step file), csv (a CSV row), ckpt_data (a checkpoint dataset), ckpt_rename
 * (the rename of a checkpoint's temporary file), run_json (a write of run.json). */
int util_fault_io(const char *kind);
/* util_io_errno: err if non-zero, else the likely errno of a failed write of about need bytes to path whose
 * library lost errno: ENOSPC if path's file system has less than need + 1 MiB free, else EIO (ufault.c). */
int util_io_errno(const char *path, int err, int64_t need);

#endif
