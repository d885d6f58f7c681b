/* fsi post: derived outputs for the diseased / stented artery studies (docs/output.md "Derived fields").
 *
 *   wall  (per solid tet, cell fields of the "wall" XDMF block):
 *     strain            eps = sym grad d_s (small strain, reference configuration), 9 comps row-major,
 *                       evaluated at the tet centroid = the cell average (grad d_s is linear on an affine
 *                       P2 tet, so its value at the centroid is its mean over the tet)
 *     principal_strain  eigenvalues eps1 >= eps2 >= eps3 of eps (fsi_post_eig_sym3, cyclic Jacobi)
 *     max_shear_strain  gamma_max = eps1 - eps3 (engineering shear strain: twice the tensor shear)
 *   Gamma (per interface triangle, cell fields of the "interface" XDMF block, dyne/cm^2):
 *     wss               tau_w = sigma n - (n . sigma n) n, sigma = -p I + mu (grad u + grad u^T) of the
 *                       adjacent fluid tet on the current (ALE) configuration x + d_f, n the unit normal
 *                       pointing OUT of the fluid (fluid_face_traction), at the triangle's centroid
 *     wss_magnitude     |tau_w|
 *     tawss, osi        over each completed cycle of period T = output.cycle (only in the XDMF step that
 *                       completes the cycle): TAWSS = (1/T) int |tau_w| dt,
 *                       OSI = 1/2 (1 - |int tau_w dt| / int |tau_w| dt) (0 where int |tau_w| dt = 0),
 *                       time integrals by the trapezoidal rule over the steps of the cycle.
 * The cycle accumulators are stored in the checkpoint (fsi_post_checkpoint_write/read) so that
 * N steps + restart + N steps give the TAWSS/OSI of 2N steps. */
#ifndef LAMINA_FSI_POST_H
#define LAMINA_FSI_POST_H

#include <stdint.h>

#include "fsi.h"
#include "post_kernel.h"
#include "io/checkpoint.h"
#include "io/xdmf.h"

/* ---- outputs of a run ---------------------------------------------------------------------------- */
typedef struct fsi_post {
  int strain, wss;          /* output.strain, output.wss */
  double cycle;             /* output.cycle T [s], 0 = off */
  int64_t cycle_steps;      /* T / time.dt */
  /* interface triangles whose fluid tet is local here (any rank's triangle): tau_w is evaluated on the
   * rank of the fluid tet and summed into tau_global (3 * niface_global) */
  int nwork;
  int64_t *work_gid;
  int *work_tet, *work_face;
  double *tau_global;
  double *tau;              /* 3 * dm.niface: tau_w of this rank's interface triangles (dm.iface order) */
  fsi_post_cycle cyc;       /* over dm.niface (cycle > 0) */
  int started;              /* the cycle accumulator holds a sample */
  int64_t done_step;        /* step that completed the last cycle (-1: none) */
} fsi_post;

/* [collective] From P->cfg.output: the keys, the WSS work list, the accumulators. UTIL_ERR_INPUT if
 * output.cycle is not a whole multiple of time.dt. */
__attribute__((warn_unused_result)) int fsi_post_create(const fsi_problem *P, fsi_post *o);
void fsi_post_free(fsi_post *o);
/* [collective] Refresh P->ovl from X (the views of u, p, d_s, d_f) and o->tau from them. */
__attribute__((warn_unused_result)) int fsi_post_eval_wss(fsi_post *o, fsi_problem *P, la_vec X);
/* [collective] At the start of a run (fresh, or restarted from a checkpoint without accumulators at a
 * cycle boundary): the sample tau_w(X^n) begins the cycle. No-op when cycle = 0 or a sample is held. */
__attribute__((warn_unused_result)) int fsi_post_start(fsi_post *o, fsi_problem *P, const fsi_state *S);
/* [collective] After step S->step (S->X = X^n), cycle > 0: the trapezoid of the step over time.dt, and
 * at a cycle end (step a multiple of cycle_steps) TAWSS/OSI and done_step = S->step. *done = 1 if this
 * step completed a cycle (0 with cycle = 0). */
__attribute__((warn_unused_result)) int fsi_post_step(fsi_post *o, fsi_problem *P, const fsi_state *S, int *done);
/* [collective] Refresh P->ovl[FSI_DS] from X; then per local solid tet (dm order, the wall block's
 * cells): e9 the strain (9), pr3 the principal strains (3), gm gamma_max (1). */
__attribute__((warn_unused_result)) int fsi_post_wall_strain(fsi_problem *P, la_vec X, double *e9, double *pr3,
                                                             double *gm);
/* [collective] Cell fields of the current step (P->ovl must hold X: xdmf_write imports them):
 * strain, principal_strain, max_shear_strain on the wall block (output.strain); wss, wss_magnitude on
 * the interface block (output.wss), plus tawss, osi when step == done_step. */
__attribute__((warn_unused_result)) int fsi_post_write_wall(const fsi_post *o, fsi_problem *P, la_vec X, io_xdmf *w);
__attribute__((warn_unused_result)) int fsi_post_write_interface(fsi_post *o, fsi_problem *P, la_vec X,
                                                                 int64_t step, io_xdmf *w);
/* [collective] The accumulators (cycle > 0 only): attributes post.cycle, post.started, post.done_step and
 * the dataset post.cycle_acc keyed by the global interface triangle index. Reading a checkpoint without
 * them (an older run, or one with output.cycle = 0) is allowed at a cycle boundary (the cycle starts
 * there) and refused otherwise; a stored post.cycle different from output.cycle is refused. */
__attribute__((warn_unused_result)) int fsi_post_checkpoint_write(const fsi_post *o, const fsi_problem *P,
                                                                  io_ckpt *c);
__attribute__((warn_unused_result)) int fsi_post_checkpoint_read(fsi_post *o, const fsi_problem *P, io_ckpt *c,
                                                                 int64_t step);

#endif
