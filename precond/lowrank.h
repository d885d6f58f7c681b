/* lowrank: a rank-k term U diag(alpha) U^T of the u-u block in FaCSI (facsi.h "low-rank term"; the 0D
 * outlets, docs/facsi.md "0D outlets"). Internal to precond: facsi.c uses it for the GMRES operator
 * (facsi_lowrank_add) and for the Woodbury correction of its fluid solve (facsi_lowrank_setup / _correct):
 *   (M + U A U^T)^-1 x = M^-1 x - Z c,   Z = M^-1 U,  (I + A U^T Z) c = A U^T M^-1 x,
 * exact for any linear M^-1 (the fluid part of FaCSI with fixed sub-solvers), so the corrected fluid solve is
 * the inverse of (M + U A U^T). */
#ifndef LAMINA_PRECOND_LOWRANK_H
#define LAMINA_PRECOND_LOWRANK_H

#include "facsi.h"
#include "la/la.h"

#define FACSI_LOWRANK_NF 3 /* the vectors Z_j live on (u, p, lambda) */

typedef struct facsi_lowrank {
  int k;
  la_vec z[FACSI_LOWRANK_MAX][FACSI_LOWRANK_NF]; /* Z_j = M^-1 [v_j; 0; 0] */
  double W[FACSI_LOWRANK_MAX * FACSI_LOWRANK_MAX]; /* W[i k + j] = v_i . (Z_j)_u */
  int ready;                                     /* Z and W belong to the current fluid build */
} facsi_lowrank;

/* The fluid solve M^-1 on (u, p, lambda) field vectors: y = M^-1 x. */
typedef int (*facsi_lowrank_solve_fn)(void *ctx, la_vec *x, la_vec *y);

__attribute__((warn_unused_result)) int facsi_lowrank_create(facsi_lowrank *lr, int k, const la_map maps[FACSI_LOWRANK_NF]);
void facsi_lowrank_free(facsi_lowrank *lr);
/* d_j = v_j . x for j < k (one allreduce). */
__attribute__((warn_unused_result)) int facsi_lowrank_dots(int k, const la_vec *v, la_vec x, double *d);
/* y += sum_j alpha_j v_j (v_j . x). */
__attribute__((warn_unused_result)) int facsi_lowrank_add(int k, const la_vec *v, const double *alpha, la_vec x, la_vec y);
/* Z_j = M^-1 [v_j; 0; 0] and W; x is (u, p, lambda) scratch. */
__attribute__((warn_unused_result)) int facsi_lowrank_setup(facsi_lowrank *lr, const la_vec *v, facsi_lowrank_solve_fn solve,
                                                            void *ctx, la_vec *x);
/* y <- y - Z c for y = M^-1 x (u, p, lambda). */
__attribute__((warn_unused_result)) int facsi_lowrank_correct(const facsi_lowrank *lr, const la_vec *v, const double *alpha,
                                                              la_vec *y);

#endif
