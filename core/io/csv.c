/* io/csv: rank-0 CSV logs (see csv.h and docs/output.md). */
#define _POSIX_C_SOURCE 200809L
#include "io/csv.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

#include "util/util.h"

#define IO_CSV_PATH_MAX 4096

struct io_csv {
  FILE *fp; /* rank 0 only */
  int ncol;
  long good_end; /* file size after the last complete row (rank 0) */
  int failed;    /* a row could not be written: the close cuts the file back to good_end */
  char path[IO_CSV_PATH_MAX];
};

int io_csv_ncols(const io_csv *f) { return f ? f->ncol : 0; }

static int io_csv_count_cols(const char *header) {
  int n = 1;
  for (const char *p = header; *p; p++) n += *p == ',';
  return n;
}

/* mkdir -p of the directory part of path (nothing for a bare file name). */
static int io_csv_make_parent(const char *path) {
  char dir[IO_CSV_PATH_MAX];
  snprintf(dir, sizeof dir, "%s", path);
  char *slash = strrchr(dir, '/');
  if (!slash || slash == dir) return UTIL_OK;
  *slash = 0;
  UTIL_CHECK(util_mkdir_p(dir));
  return UTIL_OK;
}

/* Cut an incomplete last line (a run killed in the middle of a row) so appended rows stay
 * aligned. fp is open for reading and writing. */
static int io_csv_trim_partial(FILE *fp, const char *path) {
  if (fseek(fp, 0, SEEK_END)) return UTIL_ERROR(UTIL_ERR_IO, "cannot seek '%s'", path);
  long end = ftell(fp), pos = end;
  while (pos > 0) {
    if (fseek(fp, pos - 1, SEEK_SET)) return UTIL_ERROR(UTIL_ERR_IO, "cannot seek '%s'", path);
    if (fgetc(fp) == '\n') break;
    pos--;
  }
  if (pos < end && ftruncate(fileno(fp), pos))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot truncate '%s': %s", path, strerror(errno));
  if (fseek(fp, 0, SEEK_END)) return UTIL_ERROR(UTIL_ERR_IO, "cannot seek '%s'", path);
  return UTIL_OK;
}

/* Append mode on an existing file: compare the header line, trim a partial row. Returns 1 in
 * *has_header if the file already had one. */
static int io_csv_check_existing(FILE *fp, const char *path, const char *header, int *has_header) {
  char line[8192];
  *has_header = 0;
  if (!fgets(line, sizeof line, fp)) return UTIL_OK; /* empty file */
  line[strcspn(line, "\r\n")] = 0;
  if (strcmp(line, header) != 0)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "cannot append to '%s': its header '%s' differs from the expected '%s'",
                      path, line, header);
  *has_header = 1;
  UTIL_CHECK(io_csv_trim_partial(fp, path));
  return UTIL_OK;
}

static int io_csv_open_local(io_csv *f, const char *header, int append) {
  UTIL_CHECK(io_csv_make_parent(f->path));
  int has_header = 0;
  if (append) f->fp = fopen(f->path, "r+");
  if (f->fp) {
    UTIL_CHECK(io_csv_check_existing(f->fp, f->path, header, &has_header));
  } else {
    f->fp = fopen(f->path, "w");
    if (!f->fp)
      return UTIL_ERROR(UTIL_ERR_IO, "cannot open CSV file '%s' for writing: %s", f->path,
                        strerror(errno));
  }
  if (!has_header && fprintf(f->fp, "%s\n", header) < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "cannot write the header of '%s'", f->path);
  if (fflush(f->fp)) return UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': %s", f->path, strerror(errno));
  f->good_end = ftell(f->fp);
  return UTIL_OK;
}

