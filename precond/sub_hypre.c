/* facsi_sub kind `hypre`: hypre BoomerAMG V-cycles, distributed over every rank (docs/facsi.md
 * "Sub-solvers", "hypre for S and G").
 *
 * Identity rows are set aside as la_chol does (core/la/la_chol.h): with D the rows e_i^T and I the rest,
 *   y_D = x_D,   y_I = M_II^-1 (x_I - A_ID x_D),
 * where M_II^-1 is `cycles` BoomerAMG V-cycles on A_II (renumbered contiguously per rank). The coupling
 * A_ID x_D costs one product with A per application and only when A has such entries.
 * Systems (pde_equations = 3): BoomerAMG's systems version with the function of every row (dof_func);
 * nodal coarsening (`nodal`, the row-sum norm of the 3 x 3 node blocks by default) when every node keeps
 * all its three rows in I; for S the three rigid rotations as interpolation vectors (`rbm`, Gauss-Maxwell
 * variant 2 of hypre), the translations being reproduced by the unknown-based interpolation.
 * Defaults (measured on data/tube.ini, docs/facsi.md "hypre for S and G"): HMIS coarsening, extended+i
 * interpolation with at most 4 entries per row, l1 symmetric Gauss-Seidel (hybrid GS is Jacobi between the
 * ranks and lost the iteration count on 16 ranks), strong threshold 0.5; for S 0.8, one level of aggressive
 * coarsening (at 0.8 the first level kept 90 % of the rows) and 2 V-cycles. */
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <_hypre_parcsr_ls.h> /* hypre_ParAMGDataNumLevels, the local data of a ParVector */

#include "subsolver.h"
#include "util/util.h"

static const char *const COARSEN[] = {"hmis", "pmis", "falgout", NULL};
static const int COARSEN_ID[] = {10, 8, 6};
static const char *const INTERP[] = {"ext+i", "classical", "ext", NULL};
static const int INTERP_ID[] = {6, 0, 14};
static const char *const RELAX[] = {"hybrid_sgs", "l1_sgs", "l1_jacobi", "chebyshev", NULL};
static const int RELAX_ID[] = {6, 8, 18, 16};


#define STRUCTURE_ONLY(v) {[FACSI_SUB_STRUCTURE] = v}
static const facsi_sub_option OPTIONS[] = {
    {"cycles", FACSI_SUB_OPT_INT, "1", 1, 20, NULL, "V-cycles per application", STRUCTURE_ONLY("2")},
    {"strong_threshold", FACSI_SUB_OPT_DOUBLE, "0.5", 0, 1, NULL, "strength of connection threshold",
     STRUCTURE_ONLY("0.8")},
    {"coarsen", FACSI_SUB_OPT_CHOICE, "hmis", 0, 0, COARSEN, "coarsening", {0}},
    {"interp", FACSI_SUB_OPT_CHOICE, "ext+i", 0, 0, INTERP, "interpolation", {0}},
    {"pmax", FACSI_SUB_OPT_INT, "4", 0, 20, NULL, "interpolation entries per row (0 = no limit)", {0}},
    {"relax", FACSI_SUB_OPT_CHOICE, "l1_sgs", 0, 0, RELAX, "smoother (l1: convergent on any partition)", {0}},
    {"sweeps", FACSI_SUB_OPT_INT, "1", 1, 10, NULL, "smoother sweeps down and up", {0}},
    {"agg_levels", FACSI_SUB_OPT_INT, "0", 0, 10, NULL, "levels of aggressive coarsening", STRUCTURE_ONLY("1")},
    {"max_levels", FACSI_SUB_OPT_INT, "25", 2, 50, NULL, "maximum number of levels", {0}},
    {"nodal", FACSI_SUB_OPT_INT, "4", 0, 6, NULL, "systems: nodal coarsening norm (0 = unknown-based)", {0}},
    {"rbm", FACSI_SUB_OPT_INT, "1", 0, 1, NULL, "structure: rigid rotations as interpolation vectors", {0}},
    {"print_level", FACSI_SUB_OPT_INT, "0", 0, 3, NULL, "hypre's own set-up statistics on stdout (1: hierarchy)", {0}},
};
extern const facsi_sub_kind facsi_sub_kind_hypre;
#define OPT_INT(o, n) facsi_sub_opt_int(&facsi_sub_kind_hypre, b->block, o, n)
#define OPT_STR(o, n) facsi_sub_opt_str(&facsi_sub_kind_hypre, b->block, o, n)
#define OPT_CHOICE(o, n) facsi_sub_opt_choice(&facsi_sub_kind_hypre, b->block, o, n)

