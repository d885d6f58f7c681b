/* io/csv: rank-0 CSV logs (per-step iteration counts, residuals, timings, probes); docs/output.md.
 *
 * Format: a header line with the column names as given ("col1,col2,..."), then one line per
 * io_csv_row with exactly as many comma-separated values. Values are printed with full double
 * precision (%.17g, so they read back bit-identically); values that are integers (|v| < 1e15)
 * are printed as integers ("3", not "3.0000000000000000"). The stream is flushed after every row,
 * so an interrupted run leaves only complete rows (an incomplete last line found when appending
 * is cut off).
 *
 * Only rank 0 touches the file. io_csv_open is collective (every rank gets the same status);
 * io_csv_row and io_csv_close are local: on ranks other than 0 they only check their arguments. */
#ifndef LAMINA_IO_CSV_H
#define LAMINA_IO_CSV_H

#include <stdint.h>

typedef struct io_csv io_csv;

/* Collective. Open `path` (its parent directories are created). append = 0: truncate and write
 * the header. append = 1: keep existing rows if the file exists and its header equals `header`
 * (else UTIL_ERR_INPUT naming both headers); write the header if the file is new or empty.
 * Errors: UTIL_ERR_IO naming the path, UTIL_ERR_INPUT for an empty header or one with a newline. */
__attribute__((warn_unused_result)) int io_csv_open(const char *path, const char *header, int append, io_csv **out);

/* Collective. Restart: keep the header and the complete rows of path whose first column is <= last (the
 * step, or the time, of the checkpoint), dropping the later rows of an interrupted run; the file is
 * rewritten atomically (tmp + rename). A missing file is left missing. Then open it with append = 1. */
int io_csv_truncate_after(const char *path, double last) __attribute__((warn_unused_result));

/* Write one row of n values (n must equal the number of header columns, else UTIL_ERR_INPUT). */
__attribute__((warn_unused_result)) int io_csv_row(io_csv *f, int n, const double *vals);

/* Number of columns of the header. */
int io_csv_ncols(const io_csv *f);

/* Close and free (sets *f = NULL; no-op for NULL). */
__attribute__((warn_unused_result)) int io_csv_close(io_csv **f);

/* Restart (rank 0 only, read-only): what the log `path` holds, for the checks of solver/run.c before
 * io_csv_truncate_after (docs/running.md "Checkpoint and restart"). A missing file gives exists = 0 and
 * UTIL_OK; a file that cannot be read, UTIL_ERR_IO naming it. Rows are the complete (newline-terminated)
 * lines after the header whose first value parses; `kept` of them have a first value <= last (relative
 * slack 1e-12). col >= 0: col_last is the first value of the last kept row whose column col is > 0. */
typedef struct {
  int exists, header;  /* the file exists; its first line is complete */
  int torn;            /* an incomplete last line (a run killed in the middle of a row) */
  int increasing;      /* the kept rows' first values strictly increase */
  int64_t bytes;       /* bytes read */
  int64_t rows, kept;  /* complete data rows; those with first value <= last */
  int64_t unparsed;    /* complete lines after the header whose first value is not a number */
  double last_value;   /* first value of the last complete row (-HUGE_VAL: none) */
  double kept_first, kept_last; /* first values of the first and last kept rows (-HUGE_VAL: none) */
  double col_last;     /* see above (-HUGE_VAL: none) */
} io_csv_tail;
__attribute__((warn_unused_result)) int io_csv_scan(const char *path, double last, int col, io_csv_tail *t);

#endif
