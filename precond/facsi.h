/* facsi: the FaCSI block preconditioner for the monolithic FSI Jacobian (docs/architecture.md "Block
 * system"; Deparis, Forti, Grandperrin, Quarteroni, JCP 2016; user documentation in docs/facsi.md).
 *
 * Works on a block-system view (facsi_system: field maps, named blocks, coupled rows), never on one
 * monolithic matrix and never on the FSI discretisation itself (precond depends on core/la and
 * core/util only; solver/linsys.c fills the view from an fsi_problem):
 *   facsi_block_apply  y = J x from the blocks (the GMRES operator);
 *   facsi_apply        y = P^-1 x (FaCSI steps 1-7, or a block-Jacobi / block-Gauss-Seidel variant);
 *   facsi_solve        right-preconditioned GMRES (AztecOO) with both callbacks.
 * Life cycle: facsi_create once per run (the S and G blocks must hold their values: builds the
 * structure and geometry preconditioners, whose matrices are constant), facsi_update after every
 * Jacobian assembly (rebuilds F^, B^t, D, S_p and the fluid preconditioners), then any number of
 * facsi_apply / facsi_solve, facsi_destroy at the end. If S changes (BDF order or time step), call
 * facsi_update_structure. All functions are collective. The view's matrices are referenced, not
 * copied: they must outlive the facsi object and keep their graphs. */
#ifndef LAMINA_FACSI_H
#define LAMINA_FACSI_H

#include <stdint.h>

#include "la/la.h"
#include "subsolver.h"

#define FACSI_MUST_CHECK __attribute__((warn_unused_result))

#define FACSI_LOWRANK_MAX 16 /* terms of the low-rank part of the u-u block (facsi_system.nlowrank) */

/* Fields of the block system, in the monolithic order. */
enum { FACSI_U = 0, FACSI_P = 1, FACSI_DS = 2, FACSI_LAM = 3, FACSI_DF = 4, FACSI_NFIELDS = 5 };
/* Named blocks (row field, column field):
 *        u      p      d_s      lambda  d_f
 *   u   [ F      Bt     .       C1t     SDu ]
 *   p   [ B      .      .       .       SDp ]
 *   d_s [ .      .      S       C1s_t   .   ]
 *   lam [ C1     .      C2      .       .   ]
 *   d_f [ .      .      C3      .       G   ]  */
enum {
  FACSI_BLK_F = 0, FACSI_BLK_BT, FACSI_BLK_B, FACSI_BLK_SDU, FACSI_BLK_SDP, FACSI_BLK_S, FACSI_BLK_G,
  FACSI_BLK_C1, FACSI_BLK_C1T, FACSI_BLK_C2, FACSI_BLK_C1ST, FACSI_BLK_C3, FACSI_NBLOCKS
};
/* Row and column field of block b; its name ("F", "Bt", ...). */
int facsi_block_row(int b);
int facsi_block_col(int b);
const char *facsi_block_name(int b);

/* The block-system view FaCSI works on (filled by the caller; arrays are referenced, not copied). */
typedef struct facsi_system {
  la_map mono_map;                     /* monolithic owned map (the GMRES vectors) */
  la_map field_map[FACSI_NFIELDS];     /* owned map of each field */
  int field_offset[FACSI_NFIELDS];     /* offset of field f's owned entries in a local monolithic vector */
  int field_nlocal[FACSI_NFIELDS];     /* owned entries of field f */
  la_mat block[FACSI_NBLOCKS];         /* the named blocks (every one present) */
  /* coupled rows: lambda owned DoF k is the multiplier of the u row with owned lid coupled_u_lid[k] and
   * gid coupled_u_gid[k] (the column of C1's row k; both live on this rank) */
  int ncoupled;
  const int *coupled_u_lid;
  const int64_t *coupled_u_gid;
  const double *structure_coords;      /* 3 per owned d_s node: rigid-body null space of S */
  int shape_derivatives;               /* the Jacobian carries SDu, SDp */
  /* a rank-k term of the u-u block, F + sum_j alpha_j v_j v_j^T (the 0D outlets, fsi/outlets.h): never
   * assembled; facsi_block_apply adds it, facsi_apply's fluid solve includes it exactly by Woodbury
   * (params.lowrank_correction). alpha is read at every apply (it may change with the time step). */
  int nlowrank;                        /* at most FACSI_LOWRANK_MAX */
  const la_vec *lowrank_v;             /* nlowrank vectors on the u owned map */
  const double *lowrank_alpha;
  /* exact fluid solve: first u and p field gid owned by each rank (nranks + 1 entries each) */
  int nranks;
  const int64_t *u_first, *p_first;
} facsi_system;