typedef struct hyp {
  la_mat a;                    /* the block (for A_ID x_D) */
  int n, ni;                   /* owned rows, of which in I */
  int *irow;                   /* ni local rows of I */
  int coupled;                 /* A_ID != 0 somewhere (global) */
  la_vec xd, w;                /* x masked to D, A xd */
  double *bi;                  /* ni: the right-hand side on I */
  HYPRE_BigInt *ind;           /* ni global indices of the I rows in the hypre numbering */
  HYPRE_IJMatrix ij;
  HYPRE_ParCSRMatrix par;
  HYPRE_IJVector bv, xv;
  HYPRE_ParVector bp, xp;
  HYPRE_IJVector rv[3];        /* rigid rotations (structure) */
  HYPRE_Solver amg;
  int cycles, levels;
  double setup_seconds;
} hyp;

static int hcheck(HYPRE_Int rc, const char *what) {
  if (rc) {
    char msg[256];
    HYPRE_DescribeError(rc, msg);
    HYPRE_ClearAllErrors();
    return UTIL_ERROR(UTIL_ERR_LIBRARY, "hypre %s failed (%d: %s)", what, (int)rc, msg);
  }
  return UTIL_OK;
}
#define HCHECK(call) UTIL_CHECK(hcheck((call), #call))

/* Row i is an identity row: its only non-zero is the diagonal, equal to 1 (la_chol.h). */
static int identity_row(const int *rp, const int64_t *cg, const double *v, int i, int64_t gi) {
  int diag = 0;
  for (int k = rp[i]; k < rp[i + 1]; k++) {
    if (cg[k] == gi) diag = v[k] == 1.0;
    else if (v[k] != 0.0) return 0;
  }
  return diag;
}

/* New (hypre) index of every column gid of the local CSR: -1 for D columns. Through an import of the
 * owned new indices onto the distinct column gids. */
static int map_columns(la_mat a, const double *own_new, int ncol, const int64_t *cg, HYPRE_Int *cnew) {
  la_map rmap = la_mat_row_map(a);
  int64_t *ug = util_malloc((size_t)(ncol > 0 ? ncol : 1), sizeof *ug);
  if (!ug) return UTIL_ERROR(UTIL_ERR_MEMORY, "hypre: no memory for the column map");
  memcpy(ug, cg, sizeof *ug * (size_t)ncol);
  util_sort_int64(ug, ncol);
  int nu = 0;
  for (int k = 0; k < ncol; k++)
    if (!nu || ug[k] != ug[nu - 1]) ug[nu++] = ug[k];
  la_map cmap = NULL;
  la_import im = NULL;
  la_vec src = NULL, dst = NULL;
  int st = la_map_create(nu, ug, &cmap);
  if (!st) st = la_import_create(cmap, rmap, &im);
  if (!st) st = la_vec_create(rmap, &src);
  if (!st) st = la_vec_create(cmap, &dst);
  if (!st) {
    memcpy(la_vec_data(src), own_new, sizeof(double) * (size_t)la_map_num_local(rmap));
    st = la_vec_import(dst, src, im);
  }
  if (!st) {
    const double *d = la_vec_data(dst);
    for (int k = 0; k < ncol; k++) cnew[k] = (HYPRE_Int)d[la_map_lid(cmap, cg[k])];
  }
  if (dst) la_vec_destroy(&dst);
  if (src) la_vec_destroy(&src);
  if (im) la_import_destroy(&im);
  if (cmap) la_map_destroy(&cmap);
  free(ug);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static int make_vector(int64_t lo, int ni, HYPRE_IJVector *v, HYPRE_ParVector *p) {
  MPI_Comm comm = *(MPI_Comm *)util_comm();
  HCHECK(HYPRE_IJVectorCreate(comm, (HYPRE_BigInt)lo, (HYPRE_BigInt)(lo + ni - 1), v));
  HCHECK(HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR));
  HCHECK(HYPRE_IJVectorInitialize(*v));
  HCHECK(HYPRE_IJVectorAssemble(*v));
  if (p) HCHECK(HYPRE_IJVectorGetObject(*v, (void **)p));
  return UTIL_OK;
}

