/* la: the C API over Trilinos (Epetra, AztecOO, ML, Amesos) and SuiteSparse (UMFPACK).
 *
 * The only C++ in lamina lives behind this header (la_trilinos.cpp); no C file includes a Trilinos
 * header. Objects are opaque handles with a create -> (configure) -> use -> destroy life cycle.
 * Every function returns a util status (0 = ok) and records a message naming the cause; C++
 * exceptions and Trilinos error codes never cross this boundary.
 *
 * Indices: global indices (gids) are int64_t (Epetra is built with 32-bit global ids in Debian, so
 * the shim checks gids < 2^31 and errors otherwise). Local indices are int.
 * All collective functions must be called on every rank of the communicator (MPI_COMM_WORLD).
 */
#ifndef LAMINA_LA_H
#define LAMINA_LA_H

#include <stdint.h>

typedef struct la_map_s *la_map;       /* Epetra_Map: distribution of global indices over ranks */
typedef struct la_import_s *la_import; /* Epetra_Import between an owned map and an overlapping map */
typedef struct la_vec_s *la_vec;       /* Epetra_FEVector on a map */
typedef struct la_graph_s *la_graph;   /* Epetra_FECrsGraph: sparsity built once */
typedef struct la_mat_s *la_mat;       /* Epetra_FECrsMatrix on a graph (or a product result) */
typedef struct la_prec_s *la_prec;     /* ML preconditioner (or exact factorisation used as one) */
typedef struct la_direct_s *la_direct; /* direct solver: KLU / MUMPS (Amesos) or UMFPACK */

/* ---- maps ------------------------------------------------------------------------------------ */
/* A map with the given locally owned gids (any order, no duplicates across ranks when owned; an
 * overlapping map may repeat gids across ranks). nglobal = -1 lets Epetra compute it. */
__attribute__((warn_unused_result)) int la_map_create(int nlocal, const int64_t *gids, la_map *out);
/* Contiguous map: this rank owns nlocal consecutive gids after the lower ranks' ones. */
__attribute__((warn_unused_result)) int la_map_create_contiguous(int nlocal, la_map *out);
int la_map_num_local(la_map m);
int64_t la_map_num_global(la_map m);
int64_t la_map_gid(la_map m, int lid);
int la_map_lid(la_map m, int64_t gid); /* -1 if not on this rank */
int64_t la_map_min_gid(la_map m);      /* smallest gid on this rank (first gid of a contiguous map) */
void la_map_destroy(la_map *m);

/* Import from an owned (one-to-one) map to an overlapping map (target must contain... any gids). */
__attribute__((warn_unused_result)) int la_import_create(la_map target, la_map source, la_import *out);
void la_import_destroy(la_import *im);

/* ---- vectors --------------------------------------------------------------------------------- */
__attribute__((warn_unused_result)) int la_vec_create(la_map m, la_vec *out);
void la_vec_destroy(la_vec *v);
int la_vec_local_size(la_vec v);
/* Direct access to the local (owned or overlapped) values; valid until destroy. */
double *la_vec_data(la_vec v);
__attribute__((warn_unused_result)) int la_vec_set(la_vec v, double a);                 /* v = a */
__attribute__((warn_unused_result)) int la_vec_copy(la_vec dst, la_vec src);            /* same map */
__attribute__((warn_unused_result)) int la_vec_axpby(la_vec y, double a, la_vec x, double b); /* y = a x + b y */
__attribute__((warn_unused_result)) int la_vec_scale(la_vec v, double a);
__attribute__((warn_unused_result)) int la_vec_dot(la_vec x, la_vec y, double *out);    /* collective */
__attribute__((warn_unused_result)) int la_vec_norm2(la_vec v, double *out);            /* collective */
__attribute__((warn_unused_result)) int la_vec_norminf(la_vec v, double *out);          /* collective */
__attribute__((warn_unused_result)) int la_vec_pointwise_mult(la_vec y, la_vec a, la_vec x); /* y_i = a_i x_i */
__attribute__((warn_unused_result)) int la_vec_reciprocal(la_vec y, la_vec x);          /* y_i = 1/x_i (error on a zero) */
/* Finite-element style assembly: add values at (possibly off-rank) gids, then a collective
 * la_vec_assemble sums contributions onto the owners (Epetra_FEVector::GlobalAssemble(Add)). */
__attribute__((warn_unused_result)) int la_vec_sum_values(la_vec v, int n, const int64_t *gids, const double *vals);
__attribute__((warn_unused_result)) int la_vec_assemble(la_vec v);
/* dst (overlapping) = src (owned) through an import; collective. */
__attribute__((warn_unused_result)) int la_vec_import(la_vec dst, la_vec src, la_import im);
/* dst (owned) += sum of src (overlapping) contributions; collective (Export with Add). */
__attribute__((warn_unused_result)) int la_vec_export_add(la_vec dst, la_vec src, la_import im);