int io_csv_open(const char *path, const char *header, int append, io_csv **out) {
  io_csv *f = NULL;
  int st = UTIL_OK;
  *out = NULL;
  if (!path || !*path || strlen(path) >= IO_CSV_PATH_MAX)
    st = UTIL_ERROR(UTIL_ERR_INPUT, "CSV: empty or too long path '%s'", path ? path : "(null)");
  else if (!header || !*header || strpbrk(header, "\r\n"))
    st = UTIL_ERROR(UTIL_ERR_INPUT, "CSV '%s': header must be one non-empty line", path);
  else if (!(f = util_calloc(1, sizeof *f)))
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  if (!st) {
    snprintf(f->path, sizeof f->path, "%s", path);
    f->ncol = io_csv_count_cols(header);
    if (util_rank() == 0) st = io_csv_open_local(f, header, append);
  }
  st = util_agree(st);
  if (st) {
    if (f && f->fp) fclose(f->fp);
    free(f);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  *out = f;
  return UTIL_OK;
}

/* One value: integers as integers, everything else with 17 significant digits (round trip). */
static int io_csv_value(FILE *fp, double v) {
  if (isfinite(v) && v == floor(v) && fabs(v) < 1e15)
    return fprintf(fp, "%lld", (long long)v);
  return fprintf(fp, "%.17g", v);
}

int io_csv_row(io_csv *f, int n, const double *vals) {
  if (!f) return UTIL_ERROR(UTIL_ERR_INPUT, "CSV: NULL file");
  if (n != f->ncol || (n > 0 && !vals))
    return UTIL_ERROR(UTIL_ERR_INPUT, "CSV '%s': row has %d values, the header has %d columns",
                      f->path, n, f->ncol);
  if (!f->fp) return UTIL_OK; /* not rank 0 */
  int bad = 0;
  for (int i = 0; i < n; i++) {
    if (i && fputc(',', f->fp) == EOF) bad = 1;
    if (io_csv_value(f->fp, vals[i]) < 0) bad = 1;
  }
  int err = fputc('\n', f->fp) == EOF || fflush(f->fp) || bad ? errno : util_fault_io("csv");
  if (err || bad) { /* docs/running.md "I/O errors": the close drops the torn row */
    f->failed = 1;
    return UTIL_ERROR(UTIL_ERR_IO, "cannot write a row to '%s': %s", f->path, strerror(err ? err : EIO));
  }
  f->good_end = ftell(f->fp);
  return UTIL_OK;
}

int io_csv_close(io_csv **pf) {
  if (!pf || !*pf) return UTIL_OK;
  io_csv *f = *pf;
  int st = UTIL_OK;
  if (f->fp && f->failed) { /* after a failed row: keep the complete rows only (the error is reported) */
    fclose(f->fp);
    if (f->good_end >= 0 && truncate(f->path, f->good_end))
      util_log(UTIL_LOG_WARN, "cannot cut '%s' back to its complete rows: %s", f->path, strerror(errno));
  } else if (f->fp && fclose(f->fp)) {
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot close '%s': %s", f->path, strerror(errno));
  }
  free(f);
  *pf = NULL;
  return st;
}

/* ---- restart: drop the rows after the checkpoint ------------------------------------------------ */
/* Rank 0: copy the header and every complete row whose first value is <= last (relative slack 1e-12)
 * to <path>.tmp, then rename it over path. A missing file is not an error (nothing to keep). */
static int io_csv_truncate_local(const char *path, double last) {
  FILE *in = fopen(path, "r");
  if (!in) return UTIL_OK;
  char tmp[IO_CSV_PATH_MAX + 8], line[16384];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  FILE *out = fopen(tmp, "w");
  if (!out) {
    fclose(in);
    return UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': %s", tmp, strerror(errno));
  }
  double slack = 1e-12 * fabs(last) + 1e-300;
  for (int k = 0; fgets(line, sizeof line, in); k++) {
    size_t n = strlen(line);
    if (n == 0 || line[n - 1] != '\n') break; /* a partial last row */
    char *end = NULL;
    double v = strtod(line, &end);
    if (k == 0 || (end != line && v <= last + slack)) fputs(line, out);
  }
  fclose(in);
  int bad = fflush(out) != 0 || fsync(fileno(out)) != 0;
  bad |= fclose(out) != 0;
  if (bad || rename(tmp, path))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot rewrite '%s' for the restart: %s", path, strerror(errno));
  return UTIL_OK;
}

int io_csv_truncate_after(const char *path, double last) {
  int st = util_rank() == 0 ? io_csv_truncate_local(path, last) : UTIL_OK;
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

/* ---- restart: what a log holds up to the checkpoint (docs/running.md "Checkpoint and restart") ---- */
/* The first value of a complete row, and the value of column col (col < 0: none) into *cv. 0 if the first
 * value does not parse. */
static int io_csv_row_values(const char *line, int col, double *first, double *cv) {
  char *end = NULL;
  *first = strtod(line, &end);
  if (end == line) return 0;
  *cv = 0;
  const char *p = line;
  for (int k = 0; col >= 0 && k < col && p; k++) {
    p = strchr(p, ',');
    if (p) p++;
  }
  if (col >= 0 && p) *cv = strtod(p, NULL);
  return 1;
}

/* Fold one complete data row into t (rows after `last` only move last_value). */
static void io_csv_scan_row(io_csv_tail *t, const char *line, double last, double slack, int col) {
  double v, cv;
  if (!io_csv_row_values(line, col, &v, &cv)) {
    t->unparsed++;
    return;
  }
  t->rows++;
  t->last_value = v;
  if (!(v <= last + slack)) return;
  if (t->kept > 0 && !(v > t->kept_last)) t->increasing = 0;
  if (t->kept == 0) t->kept_first = v;
  t->kept++;
  t->kept_last = v;
  if (cv > 0) t->col_last = v;
}

int io_csv_scan(const char *path, double last, int col, io_csv_tail *t) {
  memset(t, 0, sizeof *t);
  t->last_value = t->kept_last = t->kept_first = t->col_last = -HUGE_VAL;
  t->increasing = 1;
  FILE *in = fopen(path, "r");
  if (!in) {
    if (errno == ENOENT) return UTIL_OK;
    return UTIL_ERROR(UTIL_ERR_IO, "restart: cannot read '%s': %s", path, strerror(errno));
  }
  t->exists = 1;
  char line[16384];
  double slack = 1e-12 * fabs(last) + 1e-300;
  for (int k = 0; fgets(line, sizeof line, in); k++) {
    size_t n = strlen(line);
    t->bytes += (int64_t)n;
    if (line[n - 1] != '\n') { /* a torn last line (or one longer than any row lamina writes) */
      t->torn = 1;
      continue;
    }
    if (k == 0) t->header = 1;
    else io_csv_scan_row(t, line, last, slack, col);
  }
  int bad = ferror(in);
  fclose(in);
  if (bad) return UTIL_ERROR(UTIL_ERR_IO, "restart: cannot read '%s': %s", path, strerror(errno));
  return UTIL_OK;
}