/* The I x I matrix in hypre numbering [lo, lo + ni). */
static int build_matrix(hyp *h, int64_t lo, const int *rp, const double *v, const HYPRE_Int *cnew) {
  MPI_Comm comm = *(MPI_Comm *)util_comm();
  HCHECK(HYPRE_IJMatrixCreate(comm, (HYPRE_BigInt)lo, (HYPRE_BigInt)(lo + h->ni - 1), (HYPRE_BigInt)lo,
                              (HYPRE_BigInt)(lo + h->ni - 1), &h->ij));
  HCHECK(HYPRE_IJMatrixSetObjectType(h->ij, HYPRE_PARCSR));
  HCHECK(HYPRE_IJMatrixInitialize(h->ij));
  HYPRE_Int *cols = util_malloc((size_t)(rp[h->n] > 0 ? rp[h->n] : 1), sizeof *cols);
  double *vals = util_malloc((size_t)(rp[h->n] > 0 ? rp[h->n] : 1), sizeof *vals);
  if (!cols || !vals) {
    free(cols), free(vals);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "hypre: no memory for the matrix rows");
  }
  int st = UTIL_OK;
  for (int r = 0; !st && r < h->ni; r++) {
    int i = h->irow[r];
    HYPRE_Int nc = 0;
    for (int k = rp[i]; k < rp[i + 1]; k++) /* explicit zeros dropped: G's graph stores 3 x 3 node blocks */
      if (cnew[k] >= 0 && (v[k] != 0.0 || cnew[k] == h->ind[r])) cols[nc] = cnew[k], vals[nc++] = v[k];
    HYPRE_BigInt row = h->ind[r];
    st = hcheck(HYPRE_IJMatrixSetValues(h->ij, 1, &nc, &row, cols, vals), "IJMatrixSetValues");
  }
  free(cols), free(vals);
  UTIL_CHECK(st);
  HCHECK(HYPRE_IJMatrixAssemble(h->ij));
  HCHECK(HYPRE_IJMatrixGetObject(h->ij, (void **)&h->par));
  return UTIL_OK;
}

/* The three rotations about the centroid of the I nodes, on the I rows (structure block). */
static int rotations(hyp *h, int64_t lo, const double *coords, HYPRE_ParVector *pv) {
  double c[4] = {0, 0, 0, 0};
  for (int r = 0; r < h->ni; r++) {
    const double *x = coords + 3 * (h->irow[r] / 3);
    for (int d = 0; d < 3; d++) c[d] += x[d] / 3.0;
    c[3] += 1.0 / 3.0;
  }
  UTIL_CHECK(util_allreduce_sum_double(c, 4));
  double *val = util_malloc((size_t)(h->ni > 0 ? h->ni : 1), sizeof *val);
  if (!val) return UTIL_ERROR(UTIL_ERR_MEMORY, "hypre: no memory for the rigid-body modes");
  int st = UTIL_OK;
  for (int k = 0; !st && k < 3; k++) {
    for (int r = 0; r < h->ni; r++) {
      const double *x = coords + 3 * (h->irow[r] / 3);
      double p[3] = {x[0] - c[0] / c[3], x[1] - c[1] / c[3], x[2] - c[2] / c[3]};
      int comp = h->irow[r] % 3;
      /* rotation about axis k: omega_k x p, omega = e_k */
      double rot[3][3] = {{0, -p[2], p[1]}, {p[2], 0, -p[0]}, {-p[1], p[0], 0}};
      val[r] = rot[k][comp];
    }
    st = make_vector(lo, h->ni, &h->rv[k], NULL);
    if (!st) st = hcheck(HYPRE_IJVectorSetValues(h->rv[k], h->ni, h->ind, val), "IJVectorSetValues");
    if (!st) st = hcheck(HYPRE_IJVectorAssemble(h->rv[k]), "IJVectorAssemble");
    if (!st) st = hcheck(HYPRE_IJVectorGetObject(h->rv[k], (void **)&pv[k]), "IJVectorGetObject");
  }
  free(val);
  return st;
}

