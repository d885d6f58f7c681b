/* io provenance: run.ini and run.json, written atomically by rank 0. See provenance.h. */
#define _POSIX_C_SOURCE 200809L
#include "io/provenance.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "util/usignal.h"
#include "util/util.h"

#define IO_PROV_HOST_MAX 256
#define IO_PROV_KEY_MAX 64

enum { IO_PROV_INT, IO_PROV_DOUBLE, IO_PROV_STRING };

typedef struct io_prov_entry {
  char key[IO_PROV_KEY_MAX];
  int type;
  int64_t i;
  double d;
  char *s;
} io_prov_entry;

struct io_prov {
  char *path;
  int argc;
  char **argv;
  char cwd[4096];
  int ranks;
  int nhosts;
  char (*hosts)[IO_PROV_HOST_MAX]; /* rank 0: hosts[0] = rank 0's, then the other distinct ones */
  time_t start, end;
  double t_start, elapsed;
  int finished, exit_status;
  char *status;
  int nentries, capacity;
  io_prov_entry *entries;
};

static const char *const io_prov_reserved[] = {
    "program", "version", "git_commit", "command_line", "argv", "working_directory", "ranks", "host",
    "hosts", "start_time", "end_time", "elapsed_seconds", "status", "exit_status"};

/* ---- small helpers ----------------------------------------------------------------------------- */

/* strdup that records UTIL_ERR_MEMORY on failure. */
static char *io_prov_strdup(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = util_malloc(n, 1);
  if (d) memcpy(d, s, n);
  return d;
}

int io_prov_path(char *buf, size_t n, const char *dir, const char *name) {
  int len = snprintf(buf, n, "%s/%s", dir, name);
  if (len < 0 || (size_t)len >= n) return UTIL_ERROR(UTIL_ERR_INPUT, "path too long: %s/%s", dir, name);
  return UTIL_OK;
}

/* Create the directory that will hold path (nothing to do for a bare file name). */
static int io_prov_mkdir_parent(const char *path) {
  char dir[4096];
  if (snprintf(dir, sizeof dir, "%s", path) >= (int)sizeof dir)
    return UTIL_ERROR(UTIL_ERR_IO, "path too long: %s", path);
  char *slash = strrchr(dir, '/');
  if (!slash || slash == dir) return UTIL_OK;
  *slash = 0;
  UTIL_CHECK(util_mkdir_p(dir));
  return UTIL_OK;
}

/* fsync the directory holding path so that a rename survives a crash (best effort). */
static void io_prov_sync_dir(const char *path) {
  char dir[4096];
  snprintf(dir, sizeof dir, "%s", path);
  char *slash = strrchr(dir, '/');
  if (slash) *slash = 0;
  else snprintf(dir, sizeof dir, ".");
  int fd = open(dir[0] ? dir : "/", O_RDONLY);
  if (fd < 0) return;
  if (fsync(fd)) errno = 0; /* some file systems refuse fsync on a directory: not an error */
  close(fd);
}

/* Rewrite an existing path in place (open, write, cut to the new length, fsync): the fallback of a full
 * disk, where no temporary file can be created but the blocks path holds can be rewritten
 * (docs/running.md "I/O errors"). Not atomic: a crash in between leaves a torn file. */
