/* la_chol: sparse Cholesky block solves with CHOLMOD (cholmod_l_*, SuiteSparse_long indices, supernodal).
 * See la_chol.h for the method: y_D = x_D, y_I = A_II^-1 (x_I - A_ID x_D), A_II = L L^T.
 *
 * Pipeline of la_chol_create:
 *   la_mat_extract_csr (owned rows, global columns)
 *   -> a square local CSR `chol_csr` with 0-based columns: the owned block (1 rank or local = 1) or the
 *      whole matrix gathered on rank 0 (local = 0 on more ranks);
 *   -> optionally the scalar matrix of component 0 (scalar_components = k, verified);
 *   -> split into Dirichlet rows D and interior rows I, symmetry check of A_II, A_ID kept for the apply;
 *   -> lower triangle of A_II in CSC -> cholmod_l_analyze (ordering) -> cholmod_l_factorize.
 * The substructured mode (schur = 1) instead gathers the matrix once to partition it (METIS), moves every
 * part to its rank and factorises it there with its interface last (section "substructured exact solve").
 * MPI is used directly (util_comm) for the gathered and the substructured modes. */
#include "la/la_chol.h"

#include <limits.h>
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <metis.h>
#include <suitesparse/cholmod.h>

#include "util/util.h"

#define CHOL_SYM_RTOL 1e-12 /* symmetry / identical-blocks tolerance, relative to max |a_ij| */

/* Square CSR with 0-based local columns; gid[i] (optional) names row i in messages. */
typedef struct {
  int64_t n;
  int64_t *rp, *ci;
  double *v;
  int64_t *gid;
} chol_csr;

/* One factorised system: A (n x n, k interleaved right-hand sides) split into D and I. */
typedef struct {
  int64_t n, ni, nd;
  int k;
  int64_t *inter;   /* interior index p -> system row */
  int64_t *dir;     /* Dirichlet rows */
  chol_csr aid;     /* A_ID: row p = interior p, columns = system rows in D */
  cholmod_common cm;
  int cm_started;
  cholmod_factor *L;
  cholmod_dense *B, *X, *Y, *E; /* solve2 workspaces, reused across applies */
} chol_sys;

enum { CHOL_MODE_LOCAL = 0, CHOL_MODE_GATHER = 1, CHOL_MODE_SCHUR = 2 };

struct chol_dd_s;
struct chol_rp_s;

struct la_chol_s {
  int mode;
  struct chol_dd_s *dd; /* substructured mode (la_chol_params.schur): the solve in the new layout */
  struct chol_rp_s *rp; /* and the move between the owned rows and that layout */
  int nlocal;       /* owned rows of the la_mat (length of x and y) */
  chol_sys *sys;    /* NULL on ranks != 0 in the gathered mode */
  int *counts, *displs; /* gathered mode, rank 0: rows per rank */
  int64_t nglobal;
  double *xg, *yg;  /* gathered mode, rank 0: the whole x and y */
  la_chol_stats st;
};

/* ---- small CSR helpers ---------------------------------------------------------------------------- */
static void csr_free(chol_csr *a) {
  free(a->rp), free(a->ci), free(a->v), free(a->gid);
  memset(a, 0, sizeof *a);
}

static int csr_alloc(chol_csr *a, int64_t n, int64_t nnz) {
  memset(a, 0, sizeof *a);
  a->n = n;
  a->rp = util_calloc((size_t)n + 1, sizeof *a->rp);
  a->ci = util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof *a->ci);
  a->v = util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof *a->v);
  if (!a->rp || !a->ci || !a->v) {
    csr_free(a);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for a CSR of %lld rows, %lld entries", (long long)n,
                      (long long)nnz);
  }
  return UTIL_OK;
}

typedef struct {
  int64_t c;
  double v;
} chol_entry;

static int entry_cmp(const void *a, const void *b) {
  const chol_entry *x = a, *y = b;
  return (x->c > y->c) - (x->c < y->c);
}

/* Sort the columns of every row ascending (in place); a duplicate column is an internal error. */
static int csr_sort_rows(chol_csr *a) {
  int64_t maxlen = 1;
  for (int64_t i = 0; i < a->n; i++)
    if (a->rp[i + 1] - a->rp[i] > maxlen) maxlen = a->rp[i + 1] - a->rp[i];
  chol_entry *t;
  UTIL_ALLOC(t, maxlen);
  for (int64_t i = 0; i < a->n; i++) {
    int64_t b = a->rp[i], len = a->rp[i + 1] - b;
    for (int64_t k = 0; k < len; k++) t[k] = (chol_entry){a->ci[b + k], a->v[b + k]};
    qsort(t, (size_t)len, sizeof *t, entry_cmp);
    for (int64_t k = 0; k < len; k++) {
      if (k > 0 && t[k].c == t[k - 1].c) {
        long long dup = (long long)t[k].c;
        free(t);
        return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_chol: duplicate column %lld in row %lld", dup, (long long)i);
      }
      a->ci[b + k] = t[k].c, a->v[b + k] = t[k].v;
    }
  }
  free(t);
  return UTIL_OK;
}

/* a_ij of a row-sorted CSR (0 if not stored), by binary search in row i. */
static double csr_get(const chol_csr *a, int64_t i, int64_t j) {
  int64_t lo = a->rp[i], hi = a->rp[i + 1] - 1;
  while (lo <= hi) {
    int64_t m = lo + (hi - lo) / 2;
    if (a->ci[m] == j) return a->v[m];
    if (a->ci[m] < j) lo = m + 1;
    else hi = m - 1;
  }
  return 0.0;
}

static double csr_maxabs(const chol_csr *a) {
  double m = 0;
  for (int64_t k = 0; k < a->rp[a->n]; k++) m = fmax(m, fabs(a->v[k]));
  return m;
}

static long long row_name(const chol_csr *a, int64_t i) { return a->gid ? (long long)a->gid[i] : (long long)i; }

/* ---- scalar components: A = k identical decoupled blocks interleaved node-major ------------------ */
/* 1 if every stored a_rq with r % k != q % k is zero (decoupled components). */
static int scalar_decoupled(const chol_csr *a, int k) {
  for (int64_t r = 0; r < a->n; r++)
    for (int64_t e = a->rp[r]; e < a->rp[r + 1]; e++)
      if (a->ci[e] % k != r % k && a->v[e] != 0.0) {
        util_log(UTIL_LOG_DEBUG, "la_chol: components coupled: a(%lld, %lld) = %g; full factorisation",
                 row_name(a, r), (long long)a->ci[e], a->v[e]);
        return 0;
      }
  return 1;
}

/* s = the scalar matrix of component c: s_ij = a(k i + c, k j + c) (rows sorted). */
static int scalar_extract(const chol_csr *a, int k, int c, chol_csr *s) {
  int64_t ns = a->n / k, nnz = 0;
  for (int64_t i = 0; i < ns; i++)
    for (int64_t e = a->rp[k * i + c]; e < a->rp[k * i + c + 1]; e++) nnz += a->ci[e] % k == c;
  UTIL_CHECK(csr_alloc(s, ns, nnz));
  nnz = 0;
  for (int64_t i = 0; i < ns; i++) {
    for (int64_t e = a->rp[k * i + c]; e < a->rp[k * i + c + 1]; e++)
      if (a->ci[e] % k == c) s->ci[nnz] = a->ci[e] / k, s->v[nnz++] = a->v[e];
    s->rp[i + 1] = nnz;
  }
  if (a->gid) {
    s->gid = util_malloc(ns > 0 ? (size_t)ns : 1, sizeof *s->gid);
    if (!s->gid) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
    for (int64_t i = 0; i < ns; i++) s->gid[i] = a->gid[k * i + c];
  }
  return csr_sort_rows(s);
}

/* max_ij |s_ij - t_ij| over the union of the patterns of two row-sorted CSRs of equal size. */
static double csr_maxdiff(const chol_csr *s, const chol_csr *t) {
  double d = 0;
  for (int64_t i = 0; i < s->n; i++) {
    int64_t p = s->rp[i], q = t->rp[i];
    while (p < s->rp[i + 1] || q < t->rp[i + 1]) {
      int64_t cs = p < s->rp[i + 1] ? s->ci[p] : INT64_MAX, ct = q < t->rp[i + 1] ? t->ci[q] : INT64_MAX;
      double vs = cs <= ct ? s->v[p] : 0.0, vt = ct <= cs ? t->v[q] : 0.0;
      d = fmax(d, fabs(vs - vt));
      p += cs <= ct, q += ct <= cs;
    }
  }
  return d;
}

/* If a is k identical decoupled blocks, *s = the component-0 block and *ok = 1; otherwise *ok = 0. */
static int scalar_try(const chol_csr *a, int k, chol_csr *s, int *ok) {
  *ok = 0;
  if (a->n % k) {
    util_log(UTIL_LOG_DEBUG, "la_chol: %lld rows are not a multiple of %d components; full factorisation",
             (long long)a->n, k);
    return UTIL_OK;
  }
  if (!scalar_decoupled(a, k)) return UTIL_OK;
  UTIL_CHECK(scalar_extract(a, k, 0, s));
  double tol = CHOL_SYM_RTOL * csr_maxabs(a);
  for (int c = 1; c < k; c++) {
    chol_csr t;
    int st = scalar_extract(a, k, c, &t);
    double d = st ? 0 : csr_maxdiff(s, &t);
    csr_free(&t);
    if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
    if (d > tol) {
      util_log(UTIL_LOG_DEBUG, "la_chol: component %d differs from component 0 by %.3e (> %.3e); full factorisation",
               c, d, tol);
      csr_free(s);
      return UTIL_OK;
    }
  }
  *ok = 1;
  return UTIL_OK;
}

/* ---- Dirichlet split and symmetry ---------------------------------------------------------------- */
/* Row i is e_i^T: its diagonal is exactly 1 and every other stored entry is exactly 0. */
static int is_identity_row(const chol_csr *a, int64_t i) {
  int diag = 0;
  for (int64_t e = a->rp[i]; e < a->rp[i + 1]; e++) {
    if (a->ci[e] == i) diag = a->v[e] == 1.0;
    else if (a->v[e] != 0.0) return 0;
  }
  return diag;
}

/* Fill sys->inter, sys->dir; pos[i] = interior index of row i or -1. */
static int split_dirichlet(const chol_csr *a, chol_sys *sys, int64_t *pos) {
  sys->ni = sys->nd = 0;
  for (int64_t i = 0; i < a->n; i++) {
    int d = is_identity_row(a, i);
    pos[i] = d ? -1 : sys->ni;
    sys->nd += d, sys->ni += !d;
  }
  UTIL_ALLOC(sys->inter, sys->ni + 1);
  UTIL_ALLOC(sys->dir, sys->nd + 1);
  for (int64_t i = 0, p = 0, d = 0; i < a->n; i++) {
    if (pos[i] < 0) sys->dir[d++] = i;
    else sys->inter[p++] = i;
  }
  return UTIL_OK;
}

/* a_II (interior rows and columns, renumbered, rows sorted) and a_ID (interior rows, D columns in system
 * numbering) from a row-sorted a and pos. Stored zeros are dropped (but the diagonal): they would only add
 * fill to L (e.g. the zero blocks between the components of a vector Laplacian). */
