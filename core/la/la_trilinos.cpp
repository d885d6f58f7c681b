/* la_trilinos.cpp: the Trilinos shim, the only C++ in lamina. It implements the extern "C" API of
 * la.h over Epetra (maps, FE vectors, FE graphs and matrices, import/export), EpetraExt (matrix
 * products, Matrix Market output), ML (smoothed-aggregation AMG), AztecOO (GMRES) and Amesos (KLU,
 * MUMPS); UMFPACK is reached through la_umfpack.c. See docs/linear-algebra.md.
 *
 * Rules of the boundary:
 *  - every entry point is wrapped in LA_BEGIN / LA_END, which converts any C++ exception (std::
 *    exception, Epetra's thrown int codes, anything else) into UTIL_ERR_LIBRARY with the what();
 *  - every Epetra/AztecOO/Amesos/ML return code is checked (LA_CALL: negative = error; LA_CALL0:
 *    any non-zero = error, for calls whose positive "warnings" mean data was dropped);
 *  - global ids are int64_t at the API and int inside (Epetra with 32-bit gids, as ML and AztecOO
 *    require); every conversion checks the range.
 */
#include <mpi.h>

#include <Amesos.h>
#include <Amesos_BaseSolver.h>
#include <AztecOO.h>
#include <EpetraExt_MatrixMatrix.h>
#include <EpetraExt_RowMatrixOut.h>
#include <Epetra_CrsMatrix.h>
#include <Epetra_Export.h>
#include <Epetra_FECrsGraph.h>
#include <Epetra_FECrsMatrix.h>
#include <Epetra_FEVector.h>
#include <Epetra_Import.h>
#include <Epetra_LinearProblem.h>
#include <Epetra_Map.h>
#include <Epetra_MpiComm.h>
#include <Epetra_Operator.h>
#include <Epetra_Vector.h>
#include <Teuchos_ParameterList.hpp>
#include <ml_MultiLevelPreconditioner.h>
#include <ml_utils.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

extern "C" {
#include "la/la.h"
#include "la/la_umfpack.h"
#include "util/util.h"
}

/* ---- boundary helpers ------------------------------------------------------------------------ */
#define LA_BEGIN try {
#define LA_END                                                                                     \
  }                                                                                                \
  catch (const std::exception &e) {                                                                \
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "C++ exception from Trilinos: %s", e.what());              \
  }                                                                                                \
  catch (int code) {                                                                               \
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "Trilinos threw error code %d", code);                     \
  }                                                                                                \
  catch (...) {                                                                                    \
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "unknown C++ exception from Trilinos");                    \
  }