static int configure(hyp *h, const facsi_sub_block *b, const facsi_sub_opts *o, int whole_nodes, int64_t lo,
                     HYPRE_Int *dof_func) {
  HYPRE_Solver s = h->amg;
  HCHECK(HYPRE_BoomerAMGSetMaxIter(s, h->cycles));
  HCHECK(HYPRE_BoomerAMGSetTol(s, 0.0));
  HCHECK(HYPRE_BoomerAMGSetPrintLevel(s, OPT_INT(o, "print_level")));
  HCHECK(HYPRE_BoomerAMGSetStrongThreshold(s, facsi_sub_opt_double(&facsi_sub_kind_hypre, b->block, o, "strong_threshold")));
  HCHECK(HYPRE_BoomerAMGSetCoarsenType(s, COARSEN_ID[OPT_CHOICE(o, "coarsen")]));
  HCHECK(HYPRE_BoomerAMGSetInterpType(s, INTERP_ID[OPT_CHOICE(o, "interp")]));
  HCHECK(HYPRE_BoomerAMGSetPMaxElmts(s, OPT_INT(o, "pmax")));
  HCHECK(HYPRE_BoomerAMGSetRelaxType(s, RELAX_ID[OPT_CHOICE(o, "relax")]));
  HCHECK(HYPRE_BoomerAMGSetNumSweeps(s, OPT_INT(o, "sweeps")));
  HCHECK(HYPRE_BoomerAMGSetAggNumLevels(s, OPT_INT(o, "agg_levels")));
  HCHECK(HYPRE_BoomerAMGSetMaxLevels(s, OPT_INT(o, "max_levels")));
  HCHECK(HYPRE_BoomerAMGSetRelaxOrder(s, 0));
  if (b->pde_equations > 1) {
    HCHECK(HYPRE_BoomerAMGSetNumFunctions(s, b->pde_equations));
    HCHECK(HYPRE_BoomerAMGSetDofFunc(s, dof_func)); /* hypre takes ownership */
    int nodal = whole_nodes ? OPT_INT(o, "nodal") : 0;
    if (nodal) HCHECK(HYPRE_BoomerAMGSetNodal(s, nodal));
    if (nodal && b->block == FACSI_SUB_STRUCTURE && b->coords && OPT_INT(o, "rbm")) {
      HYPRE_ParVector pv[3];
      UTIL_CHECK(rotations(h, lo, b->coords, pv));
      HCHECK(HYPRE_BoomerAMGSetInterpVectors(s, 3, pv));
      HCHECK(HYPRE_BoomerAMGSetInterpVecVariant(s, 2));
    }
  } else {
    free(dof_func);
  }
  return UTIL_OK;
}

