/* la_chol: sparse Cholesky block solves (SuiteSparse CHOLMOD, supernodal) on top of la.h (docs/facsi.md,
 * "Cholesky block solves").
 *
 * For a square la_mat A (row map = domain map) whose rows are either Dirichlet identity rows e_i^T or the
 * rows of a symmetric positive definite operator, la_chol_apply computes y = A^-1 x exactly:
 *
 *   D = { i : row i of A is e_i^T (a single stored non-zero, the diagonal, equal to 1) },  I = the rest,
 *   y_D = x_D,   y_I = A_II^-1 (x_I - A_ID x_D),   A_II = L L^T (CHOLMOD, supernodal, fill-reducing
 *   ordering chosen by CHOLMOD: AMD, or METIS when AMD fills badly).
 *
 * Column i of a Dirichlet row may still hold coupling entries (A_ID != 0): removing the D rows and
 * columns keeps A_II symmetric, so the identity rows are handled exactly and symmetrically. A_II must be
 * symmetric to 1e-12 of max |a_ij| and positive definite; otherwise la_chol_create refuses with a message.
 *
 * Distribution (la_chol_params.local):
 *   - 1 rank: the whole matrix is factorised (local is irrelevant);
 *   - more ranks, local = 0: the matrix is gathered and factorised on rank 0; each apply gathers x on
 *     rank 0, solves, and scatters y (exact, serial on rank 0);
 *   - more ranks, local = 1: each rank factorises the block of its owned rows x owned columns and applies
 *     y_loc = A_loc^-1 x_loc (block Jacobi = additive Schwarz without overlap; no communication);
 *   - more ranks, schur = 1 (local = 0): exact and substructured. The matrix graph is partitioned once by
 *     METIS into one part per rank (independently of the row ownership) and every part moved to its rank;
 *     each rank factorises its interior rows with its interface rows (rows coupled to another part's rows)
 *     ordered last; the Schur complement of the interface, Σ = A_ΓΓ - Σ_r A_ΓI^r (A_II^r)^-1 A_IΓ^r, is
 *     assembled from the trailing blocks of the local factors and factorised on rank 0. Each apply moves
 *     x to the parts and y back, runs the local sweeps on every rank at once and only the interface solve
 *     on rank 0 (docs/facsi.md "Substructured Cholesky").
 *
 * scalar_components = k > 1: if the (gathered or local) matrix is k identical, decoupled scalar blocks
 * interleaved node-major (local index r = k * node + component; the vector Laplacian of the harmonic
 * extension), only the scalar matrix of component 0 is factorised and applied to the k components at
 * once (k right-hand sides). la_chol_create verifies it (entries between different components are 0,
 * component c equals component 0 to 1e-12 of max |a_ij|) and otherwise falls back to the full
 * factorisation with a debug log; la_chol_stats.scalar_components tells which one was used. */
#ifndef LAMINA_LA_CHOL_H
#define LAMINA_LA_CHOL_H

#include <stdint.h>

#include "la/la.h"

typedef struct la_chol_s la_chol;

typedef struct {
  int scalar_components; /* 0 (or 1): factorise the whole matrix; k > 1: try the k-identical-scalar-blocks path */
  int local;             /* 1: on more than one rank, factorise each rank's owned block (block Jacobi) */
  int schur;             /* 1 (local = 0): exact, substructured over the ranks instead of gathered (see above) */
} la_chol_params;

typedef struct {
  double analyse_seconds;  /* symbolic analysis incl. ordering (max over the factorising ranks) */
  double factor_seconds;   /* numeric factorisation (max over ranks) */
  double setup_seconds;    /* the whole la_chol_create (extraction, checks, gather, analyse, factor; max) */
  int64_t n;               /* rows factorised (sum over factorising ranks; scalar size when scalar path) */
  int64_t n_dirichlet;     /* identity rows removed (of the factorised system; sum) */
  int64_t nnz_a;           /* stored entries of the lower triangle of A_II (sum) */
  int64_t nnz_l;           /* non-zeros of L (CHOLMOD's Common.lnz; sum) */
  double factor_flops;     /* floating-point operations of the numeric factorisation (Common.fl; sum) */
  int64_t memory_bytes;    /* bytes held by the factor L: values + supernode indices (sum) */
  int64_t peak_bytes;      /* CHOLMOD peak memory use during create (Common.memory_usage; max) */
  int supernodal;          /* 1 if L is supernodal (on every factorising rank) */
  int scalar_components;   /* k actually used (1 = full factorisation) */
  int local;               /* 1 = block Jacobi (owned blocks), 0 = exact */
  int schur;               /* 1 = exact, substructured (la_chol_params.schur on more than one rank) */
  int64_t n_interface;     /* substructured: interface units (the size of the Schur complement on rank 0) */
  char ordering[16];       /* "AMD", "METIS", "NESDIS", "natural", ... as CHOLMOD picked (rank 0) */
} la_chol_stats;

void la_chol_params_default(la_chol_params *p); /* scalar_components = 0, local = 0, schur = 0 */

/* Extract, check, analyse and factorise A (collective). A is not referenced afterwards. */
__attribute__((warn_unused_result)) int la_chol_create(la_mat a, const la_chol_params *p, la_chol **out);
/* y = A^-1 x (la_apply_fn; ctx is the la_chol *). x and y on A's row map; they may be the same vector.
 * Collective when local = 0 on more than one rank. */
__attribute__((warn_unused_result)) int la_chol_apply(void *ctx, la_vec x, la_vec y);
/* Set-up statistics (identical on every rank: sums/maxima taken at create). */
void la_chol_get_stats(const la_chol *c, la_chol_stats *s);
void la_chol_destroy(la_chol **c);

/* Estimated bytes of the supernodal factor of a block of n rows before it is built: a fit
 * bytes = 116 n^1.35 (the 3-component structure block S) to the factors of data/tube.ini at refinements
 * 1-3 on 1 rank (5.5, 69.4, 324 MB at n = 3,024, 19,680, 61,488), and 11.5 n^1.38 (n = all rows) for a
 * block factorised as one scalar matrix applied to scalar_components > 1 components (the geometry block G,
 * 3: 0.6, 13.4, 68 MB at n = 3,591, 25,707, 83,631); docs/facsi.md "auto". Used by FaCSI's `auto` and by the
 * memory check (fsi/memcheck.c). */
double la_chol_estimate_bytes(int64_t n, int scalar_components);

#endif