/* A Trilinos call whose negative return is an error (positive = informational warning). */
#define LA_CALL(call)                                                                              \
  do {                                                                                             \
    int la_rc_ = (call);                                                                           \
    if (la_rc_ < 0) return UTIL_ERROR(UTIL_ERR_LIBRARY, "%s returned %d", #call, la_rc_);          \
  } while (0)
/* A Trilinos call where any non-zero return is an error. */
#define LA_CALL0(call)                                                                             \
  do {                                                                                             \
    int la_rc_ = (call);                                                                           \
    if (la_rc_ != 0) return UTIL_ERROR(UTIL_ERR_LIBRARY, "%s returned %d", #call, la_rc_);         \
  } while (0)

static const Epetra_MpiComm &la_comm() {
  static Epetra_MpiComm *comm = nullptr; /* lives until exit; Epetra objects hold clones */
  if (!comm) comm = new Epetra_MpiComm(MPI_COMM_WORLD);
  return *comm;
}

static int la_gid_to_int(int64_t g, int *out, const char *what, int index) {
  if (g < 0 || g > INT_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s[%d] = %lld is outside the 32-bit global id range of Epetra [0, %d]",
                      what, index, (long long)g, INT_MAX);
  *out = (int)g;
  return 0;
}

static int la_gids_to_int(int n, const int64_t *g, std::vector<int> &out, const char *what) {
  if (n < 0) return UTIL_ERROR(UTIL_ERR_INPUT, "negative count %d of %s", n, what);
  if (n > 0 && !g) return UTIL_ERROR(UTIL_ERR_INPUT, "NULL %s array for %d entries", what, n);
  out.resize((size_t)n);
  for (int i = 0; i < n; i++) UTIL_CHECK(la_gid_to_int(g[i], &out[(size_t)i], what, i));
  return 0;
}

/* ---- object layouts ---------------------------------------------------------------------------- */
struct la_map_s {
  Epetra_Map *map;
};
struct la_import_s {
  Epetra_Import *imp;
};
struct la_vec_s {
  Epetra_FEVector *v; /* owned copy or a View (callback wrappers) */
};
/* Off-rank rows declared on this rank: row gid -> sorted column gids. Epetra silently drops values
 * exported to entries missing from the owner's static graph, so the shim checks off-rank sums
 * against what this rank declared (an FE assembly sums exactly the blocks it declared). */
typedef std::unordered_map<int, std::vector<int>> la_nonlocal_pattern;
struct la_graph_s {
  Epetra_FECrsGraph *g;
  std::shared_ptr<la_nonlocal_pattern> nonlocal;
  bool finalized;
};
struct la_mat_s {
  Epetra_CrsMatrix *A;    /* the matrix */
  Epetra_FECrsMatrix *fe; /* == A when assembled from a graph, NULL for product results */
  std::shared_ptr<la_nonlocal_pattern> nonlocal;
  la_map_s row_map, domain_map; /* borrowed views for la_mat_row_map / la_mat_domain_map */
  int sorted = -1;               /* local column indices ascending in every row: 1, 0, or -1 not known yet */
};
enum { LA_DIRECT_AMESOS = 0, LA_DIRECT_UMFPACK = 1 };
struct la_direct_s {
  int kind;
  std::string name;
  Epetra_CrsMatrix *A; /* borrowed: the la_mat must outlive the solver */
  Epetra_LinearProblem *problem;
  Amesos_BaseSolver *amesos;
  la_umfpack *umf;
  std::vector<int> umf_cols_lid; /* UMFPACK: per CSR entry, domain-map lid of the column */
};
struct la_prec_s {
  ML_Epetra::MultiLevelPreconditioner *ml;
  la_direct direct;
  int cycles;
  Epetra_CrsMatrix *A;           /* borrowed */
  std::vector<double> nullspace; /* must outlive ml (ML keeps the pointer) */
  double setup_seconds;
};

static la_mat la_mat_wrap(Epetra_CrsMatrix *A, Epetra_FECrsMatrix *fe) {
  la_mat m = new la_mat_s;
  m->A = A;
  m->fe = fe;
  m->row_map.map = new Epetra_Map(A->RowMap());
  m->domain_map.map = new Epetra_Map(A->DomainMap());
  return m;
}

/* ---- maps -------------------------------------------------------------------------------------- */
extern "C" int la_map_create(int nlocal, const int64_t *gids, la_map *out) {
  LA_BEGIN
  *out = nullptr;
  std::vector<int> g;
  UTIL_CHECK(la_gids_to_int(nlocal, gids, g, "gids"));
  la_map m = new la_map_s;
  m->map = new Epetra_Map(-1, nlocal, nlocal ? g.data() : nullptr, 0, la_comm());
  *out = m;
  return 0;
  LA_END
}

extern "C" int la_map_create_contiguous(int nlocal, la_map *out) {
  LA_BEGIN
  *out = nullptr;
  if (nlocal < 0) return UTIL_ERROR(UTIL_ERR_INPUT, "negative local size %d", nlocal);
  int64_t total = nlocal;
  UTIL_CHECK(util_allreduce_sum_int64(&total, 1));
  if (total > INT_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "global size %lld exceeds Epetra's 32-bit global ids", (long long)total);
  la_map m = new la_map_s;
  m->map = new Epetra_Map(-1, nlocal, 0, la_comm());
  *out = m;
  return 0;
  LA_END
}

extern "C" int la_map_num_local(la_map m) { return m->map->NumMyElements(); }
extern "C" int64_t la_map_num_global(la_map m) { return m->map->NumGlobalElements64(); }
extern "C" int64_t la_map_gid(la_map m, int lid) { return m->map->GID(lid); }
extern "C" int la_map_lid(la_map m, int64_t gid) {
  if (gid < 0 || gid > INT_MAX) return -1;
  return m->map->LID((int)gid);
}
extern "C" int64_t la_map_min_gid(la_map m) { return m->map->MinMyGID(); }
extern "C" void la_map_destroy(la_map *m) {
  if (!m || !*m) return;
  delete (*m)->map;
  delete *m;
  *m = nullptr;
}

extern "C" int la_import_create(la_map target, la_map source, la_import *out) {
  LA_BEGIN
  *out = nullptr;
  la_import im = new la_import_s;
  im->imp = new Epetra_Import(*target->map, *source->map);
  *out = im;
  return 0;
  LA_END
}
extern "C" void la_import_destroy(la_import *im) {
  if (!im || !*im) return;
  delete (*im)->imp;
  delete *im;
  *im = nullptr;
}

/* ---- vectors ----------------------------------------------------------------------------------- */
extern "C" int la_vec_create(la_map m, la_vec *out) {
  LA_BEGIN
  *out = nullptr;
  la_vec v = new la_vec_s;
  v->v = new Epetra_FEVector(*m->map, 1);
  *out = v;
  return 0;
  LA_END
}
/* A non-owning la_vec over column 0 of an Epetra multivector (for callbacks). */
static la_vec la_vec_view(const Epetra_MultiVector &X) {
  la_vec v = new la_vec_s;
  v->v = new Epetra_FEVector(View, X.Map(), const_cast<double *>(X[0]), X.MyLength(), 1);
  return v;
}
extern "C" void la_vec_destroy(la_vec *v) {
  if (!v || !*v) return;
  delete (*v)->v;
  delete *v;
  *v = nullptr;
}
extern "C" int la_vec_local_size(la_vec v) { return v->v->MyLength(); }
extern "C" double *la_vec_data(la_vec v) { return (*v->v)[0]; }

extern "C" int la_vec_set(la_vec v, double a) {
  LA_BEGIN
  LA_CALL0(v->v->PutScalar(a));
  return 0;
  LA_END
}

static int la_vec_check_same(la_vec a, la_vec b, const char *what) {
  if (a->v->MyLength() != b->v->MyLength() || !a->v->Map().SameAs(b->v->Map()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s: vectors on different maps (local sizes %d and %d)", what,
                      a->v->MyLength(), b->v->MyLength());
  return 0;
}

extern "C" int la_vec_copy(la_vec dst, la_vec src) {
  LA_BEGIN
  UTIL_CHECK(la_vec_check_same(dst, src, "la_vec_copy"));
  LA_CALL0(dst->v->Update(1.0, *src->v, 0.0));
  return 0;
  LA_END
}
/* y = a x + b y */
extern "C" int la_vec_axpby(la_vec y, double a, la_vec x, double b) {
  LA_BEGIN
  UTIL_CHECK(la_vec_check_same(y, x, "la_vec_axpby"));
  LA_CALL0(y->v->Update(a, *x->v, b));
  return 0;
  LA_END
}
extern "C" int la_vec_scale(la_vec v, double a) {
  LA_BEGIN
  LA_CALL0(v->v->Scale(a));
  return 0;
  LA_END
}
extern "C" int la_vec_dot(la_vec x, la_vec y, double *out) {
  LA_BEGIN
  UTIL_CHECK(la_vec_check_same(x, y, "la_vec_dot"));
  LA_CALL0(x->v->Dot(*y->v, out));
  return 0;
  LA_END
}
extern "C" int la_vec_norm2(la_vec v, double *out) {
  LA_BEGIN
  LA_CALL0(v->v->Norm2(out));
  return 0;
  LA_END
}
extern "C" int la_vec_norminf(la_vec v, double *out) {
  LA_BEGIN
  LA_CALL0(v->v->NormInf(out));
  return 0;
  LA_END
}
/* y_i = a_i x_i */
extern "C" int la_vec_pointwise_mult(la_vec y, la_vec a, la_vec x) {
  LA_BEGIN
  UTIL_CHECK(la_vec_check_same(y, a, "la_vec_pointwise_mult"));
  UTIL_CHECK(la_vec_check_same(y, x, "la_vec_pointwise_mult"));
  LA_CALL0(y->v->Multiply(1.0, *a->v, *x->v, 0.0));
  return 0;
  LA_END
}
/* y_i = 1 / x_i; a zero x_i is an error naming the gid. */
extern "C" int la_vec_reciprocal(la_vec y, la_vec x) {
  LA_BEGIN
  UTIL_CHECK(la_vec_check_same(y, x, "la_vec_reciprocal"));
  const double *xv = (*x->v)[0];
  double *yv = (*y->v)[0];
  for (int i = 0; i < x->v->MyLength(); i++) {
    if (xv[i] == 0.0)
      return UTIL_ERROR(UTIL_ERR_SOLVER, "reciprocal of a zero entry at gid %lld", (long long)x->v->Map().GID64(i));
    yv[i] = 1.0 / xv[i];
  }
  return 0;
  LA_END
}

extern "C" int la_vec_sum_values(la_vec v, int n, const int64_t *gids, const double *vals) {
  LA_BEGIN
  std::vector<int> g;
  UTIL_CHECK(la_gids_to_int(n, gids, g, "gids"));
  if (n == 0) return 0;
  LA_CALL0(v->v->SumIntoGlobalValues(n, g.data(), vals));
  return 0;
  LA_END
}
extern "C" int la_vec_assemble(la_vec v) {
  LA_BEGIN
  LA_CALL0(v->v->GlobalAssemble(Add));
  return 0;
  LA_END
}
extern "C" int la_vec_import(la_vec dst, la_vec src, la_import im) {
  LA_BEGIN
  if (!dst->v->Map().SameAs(im->imp->TargetMap()) || !src->v->Map().SameAs(im->imp->SourceMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_vec_import: vectors do not match the import's target/source maps");
  LA_CALL0(dst->v->Import(*src->v, *im->imp, Insert));
  return 0;
  LA_END
}
extern "C" int la_vec_export_add(la_vec dst, la_vec src, la_import im) {
  LA_BEGIN
  if (!dst->v->Map().SameAs(im->imp->SourceMap()) || !src->v->Map().SameAs(im->imp->TargetMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_vec_export_add: dst must be on the import's source (owned) map and src on its target map");
  LA_CALL0(dst->v->Export(*src->v, *im->imp, Add));
  return 0;
  LA_END
}

/* ---- graphs ------------------------------------------------------------------------------------ */
extern "C" int la_graph_create(la_map row_map, int max_entries_per_row_hint, la_graph *out) {
  LA_BEGIN
  *out = nullptr;
  if (max_entries_per_row_hint < 0) max_entries_per_row_hint = 0;
  la_graph g = new la_graph_s;
  g->g = new Epetra_FECrsGraph(Copy, *row_map->map, max_entries_per_row_hint);
  g->nonlocal = std::make_shared<la_nonlocal_pattern>();
  g->finalized = false;
  *out = g;
  return 0;
  LA_END
}

extern "C" int la_graph_insert(la_graph g, int nrows, const int64_t *row_gids, int ncols, const int64_t *col_gids) {
  LA_BEGIN
  if (g->finalized) return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_graph_insert after la_graph_finalize");
  static thread_local std::vector<int> r, c; /* reused: called once per element */
  UTIL_CHECK(la_gids_to_int(nrows, row_gids, r, "row_gids"));
  UTIL_CHECK(la_gids_to_int(ncols, col_gids, c, "col_gids"));
  if (nrows == 0 || ncols == 0) return 0;
  LA_CALL(g->g->InsertGlobalIndices(nrows, r.data(), ncols, c.data()));
  for (int i = 0; i < nrows; i++) {
    if (g->g->RowMap().MyGID(r[(size_t)i])) continue;
    std::vector<int> &cols = (*g->nonlocal)[r[(size_t)i]];
    cols.insert(cols.end(), c.begin(), c.end());
  }
  return 0;
  LA_END
}

/* Collective: ship off-rank rows to their owners (GlobalAssemble), FillComplete with the given
 * domain/range maps, compress storage. */
extern "C" int la_graph_finalize(la_graph g, la_map domain_map, la_map range_map) {
  LA_BEGIN
  if (g->finalized) return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_graph_finalize called twice");
  LA_CALL0(g->g->GlobalAssemble(*domain_map->map, *range_map->map, true));
  LA_CALL0(g->g->OptimizeStorage());
  for (auto &kv : *g->nonlocal) {
    std::sort(kv.second.begin(), kv.second.end());
    kv.second.erase(std::unique(kv.second.begin(), kv.second.end()), kv.second.end());
  }
  g->finalized = true;
  return 0;
  LA_END
}

extern "C" void la_graph_destroy(la_graph *g) {
  if (!g || !*g) return;
  delete (*g)->g;
  delete *g;
  *g = nullptr;
}

/* ---- matrices ---------------------------------------------------------------------------------- */
extern "C" int la_mat_create(la_graph g, la_mat *out) {
  LA_BEGIN
  *out = nullptr;
  if (!g->finalized) return UTIL_ERROR(UTIL_ERR_INTERNAL, "la_mat_create on a graph not finalised");
  Epetra_FECrsMatrix *fe = new Epetra_FECrsMatrix(Copy, *g->g);
  la_mat m = la_mat_wrap(fe, fe);
  m->nonlocal = g->nonlocal;
  *out = m;
  LA_CALL0(fe->PutScalar(0.0));
  return 0;
  LA_END
}

extern "C" void la_mat_destroy(la_mat *a) {
  if (!a || !*a) return;
  delete (*a)->A;
  delete (*a)->row_map.map;
  delete (*a)->domain_map.map;
  delete *a;
  *a = nullptr;
}

extern "C" int la_mat_zero(la_mat a) {
  LA_BEGIN
  LA_CALL0(a->A->PutScalar(0.0));
  return 0;
  LA_END
}

static int la_mat_missing_entry(la_mat a, int row, int ncols, const int *cols) {
  /* name the first column not in the pattern of this row (owned rows) */
  int lid = a->A->RowMap().LID(row);
  if (lid >= 0) {
    int n = 0;
    int *idx = nullptr;
    double *v = nullptr;
    if (a->A->ExtractMyRowView(lid, n, v, idx) == 0) {
      for (int j = 0; j < ncols; j++) {
        int clid = a->A->ColMap().LID(cols[j]);
        bool found = false;
        for (int k = 0; k < n && clid >= 0; k++) found = found || idx[k] == clid;
        if (!found)
          return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_mat_sum_block: entry (%d, %d) is not in the matrix graph", row, cols[j]);
      }
    }
  }
  return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_mat_sum_block: Epetra SumIntoGlobalValues failed on row %d", row);
}

/* Owned row lrow += rv at the local columns clid[perm[0..n)] (sorted ascending, no -1). pos[0..n) holds the
 * positions in the row found for the previous row of the block: the rows of one node (its components) have
 * the same column pattern, so they are tried first and checked entry by entry (n loads of the row's index
 * array); when they do not fit, a forward walk over the row's sorted local column indices (one step for the
 * next component of a node, a binary search for the jump to the next node) finds and stores new positions.
 * Returns the position in perm of a column not in the row, or -1. */
static int la_row_merge_sum(Epetra_CrsMatrix *A, int lrow, int n, const int *clid, const int *perm,
                            const double *rv, int *pos, int *pos_len) {
  int len = 0, *idx = nullptr;
  double *v = nullptr;
  if (A->ExtractMyRowView(lrow, len, v, idx) != 0) return 0;
  bool same = *pos_len == len;
  for (int jj = 0; same && jj < n; jj++) same = idx[pos[jj]] == clid[perm[jj]];
  if (same) {
    for (int jj = 0; jj < n; jj++) v[pos[jj]] += rv[perm[jj]];
    return -1;
  }
  *pos_len = -1; /* the positions below are valid only once the whole row matched */
  int k = 0;
  for (int jj = 0; jj < n; jj++) {
    const int j = perm[jj], c = clid[j];
    if (k < len && idx[k] < c) {
      if (k + 1 < len && idx[k + 1] >= c) k++; /* the next column of a node's run */
      else k = (int)(std::lower_bound(idx + k + 1, idx + len, c) - idx); /* a jump to the next node */
    }
    if (k == len || idx[k] != c) return jj;
    v[k] += rv[j];
    pos[jj] = k;
  }
  *pos_len = len;
  return -1;
}

/* Whether every row of A holds its local column indices in ascending order (checked once per matrix: the
 * pattern is static after la_mat_create). */
static bool la_mat_sorted(la_mat a) {
  if (a->sorted >= 0) return a->sorted == 1;
  a->sorted = a->A->IndicesAreLocal() ? 1 : 0;
  for (int i = 0; a->sorted == 1 && i < a->A->NumMyRows(); i++) {
    int len = 0, *idx = nullptr;
    double *v = nullptr;
    if (a->A->ExtractMyRowView(i, len, v, idx) != 0) a->sorted = 0;
    for (int k = 1; a->sorted == 1 && k < len; k++)
      if (idx[k] <= idx[k - 1]) a->sorted = 0;
  }
  return a->sorted == 1;
}

/* Local column ids of the block's columns and their ascending order, for la_row_merge_sum; false when a
 * column is not in the column map (then the generic path names the missing entry). */
static bool la_block_columns(const Epetra_CrsMatrix *A, int ncols, const int *cols, std::vector<int> &clid,
                             std::vector<int> &perm) {
  clid.resize((size_t)ncols), perm.resize((size_t)ncols);
  const Epetra_Map &cm = A->ColMap();
  for (int j = 0; j < ncols; j++) {
    clid[(size_t)j] = cm.LID(cols[j]);
    if (clid[(size_t)j] < 0) return false;
    perm[(size_t)j] = j;
  }
  const int *cl = clid.data();
  std::sort(perm.begin(), perm.end(), [cl](int a, int b) { return cl[a] < cl[b]; });
  return true;
}

/* A += block (row-major). Owned rows of a matrix with sorted local indices (every matrix created from a
 * finalised graph): summed in place by la_row_merge_sum; otherwise Epetra_CrsMatrix::SumIntoGlobalValues
 * on the static pattern; off-rank rows (FE matrices only): checked against the declared pattern, stored by
 * Epetra_FECrsMatrix until la_mat_assemble. A repeated column sums both values in either path. */
extern "C" int la_mat_sum_block(la_mat a, int nrows, const int64_t *row_gids, int ncols, const int64_t *col_gids,
                                const double *vals) {
  LA_BEGIN
  static thread_local std::vector<int> r, c, clid, perm, pos; /* reused: called once per element */
  UTIL_CHECK(la_gids_to_int(nrows, row_gids, r, "row_gids"));
  UTIL_CHECK(la_gids_to_int(ncols, col_gids, c, "col_gids"));
  if (nrows == 0 || ncols == 0) return 0;
  const Epetra_Map &rm = a->A->RowMap();
  const bool fast = la_mat_sorted(a) && la_block_columns(a->A, ncols, c.data(), clid, perm);
  int pos_len = -1; /* no positions of a previous row yet */
  if (fast) pos.resize((size_t)ncols);
  for (int i = 0; i < nrows; i++) {
    int row = r[(size_t)i];
    const double *rv = vals + (size_t)i * (size_t)ncols;
    int lrow = rm.LID(row);
    if (lrow >= 0) {
      if (fast) {
        if (la_row_merge_sum(a->A, lrow, ncols, clid.data(), perm.data(), rv, pos.data(), &pos_len) >= 0)
          return la_mat_missing_entry(a, row, ncols, c.data());
        continue;
      }
      int rc = a->A->Epetra_CrsMatrix::SumIntoGlobalValues(row, ncols, rv, c.data());
      if (rc != 0) return la_mat_missing_entry(a, row, ncols, c.data());
      continue;
    }
    if (!a->fe || !a->nonlocal)
      return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_sum_block: row %d is not owned by rank %d and this matrix is not an FE matrix",
                        row, util_rank());
    auto it = a->nonlocal->find(row);
    if (it == a->nonlocal->end())
      return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_mat_sum_block: off-rank row %d was not declared in the graph on rank %d", row,
                        util_rank());
    for (int j = 0; j < ncols; j++)
      if (!std::binary_search(it->second.begin(), it->second.end(), c[(size_t)j]))
        return UTIL_ERROR(UTIL_ERR_LIBRARY, "la_mat_sum_block: entry (%d, %d) of an off-rank row is not in the graph", row,
                          c[(size_t)j]);
    LA_CALL0(a->fe->SumIntoGlobalValues(1, &row, ncols, c.data(), rv, Epetra_FECrsMatrix::ROW_MAJOR));
  }
  return 0;
  LA_END
}

extern "C" int la_mat_assemble(la_mat a) {
  LA_BEGIN
  if (!a->fe) return 0; /* product results have no off-rank contributions */
  LA_CALL0(a->fe->GlobalAssemble(a->A->DomainMap(), a->A->RangeMap(), false));
  return 0;
  LA_END
}

extern "C" int la_mat_apply(la_mat a, la_vec x, la_vec y) {
  LA_BEGIN
  if (!x->v->Map().SameAs(a->A->DomainMap()) || !y->v->Map().SameAs(a->A->RangeMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_apply: x must be on the domain map and y on the range map");
  LA_CALL0(a->A->Multiply(false, *x->v, *y->v));
  return 0;
  LA_END
}

extern "C" int la_mat_apply_transpose(la_mat a, la_vec x, la_vec y) {
  LA_BEGIN
  if (!x->v->Map().SameAs(a->A->RangeMap()) || !y->v->Map().SameAs(a->A->DomainMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_apply_transpose: x must be on the range map and y on the domain map");
  LA_CALL0(a->A->Multiply(true, *x->v, *y->v));
  return 0;
  LA_END
}

extern "C" int la_mat_get_diagonal(la_mat a, la_vec d) {
  LA_BEGIN
  if (!d->v->Map().SameAs(a->A->RowMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_get_diagonal: d must be on the row map");
  LA_CALL0(a->A->ExtractDiagonalCopy(*(*d->v)(0)));
  return 0;
  LA_END
}

/* d_i = sum_j |a_ij| over the owned rows. */
extern "C" int la_mat_get_abs_row_sum(la_mat a, la_vec d) {
  LA_BEGIN
  if (!d->v->Map().SameAs(a->A->RowMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_get_abs_row_sum: d must be on the row map");
  double *dv = (*d->v)[0];
  for (int i = 0; i < a->A->NumMyRows(); i++) {
    int n = 0;
    double *v = nullptr;
    int *idx = nullptr;
    LA_CALL0(a->A->ExtractMyRowView(i, n, v, idx));
    double s = 0.0;
    for (int k = 0; k < n; k++) s += std::fabs(v[k]);
    dv[i] = s;
  }
  return 0;
  LA_END
}

/* Rows of a filled matrix rewritten in place on their existing pattern (ReplaceMyValues-style, through
 * the row view): identity = 1 on the diagonal (which must be in the pattern), 0 elsewhere. */
static int la_mat_set_rows(la_mat a, int n, const int64_t *gids, bool identity) {
  for (int i = 0; i < n; i++) {
    if (gids[i] < 0 || gids[i] > INT_MAX) continue; /* cannot be owned here */
    int row = (int)gids[i];
    int lid = a->A->RowMap().LID(row);
    if (lid < 0) continue;
    int nent = 0;
    double *v = nullptr;
    int *idx = nullptr;
    LA_CALL0(a->A->ExtractMyRowView(lid, nent, v, idx));
    int diag = identity ? a->A->ColMap().LID(row) : -1;
    bool found = false;
    for (int k = 0; k < nent; k++) {
      v[k] = (identity && idx[k] == diag) ? 1.0 : 0.0;
      found = found || (identity && idx[k] == diag);
    }
    if (identity && !found)
      return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_set_rows_identity: row %d has no diagonal entry in its graph", row);
  }
  return 0;
}
extern "C" int la_mat_set_rows_identity(la_mat a, int n, const int64_t *gids) {
  LA_BEGIN
  UTIL_CHECK(la_mat_set_rows(a, n, gids, true));
  return 0;
  LA_END
}
extern "C" int la_mat_set_rows_zero(la_mat a, int n, const int64_t *gids) {
  LA_BEGIN
  UTIL_CHECK(la_mat_set_rows(a, n, gids, false));
  return 0;
  LA_END
}

/* C = B diag(d)^-1 Bt: scale a copy of Bt's rows by 1/d (LeftScale), then EpetraExt Multiply. */
extern "C" int la_mat_triple_bdbt(la_mat b, la_vec d, la_mat bt, la_mat *c) {
  LA_BEGIN
  *c = nullptr;
  if (!d->v->Map().SameAs(b->A->DomainMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_triple_bdbt: d must be on B's domain map");
  if (!bt->A->RowMap().SameAs(b->A->DomainMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_mat_triple_bdbt: Bt's row map must equal B's domain map");
  Epetra_Vector dinv(d->v->Map());
  const double *dv = (*d->v)[0];
  for (int i = 0; i < dinv.MyLength(); i++) {
    if (dv[i] == 0.0)
      return UTIL_ERROR(UTIL_ERR_SOLVER, "la_mat_triple_bdbt: d is zero at gid %lld", (long long)dinv.Map().GID64(i));
    dinv[i] = 1.0 / dv[i];
  }
  Epetra_CrsMatrix scaled(*bt->A);
  LA_CALL0(scaled.LeftScale(dinv));
  std::unique_ptr<Epetra_CrsMatrix> prod(new Epetra_CrsMatrix(Copy, b->A->RowMap(), 0));
  LA_CALL0(EpetraExt::MatrixMatrix::Multiply(*b->A, false, scaled, false, *prod, true));
  la_mat m = la_mat_wrap(prod.release(), nullptr);
  *c = m;
  return 0;
  LA_END
}

extern "C" int la_mat_duplicate(la_mat a, la_mat *out) {
  LA_BEGIN
  *out = nullptr;
  if (a->fe) {
    Epetra_FECrsMatrix *fe = new Epetra_FECrsMatrix(*a->fe);
    la_mat m = la_mat_wrap(fe, fe);
    m->nonlocal = a->nonlocal;
    *out = m;
  } else {
    *out = la_mat_wrap(new Epetra_CrsMatrix(*a->A), nullptr);
  }
  return 0;
  LA_END
}

extern "C" int64_t la_mat_num_global_nonzeros(la_mat a) { return a->A->NumGlobalNonzeros64(); }

extern "C" int la_mat_extract_csr(la_mat a, int *nrows, int64_t **row_gids, int **rowptr, int64_t **col_gids,
                                  double **vals) {
  LA_BEGIN
  int n = a->A->NumMyRows();
  int nnz = a->A->NumMyNonzeros();
  *nrows = n;
  *row_gids = nullptr;
  *col_gids = nullptr;
  *vals = nullptr;
  *rowptr = (int *)util_malloc((size_t)n + 1, sizeof(int));
  int64_t *rg = (int64_t *)util_malloc(n > 0 ? (size_t)n : 1, sizeof(int64_t));
  int64_t *cg = (int64_t *)util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof(int64_t));
  double *vv = (double *)util_malloc(nnz > 0 ? (size_t)nnz : 1, sizeof(double));
  if (!*rowptr || !rg || !cg || !vv) {
    free(*rowptr);
    free(rg);
    free(cg);
    free(vv);
    *rowptr = nullptr;
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  int pos = 0;
  (*rowptr)[0] = 0;
  for (int i = 0; i < n; i++) {
    int ne = 0;
    double *v = nullptr;
    int *idx = nullptr;
    a->A->ExtractMyRowView(i, ne, v, idx);
    rg[i] = a->A->RowMap().GID64(i);
    for (int k = 0; k < ne; k++, pos++) {
      cg[pos] = a->A->ColMap().GID64(idx[k]);
      vv[pos] = v[k];
    }
    (*rowptr)[i + 1] = pos;
  }
  *row_gids = rg;
  *col_gids = cg;
  *vals = vv;
  return 0;
  LA_END
}

extern "C" la_map la_mat_row_map(la_mat a) { return &a->row_map; }
extern "C" la_map la_mat_domain_map(la_mat a) { return &a->domain_map; }

extern "C" int la_mat_write_mm(la_mat a, const char *path) {
  LA_BEGIN
  int rc = EpetraExt::RowMatrixToMatrixMarketFile(path, *a->A);
  if (rc != 0) return UTIL_ERROR(UTIL_ERR_IO, "cannot write Matrix Market file '%s' (EpetraExt code %d)", path, rc);
  return 0;
  LA_END
}

/* ---- direct solvers ------------------------------------------------------------------------------ */
/* UMFPACK: the owned rows in CSR with domain-map local column indices (1 rank: all columns local). */
static int la_umf_extract(la_direct s, std::vector<int64_t> &rowptr, std::vector<int64_t> &cols, std::vector<double> &vals) {
  const Epetra_CrsMatrix &A = *s->A;
  int n = A.NumMyRows();
  rowptr.assign((size_t)n + 1, 0);
  cols.clear();
  vals.clear();
  for (int i = 0; i < n; i++) {
    int ne = 0;
    double *v = nullptr;
    int *idx = nullptr;
    LA_CALL0(A.ExtractMyRowView(i, ne, v, idx));
    for (int k = 0; k < ne; k++) {
      int lid = A.DomainMap().LID(A.ColMap().GID(idx[k]));
      if (lid < 0) return UTIL_ERROR(UTIL_ERR_INTERNAL, "UMFPACK: column gid %d not in the domain map", A.ColMap().GID(idx[k]));
      cols.push_back(lid);
      vals.push_back(v[k]);
    }
    rowptr[(size_t)i + 1] = (int64_t)cols.size();
  }
  return 0;
}

static int la_direct_factor(la_direct s) {
  if (s->kind == LA_DIRECT_UMFPACK) {
    std::vector<int64_t> rowptr, cols;
    std::vector<double> vals;
    UTIL_CHECK(la_umf_extract(s, rowptr, cols, vals));
    if (s->umf) {
      UTIL_CHECK(la_umfpack_refactor(s->umf, vals.data()));
    } else {
      UTIL_CHECK(la_umfpack_factor(s->A->NumMyRows(), rowptr.data(), cols.data(), vals.data(), &s->umf));
    }
    return 0;
  }
  int rc = s->amesos->NumericFactorization();
  if (rc != 0)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "Amesos %s numeric factorisation failed (code %d): singular matrix?", s->name.c_str(), rc);
  return 0;
}

extern "C" int la_direct_create(la_mat a, const char *kind, la_direct *out) {
  LA_BEGIN
  *out = nullptr;
  std::string k = kind ? kind : "";
  if (a->A->NumGlobalRows64() != a->A->NumGlobalCols64() || !a->A->RowMap().SameAs(a->A->DomainMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "direct solver %s: the matrix must be square with row map = domain map", k.c_str());
  std::unique_ptr<la_direct_s> s(new la_direct_s);
  s->name = k;
  s->A = a->A;
  s->problem = nullptr;
  s->amesos = nullptr;
  s->umf = nullptr;
  if (k == "UMFPACK") {
    if (util_size() > 1)
      return UTIL_ERROR(UTIL_ERR_INPUT, "direct solver UMFPACK runs on 1 rank only (this run has %d); use KLU or MUMPS",
                        util_size());
    s->kind = LA_DIRECT_UMFPACK;
    UTIL_CHECK(la_direct_factor(s.get()));
    *out = s.release();
    return 0;
  }
  std::string amesos_name;
  if (k == "KLU") amesos_name = "Amesos_Klu";
  else if (k == "MUMPS") amesos_name = "Amesos_Mumps";
  else return UTIL_ERROR(UTIL_ERR_INPUT, "unknown direct solver '%s' (KLU, MUMPS, UMFPACK)", k.c_str());
  Amesos factory;
  if (!factory.Query(amesos_name))
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "Amesos in this Trilinos build has no %s", amesos_name.c_str());
  s->kind = LA_DIRECT_AMESOS;
  s->problem = new Epetra_LinearProblem();
  s->problem->SetOperator(a->A);
  s->amesos = factory.Create(amesos_name, *s->problem);
  if (!s->amesos) {
    delete s->problem;
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "Amesos factory could not create %s", amesos_name.c_str());
  }
  la_direct d = s.release();
  int rc = d->amesos->SymbolicFactorization();
  if (rc != 0) {
    la_direct_destroy(&d);
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "Amesos %s symbolic factorisation failed (code %d)", k.c_str(), rc);
  }
  int st = la_direct_factor(d);
  if (st) {
    la_direct_destroy(&d);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  *out = d;
  return 0;
  LA_END
}

static int la_direct_solve_mv(la_direct s, const Epetra_MultiVector &B, Epetra_MultiVector &X) {
  if (!B.Map().SameAs(s->A->RowMap()) || !X.Map().SameAs(s->A->DomainMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "direct solve: b must be on the row map and x on the domain map");
  if (s->kind == LA_DIRECT_UMFPACK) {
    UTIL_CHECK(la_umfpack_solve(s->umf, B[0], X[0]));
    return 0;
  }
  s->problem->SetLHS(&X);
  s->problem->SetRHS(const_cast<Epetra_MultiVector *>(&B));
  int rc = s->amesos->Solve();
  s->problem->SetLHS(nullptr);
  s->problem->SetRHS(nullptr);
  if (rc != 0) return UTIL_ERROR(UTIL_ERR_LIBRARY, "Amesos %s solve failed (code %d)", s->name.c_str(), rc);
  return 0;
}

extern "C" int la_direct_solve(la_direct s, la_vec b, la_vec x) {
  LA_BEGIN
  if (b->v == x->v || (*b->v)[0] == (*x->v)[0]) {
    Epetra_MultiVector tmp(*b->v);
    UTIL_CHECK(la_direct_solve_mv(s, tmp, *x->v));
  } else {
    UTIL_CHECK(la_direct_solve_mv(s, *b->v, *x->v));
  }
  return 0;
  LA_END
}

extern "C" int la_direct_refactor(la_direct s) {
  LA_BEGIN
  UTIL_CHECK(la_direct_factor(s));
  return 0;
  LA_END
}

extern "C" void la_direct_destroy(la_direct *s) {
  if (!s || !*s) return;
  try {
    delete (*s)->amesos;
    delete (*s)->problem;
  } catch (...) {
  }
  la_umfpack_destroy(&(*s)->umf);
  delete *s;
  *s = nullptr;
}

/* ---- ML preconditioner --------------------------------------------------------------------------- */
static void la_copy_str(char *dst, size_t n, const char *src) {
  std::strncpy(dst, src, n - 1);
  dst[n - 1] = '\0';
}

extern "C" void la_ml_params_default(la_ml_params *p) {
  std::memset(p, 0, sizeof *p);
  la_copy_str(p->type, sizeof p->type, "SA");
  p->max_levels = 10;
  la_copy_str(p->smoother, sizeof p->smoother, "symmetric Gauss-Seidel");
  p->sweeps = 2;
  p->damping = 1.0;
  la_copy_str(p->aggregation, sizeof p->aggregation, "Uncoupled");
  la_copy_str(p->coarse, sizeof p->coarse, "Amesos-KLU");
  p->coarse_max_size = 128;
  p->cycles = 1;
  p->pde_equations = 1;
  p->threshold = 0.0;
  p->verbosity = 0;
}

static bool la_in(const std::string &s, std::initializer_list<const char *> opts) {
  for (const char *o : opts)
    if (s == o) return true;
  return false;
}

/* Rigid-body modes of a 3D vector field, interleaved dofs (3 per node), coordinates centred at the
 * global centroid: translations e_x, e_y, e_z and rotations about z (-y, x, 0), x (0, -z, y) and
 * y (z, 0, -x). ML's layout: vector k occupies [k*nlocal, (k+1)*nlocal). */
static int la_rigid_body_modes(int nlocal, const double *coords, std::vector<double> &ns) {
  if (nlocal % 3 != 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "rigid-body null space: %d local rows is not a multiple of 3", nlocal);
  double c[4] = {0, 0, 0, (double)(nlocal / 3)};
  for (int i = 0; i < nlocal / 3; i++)
    for (int d = 0; d < 3; d++) c[d] += coords[3 * i + d];
  UTIL_CHECK(util_allreduce_sum_double(c, 4));
  for (int d = 0; d < 3 && c[3] > 0; d++) c[d] /= c[3];
  ns.assign((size_t)6 * (size_t)nlocal, 0.0);
  for (int i = 0; i < nlocal / 3; i++) {
    double x = coords[3 * i] - c[0], y = coords[3 * i + 1] - c[1], z = coords[3 * i + 2] - c[2];
    for (int d = 0; d < 3; d++) ns[(size_t)d * nlocal + 3 * i + d] = 1.0;
    double *r = &ns[(size_t)3 * nlocal + 3 * i];
    r[0] = -y, r[1] = x, r[2] = 0.0; /* about z */
    r += nlocal;
    r[0] = 0.0, r[1] = -z, r[2] = y; /* about x */
    r += nlocal;
    r[0] = z, r[1] = 0.0, r[2] = -x; /* about y */
  }
  return 0;
}

/* Largest matrix factorised directly instead of ML when a rank owns none of its rows. */
#define LA_ML_EMPTY_RANK_DIRECT_MAX 200000

/* ML with a rank that owns no rows deadlocks (Trilinos 13.2): ML_Amesos_Gen splits the communicator into the
 * ranks with coarse rows, and the others leave the set-up while ML_Epetra::RowMatrix still exchanges
 * boundary data over the whole communicator (seen with gdb: 8 ranks on the 120-tet tube, the pressure
 * Schur complement of 34 rows with none on rank 7). Such matrices are small (a part of a tiny mesh):
 * factorise them with KLU instead, which gathers the rows over the whole communicator; refuse a large one.
 * *direct = 1 when the fallback applies. Collective. */
static int la_ml_empty_rank_fallback(la_mat a, int *direct) {
  *direct = 0;
  double v[2] = {a->A->NumMyRows() == 0 ? 1.0 : 0.0, a->A->NumMyRows() == 0 ? (double)util_rank() : -1.0};
  UTIL_CHECK(util_allreduce_max_double(v, 2));
  if (v[0] == 0) return 0;
  long long n = a->A->NumGlobalRows64();
  if (n > LA_ML_EMPTY_RANK_DIRECT_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "ML preconditioner: rank %d owns none of the %lld rows of the matrix (ML cannot set up with an "
                      "empty rank and the matrix is too large to factorise directly): use fewer ranks",
                      (int)v[1], n);
  static int logged = 0; /* once per process: the fallback repeats at every set-up */
  if (util_rank() == 0 && !logged++)
    util_log(UTIL_LOG_INFO, "ML preconditioner: rank %d owns none of the %lld rows; using an exact KLU "
             "factorisation of this small matrix instead (ML's coarse solver cannot run with an empty rank)",
             (int)v[1], n);
  *direct = 1;
  return 0;
}

extern "C" int la_prec_ml_create(la_mat a, const la_ml_params *p, const double *coords, la_prec *out) {
  LA_BEGIN
  *out = nullptr;
  int direct = 0;
  UTIL_CHECK(la_ml_empty_rank_fallback(a, &direct));
  if (direct) return la_prec_direct_create(a, "KLU", out);
  double t0 = util_wtime();
  std::string type = p->type, agg = p->aggregation;
  if (!la_in(type, {"SA", "NSSA", "DD", "DD-ML"}))
    return UTIL_ERROR(UTIL_ERR_INPUT, "ML type '%s' unknown (SA, NSSA, DD, DD-ML)", p->type);
  if (!la_in(agg, {"Uncoupled", "MIS", "Uncoupled-MIS"}))
    return UTIL_ERROR(UTIL_ERR_INPUT, "ML aggregation '%s' unavailable (Debian's ML has no METIS): use Uncoupled, MIS or Uncoupled-MIS",
                      p->aggregation);
  if (p->cycles < 1) return UTIL_ERROR(UTIL_ERR_INPUT, "ML cycles = %d must be >= 1", p->cycles);
  std::unique_ptr<la_prec_s> pr(new la_prec_s);
  pr->ml = nullptr;
  pr->direct = nullptr;
  pr->cycles = p->cycles;
  pr->A = a->A;
  Teuchos::ParameterList list;
  ML_Epetra::SetDefaults(type, list);
  list.set("max levels", p->max_levels);
  list.set("smoother: type", std::string(p->smoother));
  list.set("smoother: sweeps", p->sweeps);
  list.set("smoother: damping factor", p->damping);
  list.set("aggregation: type", agg);
  list.set("coarse: type", std::string(p->coarse));
  list.set("coarse: max size", p->coarse_max_size);
  list.set("PDE equations", p->pde_equations);
  list.set("aggregation: threshold", p->threshold);
  list.set("ML output", p->verbosity);
  if (coords && p->pde_equations == 3) {
    UTIL_CHECK(la_rigid_body_modes(a->A->NumMyRows(), coords, pr->nullspace));
    list.set("null space: type", std::string("pre-computed"));
    list.set("null space: dimension", 6);
    list.set("null space: vectors", pr->nullspace.data());
  }
  /* ML's set-up draws random vectors (eigenvalue estimates of smoothed aggregation) from one process-wide
   * seed that advances with every set-up: reset it to its initial value so that a preconditioner depends
   * only on its matrix, not on the set-ups done before (restart equality, docs/checkpoint-format.md). */
  static int ml_seed0 = 0;
  if (ml_seed0 <= 0) {
    ML_random_init();
    ml_seed0 = ML_get_random_seed();
    if (ml_seed0 <= 0) ml_seed0 = 31415927; /* ML requires a seed in [1, 2^31 - 2] */
  }
  ML_set_random_seed(ml_seed0);
  pr->ml = new ML_Epetra::MultiLevelPreconditioner(*a->A, list, false);
  int rc = pr->ml->ComputePreconditioner();
  if (rc != 0) {
    delete pr->ml;
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "ML ComputePreconditioner failed (code %d)", rc);
  }
  pr->setup_seconds = util_wtime() - t0;
  *out = pr.release();
  return 0;
  LA_END
}

extern "C" int la_prec_direct_create(la_mat a, const char *kind, la_prec *out) {
  LA_BEGIN
  *out = nullptr;
  double t0 = util_wtime();
  la_direct d = nullptr;
  UTIL_CHECK(la_direct_create(a, kind, &d));
  la_prec pr = new la_prec_s;
  pr->ml = nullptr;
  pr->direct = d;
  pr->cycles = 1;
  pr->A = a->A;
  pr->setup_seconds = util_wtime() - t0;
  *out = pr;
  return 0;
  LA_END
}

/* Y = P^-1 X. ML with cycles > 1: stationary iteration y_{k+1} = y_k + M^-1 (x - A y_k), y_0 = M^-1 x. */
static int la_prec_apply_mv(la_prec p, const Epetra_MultiVector &X, Epetra_MultiVector &Y) {
  if (p->direct) {
    UTIL_CHECK(la_direct_solve_mv(p->direct, X, Y));
    return 0;
  }
  LA_CALL0(p->ml->ApplyInverse(X, Y));
  if (p->cycles > 1) {
    Epetra_MultiVector r(X.Map(), X.NumVectors()), dy(Y.Map(), Y.NumVectors());
    for (int k = 1; k < p->cycles; k++) {
      LA_CALL0(p->A->Multiply(false, Y, r));
      LA_CALL0(r.Update(1.0, X, -1.0));
      LA_CALL0(p->ml->ApplyInverse(r, dy));
      LA_CALL0(Y.Update(1.0, dy, 1.0));
    }
  }
  return 0;
}

extern "C" int la_prec_apply(la_prec p, la_vec x, la_vec y) {
  LA_BEGIN
  if ((*x->v)[0] == (*y->v)[0]) {
    Epetra_MultiVector tmp(*x->v);
    UTIL_CHECK(la_prec_apply_mv(p, tmp, *y->v));
  } else {
    UTIL_CHECK(la_prec_apply_mv(p, *x->v, *y->v));
  }
  return 0;
  LA_END
}

extern "C" double la_prec_setup_seconds(la_prec p) { return p ? p->setup_seconds : 0.0; }

extern "C" double la_prec_ml_complexity(la_prec p, int *levels) {
  double c = 0.0, fine = 0.0;
  if (p && p->ml) p->ml->Complexities(c, fine); /* reads ML_Aggregate's set-up statistics, no communication */
  if (levels) *levels = p && p->ml && p->ml->GetML() ? p->ml->GetML()->ML_num_actual_levels : 0;
  return c;
}

extern "C" void la_prec_destroy(la_prec *p) {
  if (!p || !*p) return;
  try {
    delete (*p)->ml;
  } catch (...) {
  }
  la_direct_destroy(&(*p)->direct);
  delete *p;
  *p = nullptr;
}

/* ---- GMRES --------------------------------------------------------------------------------------- */
extern "C" void la_gmres_params_default(la_gmres_params *p) {
  p->rtol = 1e-8;
  p->krylov = 200;
  p->max_iters = 1000;
  p->verbose = 0;
}

/* An Epetra_Operator over C callbacks or an la_prec. Apply = the operator (op_fn); ApplyInverse =
 * the preconditioner (prec_fn or la_prec) — AztecOO applies a preconditioner set by SetPrecOperator
 * through ApplyInverse. A failing callback records its status and fills Y with NaN so that AztecOO
 * stops; la_gmres_solve then reports the callback's message. */
class la_callback_operator : public Epetra_Operator {
 public:
  la_callback_operator(const Epetra_Map &map, la_apply_fn fn, void *ctx, la_prec prec, bool inverse)
      : map_(map), fn_(fn), ctx_(ctx), prec_(prec), inverse_(inverse), status_(0) {}
  int SetUseTranspose(bool) override { return -1; }
  int Apply(const Epetra_MultiVector &X, Epetra_MultiVector &Y) const override {
    if (inverse_) return -1;
    return run(X, Y);
  }
  int ApplyInverse(const Epetra_MultiVector &X, Epetra_MultiVector &Y) const override {
    if (!inverse_) return -1;
    return run(X, Y);
  }
  double NormInf() const override { return 0.0; }
  const char *Label() const override { return "lamina callback operator"; }
  bool UseTranspose() const override { return false; }
  bool HasNormInf() const override { return false; }
  const Epetra_Comm &Comm() const override { return map_.Comm(); }
  const Epetra_Map &OperatorDomainMap() const override { return map_; }
  const Epetra_Map &OperatorRangeMap() const override { return map_; }
  int status() const { return status_; }

 private:
  int run(const Epetra_MultiVector &X, Epetra_MultiVector &Y) const {
    if (status_) return fail(Y);
    /* X and Y may alias in ApplyInverse: work on a copy of X then */
    std::unique_ptr<Epetra_MultiVector> xc;
    const Epetra_MultiVector *xp = &X;
    if (X[0] == Y[0]) {
      xc.reset(new Epetra_MultiVector(X));
      xp = xc.get();
    }
    for (int k = 0; k < X.NumVectors(); k++) {
      Epetra_MultiVector xk(View, *xp, k, 1), yk(View, Y, k, 1);
      if (prec_) {
        status_ = la_prec_apply_mv(prec_, xk, yk);
      } else {
        la_vec xv = la_vec_view(xk), yv = la_vec_view(yk);
        status_ = fn_(ctx_, xv, yv);
        la_vec_destroy(&xv);
        la_vec_destroy(&yv);
      }
      if (status_) return fail(Y);
    }
    return 0;
  }
  int fail(Epetra_MultiVector &Y) const {
    Y.PutScalar(std::nan(""));
    return -1;
  }
  Epetra_Map map_;
  la_apply_fn fn_;
  void *ctx_;
  la_prec prec_;
  bool inverse_;
  mutable int status_;
};

/* ||b - A x|| through the operator. */
static int la_residual_norm(const Epetra_Operator &op, const Epetra_MultiVector &b, const Epetra_MultiVector &x, double *out) {
  Epetra_MultiVector r(b.Map(), 1);
  LA_CALL0(op.Apply(x, r));
  LA_CALL0(r.Update(1.0, b, -1.0));
  LA_CALL0(r.Norm2(out));
  return 0;
}

static const char *la_aztec_why(int why) {
  switch (why) {
    case AZ_normal: return "converged";
    case AZ_param: return "invalid parameter";
    case AZ_breakdown: return "numerical breakdown";
    case AZ_loss: return "loss of precision";
    case AZ_ill_cond: return "ill-conditioned Hessenberg matrix";
    case AZ_maxits: return "maximum iterations reached";
    default: return "unknown AztecOO status";
  }
}

/* AztecOO's status[AZ_why] as LA_GMRES_* (la.h); an unknown code counts as a breakdown. */
static int la_gmres_status(int why) {
  switch (why) {
    case AZ_normal: return LA_GMRES_CONVERGED;
    case AZ_maxits: return LA_GMRES_MAXITS;
    case AZ_ill_cond: return LA_GMRES_ILL_COND;
    case AZ_loss: return LA_GMRES_LOSS;
    default: return LA_GMRES_BREAKDOWN;
  }
}

/* AztecOO GMRES with right preconditioning (AztecOO's GMRES preconditions on the right, so the
 * monitored residual is the true, unpreconditioned one) and AZ_conv = AZ_r0: stop when
 * ||b - A x_k||_2 / ||b - A x_0||_2 < rtol. */
extern "C" int la_gmres_solve(la_mat a, la_apply_fn op_fn, void *op_ctx, la_map map, la_prec prec, la_apply_fn prec_fn,
                              void *prec_ctx, la_vec b, la_vec x, const la_gmres_params *p, la_gmres_result *res) {
  LA_BEGIN
  double t0 = util_wtime();
  std::memset(res, 0, sizeof *res);
  if (!a && (!op_fn || !map)) return UTIL_ERROR(UTIL_ERR_INPUT, "la_gmres_solve: give a matrix or an operator callback with its map");
  std::unique_ptr<la_callback_operator> opw, precw;
  Epetra_Operator *op = a ? (Epetra_Operator *)a->A : nullptr;
  if (!a) {
    opw.reset(new la_callback_operator(*map->map, op_fn, op_ctx, nullptr, false));
    op = opw.get();
  }
  if (!b->v->Map().SameAs(op->OperatorRangeMap()) || !x->v->Map().SameAs(op->OperatorDomainMap()))
    return UTIL_ERROR(UTIL_ERR_INPUT, "la_gmres_solve: b must be on the operator's range map and x on its domain map");
  if (prec || prec_fn) {
    precw.reset(new la_callback_operator(Epetra_Map(op->OperatorDomainMap()), prec_fn, prec_ctx, prec, true));
  }
  double r0 = 0.0;
  UTIL_CHECK(la_residual_norm(*op, *b->v, *x->v, &r0));
  if (opw && opw->status()) return util_error_trace(opw->status(), __func__, __FILE__, __LINE__);
  if (!std::isfinite(r0)) return UTIL_ERROR(UTIL_ERR_SOLVER, "GMRES: initial residual is %g", r0);
  if (r0 == 0.0) {
    res->converged = 1;
    res->status = LA_GMRES_CONVERGED;
    la_copy_str(res->why, sizeof res->why, "converged");
    res->seconds = util_wtime() - t0;
    return 0;
  }
  Epetra_LinearProblem problem(op, x->v, b->v);
  AztecOO solver(problem);
  solver.SetAztecOption(AZ_solver, AZ_gmres);
  solver.SetAztecOption(AZ_kspace, p->krylov);
  solver.SetAztecOption(AZ_conv, AZ_r0);
  solver.SetAztecOption(AZ_output, p->verbose > 0 ? p->verbose : AZ_none);
  if (precw) {
    LA_CALL0(solver.SetPrecOperator(precw.get()));
  } else {
    solver.SetAztecOption(AZ_precond, AZ_none);
  }
  /* AztecOO throws when an operator returns an error: report the callback's own cause first */
  try {
    solver.Iterate(p->max_iters, p->rtol);
  } catch (...) {
    if (opw && opw->status()) return util_error_trace(opw->status(), __func__, __FILE__, __LINE__);
    if (precw && precw->status()) return util_error_trace(precw->status(), __func__, __FILE__, __LINE__);
    throw;
  }
  if (opw && opw->status()) return util_error_trace(opw->status(), __func__, __FILE__, __LINE__);
  if (precw && precw->status()) return util_error_trace(precw->status(), __func__, __FILE__, __LINE__);
  const double *status = solver.GetAztecStatus();
  int why = (int)status[AZ_why];
  res->iterations = solver.NumIters();
  double rk = 0.0;
  UTIL_CHECK(la_residual_norm(*op, *b->v, *x->v, &rk));
  res->residual = rk / r0;
  res->seconds = util_wtime() - t0;
  la_copy_str(res->why, sizeof res->why, la_aztec_why(why));
  res->status = la_gmres_status(why);
  if (!std::isfinite(rk))
    return UTIL_ERROR(UTIL_ERR_SOLVER, "GMRES: residual is %g after %d iterations (%s)", rk, res->iterations, la_aztec_why(why));
  if (why == AZ_param)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "GMRES stopped after %d iterations: %s (relative residual %g)", res->iterations,
                      la_aztec_why(why), res->residual);
  res->converged = why == AZ_normal;
  if (!res->converged)
    util_log(UTIL_LOG_DEBUG, "GMRES not converged after %d iterations: %s (relative residual %g)", res->iterations,
             la_aztec_why(why), res->residual);
  return 0;
  LA_END
}
