/* solver: Newton and the linear solvers on top of the FSI discretisation (fsi/fsi.h) and the FaCSI
 * preconditioner (precond/facsi.h), and the time loop with checkpoint/restart (docs/architecture.md).
 *
 * The solver layer is the only one that knows both fsi and precond: it fills FaCSI's block-system view
 * from an fsi_problem (linsys.c), owns the monolithic Jacobian J, the direct solver and FaCSI, runs
 * Newton (newton.c: X <- X + dX, J dX = -R, docs/formulation-structure.md "Time discretisation" / docs/running.md) and the BDF time
 * loop with its outputs (run.c), checkpoints and restarts (restart.c, docs/checkpoint-format.md). */
#ifndef LAMINA_SOLVER_H
#define LAMINA_SOLVER_H

#include <stdint.h>

#include "fsi/diagnose.h"
#include "fsi/fsi.h"
#include "precond/facsi.h"

#define SOLVER_MUST_CHECK __attribute__((warn_unused_result))

#define SOLVER_NEWTON_HIST 64 /* iterations recorded per Newton solve */
#define SOLVER_DIAG_HIST 4    /* completed steps whose lateral shift the failure diagnosis compares */

/* Why a Newton solve failed (solver_newton_result.failure). */
enum {
  SOLVER_FAIL_NONE = 0,
  SOLVER_FAIL_NEWTON,       /* newton.max_iterations reached */
  SOLVER_FAIL_GMRES,        /* GMRES reached solver.max_iterations (solver.on_failure = error) */
  SOLVER_FAIL_BREAKDOWN,    /* GMRES broke down (AztecOO: breakdown, ill-conditioned Hessenberg, loss of
                               precision), also after one restart from its last iterate */
  SOLVER_FAIL_NONFINITE,    /* residual not finite */
  SOLVER_FAIL_OTHER         /* any other solver error: inverted ALE map, singular factorisation, ... */
};

typedef struct solver_newton_result {
  int iterations;
  double r0, rfinal;
  double hist[SOLVER_NEWTON_HIST];  /* |R_k|inf (raw, mixed units), k = 0..iterations */
  /* the convergence test (docs/running.md "Newton"): scaled residual rho_k = max_f |R_f|inf / s_f with
   * s_f = sum_b |A_b|inf |X_col(b)|inf + |l_f|inf; converged when rho_k <= max(rho_target, rho_floor) */
  double rho[SOLVER_NEWTON_HIST];   /* rho_k */
  int rho_field[SOLVER_NEWTON_HIST];/* the field of the max (FSI_U .. FSI_DF) */
  double scale[FSI_NFIELDS];        /* s_f at the last iterate */
  double rho_target;                /* newton.abstol + newton.reltol rho_0 */
  double rho_floor;                 /* round-off floor C eps */
  int converged;                    /* 1 after a successful solve */
  int floor_accept;                 /* 1: GMRES broke down with rho_k near the floor; X accepted as converged */
  int gmres_restarts;               /* GMRES restarts after a breakdown */
  int gmres_unconverged;            /* GMRES solves that did not reach their tolerance (on_failure = continue) */
  int stagnated;                    /* Newton stopped early: rho_k >= rho_{k-3} (no progress in 3 iterations) */
  double assembly_seconds, solve_seconds;
  /* solver.type = facsi (zero for direct): per Newton correction k = 0..iterations-1 (k < 64) */
  int gmres_its[SOLVER_NEWTON_HIST];     /* GMRES iterations */
  double gmres_res[SOLVER_NEWTON_HIST];  /* achieved relative GMRES residual */
  double gmres_rtol[SOLVER_NEWTON_HIST]; /* tolerance used (solver.rtol or the Eisenstat-Walker forcing term) */
  double prec_setup[SOLVER_NEWTON_HIST]; /* facsi_update seconds */
  double gmres_sec[SOLVER_NEWTON_HIST];  /* facsi_solve seconds */
  int gmres_status[SOLVER_NEWTON_HIST];  /* LA_GMRES_* of the (last) solve */
  int linear_iterations;    /* sum of gmres_its */
  double prec_setup_seconds, gmres_seconds; /* sums */
  int jacobians;            /* Jacobian assemblies (one per correction: none at the converged iterate) */
  /* on failure: the cause, and the field, owned row and coordinates of the worst scaled residual */
  int failure;              /* SOLVER_FAIL_* */
  int worst_field, worst_comp;
  double worst_xyz[3];
  double worst_rho;
} solver_newton_result;

/* Time-step control of solver_run (docs/running.md "Robust solves"): a time.dt step is cut into 2^level
 * sub-steps of dt / 2^level (level <= time.max_cuts, default 4); the level drops by one after
 * time.regrow_after (default 4) good sub-steps at a sub-step boundary that is a multiple of the doubled size. */
typedef struct solver_step_control {
  int level;        /* current cut level: sub-step = time.dt / 2^level */
  int good;         /* good sub-steps since the last cut or regrowth */
  int64_t retries;  /* failed attempts in the run so far */
} solver_step_control;

