/* outlets: the 0D outlets of a problem (fsi/zerod.h models on the face groups whose condition is resistance,
 * rcr or coronary) and their exact coupling to the fluid (docs/formulation-fluid.md "0D outlets").
 *
 * Outlet k on face group Gamma_k: the flow Q_k = int u.n = v_k . u with v_k = int_Gamma_k phi_a n_c dA (the P2
 * velocity's flux vector on the u owned map, zero on Dirichlet rows: the flux of fsi/flux.c, exactly), the
 * traction sigma n = -P_k n with P_k = alpha_k Q_k + beta_k (zerod.h (Z2)), so the residual gets P_k v_k and
 * the Jacobian the rank-one term alpha_k v_k v_k^T, never assembled: the GMRES operator and the
 * preconditioner add it (precond/facsi.h "low-rank term", solver/newton.c for the direct solver).
 * The 0D states are replicated on every rank: fsi_state.zd, in the checkpoint (zerod.state). */
#ifndef LAMINA_FSI_OUTLETS_H
#define LAMINA_FSI_OUTLETS_H

#include "la/la.h"
#include "registry.h"
#include "zerod.h"

#define FSI_OUTLETS_MAX 16 /* 0D outlets per case (= FACSI_LOWRANK_MAX, checked in solver/linsys.c) */

typedef struct fsi_outlets {
  int n;                                  /* 0D outlets, in registry order */
  const fsi_registry_boundary_info **b;   /* their registry entries */
  const fsi_zerod_kind **kind;
  int *off;                               /* outlet k's states: off[k] .. off[k] + kind[k]->nstate - 1 */
  int nstate;                             /* all states */
  la_vec *v;                              /* v_k on the u owned map */
  double *xn, *xnm1;                      /* the states of levels n, n-1 of the step being assembled */
  double *alpha, *beta;                   /* (Z2) of that step (fsi_outlets_prepare) */
  double *Q, *P;                          /* flow and pressure at the last assembled iterate */
} fsi_outlets;

#endif