/* Split rows into D and I, number I contiguously over the ranks, map the columns. */
static int split_rows(hyp *h, int n, const int64_t *rg, const int *rp, const int64_t *cg, const double *v,
                      int64_t *lo, HYPRE_Int **cnew, int *whole_nodes, int pde) {
  h->irow = util_malloc((size_t)(n > 0 ? n : 1), sizeof *h->irow);
  h->ind = util_malloc((size_t)(n > 0 ? n : 1), sizeof *h->ind);
  double *own_new = util_malloc((size_t)(n > 0 ? n : 1), sizeof *own_new);
  *cnew = util_malloc((size_t)(rp[n] > 0 ? rp[n] : 1), sizeof **cnew);
  if (!h->irow || !h->ind || !own_new || !*cnew) {
    free(own_new);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "hypre: no memory for %d rows", n);
  }
  int64_t coupled = 0, broken = 0;
  for (int i = 0; i < n; i++)
    if (!identity_row(rp, cg, v, i, rg[i])) h->irow[h->ni++] = i;
  long long ni = h->ni, off = 0;
  MPI_Exscan(&ni, &off, 1, MPI_LONG_LONG, MPI_SUM, *(MPI_Comm *)util_comm());
  if (util_rank() == 0) off = 0;
  *lo = off;
  for (int i = 0; i < n; i++) own_new[i] = -1.0;
  for (int r = 0; r < h->ni; r++) own_new[h->irow[r]] = (double)(off + r), h->ind[r] = (HYPRE_BigInt)(off + r);
  for (int i = 0; pde > 1 && i + pde <= n; i += pde) { /* a node with some of its rows in D */
    int nd = 0;
    for (int c = 0; c < pde; c++) nd += own_new[i + c] < 0;
    broken += nd > 0 && nd < pde;
  }
  int st = map_columns(h->a, own_new, rp[n], cg, *cnew);
  for (int r = 0; !st && r < h->ni; r++)
    for (int k = rp[h->irow[r]]; k < rp[h->irow[r] + 1]; k++) coupled += (*cnew)[k] < 0 && v[k] != 0.0;
  free(own_new);
  UTIL_CHECK(st);
  int64_t g[2] = {coupled, broken};
  UTIL_CHECK(util_allreduce_sum_int64(g, 2));
  h->coupled = g[0] > 0;
  *whole_nodes = g[1] == 0 && n % (pde > 0 ? pde : 1) == 0;
  return UTIL_OK;
}

static void hyp_free(hyp *h) {
  if (!h) return;
  if (h->amg) HYPRE_BoomerAMGDestroy(h->amg);
  if (h->ij) HYPRE_IJMatrixDestroy(h->ij);
  if (h->bv) HYPRE_IJVectorDestroy(h->bv);
  if (h->xv) HYPRE_IJVectorDestroy(h->xv);
  for (int k = 0; k < 3; k++)
    if (h->rv[k]) HYPRE_IJVectorDestroy(h->rv[k]);
  if (h->xd) la_vec_destroy(&h->xd);
  if (h->w) la_vec_destroy(&h->w);
  free(h->irow), free(h->ind), free(h->bi);
  free(h);
}

static int hyp_build(hyp *h, const facsi_sub_block *b, const facsi_sub_opts *o) {
  int n, *rp;
  int64_t *rg, *cg, lo = 0;
  double *v;
  UTIL_CHECK(la_mat_extract_csr(b->a, &n, &rg, &rp, &cg, &v));
  h->n = n;
  HYPRE_Int *cnew = NULL;
  int whole = 0;
  int st = split_rows(h, n, rg, rp, cg, v, &lo, &cnew, &whole, b->pde_equations);
  if (!st) st = build_matrix(h, lo, rp, v, cnew);
  free(cnew), free(rg), free(rp), free(cg), free(v);
  UTIL_CHECK(st);
  UTIL_CHECK(make_vector(lo, h->ni, &h->bv, &h->bp));
  UTIL_CHECK(make_vector(lo, h->ni, &h->xv, &h->xp));
  h->bi = util_malloc((size_t)(h->ni > 0 ? h->ni : 1), sizeof *h->bi);
  HYPRE_Int *dof_func = malloc(sizeof *dof_func * (size_t)(h->ni > 0 ? h->ni : 1)); /* freed by hypre */
  if (!h->bi || !dof_func) {
    free(dof_func);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "hypre: no memory for the vectors");
  }
  for (int r = 0; r < h->ni; r++) dof_func[r] = b->pde_equations > 1 ? h->irow[r] % b->pde_equations : 0;
  if (h->coupled) {
    UTIL_CHECK(la_vec_create(la_mat_row_map(b->a), &h->xd));
    UTIL_CHECK(la_vec_create(la_mat_row_map(b->a), &h->w));
  }
  HCHECK(HYPRE_BoomerAMGCreate(&h->amg));
  UTIL_CHECK(configure(h, b, o, whole, lo, dof_func));
  HCHECK(HYPRE_BoomerAMGSetup(h->amg, h->par, h->bp, h->xp));
  h->levels = hypre_ParAMGDataNumLevels((hypre_ParAMGData *)h->amg);
  return UTIL_OK;
}