static int split_blocks(const chol_csr *a, const chol_sys *sys, const int64_t *pos, chol_csr *aii, chol_csr *aid) {
  int64_t nii = 0, nid = 0;
  for (int64_t p = 0; p < sys->ni; p++)
    for (int64_t e = a->rp[sys->inter[p]]; e < a->rp[sys->inter[p] + 1]; e++) {
      if (pos[a->ci[e]] >= 0) nii += a->v[e] != 0.0 || pos[a->ci[e]] == p;
      else nid += a->v[e] != 0.0;
    }
  UTIL_CHECK(csr_alloc(aii, sys->ni, nii));
  int st = csr_alloc(aid, sys->ni, nid);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  nii = nid = 0;
  for (int64_t p = 0; p < sys->ni; p++) {
    for (int64_t e = a->rp[sys->inter[p]]; e < a->rp[sys->inter[p] + 1]; e++) {
      int64_t q = pos[a->ci[e]];
      if (q >= 0 && (a->v[e] != 0.0 || q == p)) aii->ci[nii] = q, aii->v[nii++] = a->v[e];
      else if (a->v[e] != 0.0) aid->ci[nid] = a->ci[e], aid->v[nid++] = a->v[e];
    }
    aii->rp[p + 1] = nii, aid->rp[p + 1] = nid;
  }
  return UTIL_OK;
}

/* Refuse a_II unless |a_ij - a_ji| <= 1e-12 max |a| for every stored (i, j). */
static int check_symmetric(const chol_csr *aii, const chol_sys *sys, const chol_csr *a) {
  double tol = CHOL_SYM_RTOL * csr_maxabs(aii);
  for (int64_t i = 0; i < aii->n; i++)
    for (int64_t e = aii->rp[i]; e < aii->rp[i + 1]; e++) {
      int64_t j = aii->ci[e];
      double d = fabs(aii->v[e] - csr_get(aii, j, i));
      if (d > tol)
        return UTIL_ERROR(UTIL_ERR_INPUT,
                          "la_chol: the matrix without its identity rows is not symmetric: a(%lld, %lld) = %.17g but "
                          "a(%lld, %lld) = %.17g (|difference| %.3e > %.1e x max |a| = %.3e); Cholesky refused",
                          row_name(a, sys->inter[i]), row_name(a, sys->inter[j]), aii->v[e],
                          row_name(a, sys->inter[j]), row_name(a, sys->inter[i]), csr_get(aii, j, i), d,
                          CHOL_SYM_RTOL, tol);
    }
  return UTIL_OK;
}

/* ---- CHOLMOD ------------------------------------------------------------------------------------ */
static const char *ordering_name(int o) {
  switch (o) {
  case CHOLMOD_NATURAL: return "natural";
  case CHOLMOD_GIVEN: return "given";
  case CHOLMOD_AMD: return "AMD";
  case CHOLMOD_METIS: return "METIS";
  case CHOLMOD_NESDIS: return "NESDIS";
  case CHOLMOD_COLAMD: return "COLAMD";
  case CHOLMOD_POSTORDERED: return "postordered";
  default: return "unknown";
  }
}

/* The lower triangle of symmetric a_II in CHOLMOD CSC (stype -1): CSR row p restricted to columns >= p
 * is CSC column p of the lower triangle (a_II = a_II^T). */
static int lower_csc(const chol_csr *aii, chol_sys *sys, cholmod_sparse **out) {
  int64_t nnz = 0;
  for (int64_t p = 0; p < aii->n; p++)
    for (int64_t e = aii->rp[p]; e < aii->rp[p + 1]; e++) nnz += aii->ci[e] >= p;
  cholmod_sparse *s = cholmod_l_allocate_sparse((size_t)aii->n, (size_t)aii->n, (size_t)nnz, 1, 1, -1, CHOLMOD_REAL,
                                                &sys->cm);
  if (!s) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: cholmod_l_allocate_sparse (%lld entries) failed", (long long)nnz);
  SuiteSparse_long *cp = s->p, *ri = s->i;
  double *x = s->x;
  nnz = 0;
  for (int64_t p = 0; p < aii->n; p++) {
    cp[p] = nnz;
    for (int64_t e = aii->rp[p]; e < aii->rp[p + 1]; e++)
      if (aii->ci[e] >= p) ri[nnz] = aii->ci[e], x[nnz++] = aii->v[e];
  }
  cp[aii->n] = nnz;
  *out = s;
  return UTIL_OK;
}

/* Symbolic analysis (fill-reducing ordering chosen by CHOLMOD) and supernodal numeric L L^T. */
/* given: a fill-reducing ordering to use as is (sys->cm set up for it), or NULL for CHOLMOD's choice. */
static int factorise(cholmod_sparse *s, chol_sys *sys, const chol_csr *a, la_chol_stats *st,
                     SuiteSparse_long *given) {
  double t0 = util_wtime();
  sys->L = given ? cholmod_l_analyze_p(s, given, NULL, 0, &sys->cm) : cholmod_l_analyze(s, &sys->cm);
  st->analyse_seconds = util_wtime() - t0;
  if (!sys->L || sys->cm.status < CHOLMOD_OK)
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_analyze failed (status %d, n = %lld)", sys->cm.status,
                      (long long)s->nrow);
  t0 = util_wtime();
  int ok = cholmod_l_factorize(s, sys->L, &sys->cm);
  st->factor_seconds = util_wtime() - t0;
  if (sys->cm.status == CHOLMOD_NOT_POSDEF) {
    size_t m = sys->L->minor;
    const SuiteSparse_long *perm = sys->L->Perm;
    int64_t p = perm && m < s->nrow ? perm[m] : (int64_t)m;
    return UTIL_ERROR(UTIL_ERR_SOLVER,
                      "la_chol: matrix not positive definite: CHOLMOD failed at column %zu of %zu of the permuted "
                      "interior matrix (row %lld of the system, without its %lld identity rows); Cholesky refused",
                      m, (size_t)s->nrow, row_name(a, sys->inter[p]), (long long)sys->nd);
  }
  if (!ok || sys->cm.status < CHOLMOD_OK)
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_factorize failed (status %d)", sys->cm.status);
  cholmod_l_free_work(&sys->cm);
  st->nnz_l = (int64_t)sys->cm.lnz;
  st->factor_flops = sys->cm.fl;
  st->memory_bytes = (int64_t)sys->cm.memory_inuse;
  st->peak_bytes = (int64_t)sys->cm.memory_usage;
  st->supernodal = sys->L->is_super;
  snprintf(st->ordering, sizeof st->ordering, "%s", ordering_name(sys->L->ordering));
  return UTIL_OK;
}

static int sys_start(chol_sys *sys) {
  if (!cholmod_l_start(&sys->cm)) return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_start failed");
  sys->cm_started = 1;
  sys->cm.supernodal = CHOLMOD_SUPERNODAL;
  sys->cm.print = 0; /* errors are reported through util */
  sys->cm.error_handler = NULL;
  return UTIL_OK;
}

static void sys_destroy(chol_sys **ps) {
  chol_sys *s = *ps;
  if (!s) return;
  if (s->cm_started) {
    cholmod_l_free_factor(&s->L, &s->cm);
    cholmod_l_free_dense(&s->B, &s->cm);
    cholmod_l_free_dense(&s->X, &s->cm);
    cholmod_l_free_dense(&s->Y, &s->cm);
    cholmod_l_free_dense(&s->E, &s->cm);
    cholmod_l_finish(&s->cm);
  }
  free(s->inter), free(s->dir);
  csr_free(&s->aid);
  free(s);
  *ps = NULL;
}