static int io_prov_inplace_write(const char *path, int (*write_fn)(FILE *, const void *), const void *ctx) {
  FILE *f = fopen(path, "r+");
  if (!f) return UTIL_ERROR(UTIL_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  int st = write_fn(f, ctx);
  long end = ftell(f);
  if (!st && (fflush(f) || ferror(f) || end < 0 || ftruncate(fileno(f), end) || fsync(fileno(f))))
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot rewrite '%s' in place: %s", path, strerror(errno));
  if (fclose(f) && !st) st = UTIL_ERROR(UTIL_ERR_IO, "cannot close '%s': %s", path, strerror(errno));
  return st;
}

/* Write path atomically: fill "<path>.tmp.<pid>" with write_fn, fflush, fsync, rename over path. On a
 * full disk (ENOSPC, EDQUOT) an existing path is rewritten in place instead, with a warning. fault: the
 * LAMINA_FAULT_IO kind of this write (NULL: none), which fails both ways (docs/running.md "I/O errors"). */
static int io_prov_atomic_write(const char *path, int (*write_fn)(FILE *, const void *), const void *ctx,
                                const char *fault) {
  UTIL_CHECK(io_prov_mkdir_parent(path));
  char tmp[4200];
  if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp)
    return UTIL_ERROR(UTIL_ERR_IO, "path too long: %s", path);
  int fe = fault ? util_fault_io(fault) : 0, st = UTIL_OK, err = 0;
  FILE *f = fe ? NULL : fopen(tmp, "w");
  if (!f) {
    err = fe ? fe : errno;
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': cannot create '%s': %s", path, tmp, strerror(err));
  }
  if (f) {
    st = write_fn(f, ctx);
    if (!st && (fflush(f) || ferror(f) || fsync(fileno(f))))
      err = errno, st = UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': writing '%s': %s", path, tmp, strerror(errno));
    if (fclose(f) && !st)
      err = errno, st = UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': closing '%s': %s", path, tmp, strerror(errno));
    if (!st && rename(tmp, path))
      st = UTIL_ERROR(UTIL_ERR_IO, "cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
    if (st) remove(tmp);
  }
  if (st && !fe && (err == ENOSPC || err == EDQUOT) && access(path, F_OK) == 0) {
    char cause[1024];
    snprintf(cause, sizeof cause, "%s", util_error_cause());
    if (!io_prov_inplace_write(path, write_fn, ctx)) {
      util_log(UTIL_LOG_WARN, "%s; rewrote '%s' in place instead", cause, path);
      util_error_clear();
      st = UTIL_OK;
    } else {
      util_error_set_message(cause);
    }
  }
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  io_prov_sync_dir(path);
  return UTIL_OK;
}

/* ---- run.ini ----------------------------------------------------------------------------------- */

static int io_prov_ini_writer(FILE *f, const void *ctx) {
  UTIL_CHECK(config_print((const config *)ctx, f));
  return UTIL_OK;
}

int io_prov_write_ini(const config *c, const char *path) {
  int st = util_rank() == 0 ? io_prov_atomic_write(path, io_prov_ini_writer, c, NULL) : UTIL_OK;
  st = util_agree(st);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ---- JSON text --------------------------------------------------------------------------------- */

/* Length (2..4) of the valid UTF-8 sequence at s (s[0] >= 0x80), 0 if the bytes are not valid UTF-8
 * (overlong forms, surrogates and code points above U+10FFFF are invalid). */
static int io_prov_utf8_length(const unsigned char *s) {
  unsigned char c = s[0];
  int n = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
  if (!n) return 0;
  unsigned char lo = 0x80, hi = 0xBF;
  if (c == 0xE0) lo = 0xA0;
  if (c == 0xED) hi = 0x9F;
  if (c == 0xF0) lo = 0x90;
  if (c == 0xF4) hi = 0x8F;
  if (s[1] < lo || s[1] > hi) return 0;
  for (int k = 2; k < n; k++)
    if (s[k] < 0x80 || s[k] > 0xBF) return 0;
  return n;
}

/* The characters of s escaped for a JSON string (without the quotes): quote, backslash and control
 * characters escaped, invalid UTF-8 bytes replaced by U+FFFD. */
static void io_prov_json_chars(FILE *f, const char *s) {
  for (const unsigned char *u = (const unsigned char *)s; *u;) {
    unsigned char c = *u;
    if (c >= 0x80) {
      int n = io_prov_utf8_length(u);
      if (n) fwrite(u, 1, (size_t)n, f);
      else fputs("\\ufffd", f);
      u += n ? n : 1;
      continue;
    }
    if (c == '"') fputs("\\\"", f);
    else if (c == '\\') fputs("\\\\", f);
    else if (c == '\n') fputs("\\n", f);
    else if (c == '\t') fputs("\\t", f);
    else if (c == '\r') fputs("\\r", f);
    else if (c < 0x20 || c == 0x7f) fprintf(f, "\\u%04x", c);
    else fputc(c, f);
    u++;
  }
}

/* s as a JSON string literal. */
static void io_prov_json_string(FILE *f, const char *s) {
  fputc('"', f);
  io_prov_json_chars(f, s);
  fputc('"', f);
}

static void io_prov_json_double(FILE *f, double v) {
  if (isfinite(v)) fprintf(f, "%.17g", v);
  else fputs("null", f);
}

/* ISO 8601 UTC, e.g. 2025-01-31T12:00:00Z. */
static void io_prov_json_time(FILE *f, time_t t) {
  struct tm tm;
  char buf[32];
  if (!gmtime_r(&t, &tm) || !strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm)) {
    fputs("null", f);
    return;
  }
  io_prov_json_string(f, buf);
}

static void io_prov_json_entry_value(FILE *f, const io_prov_entry *e) {
  if (e->type == IO_PROV_INT) fprintf(f, "%lld", (long long)e->i);
  else if (e->type == IO_PROV_DOUBLE) io_prov_json_double(f, e->d);
  else io_prov_json_string(f, e->s);
}

/* Length of the group part of a key ("dofs" of "dofs.u"), 0 if the key has no dot. */
static size_t io_prov_group_length(const char *key) {
  const char *dot = strchr(key, '.');
  return dot ? (size_t)(dot - key) : 0;
}

/* Write every entry of the group of entries[first] as one JSON object. */
static void io_prov_json_group(FILE *f, const io_prov *p, int first) {
  const char *key = p->entries[first].key;
  size_t g = io_prov_group_length(key);
  fprintf(f, ",\n  \"%.*s\": {", (int)g, key);
  int n = 0;
  for (int i = first; i < p->nentries; i++) {
    const io_prov_entry *e = &p->entries[i];
    if (io_prov_group_length(e->key) != g || strncmp(e->key, key, g)) continue;
    fprintf(f, "%s\n    ", n++ ? "," : "");
    io_prov_json_string(f, e->key + g + 1);
    fputs(": ", f);
    io_prov_json_entry_value(f, e);
  }
  fputs("\n  }", f);
}

/* 1 if an entry before i has the same group as entry i. */
static int io_prov_group_seen(const io_prov *p, int i) {
  size_t g = io_prov_group_length(p->entries[i].key);
  for (int j = 0; j < i; j++)
    if (io_prov_group_length(p->entries[j].key) == g && !strncmp(p->entries[j].key, p->entries[i].key, g))
      return 1;
  return 0;
}

/* The caller values: plain keys as members, each group as one object, in order of first use. */
static void io_prov_json_entries(FILE *f, const io_prov *p) {
  for (int i = 0; i < p->nentries; i++) {
    const io_prov_entry *e = &p->entries[i];
    if (io_prov_group_length(e->key)) {
      if (!io_prov_group_seen(p, i)) io_prov_json_group(f, p, i);
      continue;
    }
    fputs(",\n  ", f);
    io_prov_json_string(f, e->key);
    fputs(": ", f);
    io_prov_json_entry_value(f, e);
  }
}

/* "command_line" (the arguments joined by spaces) and "argv" (the arguments as a list). */
static void io_prov_json_command(FILE *f, const io_prov *p) {
  fputs(",\n  \"command_line\": \"", f);
  for (int i = 0; i < p->argc; i++) {
    if (i) fputc(' ', f);
    io_prov_json_chars(f, p->argv[i]);
  }
  fputs("\",\n  \"argv\": [", f);
  for (int i = 0; i < p->argc; i++) {
    if (i) fputs(", ", f);
    io_prov_json_string(f, p->argv[i]);
  }
  fputc(']', f);
}

static void io_prov_json_hosts(FILE *f, const io_prov *p) {
  fputs(",\n  \"host\": ", f);
  io_prov_json_string(f, p->nhosts ? p->hosts[0] : "");
  fputs(",\n  \"hosts\": [", f);
  for (int i = 0; i < p->nhosts; i++) {
    if (i) fputs(", ", f);
    io_prov_json_string(f, p->hosts[i]);
  }
  fputc(']', f);
}

static int io_prov_json_writer(FILE *f, const void *ctx) {
  const io_prov *p = ctx;
  fputs("{\n  \"program\": \"lamina\",\n  \"version\": ", f);
  io_prov_json_string(f, util_version());
  fputs(",\n  \"git_commit\": ", f);
  io_prov_json_string(f, util_git_commit());
  io_prov_json_command(f, p);
  fputs(",\n  \"working_directory\": ", f);
  io_prov_json_string(f, p->cwd);
  fprintf(f, ",\n  \"ranks\": %d", p->ranks);
  io_prov_json_hosts(f, p);
  fputs(",\n  \"start_time\": ", f);
  io_prov_json_time(f, p->start);
  fputs(",\n  \"end_time\": ", f);
  if (p->finished) io_prov_json_time(f, p->end);
  else fputs("null", f);
  fputs(",\n  \"elapsed_seconds\": ", f);
  io_prov_json_double(f, p->elapsed);
  fputs(",\n  \"status\": ", f);
  io_prov_json_string(f, p->finished ? p->status : "running");
  fputs(",\n  \"exit_status\": ", f);
  if (p->finished) fprintf(f, "%d", p->exit_status);
  else fputs("null", f);
  io_prov_json_entries(f, p);
  fputs("\n}\n", f);
  return ferror(f) ? UTIL_ERROR(UTIL_ERR_IO, "write error in run.json") : UTIL_OK;
}

/* ---- the record -------------------------------------------------------------------------------- */

/* Rank 0 keeps hosts[0] = its own name, then the distinct names of the other ranks in rank order. */
static void io_prov_distinct_hosts(io_prov *p, int n) {
  p->nhosts = 0;
  for (int r = 0; r < n; r++) {
    p->hosts[r][IO_PROV_HOST_MAX - 1] = 0;
    int seen = 0;
    for (int q = 0; q < p->nhosts && !seen; q++) seen = !strcmp(p->hosts[q], p->hosts[r]);
    if (!seen) memmove(p->hosts[p->nhosts++], p->hosts[r], IO_PROV_HOST_MAX);
  }
}

/* Collective: the host names of all ranks gathered to rank 0 (p->hosts, p->nhosts there). */
static int io_prov_gather_hosts(io_prov *p) {
  char self[IO_PROV_HOST_MAX] = {0};
  if (gethostname(self, sizeof self - 1)) snprintf(self, sizeof self, "unknown");
  int n = util_size(), root = util_rank() == 0;
  if (root) p->hosts = util_calloc((size_t)n, sizeof *p->hosts);
  int st = util_agree(root && !p->hosts ? UTIL_ERR_MEMORY : UTIL_OK);
  if (!st && n > 1) {
    MPI_Comm comm = *(MPI_Comm *)util_comm();
    if (MPI_Gather(self, IO_PROV_HOST_MAX, MPI_CHAR, root ? p->hosts : NULL, IO_PROV_HOST_MAX, MPI_CHAR, 0,
                   comm) != MPI_SUCCESS)
      st = UTIL_ERROR(UTIL_ERR_MPI, "MPI_Gather of the host names failed");
  } else if (!st) {
    memcpy(p->hosts[0], self, sizeof self);
  }
  if (!st && root) io_prov_distinct_hosts(p, n);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static int io_prov_copy_args(io_prov *p, int argc, char **argv) {
  if (!argv) argc = util_argc(), argv = util_argv();
  if (!argv) argc = 0;
  p->argv = util_calloc((size_t)argc + 1, sizeof *p->argv);
  if (!p->argv) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int i = 0; i < argc; i++) {
    p->argv[i] = io_prov_strdup(argv[i] ? argv[i] : "");
    if (!p->argv[i]) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    p->argc = i + 1;
  }
  return UTIL_OK;
}

/* The local part of io_prov_create (everything but the host gathering). */
static int io_prov_init_local(io_prov *p, const char *path, int argc, char **argv) {
  p->start = time(NULL);
  p->t_start = util_wtime();
  p->ranks = util_size();
  if (!getcwd(p->cwd, sizeof p->cwd)) p->cwd[0] = 0;
  p->path = io_prov_strdup(path);
  if (!p->path) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  UTIL_CHECK(io_prov_copy_args(p, argc, argv));
  return UTIL_OK;
}

int io_prov_create(const char *path, int argc, char **argv, io_prov **out) {
  *out = NULL;
  io_prov *p = util_calloc(1, sizeof *p);
  int st = p ? io_prov_init_local(p, path, argc, argv) : UTIL_ERR_MEMORY;
  st = util_agree(st);
  if (!st) st = util_agree(io_prov_gather_hosts(p)); /* collective even when it fails on one rank */
  if (st) {
    io_prov_free(&p);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  *out = p;
  return UTIL_OK;
}

void io_prov_free(io_prov **pp) {
  io_prov *p = pp ? *pp : NULL;
  if (!p) return;
  for (int i = 0; i < p->argc; i++) free(p->argv[i]);
  for (int i = 0; i < p->nentries; i++) free(p->entries[i].s);
  free(p->argv), free(p->entries), free(p->hosts), free(p->path), free(p->status);
  free(p);
  *pp = NULL;
}

/* ---- caller values ----------------------------------------------------------------------------- */

static int io_prov_is_reserved(const char *name, size_t len) {
  for (size_t i = 0; i < sizeof io_prov_reserved / sizeof *io_prov_reserved; i++)
    if (strlen(io_prov_reserved[i]) == len && !strncmp(io_prov_reserved[i], name, len)) return 1;
  return 0;
}

/* A key is [A-Za-z0-9_-]+ with at most one inner dot, shorter than IO_PROV_KEY_MAX. */
static int io_prov_key_valid(const char *key) {
  size_t n = strlen(key), dots = 0;
  if (n == 0 || n >= IO_PROV_KEY_MAX || key[0] == '.' || key[n - 1] == '.') return 0;
  for (size_t i = 0; i < n; i++) {
    char c = key[i];
    int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (c == '.') dots++;
    else if (!ok) return 0;
  }
  return dots <= 1;
}

/* 1 if key clashes with an entry other than itself: a plain key named like a group or vice versa. */
static int io_prov_key_clashes(const io_prov *p, const char *key) {
  size_t g = io_prov_group_length(key);
  for (int i = 0; i < p->nentries; i++) {
    const char *k = p->entries[i].key;
    size_t gk = io_prov_group_length(k);
    if (!g && gk && strlen(key) == gk && !strncmp(k, key, gk)) return 1;
    if (g && !gk && strlen(k) == g && !strncmp(k, key, g)) return 1;
  }
  return 0;
}

/* *out = the entry for key: the existing one (its old string freed) or a new one appended. */
static int io_prov_entry_for(io_prov *p, const char *key, io_prov_entry **out) {
  size_t g = io_prov_group_length(key);
  if (!io_prov_key_valid(key) || io_prov_is_reserved(key, g ? g : strlen(key)))
    return UTIL_ERROR(UTIL_ERR_INPUT, "provenance key '%s' is invalid or reserved (use [A-Za-z0-9_-] with one "
                      "optional '.' for a group, not a fixed field name)", key);
  for (int i = 0; i < p->nentries; i++)
    if (!strcmp(p->entries[i].key, key)) {
      free(p->entries[i].s);
      p->entries[i].s = NULL;
      *out = &p->entries[i];
      return UTIL_OK;
    }
  if (io_prov_key_clashes(p, key))
    return UTIL_ERROR(UTIL_ERR_INPUT, "provenance key '%s' clashes with a group or value of the same name", key);
  if (p->nentries == p->capacity) {
    int cap = p->capacity ? 2 * p->capacity : 16;
    io_prov_entry *e = util_realloc(p->entries, (size_t)cap, sizeof *e);
    if (!e) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    p->entries = e, p->capacity = cap;
  }
  io_prov_entry *e = &p->entries[p->nentries++];
  memset(e, 0, sizeof *e);
  snprintf(e->key, sizeof e->key, "%s", key);
  *out = e;
  return UTIL_OK;
}

int io_prov_set_int(io_prov *p, const char *key, int64_t value) {
  io_prov_entry *e = NULL;
  UTIL_CHECK(io_prov_entry_for(p, key, &e));
  e->type = IO_PROV_INT, e->i = value;
  return UTIL_OK;
}

int io_prov_set_double(io_prov *p, const char *key, double value) {
  io_prov_entry *e = NULL;
  UTIL_CHECK(io_prov_entry_for(p, key, &e));
  e->type = IO_PROV_DOUBLE, e->d = value;
  return UTIL_OK;
}

int io_prov_set_string(io_prov *p, const char *key, const char *value) {
  io_prov_entry *e = NULL;
  UTIL_CHECK(io_prov_entry_for(p, key, &e));
  e->type = IO_PROV_STRING;
  e->s = io_prov_strdup(value ? value : "");
  if (!e->s) {
    e->type = IO_PROV_INT, e->i = 0;
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}

/* ---- writing ----------------------------------------------------------------------------------- */

int io_prov_write(io_prov *p) {
  p->elapsed = util_wtime() - p->t_start;
  int st = util_rank() == 0 ? io_prov_atomic_write(p->path, io_prov_json_writer, p, "run_json") : UTIL_OK;
  st = util_agree(st);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* The default status text of an exit status (see io_prov_finish). */
static const char *io_prov_default_status(int exit_status, char *buf, size_t n) {
  switch (exit_status) {
  case UTIL_EXIT_OK: return "completed";
  case UTIL_EXIT_USAGE: return "input error";
  case UTIL_EXIT_SIGNAL:
    snprintf(buf, n, "stopped by signal %s", util_signal_name(util_signal_stopped()));
    return buf;
  default: return "failed";
  }
}

/* 1 if the caller set key. */
static int io_prov_has(const io_prov *p, const char *key) {
  for (int i = 0; i < p->nentries; i++)
    if (!strcmp(p->entries[i].key, key)) return 1;
  return 0;
}

/* Set status, exit status, end time and (failures) the error cause. */
static int io_prov_set_end(io_prov *p, int exit_status, const char *status_text) {
  char buf[64];
  const char *text = status_text ? status_text : io_prov_default_status(exit_status, buf, sizeof buf);
  free(p->status);
  p->status = io_prov_strdup(text);
  if (!p->status) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  p->finished = 1, p->exit_status = exit_status, p->end = time(NULL);
  if (exit_status != UTIL_EXIT_OK && exit_status != UTIL_EXIT_SIGNAL && !io_prov_has(p, "error"))
    UTIL_CHECK(io_prov_set_string(p, "error", util_error_cause()));
  return UTIL_OK;
}

int io_prov_finish(io_prov *p, int exit_status, const char *status_text) {
  char *saved = exit_status != UTIL_EXIT_OK ? io_prov_strdup(util_error_message()) : NULL;
  int st = util_agree(io_prov_set_end(p, exit_status, status_text));
  if (!st) st = io_prov_write(p);
  if (st && saved) { /* a failed run: keep its own error as the one reported */
    util_log(UTIL_LOG_WARN, "could not record the end of the run in %s: %s", p->path, util_error_cause());
    util_error_set_message(saved);
    free(saved);
    return st;
  }
  free(saved);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
