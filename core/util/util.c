/* util: errors, logging, timers, collective agreement, version. See util.h. */
#define _POSIX_C_SOURCE 200809L
#include "util/util.h"

#include <errno.h>
#include <mpi.h>
#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define UTIL_MSG_MAX 8192

static char util_msg[UTIL_MSG_MAX];
static char util_cause_buf[UTIL_MSG_MAX];
static int util_rank_ = 0, util_size_ = 1, util_started_mpi = 0;
static int util_argc_ = 0;
static char **util_argv_ = NULL;
static MPI_Comm util_world = MPI_COMM_WORLD;
static int util_level = UTIL_LOG_INFO;

/* ---- errors -------------------------------------------------------------------------------- */
int util_error(int code, const char *func, const char *file, int line, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(util_msg, sizeof util_msg, fmt, ap);
  va_end(ap);
  if (n < 0) n = 0;
  if ((size_t)n < sizeof util_msg)
    snprintf(util_msg + n, sizeof util_msg - (size_t)n, "\n  in %s (%s:%d)", func, file, line);
  return code;
}

int util_error_trace(int code, const char *func, const char *file, int line) {
  size_t n = strlen(util_msg);
  if (n + 1 < sizeof util_msg)
    snprintf(util_msg + n, sizeof util_msg - n, "\n  from %s (%s:%d)", func, file, line);
  return code;
}

const char *util_error_message(void) { return util_msg; }
void util_error_clear(void) { util_msg[0] = 0; }

/* Length of the cause part of msg: up to the first "in"/"from" frame line (or all of it). */
static size_t util_cause_length(const char *msg) {
  const char *in = strstr(msg, "\n  in "), *from = strstr(msg, "\n  from ");
  const char *end = in && (!from || in < from) ? in : from;
  return end ? (size_t)(end - msg) : strlen(msg);
}

const char *util_error_cause(void) {
  size_t n = util_cause_length(util_msg);
  memcpy(util_cause_buf, util_msg, n);
  util_cause_buf[n] = 0;
  return util_cause_buf;
}

void util_error_set_message(const char *msg) { snprintf(util_msg, sizeof util_msg, "%s", msg ? msg : ""); }

const char *util_error_name(int code) {
  switch (code) {
  case UTIL_OK: return "ok";
  case UTIL_ERR_INPUT: return "input error";
  case UTIL_ERR_IO: return "I/O error";
  case UTIL_ERR_MESH: return "mesh error";
  case UTIL_ERR_SOLVER: return "solver error";
  case UTIL_ERR_MEMORY: return "out of memory";
  case UTIL_ERR_MPI: return "parallel error";
  case UTIL_ERR_INTERNAL: return "internal error";
  case UTIL_ERR_LIBRARY: return "library error";
  default: return "unknown error";
  }
}

/* ---- allocation ---------------------------------------------------------------------------- */
static int util_size_overflows(size_t n, size_t size) { return size && n > ((size_t)-1) / size; }

void *util_malloc(size_t n, size_t size) {
  if (n == 0 || size == 0) return NULL;
  void *p = util_size_overflows(n, size) ? NULL : malloc(n * size);
  if (!p) UTIL_ERROR(UTIL_ERR_MEMORY, "cannot allocate %zu x %zu bytes", n, size);
  return p;
}

void *util_calloc(size_t n, size_t size) {
  if (n == 0 || size == 0) return NULL;
  void *p = calloc(n, size);
  if (!p) UTIL_ERROR(UTIL_ERR_MEMORY, "cannot allocate %zu x %zu bytes", n, size);
  return p;
}

void *util_realloc(void *old, size_t n, size_t size) {
  if (util_size_overflows(n, size)) {
    UTIL_ERROR(UTIL_ERR_MEMORY, "allocation of %zu x %zu bytes overflows", n, size);
    return NULL;
  }
  size_t bytes = n * size;
  void *p = realloc(old, bytes > 0 ? bytes : 1);
  if (!p) UTIL_ERROR(UTIL_ERR_MEMORY, "cannot reallocate %zu x %zu bytes", n, size);
  return p;
}