/* Split a (row-sorted, k interleaved right-hand sides), check, analyse and factorise its A_II. */
static int sys_build(const chol_csr *a, int k, chol_sys *sys, la_chol_stats *st) {
  sys->n = a->n, sys->k = k;
  UTIL_CHECK(sys_start(sys));
  int64_t *pos;
  UTIL_ALLOC(pos, a->n + 1);
  chol_csr aii = {0};
  cholmod_sparse *s = NULL;
  int rc;
  UTIL_CHECK_GOTO(rc, split_dirichlet(a, sys, pos), done);
  UTIL_CHECK_GOTO(rc, split_blocks(a, sys, pos, &aii, &sys->aid), done);
  UTIL_CHECK_GOTO(rc, check_symmetric(&aii, sys, a), done);
  st->n = a->n, st->n_dirichlet = sys->nd;
  if (sys->ni > 0) {
    UTIL_CHECK_GOTO(rc, lower_csc(&aii, sys, &s), done);
    st->nnz_a = (int64_t)((SuiteSparse_long *)s->p)[sys->ni];
    UTIL_CHECK_GOTO(rc, factorise(s, sys, a, st, NULL), done);
    sys->B = cholmod_l_allocate_dense((size_t)sys->ni, (size_t)k, (size_t)sys->ni, CHOLMOD_REAL, &sys->cm);
    if (!sys->B) UTIL_CHECK_GOTO(rc, UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the right-hand sides"), done);
  } else {
    st->supernodal = 1;
    snprintf(st->ordering, sizeof st->ordering, "none");
  }
done:
  if (s) cholmod_l_free_sparse(&s, &sys->cm);
  csr_free(&aii);
  free(pos);
  return rc;
}

/* y = A^-1 x on interleaved arrays of length n k (x and y may alias):
 *   B_p,c = x_{k i_p + c} - sum_q a_ID(p, q) x_{k q + c};  L L^T X = B;  y_D = x_D;  y_{k i_p + c} = X_p,c. */
static int sys_solve(chol_sys *sys, const double *x, double *y) {
  int k = sys->k;
  int64_t ni = sys->ni;
  if (ni > 0) {
    double *b = sys->B->x;
    for (int64_t p = 0; p < ni; p++)
      for (int c = 0; c < k; c++) {
        double v = x[k * sys->inter[p] + c];
        for (int64_t e = sys->aid.rp[p]; e < sys->aid.rp[p + 1]; e++) v -= sys->aid.v[e] * x[k * sys->aid.ci[e] + c];
        b[p + c * ni] = v;
      }
    if (!cholmod_l_solve2(CHOLMOD_A, sys->L, sys->B, NULL, &sys->X, NULL, &sys->Y, &sys->E, &sys->cm))
      return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_solve2 failed (status %d)", sys->cm.status);
  }
  for (int64_t d = 0; d < sys->nd; d++)
    for (int c = 0; c < k; c++) y[k * sys->dir[d] + c] = x[k * sys->dir[d] + c];
  if (ni > 0) {
    const double *xs = sys->X->x;
    for (int64_t p = 0; p < ni; p++)
      for (int c = 0; c < k; c++) y[k * sys->inter[p] + c] = xs[p + c * ni];
  }
  return UTIL_OK;
}

/* Factorised system of a (row-sorted): the scalar path when requested and verified, else the full one. */
static int sys_create(const chol_csr *a, int k_req, chol_sys **out, la_chol_stats *st) {
  *out = NULL;
  chol_csr s = {0};
  int scalar = 0;
  if (k_req > 1) UTIL_CHECK(scalar_try(a, k_req, &s, &scalar));
  chol_sys *sys = util_calloc(1, sizeof *sys);
  if (!sys) {
    csr_free(&s);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  }
  st->scalar_components = scalar ? k_req : 1;
  int rc = scalar ? sys_build(&s, k_req, sys, st) : sys_build(a, 1, sys, st);
  csr_free(&s);
  if (rc) {
    sys_destroy(&sys);
    return util_error_trace(rc, __func__, __FILE__, __LINE__);
  }
  *out = sys;
  return UTIL_OK;
}

/* ---- extraction: owned block or gathered matrix -------------------------------------------------- */
typedef struct {
  int nrows;
  int64_t *row_gids, *col_gids;
  int *rowptr;
  double *vals;
} chol_raw;

static void raw_free(chol_raw *r) {
  free(r->row_gids), free(r->col_gids), free(r->rowptr), free(r->vals);
  memset(r, 0, sizeof *r);
}

/* The owned rows of a must be exactly its domain map's owned gids (square, same distribution). */
static int check_square(la_mat a) {
  la_map rm = la_mat_row_map(a), dm = la_mat_domain_map(a);
  int n = la_map_num_local(rm), bad = n != la_map_num_local(dm);
  for (int i = 0; i < n && !bad; i++) bad = la_map_gid(rm, i) != la_map_gid(dm, i);
  if (bad)
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: the matrix must be square with row map = domain map on every rank");
  return UTIL_OK;
}

/* Owned rows x owned columns of raw as a local CSR (columns owned elsewhere dropped), rows sorted. */
static int owned_block(const chol_raw *r, la_map rm, chol_csr *a) {
  int64_t nnz = 0, first = r->nrows ? r->row_gids[0] : 0;
  int contiguous = 1;
  for (int i = 0; i < r->nrows && contiguous; i++) contiguous = r->row_gids[i] == first + i;
  UTIL_CHECK(csr_alloc(a, r->nrows, r->rowptr[r->nrows]));
  for (int i = 0; i < r->nrows; i++) {
    for (int e = r->rowptr[i]; e < r->rowptr[i + 1]; e++) {
      int64_t g = r->col_gids[e];
      int64_t lid = contiguous ? (g >= first && g < first + r->nrows ? g - first : -1) : la_map_lid(rm, g);
      if (lid >= 0) a->ci[nnz] = lid, a->v[nnz++] = r->vals[e];
    }
    a->rp[i + 1] = nnz;
  }
  UTIL_CHECK(csr_sort_rows(a));
  a->gid = r->row_gids; /* ownership moves to a (the caller forgets it) */
  return UTIL_OK;
}

static MPI_Comm comm(void) { return *(MPI_Comm *)util_comm(); }

/* Rank 0: displacements of counts; the total must fit an int (MPI counts). */
static int displacements(const int *counts, int *displs, int size, int64_t *total) {
  *total = 0;
  for (int r = 0; r < size; r++) displs[r] = (int)*total, *total += counts[r];
  if (*total > INT32_MAX) return UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: %lld entries too many to gather", (long long)*total);
  return UTIL_OK;
}

/* Gather n items of type t (`size` bytes each) of every rank on rank 0: the counts and displacements into
 * cnt/dsp and *out allocated there (collective; rank 0's arrays only are written). */
static int gather_root(const void *in, int n, MPI_Datatype t, size_t size, void **out, int *cnt, int *dsp) {
  int rank = util_rank(), st = 0;
  int64_t tot = 0;
  MPI_Gather(&n, 1, MPI_INT, cnt, 1, MPI_INT, 0, comm());
  if (rank == 0) {
    st = displacements(cnt, dsp, util_size(), &tot);
    *out = st ? NULL : util_malloc((size_t)tot + 1, size);
    if (!st && !*out) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory to gather %lld entries on rank 0", (long long)tot);
  }
  UTIL_CHECK(util_agree(st));
  MPI_Gatherv(in, n, t, rank == 0 ? *out : NULL, cnt, dsp, t, 0, comm());
  return UTIL_OK;
}

/* Gather rows (gid, length, columns, values) of every rank on rank 0 (collective); g on rank 0. */
static int gather_raw(const chol_raw *r, la_chol *c, chol_raw *g) {
  int size = util_size(), rank = util_rank(), nnz = r->rowptr[r->nrows], st = 0;
  int *nz_counts = NULL, *nz_displs = NULL, *glen = NULL, *len = util_malloc((size_t)r->nrows + 1, sizeof *len);
  if (!len) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  for (int i = 0; i < r->nrows; i++) len[i] = r->rowptr[i + 1] - r->rowptr[i];
  if (rank == 0) {
    c->counts = util_calloc((size_t)size, sizeof(int));
    c->displs = util_calloc((size_t)size, sizeof(int));
    nz_counts = util_calloc((size_t)size, sizeof(int));
    nz_displs = util_calloc((size_t)size, sizeof(int));
    if (!c->counts || !c->displs || !nz_counts || !nz_displs) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  }
  st = util_agree(st);
  if (!st) st = gather_root(r->row_gids, r->nrows, MPI_INT64_T, sizeof(int64_t), (void **)&g->row_gids, c->counts, c->displs);
  if (!st) st = gather_root(len, r->nrows, MPI_INT, sizeof(int), (void **)&glen, c->counts, c->displs);
  if (!st) st = gather_root(r->col_gids, nnz, MPI_INT64_T, sizeof(int64_t), (void **)&g->col_gids, nz_counts, nz_displs);
  if (!st) st = gather_root(r->vals, nnz, MPI_DOUBLE, sizeof(double), (void **)&g->vals, nz_counts, nz_displs);
  int64_t n = 0;
  if (!st && rank == 0) {
    for (int q = 0; q < size; q++) n += c->counts[q];
    g->nrows = (int)n;
    g->rowptr = util_calloc((size_t)n + 1, sizeof(int));
    if (!g->rowptr) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
    for (int64_t i = 0; !st && i < n; i++) g->rowptr[i + 1] = g->rowptr[i] + glen[i];
  }
  c->nglobal = n;
  free(len), free(glen), free(nz_counts), free(nz_displs);
  return util_agree(st);
}

/* Rank 0: the gathered rows as a CSR over the gathered positions (column gid -> position of its row). */
static int gathered_csr(chol_raw *g, chol_csr *a) {
  int64_t n = g->nrows;
  uint64_t *key = util_malloc((size_t)n + 1, sizeof *key);
  int64_t *pos = util_malloc((size_t)n + 1, sizeof *pos);
  int st = (!key || !pos) ? UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory") : 0;
  for (int64_t i = 0; i < n && !st; i++) key[i] = (uint64_t)g->row_gids[i], pos[i] = i;
  if (!st) st = util_sort_kv_uint64(key, pos, (size_t)n);
  if (!st) st = csr_alloc(a, n, g->rowptr[n]);
  for (int64_t e = 0; e < (st ? 0 : g->rowptr[n]); e++) {
    ptrdiff_t k = util_search_int64((const int64_t *)key, (size_t)n, g->col_gids[e]);
    if (k < 0) {
      st = UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: column gid %lld is no row of the matrix (not square)",
                      (long long)g->col_gids[e]);
      break;
    }
    a->ci[e] = pos[k], a->v[e] = g->vals[e];
  }
  if (!st) {
    for (int64_t i = 0; i <= n; i++) a->rp[i] = g->rowptr[i];
    a->gid = g->row_gids, g->row_gids = NULL;
    st = csr_sort_rows(a);
  }
  free(key), free(pos);
  return st;
}

/* ---- substructured exact solve (la_chol_params.schur; docs/facsi.md "Substructured Cholesky") ------
 * Unknowns ("units": rows, or nodes on the scalar path) of each rank: D (identity rows), Γ (non-D rows with a
 * non-zero in a non-D column owned by another rank) and I (the rest). I couples only to its own I and Γ, so
 *   A = [A_II^r 0 A_IΓ^r ; A_ΓI^r . A_ΓΓ]  and  Σ = A_ΓΓ - Σ_r A_ΓI^r (A_II^r)^-1 A_IΓ^r.
 * Each rank factorises K_r = [A_II A_IΓ; A_ΓI A_Γ_rΓ_r] with Γ ordered last (CHOLMOD, given ordering:
 * CHOLMOD's ordering of A_II, then Γ), so L_r = [L_II 0; L_ΓI L_ΓΓ] and its local Schur complement is
 * S_r = A_Γ_rΓ_r - L_ΓI L_ΓI^T = L_ΓΓ L_ΓΓ^T. Σ = blockdiag(S_r) + (A_ΓΓ between ranks), assembled and
 * factorised on rank 0. Apply y = A^-1 x:
 *   b = x - A_ID x_D (x_D of other ranks exchanged);  z = L_r^-1 P b;  g_Γ = L_ΓΓ z_Γ  (= b_Γ - A_ΓI A_II^-1 b_I);
 *   Σ y_Γ = g (rank 0);  v = [z_I; L_ΓΓ^T y_Γ];  y = P^T L_r^-T v  (its Γ part is y_Γ);  y_D = x_D.
 * Once S_r is computed, the factor's L_ΓΓ is replaced by the identity (dd_identity_gamma): the sweeps then give
 * g_Γ and take y_Γ directly, with the same y.
 * Both triangular sweeps run on every rank at once, each over its own part of the factor. */
typedef struct chol_dd_s {
  int64_t nu, ne;        /* owned units; external units (columns owned elsewhere) */
  int k;                 /* right-hand sides per unit (components of the scalar path, else 1) */
  int64_t *ext_gid;      /* unit gid of external unit e (sorted) */
  int64_t *ext_gamma;    /* its global interface index, or -1 if it is not a Γ unit of its owner */
  int64_t *ext_dir;      /* 1 if it is an identity row of its owner */
  int64_t *pos;          /* owned unit -> index in K ([I, Γ]) or -1 (identity row) */
  int64_t *unit_of;      /* K index -> owned unit */
  int64_t nI, nG, gfirst, gtot;
  int ordering;          /* CHOLMOD's ordering of A_II (CHOLMOD_AMD, ...) */
  chol_csr aid;          /* rows = K indices, columns = identity units (owned u, external nu + e) */
  chol_sys *loc;         /* cm and L of K_r */
  SuiteSparse_long *perm;/* factor position -> K index */
  double *xe;            /* external unit values (ne k) */
  double *g;             /* g_Γ, then y_Γ: nG x k interleaved */
  int *req_counts, *req_displs, *srv_counts, *srv_displs; /* exchange plan (units) */
  int64_t *srv_units;    /* owned units other ranks need, grouped by rank */
  double *srv_buf;
  chol_sys *sigma;       /* rank 0: Σ */
  int *gcounts, *gdispls;/* rank 0: interface units per rank */
  double *gbuf;          /* rank 0: the whole g, then y_Γ */
} chol_dd;

static void dd_free(chol_dd *d) {
  if (!d) return;
  free(d->ext_gid), free(d->ext_gamma), free(d->ext_dir), free(d->pos), free(d->unit_of), free(d->perm), free(d->xe);
  free(d->g), free(d->req_counts), free(d->req_displs), free(d->srv_counts), free(d->srv_displs);
  free(d->srv_units), free(d->srv_buf), free(d->gcounts), free(d->gdispls), free(d->gbuf);
  csr_free(&d->aid);
  sys_destroy(&d->loc);
  sys_destroy(&d->sigma);
  free(d);
}