/* ---- graphs and matrices ----------------------------------------------------------------------- */
/* A graph with rows on row_map; entries are declared by element blocks (row gids x col gids),
 * possibly off-rank (FE graph). Finalised with domain map (columns) and range map (rows = row_map). */
__attribute__((warn_unused_result)) int la_graph_create(la_map row_map, int max_entries_per_row_hint, la_graph *out);
__attribute__((warn_unused_result)) int la_graph_insert(la_graph g, int nrows, const int64_t *row_gids, int ncols, const int64_t *col_gids);
__attribute__((warn_unused_result)) int la_graph_finalize(la_graph g, la_map domain_map, la_map range_map); /* collective */
void la_graph_destroy(la_graph *g);

/* A matrix on a finalised graph (shares its structure; values start at zero). */
__attribute__((warn_unused_result)) int la_mat_create(la_graph g, la_mat *out);
void la_mat_destroy(la_mat *a);
__attribute__((warn_unused_result)) int la_mat_zero(la_mat a);
/* Sum a dense block (row-major, nrows x ncols) at global indices; off-rank rows are allowed and are
 * communicated by la_mat_assemble. Entries outside the graph are an error. */
__attribute__((warn_unused_result)) int la_mat_sum_block(la_mat a, int nrows, const int64_t *row_gids, int ncols, const int64_t *col_gids,
                     const double *vals);
__attribute__((warn_unused_result)) int la_mat_assemble(la_mat a); /* collective: GlobalAssemble without changing the structure */
__attribute__((warn_unused_result)) int la_mat_apply(la_mat a, la_vec x, la_vec y);           /* y = A x (x on domain map, y on range map) */
__attribute__((warn_unused_result)) int la_mat_apply_transpose(la_mat a, la_vec x, la_vec y); /* y = A^T x */
__attribute__((warn_unused_result)) int la_mat_get_diagonal(la_mat a, la_vec d);              /* square matrices, d on row map */
__attribute__((warn_unused_result)) int la_mat_get_abs_row_sum(la_mat a, la_vec d);           /* d_i = sum_j |a_ij| (SIMPLEC) */
/* Replace the given locally owned rows by identity rows (1 on the diagonal, 0 elsewhere) or zero
 * rows; gids not owned here are ignored. */
__attribute__((warn_unused_result)) int la_mat_set_rows_identity(la_mat a, int n, const int64_t *gids);
__attribute__((warn_unused_result)) int la_mat_set_rows_zero(la_mat a, int n, const int64_t *gids);
/* New matrix C = B diag(d)^-1 Bt (the SIMPLE Schur complement), B: m x n, Bt: n x m, d on B's
 * domain map. C is owned by the caller. Collective. */
__attribute__((warn_unused_result)) int la_mat_triple_bdbt(la_mat b, la_vec d, la_mat bt, la_mat *c);
/* Copy of a matrix with identical structure and values. */
__attribute__((warn_unused_result)) int la_mat_duplicate(la_mat a, la_mat *out);
int64_t la_mat_num_global_nonzeros(la_mat a);
/* Local CSR view of the owned rows in global column indices, for the UMFPACK path and tests:
 * fills *nrows, and arrays allocated with util_malloc (caller frees). */
__attribute__((warn_unused_result)) int la_mat_extract_csr(la_mat a, int *nrows, int64_t **row_gids, int **rowptr, int64_t **col_gids,
                       double **vals);
la_map la_mat_row_map(la_mat a);
la_map la_mat_domain_map(la_mat a);
/* Write in Matrix Market format (collective; for debugging). */
__attribute__((warn_unused_result)) int la_mat_write_mm(la_mat a, const char *path);

/* ---- ML preconditioner ------------------------------------------------------------------------- */
typedef struct {
  char type[32];          /* "SA" (smoothed aggregation), "NSSA" (non-symmetric SA), "DD", "DD-ML" */
  int max_levels;         /* ML "max levels" */
  char smoother[32];      /* "symmetric Gauss-Seidel", "Chebyshev", "Jacobi", "ILU", "Gauss-Seidel" */
  int sweeps;             /* ML "smoother: sweeps" */
  double damping;         /* ML "smoother: damping factor" */
  char aggregation[32];   /* "Uncoupled", "MIS", "Uncoupled-MIS" */
  char coarse[32];        /* "Amesos-KLU", "symmetric Gauss-Seidel", "Chebyshev" */
  int coarse_max_size;    /* ML "coarse: max size" */
  int cycles;             /* V-cycles per application (>= 1; applied as repeated ML applications
                             on the residual) */
  int pde_equations;      /* ML "PDE equations" (3 for vector fields) */
  double threshold;       /* ML "aggregation: threshold" */
  int verbosity;          /* ML "ML output" */
} la_ml_params;
void la_ml_params_default(la_ml_params *p); /* SA, 10 levels, sym GS x2, Uncoupled, KLU coarse */
/* coords: NULL, or 3 x nlocal owned-node coordinates interleaved (x0 y0 z0 x1 ...) for a vector field
 * with pde_equations = 3: the rigid-body null space (3 translations + 3 rotations) is built from them. */
