/* la_umfpack: UMFPACK (SuiteSparse, umfpack_dl_* = double values, SuiteSparse_long indices) behind a
 * small C interface for the shim; see la_umfpack.h. UMFPACK requires the row indices of each CSC
 * column in ascending order without duplicates, i.e. (our CSR) sorted column indices per row, so
 * rows are sorted once at factor time and a permutation remembers where each caller value goes. */
#include "la/la_umfpack.h"
#include "util/util.h"
#include <stdlib.h>
#include <string.h>
#include <umfpack.h>

struct la_umfpack_s {
  SuiteSparse_long n;
  SuiteSparse_long *ap; /* CSR row pointers = CSC column pointers of A^T */
  SuiteSparse_long *ai; /* sorted column indices per row */
  double *ax;           /* values in sorted order */
  SuiteSparse_long *perm; /* ax[k] = caller_vals[perm[k]] */
  void *symbolic;
  void *numeric;
  double control[UMFPACK_CONTROL];
};

typedef struct {
  SuiteSparse_long col;
  SuiteSparse_long pos;
} la_umf_entry;

static int la_umf_cmp(const void *a, const void *b) {
  const la_umf_entry *x = a, *y = b;
  return (x->col > y->col) - (x->col < y->col);
}

/* Sort each row by column, fill ai and perm; duplicates are an input error. */
static int la_umf_sort_rows(la_umfpack *u, const int64_t *cols) {
  SuiteSparse_long maxlen = 0;
  for (SuiteSparse_long i = 0; i < u->n; i++)
    if (u->ap[i + 1] - u->ap[i] > maxlen) maxlen = u->ap[i + 1] - u->ap[i];
  la_umf_entry *tmp;
  UTIL_ALLOC(tmp, maxlen > 0 ? maxlen : 1);
  for (SuiteSparse_long i = 0; i < u->n; i++) {
    SuiteSparse_long b = u->ap[i], len = u->ap[i + 1] - b;
    for (SuiteSparse_long k = 0; k < len; k++) {
      if (cols[b + k] < 0 || cols[b + k] >= u->n) {
        free(tmp);
        return UTIL_ERROR(UTIL_ERR_INPUT, "UMFPACK: row %ld has column index %ld outside [0, %ld)",
                          (long)i, (long)cols[b + k], (long)u->n);
      }
      tmp[k].col = cols[b + k];
      tmp[k].pos = b + k;
    }
    qsort(tmp, (size_t)len, sizeof *tmp, la_umf_cmp);
    for (SuiteSparse_long k = 0; k < len; k++) {
      if (k > 0 && tmp[k].col == tmp[k - 1].col) {
        long dup = (long)tmp[k].col;
        free(tmp);
        return UTIL_ERROR(UTIL_ERR_INPUT, "UMFPACK: duplicate column %ld in row %ld", dup, (long)i);
      }
      u->ai[b + k] = tmp[k].col;
      u->perm[b + k] = tmp[k].pos;
    }
  }
  free(tmp);
  return 0;
}

static int la_umf_numeric(la_umfpack *u, const double *vals) {
  SuiteSparse_long nnz = u->ap[u->n];
  for (SuiteSparse_long k = 0; k < nnz; k++) u->ax[k] = vals[u->perm[k]];
  if (u->numeric) umfpack_dl_free_numeric(&u->numeric);
  double info[UMFPACK_INFO];
  SuiteSparse_long st = umfpack_dl_numeric(u->ap, u->ai, u->ax, u->symbolic, &u->numeric, u->control, info);
  if (st == UMFPACK_WARNING_singular_matrix)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "UMFPACK: matrix (n = %ld) is singular", (long)u->n);
  if (st != UMFPACK_OK)
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "umfpack_dl_numeric failed with status %ld", (long)st);
  return 0;
}

int la_umfpack_factor(int n, const int64_t *rowptr, const int64_t *cols, const double *vals, la_umfpack **out) {
  *out = NULL;
  if (n < 0) return UTIL_ERROR(UTIL_ERR_INPUT, "UMFPACK: negative size %d", n);
  la_umfpack *u;
  UTIL_CALLOC(u, 1);
  u->n = n;
  SuiteSparse_long nnz = rowptr[n];
  u->ap = util_malloc((size_t)n + 1, sizeof *u->ap);
  u->ai = util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof *u->ai);
  u->ax = util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof *u->ax);
  u->perm = util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof *u->perm);
  int st = 0;
  if (!u->ap || !u->ai || !u->ax || !u->perm) {
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    goto fail;
  }
  for (int i = 0; i <= n; i++) u->ap[i] = rowptr[i];
  UTIL_CHECK_GOTO(st, la_umf_sort_rows(u, cols), fail);
  umfpack_dl_defaults(u->control);
  double info[UMFPACK_INFO];
  /* The CSR of A is the CSC of A^T: factor A^T, solve with UMFPACK_At. */
  SuiteSparse_long us = umfpack_dl_symbolic(u->n, u->n, u->ap, u->ai, NULL, &u->symbolic, u->control, info);
  if (us != UMFPACK_OK) {
    st = UTIL_ERROR(UTIL_ERR_LIBRARY, "umfpack_dl_symbolic failed with status %ld (n = %d, nnz = %ld)",
                    (long)us, n, (long)nnz);
    goto fail;
  }
  UTIL_CHECK_GOTO(st, la_umf_numeric(u, vals), fail);
  *out = u;
  return 0;
fail:
  la_umfpack_destroy(&u);
  return st;
}

int la_umfpack_refactor(la_umfpack *u, const double *vals) {
  UTIL_CHECK(la_umf_numeric(u, vals));
  return 0;
}

int la_umfpack_solve(la_umfpack *u, const double *b, double *x) {
  double info[UMFPACK_INFO];
  SuiteSparse_long st = umfpack_dl_solve(UMFPACK_At, u->ap, u->ai, u->ax, x, b, u->numeric, u->control, info);
  if (st != UMFPACK_OK) return UTIL_ERROR(UTIL_ERR_LIBRARY, "umfpack_dl_solve failed with status %ld", (long)st);
  return 0;
}

void la_umfpack_destroy(la_umfpack **u) {
  if (!u || !*u) return;
  if ((*u)->numeric) umfpack_dl_free_numeric(&(*u)->numeric);
  if ((*u)->symbolic) umfpack_dl_free_symbolic(&(*u)->symbolic);
  free((*u)->ap);
  free((*u)->ai);
  free((*u)->ax);
  free((*u)->perm);
  free(*u);
  *u = NULL;
}