/* Owned rows as a CSR with extended column indices: owned column g -> g - first, external column ->
 * n + k e' + (g mod k) (e' = index of the external node g / k), so that scalar_try sees the components. */
static int dd_extended(const chol_raw *r, int64_t first, int k, chol_csr *a, int64_t **ext_node, int64_t *next) {
  int64_t n = r->nrows, nnz = r->rowptr[n], m = 0;
  int64_t *ex = util_malloc((size_t)nnz + 1, sizeof *ex);
  if (!ex) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  for (int64_t e = 0; e < nnz; e++) {
    int64_t g = r->col_gids[e];
    if (g < first || g >= first + n) ex[m++] = g / k;
  }
  util_sort_int64(ex, (size_t)m);
  int64_t u = 0;
  for (int64_t i = 0; i < m; i++)
    if (u == 0 || ex[i] != ex[u - 1]) ex[u++] = ex[i];
  int st = csr_alloc(a, n, nnz);
  for (int64_t i = 0; !st && i < n; i++) {
    for (int e = r->rowptr[i]; e < r->rowptr[i + 1]; e++) {
      int64_t g = r->col_gids[e];
      a->ci[e] = g >= first && g < first + n ? g - first : n + k * util_search_int64(ex, (size_t)u, g / k) + g % k;
      a->v[e] = r->vals[e];
    }
    a->rp[i + 1] = r->rowptr[i + 1];
  }
  if (!st) st = csr_sort_rows(a);
  if (st) {
    free(ex);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  a->gid = r->row_gids;
  *ext_node = ex, *next = u;
  return UTIL_OK;
}

/* Exchange plan: external unit e is owned by the rank whose unit range holds ext_gid[e] (ranges from an
 * allgather; ext_gid is sorted, so the requests to one rank are contiguous). Collective. */
static int dd_plan(chol_dd *d, int64_t ufirst) {
  int size = util_size();
  int64_t *starts = util_malloc((size_t)size + 1, sizeof *starts);
  d->req_counts = util_calloc((size_t)size, sizeof(int)), d->req_displs = util_calloc((size_t)size, sizeof(int));
  d->srv_counts = util_calloc((size_t)size, sizeof(int)), d->srv_displs = util_calloc((size_t)size, sizeof(int));
  if (!starts || !d->req_counts || !d->req_displs || !d->srv_counts || !d->srv_displs) {
    free(starts);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  }
  MPI_Allgather(&ufirst, 1, MPI_INT64_T, starts, 1, MPI_INT64_T, comm());
  int64_t total = ufirst + d->nu;
  MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_INT64_T, MPI_MAX, comm());
  starts[size] = total;
  for (int64_t e = 0, r = 0; e < d->ne; e++) {
    while (r < size - 1 && d->ext_gid[e] >= starts[r + 1]) r++;
    d->req_counts[r]++;
  }
  free(starts);
  MPI_Alltoall(d->req_counts, 1, MPI_INT, d->srv_counts, 1, MPI_INT, comm());
  int64_t nreq = 0, nsrv = 0;
  UTIL_CHECK(displacements(d->req_counts, d->req_displs, size, &nreq));
  UTIL_CHECK(displacements(d->srv_counts, d->srv_displs, size, &nsrv));
  d->srv_units = util_malloc((size_t)nsrv + 1, sizeof *d->srv_units);
  d->srv_buf = util_malloc((size_t)(nsrv * d->k) + 1, sizeof *d->srv_buf);
  d->xe = util_malloc((size_t)(d->ne * d->k) + 1, sizeof *d->xe);
  if (!d->srv_units || !d->srv_buf || !d->xe) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  MPI_Alltoallv(d->ext_gid, d->req_counts, d->req_displs, MPI_INT64_T, d->srv_units, d->srv_counts, d->srv_displs,
                MPI_INT64_T, comm());
  for (int64_t i = 0; i < nsrv; i++) {
    d->srv_units[i] -= ufirst;
    if (d->srv_units[i] < 0 || d->srv_units[i] >= d->nu)
      return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_chol: requested unit %lld is not owned here", (long long)(d->srv_units[i] + ufirst));
  }
  return UTIL_OK;
}

/* The owners answer v[unit] for every external unit of the requesting ranks: out[e] (collective). */
static int dd_ask(const chol_dd *d, const int64_t *v, int64_t *out) {
  int size = util_size();
  int64_t nsrv = d->srv_displs[size - 1] + d->srv_counts[size - 1];
  int64_t *buf = util_malloc((size_t)nsrv + 1, sizeof *buf);
  UTIL_CHECK(util_agree(buf ? 0 : UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory")));
  for (int64_t i = 0; i < nsrv; i++) buf[i] = v[d->srv_units[i]];
  MPI_Alltoallv(buf, d->srv_counts, d->srv_displs, MPI_INT64_T, out, d->req_counts, d->req_displs, MPI_INT64_T, comm());
  free(buf);
  return UTIL_OK;
}

/* x values (k per unit) of every external unit into d->xe (collective). */
static void dd_exchange(chol_dd *d, const double *x) {
  int size = util_size(), k = d->k;
  int64_t nsrv = d->srv_displs[size - 1] + d->srv_counts[size - 1];
  for (int64_t i = 0; i < nsrv; i++)
    for (int c = 0; c < k; c++) d->srv_buf[k * i + c] = x[k * d->srv_units[i] + c];
  MPI_Datatype t;
  MPI_Type_contiguous(k, MPI_DOUBLE, &t);
  MPI_Type_commit(&t);
  MPI_Alltoallv(d->srv_buf, d->srv_counts, d->srv_displs, t, d->xe, d->req_counts, d->req_displs, t, comm());
  MPI_Type_free(&t);
}

/* Identity units (pos -1), I units (K indices 0 .. nI-1) and Γ units (nI .. ) of the unit CSR u; ext_dir[e]
 * = 1 if external unit e is an identity row of its owner. */
static int dd_classify(chol_dd *d, const chol_csr *u) {
  const int64_t *ext_dir = d->ext_dir;
  int64_t nu = d->nu;
  int8_t *gam = util_calloc((size_t)nu + 1, 1);
  d->pos = util_malloc((size_t)nu + 1, sizeof *d->pos);
  d->unit_of = util_malloc((size_t)nu + 1, sizeof *d->unit_of);
  if (!gam || !d->pos || !d->unit_of) {
    free(gam);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  }
  d->nI = d->nG = 0;
  for (int64_t i = 0; i < nu; i++) {
    d->pos[i] = is_identity_row(u, i) ? -1 : 0;
    for (int64_t e = u->rp[i]; d->pos[i] == 0 && e < u->rp[i + 1]; e++)
      if (u->ci[e] >= nu && u->v[e] != 0.0 && !ext_dir[u->ci[e] - nu]) gam[i] = 1;
    if (d->pos[i] == 0) d->nI += !gam[i], d->nG += gam[i];
  }
  for (int64_t i = 0, pi = 0, pg = d->nI; i < nu; i++)
    if (d->pos[i] == 0) d->pos[i] = gam[i] ? pg++ : pi++, d->unit_of[d->pos[i]] = i;
  free(gam);
  return UTIL_OK;
}

/* K (non-identity units in K order), A_ID (columns: identity units in extended numbering) and the cross
 * couplings to other ranks' Γ as triplets (global interface rows and columns). */
static int dd_blocks(chol_dd *d, const chol_csr *u, chol_csr *K, int64_t **ct_i, int64_t **ct_j, double **ct_v,
                     int64_t *nct) {
  int64_t n = d->nI + d->nG, nk = 0, nd = 0, nc = 0, nu = d->nu;
  for (int64_t q = 0; q < n; q++)
    for (int64_t e = u->rp[d->unit_of[q]]; e < u->rp[d->unit_of[q] + 1]; e++) {
      int64_t c = u->ci[e];
      int own = c < nu, dir = own ? d->pos[c] < 0 : d->ext_dir[c - nu] != 0;
      if (dir) nd += u->v[e] != 0.0;
      else if (own) nk += u->v[e] != 0.0 || d->pos[c] == q;
      else nc += u->v[e] != 0.0;
    }
  UTIL_CHECK(csr_alloc(K, n, nk));
  UTIL_CHECK(csr_alloc(&d->aid, n, nd));
  UTIL_ALLOC(*ct_i, nc + 1);
  UTIL_ALLOC(*ct_j, nc + 1);
  UTIL_ALLOC(*ct_v, nc + 1);
  UTIL_ALLOC(K->gid, n + 1);
  nk = nd = nc = 0;
  for (int64_t q = 0; q < n; q++) {
    int64_t i = d->unit_of[q];
    K->gid[q] = u->gid ? u->gid[i] : i;
    for (int64_t e = u->rp[i]; e < u->rp[i + 1]; e++) {
      int64_t c = u->ci[e];
      int own = c < nu, dir = own ? d->pos[c] < 0 : d->ext_dir[c - nu] != 0;
      double v = u->v[e];
      if (dir) {
        if (v != 0.0) d->aid.ci[nd] = c, d->aid.v[nd++] = v;
      } else if (own) {
        if (v != 0.0 || d->pos[c] == q) K->ci[nk] = d->pos[c], K->v[nk++] = v;
      } else if (v != 0.0) {
        if (!d->ext_dir[c - nu] && d->ext_gamma[c - nu] < 0)
          return UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: row %lld couples to unit %lld of another rank, whose row does not "
                            "couple back (the matrix is not symmetric across ranks); Cholesky refused",
                            (long long)K->gid[q], (long long)d->ext_gid[c - nu]);
        if (q < d->nI) return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_chol: interior unit %lld couples to another rank", (long long)i);
        (*ct_i)[nc] = d->gfirst + q - d->nI, (*ct_j)[nc] = d->ext_gamma[c - nu], (*ct_v)[nc++] = v;
      }
    }
    K->rp[q + 1] = nk, d->aid.rp[q + 1] = nd;
  }
  *nct = nc;
  return csr_sort_rows(K);
}

/* The rows and columns 0 .. m-1 of row-sorted a (m <= a->n) as a new CSR. */
static int csr_leading(const chol_csr *a, int64_t m, chol_csr *b) {
  int64_t nnz = 0;
  for (int64_t i = 0; i < m; i++)
    for (int64_t e = a->rp[i]; e < a->rp[i + 1]; e++) nnz += a->ci[e] < m;
  UTIL_CHECK(csr_alloc(b, m, nnz));
  nnz = 0;
  for (int64_t i = 0; i < m; i++) {
    for (int64_t e = a->rp[i]; e < a->rp[i + 1]; e++)
      if (a->ci[e] < m) b->ci[nnz] = a->ci[e], b->v[nnz++] = a->v[e];
    b->rp[i + 1] = nnz;
  }
  return UTIL_OK;
}

/* The given ordering: CHOLMOD's fill-reducing ordering of A_II, then Γ in K order. */
static int dd_ordering(chol_dd *d, const chol_csr *K) {
  int64_t n = d->nI + d->nG;
  UTIL_ALLOC(d->perm, n + 1);
  for (int64_t p = d->nI; p < n; p++) d->perm[p] = p;
  if (d->nI == 0) return UTIL_OK;
  chol_csr aii = {0};
  cholmod_sparse *s = NULL;
  int rc;
  UTIL_CHECK_GOTO(rc, csr_leading(K, d->nI, &aii), done);
  UTIL_CHECK_GOTO(rc, lower_csc(&aii, d->loc, &s), done);
  cholmod_factor *L = cholmod_l_analyze(s, &d->loc->cm);
  if (L) d->ordering = L->ordering;
  if (!L || !L->Perm) {
    rc = UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_analyze of the interior block failed (status %d)",
                    d->loc->cm.status);
  } else {
    const SuiteSparse_long *p = L->Perm;
    for (int64_t j = 0; j < d->nI; j++) d->perm[j] = p[j];
  }
  cholmod_l_free_factor(&L, &d->loc->cm);
done:
  if (s) cholmod_l_free_sparse(&s, &d->loc->cm);
  csr_free(&aii);
  return rc;
}