__attribute__((warn_unused_result)) int la_prec_ml_create(la_mat a, const la_ml_params *p, const double *coords, la_prec *out);
/* An "exact" preconditioner: a direct factorisation of a ("KLU", "MUMPS", "UMFPACK"). */
__attribute__((warn_unused_result)) int la_prec_direct_create(la_mat a, const char *kind, la_prec *out);
__attribute__((warn_unused_result)) int la_prec_apply(la_prec p, la_vec x, la_vec y); /* y = P^-1 x */
/* Seconds spent in the last create (set-up) of p. */
double la_prec_setup_seconds(la_prec p);
/* ML operator complexity sum_l nnz(A_l) / nnz(A_0) of p's hierarchy (as ML computed it at set-up) and its
 * number of levels (levels may be NULL); 0 and 0 levels for an exact factorisation. Read-only, local. */
double la_prec_ml_complexity(la_prec p, int *levels);
void la_prec_destroy(la_prec *p);

/* ---- GMRES (AztecOO, right preconditioning) ---------------------------------------------------- */
typedef int (*la_apply_fn)(void *ctx, la_vec x, la_vec y); /* y = Op x; return status */
typedef struct {
  double rtol;     /* relative residual tolerance ||r|| / ||r0|| */
  int krylov;      /* restart length */
  int max_iters;
  int verbose;     /* AztecOO output every n iterations (0 = silent) */
} la_gmres_params;
/* Why GMRES stopped (AztecOO's status[AZ_why]). */
enum {
  LA_GMRES_CONVERGED = 0, /* AZ_normal: rtol reached */
  LA_GMRES_MAXITS,        /* AZ_maxits: max_iters reached */
  LA_GMRES_BREAKDOWN,     /* AZ_breakdown: the new Arnoldi vector has norm < DBL_EPSILON (or a NaN) */
  LA_GMRES_ILL_COND,      /* AZ_ill_cond: the estimated condition number of the Hessenberg least-squares
                             problem exceeds AZ_ill_cond_thresh (1e11); x is the last iterate */
  LA_GMRES_LOSS           /* AZ_loss: the recursive residual converged, the true one did not */
};
typedef struct {
  int iterations;
  double residual;      /* achieved relative residual (AztecOO's ScaledResidual / true residual) */
  int converged;        /* 1 if rtol reached */
  double seconds;
  int status;           /* LA_GMRES_*: why AztecOO stopped */
  char why[48];         /* the same as text ("maximum iterations reached", "numerical breakdown", ...) */
} la_gmres_result;
void la_gmres_params_default(la_gmres_params *p); /* 1e-8, 200, 1000, 0 */
/* Solve A x = b with x as initial guess. op: either a matrix (a != NULL) or a callback (a == NULL,
 * op_fn with op_ctx, whose domain and range maps are `map`). prec: NULL (none), an la_prec, or a
 * callback prec_fn(prec_ctx, x, y) computing y = P^-1 x. Non-convergence is NOT an error: it is
 * reported in res->converged and res->status (maximum iterations, breakdown, ill-conditioned Hessenberg
 * matrix, loss of precision; x holds the last iterate); the caller decides. A non-finite residual, an
 * invalid parameter or a failing callback is an error. */
__attribute__((warn_unused_result)) int la_gmres_solve(la_mat a, la_apply_fn op_fn, void *op_ctx, la_map map, la_prec prec,
                   la_apply_fn prec_fn, void *prec_ctx, la_vec b, la_vec x,
                   const la_gmres_params *p, la_gmres_result *res);

/* ---- direct solvers ---------------------------------------------------------------------------- */
/* kind: "KLU" or "MUMPS" (Amesos, any number of ranks), "UMFPACK" (SuiteSparse from C, 1 rank:
 * an error on more ranks). Symbolic + numeric factorisation at create. */
__attribute__((warn_unused_result)) int la_direct_create(la_mat a, const char *kind, la_direct *out);
__attribute__((warn_unused_result)) int la_direct_solve(la_direct s, la_vec b, la_vec x); /* x = A^-1 b */
/* Re-factorise after the values of a changed (same structure). */
__attribute__((warn_unused_result)) int la_direct_refactor(la_direct s);
void la_direct_destroy(la_direct *s);

#endif