/* The solver of one problem: linear solver state that persists across Newton iterations and steps. */
typedef struct solver {
  fsi_problem *P;
  /* direct: the monolithic Jacobian copied from the named blocks */
  la_graph mono_graph;
  la_mat J;
  la_direct direct;
  char direct_kind[16];
  /* FaCSI-GMRES: the block-system view (coupled rows owned here) and the preconditioner, created at the
   * first correction; the BDF order / dt its structure block was built for */
  facsi_system sys;
  int *cpl_u_lid;
  int64_t *cpl_u_gid;
  facsi *fc;
  int fc_bdf_order;
  double fc_bdf_dt, fc_bdf_a0;
  double t_assembly, t_solve; /* accumulated seconds */
  /* BDF history spacing: h_prev = t^n - t^{n-1} of the levels in the state (0: no level n-1 yet; then
   * time.dt is assumed when S->step > 0); variable-step BDF2 uses omega = dt_{n+1} / h_prev */
  double h_prev;
  int64_t step;               /* the step being solved (messages) */
  int fixed_forcing;          /* 1: GMRES to solver.rtol even with solver.eisenstat_walker (a retried step) */
  /* reference scale per field: the largest s_f of a converged iterate so far; rho_f = |R_f| / max(s_f,
   * s_ref_f), so a field whose terms vanish (the continuity rows at a steady state) is measured against
   * the size its terms have had in the run (checkpointed) */
  double s_ref[FSI_NFIELDS];
  /* scaled-norm workspace: per field, on the field's owned map */
  la_vec wx[FSI_NFIELDS], wy[FSI_NFIELDS], wt[FSI_NFIELDS], wa[FSI_NFIELDS];
  struct fsi_post *post;      /* TAWSS/OSI accumulators the checkpoint stores (fsi/post.h; NULL: none; not owned) */
  struct solver_cycles *cycles; /* time.cycles accounting the checkpoint stores (cycles.h; NULL: none; not owned) */
  /* failure diagnosis and the steps.csv column lateral_shift (fsi/diagnose.h; docs/running.md "Failure
   * diagnosis"): the tube axis (set at the first step's outputs) and the lateral shift and asymmetry
   * (shift / amplitude) of the last SOLVER_DIAG_HIST completed steps, oldest first */
  fsi_diag_axis diag_axis;
  int diag_axis_ready;
  int diag_nhist;
  double diag_shift[SOLVER_DIAG_HIST], diag_asym[SOLVER_DIAG_HIST];
} solver;

/* ---- linsys.c ---------------------------------------------------------------------------------- */
/* FaCSI's view of P's blocks (fields, named blocks, coupled rows). The coupled-row arrays are allocated
 * into *lid / *gid (caller frees). */
SOLVER_MUST_CHECK int solver_block_system(const fsi_problem *P, facsi_system *sys, int **lid, int64_t **gid);
/* FaCSI parameters from [facsi]: the sub-solver kinds and their options are checked against the sub-solver
 * registry (precond/subsolver.h; UTIL_ERR_INPUT naming the allowed names); an option of a kind the block
 * does not use is a warning. */
SOLVER_MUST_CHECK int solver_facsi_params(const config *c, facsi_params *p);
/* The same checks without building anything to keep and without the unused-option warnings (given once,
 * when FaCSI is built): what lamina run calls before the mesh. */
SOLVER_MUST_CHECK int solver_facsi_check(const config *c);

/* ---- newton.c [collective] --------------------------------------------------------------------- */
SOLVER_MUST_CHECK int solver_create(fsi_problem *P, solver *s);
void solver_free(solver *s);
/* Fill the monolithic J from the blocks (graph built at the first call). */
SOLVER_MUST_CHECK int solver_jacobian_monolithic(solver *s);
/* Newton on X for the current step (P's history and time set). The residual is assembled first; the
 * Jacobian only when another correction follows. UTIL_ERR_SOLVER on non-convergence. */
SOLVER_MUST_CHECK int solver_newton(solver *s, la_vec X, solver_newton_result *res);
/* One time step n = S->step + 1 (BDF order from [time] and n, history terms, extrapolated guess with
 * newton.extrapolate, Newton, history advance). */
SOLVER_MUST_CHECK int solver_step(solver *s, fsi_state *S, solver_newton_result *res);
/* One (sub-)step of size dt from S->time to t_new (= S->time + dt, given exactly by the caller so that
 * sub-steps land on n time.dt): BDF1 without a level n-1, else BDF2 with the variable-step coefficients
 * of omega = dt / s->h_prev (timeint_bdf_init_variable); extrapolated guess X^n + omega (X^n - X^{n-1}).
 * S->step advances by one (the caller may reset it for sub-steps); s->h_prev becomes dt. */
SOLVER_MUST_CHECK int solver_step_dt(solver *s, fsi_state *S, double dt, double t_new, solver_newton_result *res);
/* Destroy the FaCSI preconditioner so that the next correction builds it anew (a retried step). */
void solver_reset_preconditioner(solver *s);
/* Short name of field f for messages ("u", "p", "d_s", "lambda", "d_f") and the kind of its rows. */
const char *solver_field_name(int f);
const char *solver_field_rows(int f);