/* L_ΓΓ (the trailing nG columns of the supernodal factor, Γ ordered last) as a dense lower matrix *lgg
 * (nG x nG, column-major). */
static int dd_extract_lgg(const chol_dd *d, double **lgg) {
  const cholmod_factor *L = d->loc->L;
  int64_t nG = d->nG, nI = d->nI;
  double *Lgg = *lgg = util_calloc((size_t)(nG * nG) + 1, sizeof *Lgg);
  if (!Lgg) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the %lld x %lld interface factor", (long long)nG, (long long)nG);
  if (!L->is_super) return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_chol: the local factor is not supernodal");
  const SuiteSparse_long *super = L->super, *pi = L->pi, *px = L->px, *ls = L->s;
  const double *x = L->x;
  for (size_t s = 0; s < L->nsuper; s++) {
    int64_t k1 = super[s], k2 = super[s + 1], nrow = pi[s + 1] - pi[s];
    for (int64_t j = k1 > nI ? k1 : nI; j < k2; j++)
      for (int64_t rr = j - k1; rr < nrow; rr++)
        Lgg[(ls[pi[s] + rr] - nI) + (j - nI) * nG] = x[px[s] + (j - k1) * nrow + rr];
  }
  return UTIL_OK;
}

/* The Γ columns of the factor become those of the identity (L_ΓΓ := I; L_II and L_ΓI stay), once L_ΓΓ has
 * been copied: then the forward sweep leaves z_Γ = b_Γ − L_ΓI L_II⁻¹ b_I = g_Γ (the interface right-hand
 * side) and the backward sweep of [z_I; y_Γ] gives [y_I; y_Γ], with no product by L_ΓΓ in the apply. The
 * supernodal sweeps read only the lower triangle of each diagonal block. */
static void dd_identity_gamma(chol_dd *d) {
  cholmod_factor *L = d->loc->L;
  const SuiteSparse_long *super = L->super, *pi = L->pi, *px = L->px, *ls = L->s;
  double *x = L->x;
  for (size_t s = 0; s < L->nsuper; s++) {
    int64_t k1 = super[s], k2 = super[s + 1], nrow = pi[s + 1] - pi[s];
    for (int64_t j = k1 > d->nI ? k1 : d->nI; j < k2; j++)
      for (int64_t rr = j - k1; rr < nrow; rr++) x[px[s] + (j - k1) * nrow + rr] = ls[pi[s] + rr] == j ? 1.0 : 0.0;
  }
}

/* Offset of entry (i, j), i >= j, of an n x n lower triangle packed column by column. */
static int64_t packed_at(int64_t n, int64_t i, int64_t j) { return j * n - j * (j - 1) / 2 + (i - j); }

/* The lower triangle of S_r = L_ΓΓ L_ΓΓ^T (lgg: dd_extract_lgg), packed column by column: rank-1 updates
 * with the columns of L_ΓΓ. */
static int dd_local_schur(const chol_dd *d, const double *lgg, double **out, int64_t *len) {
  int64_t nG = d->nG;
  *len = nG * (nG + 1) / 2;
  double *sp = util_calloc((size_t)*len + 1, sizeof *sp);
  if (!sp) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the %lld x %lld interface Schur complement", (long long)nG, (long long)nG);
  for (int64_t m = 0; m < nG; m++) {
    const double *lm = lgg + m * nG;
    for (int64_t j = m; j < nG; j++) {
      double *sj = sp + packed_at(nG, j, j) - j, ljm = lm[j];
      for (int64_t i = j; i < nG; i++) sj[i] += lm[i] * ljm;
    }
  }
  *out = sp;
  return UTIL_OK;
}

/* Local factor of K with the given ordering (no postordering: Γ stays last), the workspace, and S_r =
 * L_ΓΓ L_ΓΓ^T packed (*sp, *len; NULL, 0 without unknowns), after which the factor's L_ΓΓ becomes the
 * identity (dd_identity_gamma). */
static int dd_factor(chol_dd *d, const chol_csr *K, la_chol_stats *st, double **sp, int64_t *len) {
  *sp = NULL, *len = 0;
  int64_t n = d->nI + d->nG;
  d->loc = util_calloc(1, sizeof *d->loc);
  if (!d->loc) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  UTIL_CHECK(sys_start(d->loc));
  d->loc->n = d->loc->ni = n, d->loc->k = d->k;
  UTIL_ALLOC(d->loc->inter, n + 1);
  for (int64_t q = 0; q < n; q++) d->loc->inter[q] = q;
  UTIL_CHECK(check_symmetric(K, d->loc, K));
  st->n += d->nu, st->n_dirichlet += d->nu - n;
  if (n == 0) return UTIL_OK;
  UTIL_CHECK(dd_ordering(d, K));
  cholmod_sparse *s = NULL;
  UTIL_CHECK(lower_csc(K, d->loc, &s));
  st->nnz_a += (int64_t)((SuiteSparse_long *)s->p)[n];
  d->loc->cm.nmethods = 1, d->loc->cm.method[0].ordering = CHOLMOD_GIVEN, d->loc->cm.postorder = 0;
  int rc = factorise(s, d->loc, K, st, d->perm);
  cholmod_l_free_sparse(&s, &d->loc->cm);
  UTIL_CHECK(rc);
  const SuiteSparse_long *lp = d->loc->L->Perm;
  for (int64_t p = 0; p < n; p++)
    if (lp[p] != d->perm[p]) return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_chol: CHOLMOD changed the given ordering");
  d->loc->B = cholmod_l_allocate_dense((size_t)n, (size_t)d->k, (size_t)n, CHOLMOD_REAL, &d->loc->cm);
  if (!d->loc->B) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the right-hand sides");
  snprintf(st->ordering, sizeof st->ordering, "%s", ordering_name(d->ordering)); /* of A_II; Γ last */
  double *lgg = NULL;
  rc = dd_extract_lgg(d, &lgg);
  if (!rc) rc = dd_local_schur(d, lgg, sp, len);
  free(lgg);
  UTIL_CHECK(rc);
  dd_identity_gamma(d);
  return UTIL_OK;
}

/* Rank 0: Σ (gtot units) as a CSR from the parts' packed S_r (part r: rows and columns gdispls[r] ...
 * + gcounts[r], both triangles written, so Σ is exactly symmetric) and the cross couplings (triplets),
 * factorised like any other system. The packed parts are freed (*sp = NULL) once copied. */
static int dd_sigma_factor(chol_dd *d, double **sp, const int *pdispls, const int64_t *gi, const int64_t *gj,
                           const double *gv, int64_t nt, la_chol_stats *st) {
  int size = util_size();
  int64_t nnz = nt;
  for (int r = 0; r < size; r++) nnz += (int64_t)d->gcounts[r] * d->gcounts[r];
  chol_csr a = {0};
  UTIL_CHECK(csr_alloc(&a, d->gtot, nnz));
  for (int r = 0; r < size; r++)
    for (int64_t i = 0; i < d->gcounts[r]; i++) a.rp[d->gdispls[r] + i + 1] = d->gcounts[r];
  for (int64_t e = 0; e < nt; e++) a.rp[gi[e] + 1]++;
  for (int64_t i = 0; i < d->gtot; i++) a.rp[i + 1] += a.rp[i];
  int64_t *fill = util_malloc((size_t)d->gtot + 1, sizeof *fill);
  if (!fill) {
    csr_free(&a);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  }
  for (int64_t i = 0; i < d->gtot; i++) fill[i] = a.rp[i];
  for (int r = 0; r < size; r++) {
    int64_t n = d->gcounts[r], g0 = d->gdispls[r];
    const double *pr = *sp + pdispls[r];
    for (int64_t j = 0; j < n; j++)
      for (int64_t i = j; i < n; i++) {
        double v = pr[packed_at(n, i, j)];
        a.ci[fill[g0 + i]] = g0 + j, a.v[fill[g0 + i]++] = v;
        if (i != j) a.ci[fill[g0 + j]] = g0 + i, a.v[fill[g0 + j]++] = v;
      }
  }
  free(*sp), *sp = NULL;
  for (int64_t e = 0; e < nt; e++) a.ci[fill[gi[e]]] = gj[e], a.v[fill[gi[e]]++] = gv[e];
  free(fill);
  int rc = csr_sort_rows(&a);
  la_chol_stats ss = {0};
  if (!rc) d->sigma = util_calloc(1, sizeof *d->sigma);
  if (!rc && !d->sigma) rc = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  if (!rc) rc = sys_build(&a, d->k, d->sigma, &ss);
  csr_free(&a);
  UTIL_CHECK(rc);
  st->nnz_l += ss.nnz_l, st->nnz_a += ss.nnz_a, st->memory_bytes += ss.memory_bytes;
  st->factor_flops += ss.factor_flops;
  return UTIL_OK;
}

/* Σ = blockdiag(S_r) + the cross couplings, assembled and factorised on rank 0 (collective). Each rank sends
 * the packed lower triangle of its S_r (8 bytes per entry) and its cross-coupling triplets; rank 0 builds
 * the CSR of Σ from them directly. */