/* Block order of the preconditioner. */
enum {
  FACSI_VARIANT_FACSI = 0,             /* lower block-triangular (structure, geometry, fluid+lambda), C1s_t dropped */
  FACSI_VARIANT_BLOCK_JACOBI = 1,      /* block diagonal: every coupling block between the three groups dropped */
  FACSI_VARIANT_BLOCK_GAUSS_SEIDEL = 2 /* lower block-triangular in the order (fluid+lambda, structure, geometry):
                                          C2, SDu, SDp dropped, C1s_t and C3 kept */
};
/* Fluid saddle-point approximation [F^ B^t; B 0]^-1. */
enum {
  FACSI_FLUID_SIMPLE = 0,  /* D = diag(F^) */
  FACSI_FLUID_SIMPLEC = 1, /* D = absolute row sums of F^ */
  FACSI_FLUID_EXACT = 2    /* direct factorisation of the assembled [F^ B^t; B 0] on the (u, p) map */
};
/* Sub-solver of one block: a kind of the sub-solver registry (precond/subsolver.h, docs/facsi.md
 * "Sub-solvers") by name, with its options; "auto" lets facsi_create choose (facsi_sub_resolve). */
typedef struct facsi_block_params {
  char kind[FACSI_SUB_NAME_MAX]; /* "auto", "hypre", "ml", "exact", "cholesky", "cholesky_schur", ... */
  facsi_sub_opts opts;           /* OPTION or KIND.OPTION = value (subsolver.h facsi_sub_check; the kind's defaults
                                    for the rest) */
} facsi_block_params;

typedef struct facsi_params {
  int variant;                  /* FACSI_VARIANT_* */
  int fluid;                    /* FACSI_FLUID_* */
  facsi_block_params structure; /* S:   default auto; 3 unknowns per node, rigid-body modes from the d_s coordinates */
  facsi_block_params geometry;  /* G:   default auto; 3 unknowns per node (3 identical scalar Laplacians) */
  facsi_block_params momentum;  /* F^:  default auto (ml, NSSA, on <= 2 ranks); 3 unknowns per node */
  facsi_block_params schur;     /* S_p: default auto (ml, SA, on <= 2 ranks) */
  char direct[16];              /* exact sub-solver kind: "" = UMFPACK on 1 rank, KLU otherwise */
  int shape_derivatives;        /* 1: step 4 subtracts SDu y_g, SDp y_g (FaCSI variant only) */
  /* Fluid preconditioner reuse (docs/facsi.md "Reuse"): with reuse = 1, facsi_update keeps F^, B^t, D, S_p
   * and their preconditioners from the last fresh build while the GMRES iterations per decade of residual
   * reduction of the last solve (facsi_gmres_rate) stay <= reuse_factor x those of the first solve after
   * that build; otherwise (and always with reuse = 0) it rebuilds them from the current blocks. */
  int reuse;
  double reuse_factor;
  int lowrank_correction;       /* 1 (default): Woodbury correction of the fluid solve for the low-rank term */
} facsi_params;

typedef struct facsi facsi; /* opaque */

/* GMRES iterations per decade of relative residual reduction, iterations / max(-log10(residual), 0.1):
 * the measure the reuse test compares (docs/facsi.md "Reuse"). */
double facsi_gmres_rate(const la_gmres_result *r);