/* ---- diagnosis.c [collective] (docs/running.md "Failure diagnosis") ------------------------------- */
/* What the state of a failed attempt shows (SOLVER_DIAG_*, checked in this order; the first found is
 * reported) and its text: the finding, the key and the boundary that fit it. */
enum {
  SOLVER_DIAG_NONE = 0,
  SOLVER_DIAG_ALE_INVERTED,  /* an ALE element with J <= 0 */
  SOLVER_DIAG_ALE_NEAR,      /* J < FSI_DIAG_ALE_NEAR */
  SOLVER_DIAG_ROUNDOFF,      /* GMRES breakdown with rho within 10 x newton.breakdown_floor x the floor */
  SOLVER_DIAG_INFLOW,        /* dt W_g / E >= FSI_DIAG_INFLOW_SHARE on an open section g, and >= 2 x its
                                value at the start of the attempt; or a concentrated inflow with a tangential
                                part (FSI_DIAG_INFLOW_CONCENTRATION, _TANGENTIAL) at the iterate or the start */
  SOLVER_DIAG_LATERAL        /* the wall's asymmetry grew to >= 5 %, at least doubled over the recorded steps */
};
typedef struct solver_diagnosis {
  int kind;          /* SOLVER_DIAG_* */
  double share;      /* SOLVER_DIAG_INFLOW: dt W_g / E */
  char text[1024];   /* finding and hint ("" for SOLVER_DIAG_NONE) */
} solver_diagnosis;
/* Examine the last iterate S->X of a failed attempt of step size dt (start: the state the attempt
 * started from, examined instead when S->X is not finite). P->ovl is overwritten. */
SOLVER_MUST_CHECK int solver_diag_failure(solver *s, const fsi_state *S, const fsi_state *start,
                                          const solver_newton_result *nr, double dt, solver_diagnosis *d);
/* steps.csv lateral_shift (cm) of the completed state S (its d_s level n), recorded for the lateral-mode
 * indicator; the axis is set at the first call (fsi_diag_axis_setup). */
SOLVER_MUST_CHECK int solver_diag_step(solver *s, const fsi_state *S, double *shift);

/* ---- restart.c [collective] -------------------------------------------------------------------- */
/* Write S (X, X_prev, the whole BDF history in mesh-node numbering, step, time, BDF order) and the
 * case it belongs to (mesh fingerprint, DoF counts, the effective configuration) to path, atomically;
 * xdmf_steps: XDMF steps written so far (the series a restart continues). */
SOLVER_MUST_CHECK int solver_checkpoint_write(const fsi_problem *P, const fsi_state *S, const char *path,
                                              int64_t xdmf_steps);
/* The same plus what affects the next step beyond S: the time-step control (cut level, good sub-steps,
 * retries) and from s the BDF history spacing h_prev and the Newton reference scales s_ref
 * (docs/running.md "Robust solves"). */
SOLVER_MUST_CHECK int solver_checkpoint_write_control(const fsi_problem *P, const fsi_state *S, const char *path,
                                                      int64_t xdmf_steps, const solver_step_control *ctl,
                                                      const solver *s);
/* Read a checkpoint into S on any number of ranks; refuses one whose mesh or discretisation differs from
 * P's, with a message naming both. */
SOLVER_MUST_CHECK int solver_checkpoint_read(const fsi_problem *P, fsi_state *S, const char *path,
                                             int64_t *xdmf_steps);
/* The same; ctl, s->h_prev and s->s_ref from the checkpoint (a checkpoint without them: level 0, h_prev
 * 0 (time.dt is then assumed after step 0), s_ref 0). */
SOLVER_MUST_CHECK int solver_checkpoint_read_control(const fsi_problem *P, fsi_state *S, const char *path,
                                                     int64_t *xdmf_steps, solver_step_control *ctl,
                                                     solver *s);

/* ---- run.c [collective] ------------------------------------------------------------------------- */
typedef struct solver_run_options {
  int quiet;              /* no progress lines */
  int write_xdmf;         /* 1 = XDMF output every output.every steps */
  int max_steps;          /* > 0: stop after this many steps of this invocation (tests) */
  const char *restart;    /* NULL, a checkpoint path or "latest" (output.directory's newest) */
  int argc;               /* the command line, for run.json (may be 0) */
  char **argv;
} solver_run_options;
/* The whole run: time loop, Newton per step, steps.csv, newton.csv, probes, XDMF, checkpoints,
 * provenance (run.ini, run.json), signals. A SIGTERM / SIGINT / SIGUSR1 stops the run after the current
 * step with a checkpoint: it returns UTIL_OK with util_signal_stopped() set (the program then exits with
 * UTIL_EXIT_SIGNAL). */
SOLVER_MUST_CHECK int solver_run(fsi_problem *P, const solver_run_options *opt);

#endif