static int dd_sigma(chol_dd *d, double **sp, int64_t len, int64_t *ct_i, int64_t *ct_j, double *ct_v, int64_t nct,
                    la_chol_stats *st) {
  int size = util_size(), rank = util_rank(), st0 = 0;
  double *gsp = NULL, *gv = NULL;
  int64_t *gi = NULL, *gj = NULL;
  if (len > INT_MAX || nct > INT_MAX)
    st0 = UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: the interface of rank %d (%lld units) is too large for cholesky_schur; "
                     "use cholesky", rank, (long long)d->nG);
  UTIL_CHECK(util_agree(st0));
  int *cnt = util_calloc((size_t)size, sizeof *cnt), *dsp = util_calloc((size_t)size, sizeof *dsp);
  int *pdsp = util_calloc((size_t)size, sizeof *pdsp);
  if (rank == 0) {
    d->gcounts = util_calloc((size_t)size, sizeof(int)), d->gdispls = util_calloc((size_t)size, sizeof(int));
    d->gbuf = util_malloc((size_t)(d->gtot * d->k) + 1, sizeof *d->gbuf);
    if (!d->gcounts || !d->gdispls || !d->gbuf) st0 = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the interface");
  }
  if (!cnt || !dsp || !pdsp) st0 = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  st0 = util_agree(st0);
  int nGi = (int)d->nG;
  if (!st0) {
    MPI_Gather(&nGi, 1, MPI_INT, d->gcounts, 1, MPI_INT, 0, comm());
    int64_t ng = 0;
    if (rank == 0) st0 = displacements(d->gcounts, d->gdispls, size, &ng);
    st0 = util_agree(st0);
  }
  if (!st0) st0 = gather_root(*sp, (int)len, MPI_DOUBLE, sizeof(double), (void **)&gsp, cnt, pdsp);
  free(*sp), *sp = NULL;
  if (!st0) st0 = gather_root(ct_i, (int)nct, MPI_INT64_T, sizeof(int64_t), (void **)&gi, cnt, dsp);
  if (!st0) st0 = gather_root(ct_j, (int)nct, MPI_INT64_T, sizeof(int64_t), (void **)&gj, cnt, dsp);
  if (!st0) st0 = gather_root(ct_v, (int)nct, MPI_DOUBLE, sizeof(double), (void **)&gv, cnt, dsp);
  int64_t tot = 0;
  for (int r = 0; rank == 0 && r < size; r++) tot += cnt[r];
  if (!st0 && rank == 0 && d->gtot > 0) st0 = dd_sigma_factor(d, &gsp, pdsp, gi, gj, gv, tot, st);
  free(gsp), free(gi), free(gj), free(gv), free(cnt), free(dsp), free(pdsp);
  return util_agree(st0);
}

/* g (interleaved nG x k) := the Γ rows of the column-major n x k array z (to_g = 1), or back (to_g = 0). */
static void dd_gamma_copy(const chol_dd *d, int to_g, double *z, double *g) {
  int64_t nG = d->nG, n = d->nI + nG;
  for (int c = 0; c < d->k; c++) {
    double *zc = z + c * n + d->nI;
    for (int64_t i = 0; i < nG; i++) {
      if (to_g) g[d->k * i + c] = zc[i];
      else zc[i] = g[d->k * i + c];
    }
  }
}

/* Σ y_Γ = g on rank 0: gather g, solve, scatter y_Γ back into g (collective). */
static int dd_interface(chol_dd *d) {
  MPI_Datatype t;
  MPI_Type_contiguous(d->k, MPI_DOUBLE, &t);
  MPI_Type_commit(&t);
  MPI_Gatherv(d->g, (int)d->nG, t, d->gbuf, d->gcounts, d->gdispls, t, 0, comm());
  int st = util_rank() == 0 && d->gtot > 0 ? sys_solve(d->sigma, d->gbuf, d->gbuf) : 0;
  st = util_agree(st);
  if (!st) MPI_Scatterv(d->gbuf, d->gcounts, d->gdispls, t, d->g, (int)d->nG, t, 0, comm());
  MPI_Type_free(&t);
  return st;
}

/* y = A^-1 x (x, y: nu k interleaved; they may alias). Collective. */
static int dd_apply(chol_dd *d, const double *x, double *y) {
  int k = d->k;
  int64_t n = d->nI + d->nG, nu = d->nu;
  dd_exchange(d, x);
  chol_sys *L = d->loc;
  double *b = n > 0 ? L->B->x : NULL;
  for (int64_t p = 0; p < n; p++) {
    int64_t q = d->perm[p], u = d->unit_of[q];
    for (int c = 0; c < k; c++) {
      double v = x[k * u + c];
      for (int64_t e = d->aid.rp[q]; e < d->aid.rp[q + 1]; e++) {
        int64_t col = d->aid.ci[e];
        v -= d->aid.v[e] * (col < nu ? x[k * col + c] : d->xe[k * (col - nu) + c]);
      }
      b[p + c * n] = v;
    }
  }
  int st = 0;
  if (n > 0 && !cholmod_l_solve2(CHOLMOD_L, L->L, L->B, NULL, &L->X, NULL, &L->Y, &L->E, &L->cm))
    st = UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_solve2 (L) failed (status %d)", L->cm.status);
  if (n > 0 && !st) dd_gamma_copy(d, 1, L->X->x, d->g); /* z_Γ = g_Γ (L_ΓΓ = I) */
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(dd_interface(d));
  if (n > 0) {
    dd_gamma_copy(d, 0, L->X->x, d->g); /* v = [z_I; y_Γ] */
    memcpy(b, L->X->x, sizeof(double) * (size_t)(n * k));
    if (!cholmod_l_solve2(CHOLMOD_Lt, L->L, L->B, NULL, &L->X, NULL, &L->Y, &L->E, &L->cm))
      st = UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: cholmod_l_solve2 (L^T) failed (status %d)", L->cm.status);
  }
  UTIL_CHECK(util_agree(st));
  const double *xs = n > 0 ? L->X->x : NULL;
  for (int64_t u = 0; u < nu; u++)
    if (d->pos[u] < 0)
      for (int c = 0; c < k; c++) y[k * u + c] = x[k * u + c];
  for (int64_t p = 0; p < n; p++) {
    int64_t u = d->unit_of[d->perm[p]];
    for (int c = 0; c < k; c++) y[k * u + c] = xs[p + c * n];
  }
  return UTIL_OK;
}

/* The unit matrix: the scalar path (k components, verified on every rank) or the rows themselves. */
static int dd_units(chol_dd *d, const chol_raw *raw, int64_t first, int k_req, chol_csr *u) {
  chol_csr a = {0};
  int64_t *ext = NULL, ne = 0;
  int ok = 0, k = k_req > 1 ? k_req : 1;
  int st = dd_extended(raw, first, k, &a, &ext, &ne);
  if (!st && k > 1 && first % k == 0 && raw->nrows % k == 0) st = scalar_try(&a, k, u, &ok);
  UTIL_CHECK(util_agree(st));
  int64_t bad = !ok;
  UTIL_CHECK(util_allreduce_max_int64(&bad, 1));
  if (k > 1 && !bad) {
    a.gid = NULL; /* still owned by raw */
    csr_free(&a);
    d->k = k;
  } else {
    csr_free(u);
    if (k > 1) {
      a.gid = NULL, csr_free(&a), free(ext);
      UTIL_CHECK(util_agree(dd_extended(raw, first, 1, &a, &ext, &ne)));
    }
    *u = a;
    d->k = 1;
  }
  d->nu = u->n, d->ne = ne, d->ext_gid = ext;
  return UTIL_OK;
}