/* Timings and counters. */
typedef struct facsi_stats {
  double setup_structure, setup_geometry; /* seconds, facsi_create / facsi_update_structure */
  int64_t chol_nnz_l[2];                  /* CHOLMOD factor non-zeros of S, G (0 when not Cholesky) */
  int64_t chol_bytes[2];                  /* bytes of those factors */
  char kind[FACSI_SUB_NBLOCKS][FACSI_SUB_NAME_MAX]; /* the sub-solver used per block (auto resolved) */
  char auto_why[FACSI_SUB_NBLOCKS][256];  /* why auto chose the block's kind ("" when not auto) */
  double setup_fluid;                     /* seconds of the last facsi_update (F^, B^t, D, S_p, preconditioners) */
  double setup_fluid_total;               /* accumulated over all facsi_update calls */
  int updates;                            /* facsi_update calls */
  int rebuilds;                           /* facsi_update calls that rebuilt the fluid part (= updates without reuse) */
  long applies;                           /* facsi_apply calls */
  double apply_seconds;                   /* accumulated in facsi_apply */
  long block_applies;                     /* facsi_block_apply calls */
  double block_apply_seconds;
} facsi_stats;

void facsi_params_default(facsi_params *p);
/* Build the structure and geometry preconditioners (the S and G blocks of sys must be assembled). */
FACSI_MUST_CHECK int facsi_create(const facsi_system *sys, const facsi_params *prm, facsi **out);
/* Rebuild the structure preconditioner after S changed (BDF order or time step change). */
FACSI_MUST_CHECK int facsi_update_structure(facsi *fc);
/* After the fluid blocks F, Bt, B (SDu, SDp) were assembled at a new iterate: rebuild the fluid part, or
 * keep it (params.reuse, see above). facsi_invalidate forces the next update to rebuild. */
FACSI_MUST_CHECK int facsi_update(facsi *fc);
void facsi_invalidate(facsi *fc);
/* y = P^-1 x on the monolithic map (la_apply_fn; ctx = facsi*). x and y may not alias. */
FACSI_MUST_CHECK int facsi_apply(void *ctx, la_vec x, la_vec y);
/* y = J x from the named blocks (la_apply_fn; ctx = facsi*). */
FACSI_MUST_CHECK int facsi_block_apply(void *ctx, la_vec x, la_vec y);
/* Right-preconditioned GMRES on J dx = rhs with dx as initial guess (op: facsi_block_apply, prec:
 * facsi_apply). Non-convergence is reported in res->converged (not an error). */
FACSI_MUST_CHECK int facsi_solve(facsi *fc, la_vec rhs, la_vec dx, const la_gmres_params *gp, la_gmres_result *res);
void facsi_get_stats(const facsi *fc, facsi_stats *s);
/* Woodbury's small system for y = M^-1 x with a rank-k term U diag(alpha) U^T added to M: given
 * W = U^T M^-1 U (k x k, row-major) and w = U^T M^-1 x, the coefficients c with
 * (M + U diag(alpha) U^T)^-1 x = M^-1 x - (M^-1 U) c, i.e. (I + diag(alpha) W) c = diag(alpha) w (k <= 16).
 * UTIL_ERR_SOLVER if the system is singular. */
FACSI_MUST_CHECK int facsi_woodbury_coeffs(int k, const double *alpha, const double *W, const double *w, double *c);
/* Read-only view of what one facsi_apply works with (bench/gmres_cost.c counts their non-zeros): F^, B^t,
 * S_p and the (u, p) saddle-point matrix (NULL when not built), the ML or exact sub-solvers (NULL when not
 * used); facsi_sub_state gives a kind's own object (la_prec for ml/exact, la_chol for cholesky*). Owned by fc. */
typedef struct facsi_parts {
  la_mat Fh, Bth, Sp, Aup;
  facsi_sub *ps, *pg, *pf, *pschur; /* sub-solvers of S, G, F^, S_p (NULL when not built) */
} facsi_parts;
void facsi_get_parts(const facsi *fc, facsi_parts *p);
void facsi_destroy(facsi **fc);

#endif