/* ---- parallel context ---------------------------------------------------------------------- */
int util_init(int *argc, char ***argv) {
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) {
    if (MPI_Init(argc, argv) != MPI_SUCCESS) return UTIL_ERROR(UTIL_ERR_MPI, "MPI_Init failed");
    util_started_mpi = 1;
  }
  MPI_Comm_rank(util_world, &util_rank_);
  MPI_Comm_size(util_world, &util_size_);
  if (util_node_ranks_init()) return util_error_trace(UTIL_ERR_MPI, __func__, __FILE__, __LINE__);
  util_argc_ = argc ? *argc : 0;
  util_argv_ = argv ? *argv : NULL;
  const char *lvl = getenv("LAMINA_LOG_LEVEL");
  if (lvl && util_log_level_from_name(lvl) >= 0) util_level = util_log_level_from_name(lvl);
  return UTIL_OK;
}

void util_finalize(void) {
  int fin = 0;
  MPI_Finalized(&fin);
  if (util_started_mpi && !fin) MPI_Finalize();
  util_started_mpi = 0;
}

int util_argc(void) { return util_argv_ ? util_argc_ : 0; }
char **util_argv(void) { return util_argv_; }
int util_rank(void) { return util_rank_; }
int util_size(void) { return util_size_; }
void *util_comm(void) { return &util_world; }

static int util_mpi_active(void) {
  int inited = 0, fin = 0;
  MPI_Initialized(&inited);
  MPI_Finalized(&fin);
  return inited && !fin;
}

int util_agree(int local_status) {
  if (!util_mpi_active() || util_size_ == 1) return local_status;
  /* lowest failing rank: min over (failed ? rank : size) */
  int key = local_status ? util_rank_ : util_size_, first = util_size_;
  MPI_Allreduce(&key, &first, 1, MPI_INT, MPI_MIN, util_world);
  if (first == util_size_) return UTIL_OK;
  int code = local_status;
  MPI_Bcast(&code, 1, MPI_INT, first, util_world);
  static char buf[UTIL_MSG_MAX];
  if (util_rank_ == first) memcpy(buf, util_msg, sizeof buf);
  MPI_Bcast(buf, UTIL_MSG_MAX, MPI_CHAR, first, util_world);
  buf[UTIL_MSG_MAX - 1] = 0;
  /* A rank that failed itself keeps its own message: it is a real cause there too. */
  if (!local_status) {
    int n = snprintf(util_msg, sizeof util_msg, "rank %d failed: ", first);
    if (n > 0 && (size_t)n < sizeof util_msg) memcpy(util_msg + n, buf, sizeof util_msg - (size_t)n - 1);
    util_msg[sizeof util_msg - 1] = 0;
  }
  return local_status ? local_status : code;
}

int util_report_failure(int status) {
  if (!status) return UTIL_EXIT_OK;
  if (util_rank_ == 0 || util_size_ == 1) {
    const char *cause = util_error_cause();
    fprintf(stderr, "lamina: error: %s\n", cause[0] ? cause : util_error_name(status));
    if (util_level >= UTIL_LOG_DEBUG)
      fprintf(stderr, "lamina: debug: %s (status %d), trace:%s\n", util_error_name(status), status,
              util_msg + util_cause_length(util_msg));
  }
  fflush(stderr);
  return UTIL_EXIT_FAILURE;
}

#define UTIL_ALLREDUCE(name, ctype, mpitype, op)                                   \
  int name(ctype *vals, int n) {                                                   \
    if (!util_mpi_active() || util_size_ == 1 || n <= 0) return UTIL_OK;         \
    if (MPI_Allreduce(MPI_IN_PLACE, vals, n, mpitype, op, util_world) != MPI_SUCCESS) \
      return UTIL_ERROR(UTIL_ERR_MPI, "MPI_Allreduce failed");                    \
    return UTIL_OK;                                                                \
  }
UTIL_ALLREDUCE(util_allreduce_sum_double, double, MPI_DOUBLE, MPI_SUM)
UTIL_ALLREDUCE(util_allreduce_max_double, double, MPI_DOUBLE, MPI_MAX)
UTIL_ALLREDUCE(util_allreduce_sum_int64, int64_t, MPI_INT64_T, MPI_SUM)
UTIL_ALLREDUCE(util_allreduce_max_int64, int64_t, MPI_INT64_T, MPI_MAX)

int util_barrier(void) {
  if (util_mpi_active()) MPI_Barrier(util_world);
  return UTIL_OK;
}

/* ---- logging ------------------------------------------------------------------------------- */
void util_log_set_level(int level) { util_level = level; }
int util_log_level(void) { return util_level; }

int util_log_level_from_name(const char *name) {
  static const char *names[] = {"error", "warn", "info", "debug"};
  for (int i = 0; i < 4; i++)
    if (!strcmp(name, names[i])) return i;
  return -1;
}