/* Set-up of the substructured solve (collective): units, exchange plan, classification, K, factor, Σ. */
static int dd_setup(chol_dd *d, const chol_raw *raw, int64_t first, int k_req, la_chol_stats *st) {
  int bad = 0;
  for (int i = 0; i < raw->nrows; i++) bad |= raw->row_gids[i] != first + i;
  UTIL_CHECK(util_agree(bad ? UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: schur needs contiguous owned rows on every rank") : 0));
  chol_csr u = {0}, K = {0};
  int64_t *flag = NULL, *ct_i = NULL, *ct_j = NULL, nct = 0;
  double *ct_v = NULL;
  int rc = dd_units(d, raw, first, k_req, &u);
  if (!rc) rc = dd_plan(d, first / d->k);
  if (!rc) {
    flag = util_malloc((size_t)d->nu + 1, sizeof *flag);
    d->ext_dir = util_malloc((size_t)d->ne + 1, sizeof *d->ext_dir);
    d->ext_gamma = util_malloc((size_t)d->ne + 1, sizeof *d->ext_gamma);
    rc = util_agree(flag && d->ext_dir && d->ext_gamma ? 0 : UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory"));
  }
  for (int64_t i = 0; !rc && i < d->nu; i++) flag[i] = is_identity_row(&u, i);
  if (!rc) rc = dd_ask(d, flag, d->ext_dir);
  if (!rc) rc = util_agree(dd_classify(d, &u));
  if (!rc) {
    int64_t ng = d->nG;
    d->gfirst = 0;
    MPI_Exscan(&ng, &d->gfirst, 1, MPI_INT64_T, MPI_SUM, comm());
    if (util_rank() == 0) d->gfirst = 0;
    d->gtot = ng;
    rc = util_allreduce_sum_int64(&d->gtot, 1);
  }
  for (int64_t i = 0; !rc && i < d->nu; i++) flag[i] = d->pos[i] >= d->nI ? d->gfirst + d->pos[i] - d->nI : -1;
  if (!rc) rc = dd_ask(d, flag, d->ext_gamma);
  if (!rc) rc = util_agree(dd_blocks(d, &u, &K, &ct_i, &ct_j, &ct_v, &nct));
  double t0 = util_wtime();
  double *sp = NULL; /* S_r packed */
  int64_t sp_len = 0;
  if (!rc) rc = util_agree(dd_factor(d, &K, st, &sp, &sp_len));
  double t1 = util_wtime();
  if (!rc) {
    d->g = util_malloc((size_t)(d->nG * d->k) + 1, sizeof *d->g);
    rc = util_agree(d->g ? 0 : UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory"));
  }
  if (!rc) rc = dd_sigma(d, &sp, sp_len, ct_i, ct_j, ct_v, nct, st);
  free(sp);
  util_log(UTIL_LOG_DEBUG, "la_chol: substructured: %lld interior, %lld interface units on rank %d; local factor and S_r "
           "%.3f s, interface Schur complement %.3f s", (long long)d->nI, (long long)d->nG, util_rank(), t1 - t0,
           util_wtime() - t1);
  st->scalar_components = d->k, st->n_interface = d->gtot;
  if (u.gid == raw->row_gids) u.gid = NULL; /* borrowed (the scalar path made its own) */
  csr_free(&u), csr_free(&K);
  free(flag), free(ct_i), free(ct_j), free(ct_v);
  return rc;
}

/* ---- substructured mode: subdomains of the block's own graph ------------------------------------------
 * The rows a rank owns follow the mesh partition (balanced over fluid and wall elements); for S and G alone
 * their cut is long (refinement 2, 2 ranks: 2514 interface rows of S's 19,680). So the substructured solve
 * takes its own subdomains: the matrix graph of groups of kk rows (the nodes when kk = components) is
 * partitioned by METIS (k-way, one part per rank) on rank 0, the rows renumbered part by part, and every
 * apply moves x to that layout and y back (an all-to-all of the vector: cheap against the solve). */
typedef struct chol_rp_s {
  int64_t nfirst;            /* first row of this rank in the new numbering */
  int *to_counts, *to_displs, *from_counts, *from_displs;
  int64_t *send_idx;         /* owned row (original order) of each value sent, grouped by destination */
  int64_t *recv_pos;         /* new local row of each value received */
  double *sbuf, *rbuf, *xn, *yn;
  int nnew;                  /* rows of this rank in the new layout */
} chol_rp;

static void rp_free(chol_rp *r) {
  if (!r) return;
  free(r->to_counts), free(r->to_displs), free(r->from_counts), free(r->from_displs);
  free(r->send_idx), free(r->recv_pos), free(r->sbuf), free(r->rbuf), free(r->xn), free(r->yn);
  free(r);
}

/* Rank 0: part[g] for the ng groups of the gathered rows g (groups of kk consecutive gids). */
static int rp_metis(const chol_raw *g, int kk, int64_t ng, int nparts, idx_t *part) {
  idx_t n = (idx_t)ng, ncon = 1, np = nparts, objval = 0;
  idx_t *xadj = util_calloc((size_t)ng + 1, sizeof *xadj), *adj = NULL;
  int st = !xadj ? UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the graph") : 0;
  /* adjacency of group a: the groups of the columns of its rows (without a), duplicates kept (METIS sums) */
  for (int i = 0; !st && i < g->nrows; i++) {
    int64_t a = g->row_gids[i] / kk;
    for (int e = g->rowptr[i]; e < g->rowptr[i + 1]; e++) xadj[a + 1] += g->col_gids[e] / kk != a && g->vals[e] != 0.0;
  }
  for (int64_t a = 0; !st && a < ng; a++) xadj[a + 1] += xadj[a];
  if (!st) adj = util_malloc((size_t)xadj[ng] + 1, sizeof *adj);
  if (!st && !adj) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the graph");
  idx_t *fill = st ? NULL : util_malloc((size_t)ng + 1, sizeof *fill);
  if (!st && !fill) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory for the graph");
  for (int64_t a = 0; !st && a < ng; a++) fill[a] = xadj[a];
  for (int i = 0; !st && i < g->nrows; i++) {
    int64_t a = g->row_gids[i] / kk;
    for (int e = g->rowptr[i]; e < g->rowptr[i + 1]; e++)
      if (g->col_gids[e] / kk != a && g->vals[e] != 0.0) adj[fill[a]++] = (idx_t)(g->col_gids[e] / kk);
  }
  if (!st) {
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    int ms = METIS_PartGraphKway(&n, &ncon, xadj, adj, NULL, NULL, NULL, &np, NULL, NULL, options, &objval, part);
    if (ms != METIS_OK) st = UTIL_ERROR(UTIL_ERR_LIBRARY, "la_chol: METIS_PartGraphKway failed (%d)", ms);
  }
  free(xadj), free(adj), free(fill);
  return st;
}

/* Rank 0: the new gid of every gathered row (newgid, gathered order), the rows of every part in new order
 * as flat arrays (lengths, columns in new gids, values; rows_of[r] rows for part r) and the part starts. */
static int rp_number(const chol_raw *g, int kk, int nparts, int64_t *newgid, int *rows_of, int64_t *starts,
                     int **len_out, int64_t **col_out, double **val_out) {
  int64_t n = g->nrows, ng = n / kk;
  idx_t *part = util_malloc((size_t)ng + 1, sizeof *part);
  int64_t *pos = util_malloc((size_t)n + 1, sizeof *pos), *gnew = util_malloc((size_t)ng + 1, sizeof *gnew);
  int64_t *cnt = util_calloc((size_t)nparts + 1, sizeof *cnt);
  int st = (!part || !pos || !gnew || !cnt) ? UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory") : 0;
  for (int64_t i = 0; !st && i < n; i++) {
    if (g->row_gids[i] < 0 || g->row_gids[i] >= n) st = UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: row gid %lld outside 0 .. %lld", (long long)g->row_gids[i], (long long)n - 1);
    else pos[g->row_gids[i]] = i;
  }
  if (!st) st = rp_metis(g, kk, ng, nparts, part);
  for (int64_t a = 0; !st && a < ng; a++) cnt[part[a] + 1]++;
  for (int r = 0; !st && r < nparts; r++) cnt[r + 1] += cnt[r];
  for (int r = 0; !st && r <= nparts; r++) starts[r] = cnt[r] * kk;
  for (int64_t a = 0; !st && a < ng; a++) gnew[a] = cnt[part[a]]++;
  for (int64_t i = 0; !st && i < n; i++) newgid[i] = gnew[g->row_gids[i] / kk] * kk + g->row_gids[i] % kk;
  int64_t nnz = g->rowptr[n];
  int *len = st ? NULL : util_malloc((size_t)n + 1, sizeof *len);
  int64_t *col = st ? NULL : util_malloc((size_t)nnz + 1, sizeof *col);
  double *val = st ? NULL : util_malloc((size_t)nnz + 1, sizeof *val);
  if (!st && (!len || !col || !val)) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  /* rows in new-gid order: new gid q is gathered row pos[old gid of q] */
  int64_t *old_of = st ? NULL : util_malloc((size_t)n + 1, sizeof *old_of);
  if (!st && !old_of) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  for (int64_t i = 0; !st && i < n; i++) old_of[newgid[i]] = i;
  for (int64_t q = 0, e0 = 0; !st && q < n; q++) {
    int64_t i = old_of[q];
    len[q] = g->rowptr[i + 1] - g->rowptr[i];
    for (int e = g->rowptr[i]; e < g->rowptr[i + 1]; e++, e0++)
      col[e0] = newgid[pos[g->col_gids[e]]], val[e0] = g->vals[e];
  }
  for (int r = 0; !st && r < nparts; r++) rows_of[r] = (int)(starts[r + 1] - starts[r]);
  free(part), free(pos), free(gnew), free(cnt), free(old_of);
  if (st) {
    free(len), free(col), free(val);
    return st;
  }
  *len_out = len, *col_out = col, *val_out = val;
  return UTIL_OK;
}

/* Scatter the rows of every part from rank 0 (len, col, val in new order; starts) into nr (collective). */
static int rp_scatter_rows(const int64_t *starts, const int *rows_of, const int *len, const int64_t *col,
                           const double *val, chol_raw *nr) {
  int size = util_size(), rank = util_rank(), n = 0, st = 0;
  int *rd = NULL, *zc = NULL, *zd = NULL;
  if (rank == 0) {
    rd = util_calloc((size_t)size, sizeof *rd), zc = util_calloc((size_t)size, sizeof *zc);
    zd = util_calloc((size_t)size, sizeof *zd);
    if (!rd || !zc || !zd) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
    for (int r = 0, q = 0, z = 0; !st && r < size; r++) {
      rd[r] = (int)starts[r], zd[r] = z;
      for (int i = 0; i < rows_of[r]; i++) zc[r] += len[q++];
      z += zc[r];
    }
  }
  UTIL_CHECK(util_agree(st));
  MPI_Scatter(rows_of, 1, MPI_INT, &n, 1, MPI_INT, 0, comm());
  int nz = 0;
  MPI_Scatter(zc, 1, MPI_INT, &nz, 1, MPI_INT, 0, comm());
  nr->nrows = n;
  nr->row_gids = util_malloc((size_t)n + 1, sizeof(int64_t));
  nr->rowptr = util_calloc((size_t)n + 1, sizeof(int));
  nr->col_gids = util_malloc((size_t)nz + 1, sizeof(int64_t));
  nr->vals = util_malloc((size_t)nz + 1, sizeof(double));
  st = (!nr->row_gids || !nr->rowptr || !nr->col_gids || !nr->vals) ? UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory") : 0;
  st = util_agree(st);
  if (!st) {
    MPI_Scatterv(len, rows_of, rd, MPI_INT, nr->rowptr + 1, n, MPI_INT, 0, comm());
    MPI_Scatterv(col, zc, zd, MPI_INT64_T, nr->col_gids, nz, MPI_INT64_T, 0, comm());
    MPI_Scatterv(val, zc, zd, MPI_DOUBLE, nr->vals, nz, MPI_DOUBLE, 0, comm());
    for (int i = 0; i < n; i++) nr->rowptr[i + 1] += nr->rowptr[i], nr->row_gids[i] = starts[rank] + i;
  }
  free(rd), free(zc), free(zd);
  return st;
}

/* The exchange plan between the owned rows (new gids mynew, original order) and the new layout. */
static int rp_plan(chol_rp *r, int nlocal, const int64_t *mynew, const int64_t *starts) {
  int size = util_size();
  r->to_counts = util_calloc((size_t)size, sizeof(int)), r->to_displs = util_calloc((size_t)size, sizeof(int));
  r->from_counts = util_calloc((size_t)size, sizeof(int)), r->from_displs = util_calloc((size_t)size, sizeof(int));
  r->send_idx = util_malloc((size_t)nlocal + 1, sizeof *r->send_idx);
  int *dest = util_malloc((size_t)nlocal + 1, sizeof *dest);
  int64_t *sg = util_malloc((size_t)nlocal + 1, sizeof *sg);
  int st = (!r->to_counts || !r->to_displs || !r->from_counts || !r->from_displs || !r->send_idx || !dest || !sg)
               ? UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory") : 0;
  for (int i = 0; !st && i < nlocal; i++) {
    int lo = 0;
    while (lo < size - 1 && mynew[i] >= starts[lo + 1]) lo++;
    dest[i] = lo, r->to_counts[lo]++;
  }
  st = util_agree(st);
  if (!st) {
    MPI_Alltoall(r->to_counts, 1, MPI_INT, r->from_counts, 1, MPI_INT, comm());
    int64_t ns = 0, nf = 0;
    st = displacements(r->to_counts, r->to_displs, size, &ns);
    if (!st) st = displacements(r->from_counts, r->from_displs, size, &nf);
    int *fill = st ? NULL : util_malloc((size_t)size + 1, sizeof *fill);
    r->recv_pos = st ? NULL : util_malloc((size_t)nf + 1, sizeof *r->recv_pos);
    r->sbuf = util_malloc((size_t)nlocal + 1, sizeof *r->sbuf), r->rbuf = util_malloc((size_t)nf + 1, sizeof *r->rbuf);
    r->xn = util_malloc((size_t)nf + 1, sizeof *r->xn), r->yn = util_malloc((size_t)nf + 1, sizeof *r->yn);
    if (!st && (!fill || !r->recv_pos || !r->sbuf || !r->rbuf || !r->xn || !r->yn))
      st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
    for (int q = 0; !st && q < size; q++) fill[q] = r->to_displs[q];
    for (int i = 0; !st && i < nlocal; i++) r->send_idx[fill[dest[i]]] = i, sg[fill[dest[i]]++] = mynew[i];
    free(fill);
    st = util_agree(st);
    if (!st) {
      MPI_Alltoallv(sg, r->to_counts, r->to_displs, MPI_INT64_T, r->recv_pos, r->from_counts, r->from_displs,
                    MPI_INT64_T, comm());
      for (int64_t j = 0; j < nf; j++) r->recv_pos[j] -= r->nfirst;
    }
  }
  free(dest), free(sg);
  return st;
}

/* Gather the matrix on rank 0, partition and renumber it there, scatter the parts: nr on every rank. */
static int rp_setup(la_chol *c, const chol_raw *raw, int kk, chol_raw *nr) {
  int size = util_size(), rank = util_rank();
  chol_raw g = {0};
  UTIL_CHECK(gather_raw(raw, c, &g));
  int64_t *newgid = NULL, *starts = util_calloc((size_t)size + 1, sizeof *starts), *mynew = NULL;
  int *rows_of = NULL, *len = NULL;
  int64_t *col = NULL;
  double *val = NULL;
  int st = starts ? 0 : UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  if (!st && rank == 0) {
    newgid = util_malloc((size_t)g.nrows + 1, sizeof *newgid);
    rows_of = util_calloc((size_t)size, sizeof *rows_of);
    st = (!newgid || !rows_of) ? UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory")
                               : rp_number(&g, kk, size, newgid, rows_of, starts, &len, &col, &val);
  }
  raw_free(&g);
  st = util_agree(st);
  if (!st) {
    MPI_Bcast(starts, size + 1, MPI_INT64_T, 0, comm());
    st = rp_scatter_rows(starts, rows_of, len, col, val, nr);
  }
  if (!st) {
    mynew = util_malloc((size_t)raw->nrows + 1, sizeof *mynew);
    c->rp = util_calloc(1, sizeof *c->rp);
    st = util_agree(mynew && c->rp ? 0 : UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory"));
  }
  if (!st) {
    MPI_Scatterv(newgid, c->counts, c->displs, MPI_INT64_T, mynew, raw->nrows, MPI_INT64_T, 0, comm());
    c->rp->nfirst = starts[rank], c->rp->nnew = nr->nrows;
    st = rp_plan(c->rp, raw->nrows, mynew, starts);
  }
  free(newgid), free(starts), free(mynew), free(rows_of), free(len), free(col), free(val);
  return st;
}

/* y = A^-1 x in the substructured mode: to the new layout, solve, back (collective). */
static int rp_apply(la_chol *c, const double *x, double *y) {
  chol_rp *r = c->rp;
  for (int j = 0; j < c->nlocal; j++) r->sbuf[j] = x[r->send_idx[j]];
  MPI_Alltoallv(r->sbuf, r->to_counts, r->to_displs, MPI_DOUBLE, r->rbuf, r->from_counts, r->from_displs, MPI_DOUBLE,
                comm());
  for (int j = 0; j < r->nnew; j++) r->xn[r->recv_pos[j]] = r->rbuf[j];
  UTIL_CHECK(dd_apply(c->dd, r->xn, r->yn));
  for (int j = 0; j < r->nnew; j++) r->rbuf[j] = r->yn[r->recv_pos[j]];
  MPI_Alltoallv(r->rbuf, r->from_counts, r->from_displs, MPI_DOUBLE, r->sbuf, r->to_counts, r->to_displs, MPI_DOUBLE,
                comm());
  for (int j = 0; j < c->nlocal; j++) y[r->send_idx[j]] = r->sbuf[j];
  return UTIL_OK;
}

/* ---- statistics over ranks ------------------------------------------------------------------------ */
/* Local mode: sums of sizes, maxima of times and peak memory, AND of supernodal; rank 0's ordering. */
static int stats_reduce(la_chol_stats *s) {
  int64_t sum[5] = {s->n, s->n_dirichlet, s->nnz_a, s->nnz_l, s->memory_bytes};
  int64_t mx[3] = {s->peak_bytes, !s->supernodal, s->scalar_components == 1};
  double t[3] = {s->analyse_seconds, s->factor_seconds, s->setup_seconds}, fl = s->factor_flops;
  UTIL_CHECK(util_allreduce_sum_int64(sum, 5));
  UTIL_CHECK(util_allreduce_sum_double(&fl, 1));
  s->factor_flops = fl;
  UTIL_CHECK(util_allreduce_max_int64(mx, 3));
  UTIL_CHECK(util_allreduce_max_double(t, 3));
  s->n = sum[0], s->n_dirichlet = sum[1], s->nnz_a = sum[2], s->nnz_l = sum[3], s->memory_bytes = sum[4];
  s->peak_bytes = mx[0], s->supernodal = !mx[1];
  if (mx[2]) s->scalar_components = 1; /* one rank fell back: report the full path */
  s->analyse_seconds = t[0], s->factor_seconds = t[1], s->setup_seconds = t[2];
  MPI_Bcast(s->ordering, (int)sizeof s->ordering, MPI_CHAR, 0, comm());
  return UTIL_OK;
}

/* ---- public ---------------------------------------------------------------------------------------- */
void la_chol_params_default(la_chol_params *p) {
  p->scalar_components = 0;
  p->local = 0;
  p->schur = 0;
}

/* Local mode: factorise the owned block on every rank. */
static int create_local(la_chol *c, chol_raw *raw, la_map rm, int k) {
  chol_csr a = {0};
  int st = owned_block(raw, rm, &a);
  if (a.gid) raw->row_gids = NULL; /* owned by a now */
  if (!st) st = sys_create(&a, k, &c->sys, &c->st);
  csr_free(&a);
  return util_agree(st);
}

/* Gathered mode: factorise the whole matrix on rank 0; statistics broadcast. */
static int create_gathered(la_chol *c, chol_raw *raw, int k) {
  chol_raw g = {0};
  UTIL_CHECK(gather_raw(raw, c, &g));
  int st = 0;
  if (util_rank() == 0) {
    chol_csr a = {0};
    st = gathered_csr(&g, &a);
    if (!st) st = sys_create(&a, k, &c->sys, &c->st);
    csr_free(&a);
    if (!st) {
      c->xg = util_malloc((size_t)c->nglobal + 1, sizeof(double));
      c->yg = util_malloc((size_t)c->nglobal + 1, sizeof(double));
      if (!c->xg || !c->yg) st = UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
    }
  }
  raw_free(&g);
  UTIL_CHECK(util_agree(st));
  MPI_Bcast(&c->st, (int)sizeof c->st, MPI_BYTE, 0, comm());
  return UTIL_OK;
}

/* Substructured mode: the block's own subdomains (groups of kk rows: the k components of the scalar path,
 * else 3 when the rows come in threes), then every rank factorises its interior with its interface last and
 * rank 0 the interface Schur complement. */
static int create_schur(la_chol *c, chol_raw *raw, int k) {
  int kk = k > 1 ? k : 3;
  int64_t bad = raw->nrows % kk != 0 || (raw->nrows > 0 && raw->row_gids[0] % kk != 0);
  UTIL_CHECK(util_allreduce_max_int64(&bad, 1));
  if (bad) kk = 1;
  chol_raw nr = {0};
  double t0 = util_wtime();
  int st = rp_setup(c, raw, kk, &nr);
  util_log(UTIL_LOG_DEBUG, "la_chol: substructured: subdomains (gather, METIS, scatter) %.3f s", util_wtime() - t0);
  if (!st) {
    c->dd = util_calloc(1, sizeof *c->dd);
    st = util_agree(c->dd ? 0 : UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory"));
  }
  if (!st) st = dd_setup(c->dd, &nr, c->rp->nfirst, k, &c->st);
  raw_free(&nr);
  return st;
}

static int create_impl(la_mat a, const la_chol_params *p, la_chol *c) {
  UTIL_CHECK(util_agree(check_square(a)));
  chol_raw raw = {0};
  UTIL_CHECK(util_agree(la_mat_extract_csr(a, &raw.nrows, &raw.row_gids, &raw.rowptr, &raw.col_gids, &raw.vals)));
  c->nlocal = raw.nrows;
  c->mode = (util_size() == 1 || p->local) ? CHOL_MODE_LOCAL : p->schur ? CHOL_MODE_SCHUR : CHOL_MODE_GATHER;
  c->st.local = util_size() > 1 && p->local;
  c->st.schur = c->mode == CHOL_MODE_SCHUR;
  int k = p->scalar_components > 1 ? p->scalar_components : 1;
  int st = c->mode == CHOL_MODE_LOCAL  ? create_local(c, &raw, la_mat_row_map(a), k)
           : c->mode == CHOL_MODE_SCHUR ? create_schur(c, &raw, k)
                                        : create_gathered(c, &raw, k);
  raw_free(&raw);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  if (c->mode != CHOL_MODE_GATHER) UTIL_CHECK(stats_reduce(&c->st));
  return UTIL_OK;
}

int la_chol_create(la_mat a, const la_chol_params *p, la_chol **out) {
  *out = NULL;
  la_chol_params def;
  if (!p) la_chol_params_default(&def), p = &def;
  if (p->scalar_components < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_chol: scalar_components = %d (0 or the number of components)",
                      p->scalar_components);
  double t0 = util_wtime();
  la_chol *c = util_calloc(1, sizeof *c);
  if (!c) return UTIL_ERROR(UTIL_ERR_MEMORY, "la_chol: no memory");
  int st = create_impl(a, p, c);
  if (st) {
    la_chol_destroy(&c);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  double t = util_wtime() - t0;
  UTIL_CHECK(util_allreduce_max_double(&t, 1));
  c->st.setup_seconds = t;
  util_log(UTIL_LOG_DEBUG,
           "la_chol: %lld rows (%lld identity), %d component(s), %s, ordering %s, nnz(L) %lld, %.1f MB, interface %lld, "
           "analyse %.3f s, factor %.3f s (%.2g flop)",
           (long long)c->st.n, (long long)c->st.n_dirichlet, c->st.scalar_components,
           c->st.local ? "block Jacobi" : c->st.schur ? "exact, substructured" : "exact", c->st.ordering, (long long)c->st.nnz_l,
           (double)c->st.memory_bytes / 1048576.0, (long long)c->st.n_interface, c->st.analyse_seconds, c->st.factor_seconds, c->st.factor_flops);
  *out = c;
  return UTIL_OK;
}

/* Gathered mode: x -> rank 0, solve there, y <- rank 0 (collective). */
static int apply_gathered(la_chol *c, const double *x, double *y) {
  int rank = util_rank(), st = 0;
  MPI_Gatherv(x, c->nlocal, MPI_DOUBLE, c->xg, c->counts, c->displs, MPI_DOUBLE, 0, comm());
  if (rank == 0) st = sys_solve(c->sys, c->xg, c->yg);
  UTIL_CHECK(util_agree(st));
  MPI_Scatterv(c->yg, c->counts, c->displs, MPI_DOUBLE, y, c->nlocal, MPI_DOUBLE, 0, comm());
  return UTIL_OK;
}

int la_chol_apply(void *ctx, la_vec x, la_vec y) {
  la_chol *c = ctx;
  if (la_vec_local_size(x) != c->nlocal || la_vec_local_size(y) != c->nlocal)
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_chol_apply: vectors of local size %d and %d, matrix has %d owned rows",
                      la_vec_local_size(x), la_vec_local_size(y), c->nlocal);
  const double *xd = la_vec_data(x);
  double *yd = la_vec_data(y);
  if (c->mode == CHOL_MODE_GATHER) UTIL_CHECK(apply_gathered(c, xd, yd));
  else if (c->mode == CHOL_MODE_SCHUR) UTIL_CHECK(rp_apply(c, xd, yd));
  else if (c->nlocal > 0) UTIL_CHECK(sys_solve(c->sys, xd, yd));
  return UTIL_OK;
}

void la_chol_get_stats(const la_chol *c, la_chol_stats *s) { *s = c->st; }

void la_chol_destroy(la_chol **pc) {
  if (!pc || !*pc) return;
  la_chol *c = *pc;
  sys_destroy(&c->sys);
  dd_free(c->dd);
  rp_free(c->rp);
  free(c->counts), free(c->displs), free(c->xg), free(c->yg);
  free(c);
  *pc = NULL;
}

double la_chol_estimate_bytes(int64_t n, int scalar_components) { /* la_chol.h: the fit and its data */
  if (scalar_components > 1) return 11.5 * pow((double)n, 1.38);
  return 116.0 * pow((double)n, 1.35);
}
