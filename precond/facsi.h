/* facsi: the FaCSI block preconditioner for the monolithic FSI Jacobian (DESIGN.md section 3;
 * Deparis, Forti, Grandperrin, Quarteroni, JCP 2016; user documentation in docs/facsi.md).
 *
 * Works on the named blocks of an fsi_problem (fsi/fsi.h), never on one monolithic matrix:
 *   facsi_block_apply  y = J x from the blocks (the GMRES operator);
 *   facsi_apply        y = P^-1 x (FaCSI steps 1-7, or a block-Jacobi / block-Gauss-Seidel variant);
 *   facsi_solve        right-preconditioned GMRES (AztecOO) with both callbacks.
 * Life cycle: facsi_create once per run (after fsi_problem_create: builds the structure and geometry
 * preconditioners, whose matrices are constant), facsi_update after every Jacobian assembly
 * (fsi_assemble(..., jac = 1): rebuilds F^, B^t, D, S_p and the fluid preconditioners), then any
 * number of facsi_apply / facsi_solve, facsi_destroy at the end. If the BDF order changes (S and C2
 * rebuilt by fsi_problem_set_bdf), call facsi_update_structure. All functions are collective. */
#ifndef LAMINA_FACSI_H
#define LAMINA_FACSI_H

#include "fsi.h"
#include "la/la.h"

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
/* Sub-solver of one block. */
enum { FACSI_SOLVER_ML = 0, FACSI_SOLVER_EXACT = 1 };

typedef struct facsi_block_params {
  int solver;      /* FACSI_SOLVER_ML | FACSI_SOLVER_EXACT */
  la_ml_params ml; /* used when solver = ML (ml.cycles V-cycles per application) */
} facsi_block_params;

typedef struct facsi_params {
  int variant;                  /* FACSI_VARIANT_* */
  int fluid;                    /* FACSI_FLUID_* */
  facsi_block_params structure; /* S:   SA, PDE equations 3, rigid-body null space from the d_s coordinates */
  facsi_block_params geometry;  /* G:   SA, PDE equations 3 */
  facsi_block_params momentum;  /* F^:  NSSA, PDE equations 3 */
  facsi_block_params schur;     /* S_p: SA */
  char direct[16];              /* EXACT sub-solver kind: "" = UMFPACK on 1 rank, KLU otherwise */
  int shape_derivatives;        /* 1: step 4 subtracts SDu y_g, SDp y_g (FaCSI variant only) */
} facsi_params;

typedef struct facsi facsi; /* opaque */

/* Timings and counters. */
typedef struct facsi_stats {
  double setup_structure, setup_geometry; /* seconds, facsi_create / facsi_update_structure */
  double setup_fluid;                     /* seconds of the last facsi_update (F^, B^t, D, S_p, preconditioners) */
  double setup_fluid_total;               /* accumulated over all facsi_update calls */
  int updates;                            /* facsi_update calls */
  long applies;                           /* facsi_apply calls */
  double apply_seconds;                   /* accumulated in facsi_apply */
  long block_applies;                     /* facsi_block_apply calls */
  double block_apply_seconds;
} facsi_stats;

void facsi_params_default(facsi_params *p);
/* Build the structure and geometry preconditioners (P->blk[FSI_BLK_S], [FSI_BLK_G] must be assembled:
 * fsi_problem_create does it). */
int facsi_create(fsi_problem *P, const facsi_params *prm, facsi **out);
/* Rebuild the structure preconditioner after S changed (BDF order or time step change). */
int facsi_update_structure(facsi *fc);
/* Rebuild the fluid part after the fluid blocks F, Bt, B (SDu, SDp) were assembled at a new iterate. */
int facsi_update(facsi *fc);
/* y = P^-1 x on the monolithic map (la_apply_fn; ctx = facsi*). x and y may not alias. */
int facsi_apply(void *ctx, la_vec x, la_vec y);
/* y = J x from the named blocks (la_apply_fn; ctx = facsi*). */
int facsi_block_apply(void *ctx, la_vec x, la_vec y);
/* Right-preconditioned GMRES on J dx = rhs with dx as initial guess (op: facsi_block_apply, prec:
 * facsi_apply). Non-convergence is reported in res->converged (not an error). */
int facsi_solve(facsi *fc, la_vec rhs, la_vec dx, const la_gmres_params *gp, la_gmres_result *res);
void facsi_get_stats(const facsi *fc, facsi_stats *s);
void facsi_destroy(facsi **fc);

#endif