static void util_vlog(int level, int all, const char *fmt, va_list ap) {
  if (level > util_level || (!all && util_rank_ != 0)) return;
  FILE *out = level <= UTIL_LOG_WARN ? stderr : stdout;
  if (level == UTIL_LOG_WARN) fputs("warning: ", out);
  if (level == UTIL_LOG_ERROR) fputs("error: ", out);
  if (all && util_size_ > 1) fprintf(out, "[rank %d] ", util_rank_);
  vfprintf(out, fmt, ap);
  fputc('\n', out);
  fflush(out);
}

void util_log(int level, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  util_vlog(level, 0, fmt, ap);
  va_end(ap);
}

void util_log_all(int level, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  util_vlog(level, 1, fmt, ap);
  va_end(ap);
}

/* ---- timers -------------------------------------------------------------------------------- */
#define UTIL_TIMERS_MAX 128
typedef struct {
  char name[48];
  double total, started;
  long count;
  int running;
} util_timer;
static util_timer util_timers[UTIL_TIMERS_MAX];
static int util_ntimers = 0;

double util_wtime(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static util_timer *util_timer_find(const char *name, int create) {
  for (int i = 0; i < util_ntimers; i++)
    if (!strncmp(util_timers[i].name, name, sizeof util_timers[i].name - 1)) return &util_timers[i];
  if (!create || util_ntimers == UTIL_TIMERS_MAX) return NULL;
  util_timer *t = &util_timers[util_ntimers++];
  memset(t, 0, sizeof *t);
  snprintf(t->name, sizeof t->name, "%s", name);
  return t;
}

void util_timer_start(const char *name) {
  util_timer *t = util_timer_find(name, 1);
  if (!t || t->running) return;
  t->running = 1;
  t->started = util_wtime();
}

void util_timer_stop(const char *name) {
  util_timer *t = util_timer_find(name, 0);
  if (!t || !t->running) return;
  t->total += util_wtime() - t->started;
  t->count++;
  t->running = 0;
}

double util_timer_seconds(const char *name) {
  util_timer *t = util_timer_find(name, 0);
  if (!t) return 0.0;
  return t->total + (t->running ? util_wtime() - t->started : 0.0);
}

long util_timer_count(const char *name) {
  util_timer *t = util_timer_find(name, 0);
  return t ? t->count : 0;
}

void util_timer_reset_all(void) { util_ntimers = 0; }

void util_timer_report(void) {
  /* Timers may differ between ranks in number; report rank 0's names with the max over ranks. */
  int n = util_ntimers;
  if (util_mpi_active() && util_size_ > 1) MPI_Bcast(&n, 1, MPI_INT, 0, util_world);
  for (int i = 0; i < n; i++) {
    char name[48] = {0};
    if (util_rank_ == 0) memcpy(name, util_timers[i].name, sizeof name);
    if (util_mpi_active() && util_size_ > 1) MPI_Bcast(name, sizeof name, MPI_CHAR, 0, util_world);
    double s = util_timer_seconds(name);
    if (util_allreduce_max_double(&s, 1)) s = NAN; /* reported as nan: the reduction failed */
    util_log(UTIL_LOG_INFO, "  timer %-32s %10.4f s  (%ld calls)", name, s, util_timer_count(name));
  }
}

/* ---- version ------------------------------------------------------------------------------- */
#ifndef LAMINA_VERSION
#define LAMINA_VERSION "unknown"
#endif
#ifndef LAMINA_GIT_COMMIT
#define LAMINA_GIT_COMMIT "unknown"
#endif
const char *util_version(void) { return LAMINA_VERSION; }
const char *util_git_commit(void) { return LAMINA_GIT_COMMIT; }

/* ---- helpers ------------------------------------------------------------------------------- */
static int util_cmp_int64(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

void util_sort_int64(int64_t *a, size_t n) {
  if (n > 1) qsort(a, n, sizeof *a, util_cmp_int64);
}

ptrdiff_t util_search_int64(const int64_t *a, size_t n, int64_t key) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (a[mid] < key) lo = mid + 1;
    else hi = mid;
  }
  return (lo < n && a[lo] == key) ? (ptrdiff_t)lo : -1;
}

/* LSD radix sort of (key, val) pairs by key, stable, 16-bit digits (passes whose digit is the same
 * for every key are skipped): O(n) per pass, the rank-0 preprocessing hot spot. */