static int hyp_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **state) {
  hyp *h = util_calloc(1, sizeof *h);
  if (!h) return UTIL_ERROR(UTIL_ERR_MEMORY, "hypre: no memory");
  h->a = b->a;
  h->cycles = OPT_INT(o, "cycles");
  double t0 = util_wtime();
  int st = util_agree(hyp_build(h, b, o));
  if (st) {
    hyp_free(h);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  h->setup_seconds = util_wtime() - t0;
  *state = h;
  return UTIL_OK;
}

/* y_D = x_D, y_I = M_II^-1 (x_I - A_ID x_D). */
static int hyp_apply(void *state, la_vec x, la_vec y) {
  hyp *h = state;
  const double *xv = la_vec_data(x);
  for (int r = 0; r < h->ni; r++) h->bi[r] = xv[h->irow[r]];
  if (h->coupled) {
    double *xd = la_vec_data(h->xd);
    memcpy(xd, xv, sizeof(double) * (size_t)h->n);
    for (int r = 0; r < h->ni; r++) xd[h->irow[r]] = 0.0;
    UTIL_CHECK(la_mat_apply(h->a, h->xd, h->w));
    const double *w = la_vec_data(h->w);
    for (int r = 0; r < h->ni; r++) h->bi[r] -= w[h->irow[r]];
  }
  double *bd = hypre_VectorData(hypre_ParVectorLocalVector((hypre_ParVector *)h->bp));
  double *yd = hypre_VectorData(hypre_ParVectorLocalVector((hypre_ParVector *)h->xp));
  memcpy(bd, h->bi, sizeof(double) * (size_t)h->ni);
  memset(yd, 0, sizeof(double) * (size_t)h->ni);
  HCHECK(HYPRE_BoomerAMGSolve(h->amg, h->par, h->bp, h->xp));
  double *yv = la_vec_data(y);
  if (y != x) memcpy(yv, xv, sizeof(double) * (size_t)h->n); /* y_D = x_D */
  for (int r = 0; r < h->ni; r++) yv[h->irow[r]] = yd[r];
  return UTIL_OK;
}

static void hyp_stats(const void *state, facsi_sub_stats *st) {
  const hyp *h = state;
  st->setup_seconds = h->setup_seconds;
  st->levels = h->levels;
  snprintf(st->detail, sizeof st->detail, "BoomerAMG, %d levels, %d identity rows set aside on this rank%s", h->levels,
           h->n - h->ni, h->coupled ? ", coupled" : "");
}

static void hyp_destroy(void *state) { hyp_free(state); }

const facsi_sub_kind facsi_sub_kind_hypre = {
    .name = "hypre", .doc = "hypre BoomerAMG V-cycles, distributed (systems AMG with rigid rotations for S)",
    .blocks = FACSI_SUB_ALL_BLOCKS, .exact = 0, .options = OPTIONS, .noptions = sizeof OPTIONS / sizeof OPTIONS[0],
    .create = hyp_create, .apply = hyp_apply, .stats = hyp_stats, .destroy = hyp_destroy};