int util_sort_kv_uint64(uint64_t *key, int64_t *val, size_t n) {
  uint64_t *k2 = util_malloc(n + 1, sizeof *k2);
  int64_t *v2 = util_malloc(n + 1, sizeof *v2);
  size_t *cnt = util_malloc(65536, sizeof *cnt);
  if (!k2 || !v2 || !cnt) {
    free(k2), free(v2), free(cnt);
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  uint64_t *ka = key, *kb = k2;
  int64_t *va = val, *vb = v2;
  for (int shift = 0; shift < 64; shift += 16) {
    memset(cnt, 0, 65536 * sizeof *cnt);
    for (size_t i = 0; i < n; i++) cnt[(ka[i] >> shift) & 0xffff]++;
    if (n == 0 || cnt[(ka[0] >> shift) & 0xffff] == n) continue;
    for (size_t d = 0, sum = 0; d < 65536; d++) {
      size_t c = cnt[d];
      cnt[d] = sum, sum += c;
    }
    for (size_t i = 0; i < n; i++) {
      size_t j = cnt[(ka[i] >> shift) & 0xffff]++;
      kb[j] = ka[i], vb[j] = va[i];
    }
    uint64_t *tk = ka; ka = kb, kb = tk;
    int64_t *tv = va; va = vb, vb = tv;
  }
  if (ka != key) memcpy(key, ka, n * sizeof *key), memcpy(val, va, n * sizeof *val);
  free(k2), free(v2), free(cnt);
  return 0;
}

void util_sort3_int64(int64_t *v) {
  int64_t t;
  if (v[0] > v[1]) t = v[0], v[0] = v[1], v[1] = t;
  if (v[1] > v[2]) t = v[1], v[1] = v[2], v[2] = t;
  if (v[0] > v[1]) t = v[0], v[0] = v[1], v[1] = t;
}

/* The input error for a directory component that is a symbolic link which does not resolve: a loop (ELOOP)
 * or a missing target (docs/running.md "Exit status": a path the user gave that cannot be a directory). */
static int util_mkdir_bad_link(const char *dir, const char *path, int err) {
  if (err == ELOOP)
    return UTIL_ERROR(UTIL_ERR_INPUT, "cannot create directory '%s': '%s' is a symbolic-link loop (ELOOP: %s); "
                      "allowed: a directory, a link to one, or a path that does not exist yet", path, dir, strerror(err));
  return UTIL_ERROR(UTIL_ERR_INPUT, "cannot create directory '%s': '%s' is a symbolic link whose target cannot be "
                    "resolved (%s); allowed: a directory, a link to one, or a path that does not exist yet", path, dir,
                    strerror(err));
}

/* mkdir of one component; a file or device in the way, a symbolic-link loop or a component longer than
 * NAME_MAX is an input error (the user gave a path that cannot be a directory: exit status 2,
 * docs/running.md "Exit status"); other failures are I/O errors. */
static int util_mkdir_one(const char *dir, const char *path) {
  if (!mkdir(dir, 0777)) return UTIL_OK;
  int err = errno;
  struct stat st;
  if (err == EEXIST && !stat(dir, &st) && S_ISDIR(st.st_mode)) return UTIL_OK;
  if (err == ELOOP) return util_mkdir_bad_link(dir, path, ELOOP);
  if (err == EEXIST && !lstat(dir, &st) && S_ISLNK(st.st_mode) && stat(dir, &st))
    return util_mkdir_bad_link(dir, path, errno);
  if (err == EEXIST || err == ENOTDIR)
    return UTIL_ERROR(UTIL_ERR_INPUT, "cannot create directory '%s': '%s' exists and is not a directory; allowed: "
                      "a directory or a path that does not exist yet", path, dir);
  if (err == ENAMETOOLONG)
    return UTIL_ERROR(UTIL_ERR_INPUT, "cannot create directory '%s': path too long (%s); allowed: components of at "
                      "most 255 bytes, paths of at most 4095", path, strerror(err));
  return UTIL_ERROR(UTIL_ERR_IO, "cannot create directory '%s': %s", dir, strerror(err));
}

int util_mkdir_p(const char *path) {
  char buf[4096];
  if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf)
    return UTIL_ERROR(UTIL_ERR_INPUT, "cannot create directory '%.200s...': path too long (%zu bytes); allowed: at "
                      "most %zu bytes", path, strlen(path), sizeof buf - 1);
  for (char *p = buf + 1; *p; p++) {
    if (*p != '/') continue;
    *p = 0;
    UTIL_CHECK(util_mkdir_one(buf, path));
    *p = '/';
  }
  UTIL_CHECK(util_mkdir_one(buf, path));
  return UTIL_OK;
}
