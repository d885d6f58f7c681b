/* diagnosis: what a failed (sub-)step's state shows and the hint that fits it, and the steps.csv column
 * lateral_shift (solver.h; fsi/diagnose.h for the indicators; docs/running.md "Failure diagnosis",
 * docs/output.md "steps.csv: lateral shift"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi/backflow.h"
#include "solver.h"
#include "util/util.h"

/* The tube axis, once (collective). */
static int diag_axis(solver *s) {
  if (s->diag_axis_ready) return UTIL_OK;
  UTIL_CHECK(fsi_diag_axis_setup(s->P, &s->diag_axis));
  s->diag_axis_ready = 1;
  return UTIL_OK;
}

int solver_diag_step(solver *s, const fsi_state *S, double *shift) {
  double amp = 0;
  UTIL_CHECK(diag_axis(s));
  UTIL_CHECK(fsi_diag_lateral(s->P, &s->diag_axis, la_vec_data(S->h[FSI_H_DS][0]), shift, &amp));
  if (s->diag_nhist == SOLVER_DIAG_HIST) {
    memmove(s->diag_shift, s->diag_shift + 1, (SOLVER_DIAG_HIST - 1) * sizeof *s->diag_shift);
    memmove(s->diag_asym, s->diag_asym + 1, (SOLVER_DIAG_HIST - 1) * sizeof *s->diag_asym);
    s->diag_nhist--;
  }
  s->diag_shift[s->diag_nhist] = *shift;
  s->diag_asym[s->diag_nhist] = amp > 0 ? *shift / amp : 0;
  s->diag_nhist++;
  return UTIL_OK;
}

/* An inverted (J <= 0) or nearly inverted (J < FSI_DIAG_ALE_NEAR) ALE element of X. */
static int diag_ale(solver *s, la_vec X, solver_diagnosis *d) {
  fsi_diag_ale a;
  UTIL_CHECK(fsi_diag_ale_min(s->P, X, &a));
  if (!(a.jmin < FSI_DIAG_ALE_NEAR)) return UTIL_OK;
  const fsi_registry_region_info *reg = fsi_registry_region(&s->P->reg, a.region_tag);
  d->kind = a.jmin <= 0 ? SOLVER_DIAG_ALE_INVERTED : SOLVER_DIAG_ALE_NEAR;
  snprintf(d->text, sizeof d->text,
           "the ALE map of fluid element %lld (region %s, centroid (%.4g, %.4g, %.4g) cm) is %s (J = %.3g%s): the "
           "wall moved farther than the fluid mesh can follow; reduce the load (e.g. [inlet] amplitude) or time.dt, "
           "set geometry.extension = elastic%s, or refine the fluid mesh there",
           (long long)a.tet_gid, reg ? reg->name : "?", a.centroid[0], a.centroid[1], a.centroid[2],
           a.jmin <= 0 ? "inverted" : "nearly inverted", a.jmin, a.jmin <= 0 ? "" : " < 0.1",
           s->P->cfg.geometry.extension == CONFIG_EXTENSION_ELASTIC ? " (it is)" : "");
  return UTIL_OK;
}

/* A GMRES breakdown with Newton's scaled residual within 10 x the accepted breakdown level. */
static void diag_roundoff(const solver *s, const solver_newton_result *nr, solver_diagnosis *d) {
  const config *c = &s->P->cfg;
  double accept = c->newton.breakdown_floor * nr->rho_floor;
  if (nr->failure != SOLVER_FAIL_BREAKDOWN || !(nr->worst_rho <= 10 * accept)) return;
  d->kind = SOLVER_DIAG_ROUNDOFF;
  snprintf(d->text, sizeof d->text,
           "GMRES broke down at round-off: the scaled Newton residual %.3e is within 10 x the level accepted as "
           "converged (newton.breakdown_floor %g x the floor %.3e = newton.floor_factor %g x DBL_EPSILON); raise "
           "newton.breakdown_floor or newton.floor_factor (docs/running.md \"Settings\")",
           nr->worst_rho, c->newton.breakdown_floor, nr->rho_floor, c->newton.floor_factor);
}

/* The inflow of a state at its open section with the largest W (best = -1: no inflow anywhere): the share
 * dt W / E of the kinetic energy entering in a step, the concentration D A / W (>= 1; the largest face density
 * over the section mean) and the tangential share Wt / W (fsi/diagnose.h). */
typedef struct diag_in {
  int best;
  double share, w, E, conc, tang;
} diag_in;

static int diag_inflow_state(solver *s, la_vec X, double dt, diag_in *o) {
  fsi_problem *P = s->P;
  int nb = fsi_registry_nboundary(&P->reg);
  double *W = util_calloc(4 * (size_t)nb + 1, sizeof *W); /* W, Wt, A, D */
  int st = W ? fsi_diag_inflow(P, X, W, &o->E) : UTIL_ERROR(UTIL_ERR_MEMORY, "diagnosis: no memory");
  st = util_agree(st);
  if (!st) st = fsi_diag_inflow_peak(P, X, W + nb, W + 2 * nb, W + 3 * nb);
  o->best = -1, o->share = o->w = o->conc = o->tang = 0;
  for (int i = 0; !st && i < nb; i++)
    if (W[i] > 0 && (o->best < 0 || W[i] > W[o->best])) o->best = i;
  int i = o->best;
  if (!st && i >= 0) {
    o->w = W[i], o->share = o->E > 0 ? dt * W[i] / o->E : 0;
    o->conc = W[3 * nb + i] * W[2 * nb + i] / W[i], o->tang = W[nb + i] / W[i];
    util_log(UTIL_LOG_DEBUG, "diagnosis: inflow through %s: share %.4g (dt %.4g, W %.4g, E %.4g), concentration %.4g, "
             "tangential share %.4g", P->reg.boundary[i].name, o->share, dt, o->w, o->E, o->conc, o->tang);
  }
  free(W);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static int diag_concentrated(const diag_in *o) {
  return o->best >= 0 && o->conc >= FSI_DIAG_INFLOW_CONCENTRATION && o->tang >= FSI_DIAG_INFLOW_TANGENTIAL;
}

/* The keys of the hint on section b. */
static void diag_inflow_keys(const fsi_registry_boundary_info *b, char *buf, size_t n) {
  snprintf(buf, n, "raise [boundary %s] backflow_gradient (now %g, default %g) or set [boundary %s] backflow = 1 "
           "(now %g) (docs/running.md \"Backflow stabilisation\")", b->name, b->backflow_gradient,
           FSI_BACKFLOW_GRADIENT_DEFAULT, b->name, b->backflow);
}

/* Inflow (docs/running.md "Failure diagnosis"): (a) the share at X is at least FSI_DIAG_INFLOW_SHARE and twice
 * the share at the attempt's start (a healthy inlet carries dt U / L of the energy in), or (b) the inflow of
 * X or of the start is concentrated (D A / W >= FSI_DIAG_INFLOW_CONCENTRATION) with a tangential share of at
 * least FSI_DIAG_INFLOW_TANGENTIAL: the one-node backflow mode of an open section before it blows up. */
static int diag_inflow(solver *s, la_vec X, la_vec start, double dt, solver_diagnosis *d) {
  diag_in x, x0;
  UTIL_CHECK(diag_inflow_state(s, X, dt, &x));
  UTIL_CHECK(diag_inflow_state(s, start, dt, &x0));
  char keys[512];
  if (x.best >= 0 && x.share >= FSI_DIAG_INFLOW_SHARE && x.share >= 2 * x0.share && isfinite(x.share)) {
    const fsi_registry_boundary_info *b = &s->P->reg.boundary[x.best];
    diag_inflow_keys(b, keys, sizeof keys);
    d->kind = SOLVER_DIAG_INFLOW, d->share = x.share;
    snprintf(d->text, sizeof d->text,
             "inflow through [boundary %s]: %.0f %% of the fluid kinetic energy per step enters there at the failed "
             "iterate (dt (rho/2) int (u.n)_- |u|^2 = %.3g of %.3g dyne cm; %.1f %% at the start of the step); %s",
             b->name, 100 * x.share, dt * x.w, x.E, 100 * x0.share, keys);
    return UTIL_OK;
  }
  const diag_in *c = diag_concentrated(&x) ? &x : diag_concentrated(&x0) ? &x0 : NULL;
  if (!c) return UTIL_OK;
  const fsi_registry_boundary_info *b = &s->P->reg.boundary[c->best];
  diag_inflow_keys(b, keys, sizeof keys);
  d->kind = SOLVER_DIAG_INFLOW, d->share = c->share;
  snprintf(d->text, sizeof d->text,
           "concentrated inflow through [boundary %s]: where the flow enters, the largest face density of the entering "
           "kinetic energy is %.3g x the section's mean, %.0f %% of it tangential velocity (at the %s; %.3g x and "
           "%.0f %% at the %s; a smooth inflow has 1-5 x): the backflow instability of an open section; %s",
           b->name, c->conc, 100 * c->tang, c == &x ? "failed iterate" : "start of the step", c == &x ? x0.conc : x.conc,
           100 * (c == &x ? x0.tang : x.tang), c == &x ? "start" : "failed iterate", keys);
  return UTIL_OK;
}

/* A growing lateral mode: the wall's asymmetry (lateral shift / amplitude) of X at least 5 % and at least 1.1 x
 * that of the oldest recorded completed step (or at least 50 %: the lateral motion dominates), the lateral shift
 * rising through those steps to X. A static
 * asymmetry (an eccentric plaque) scales with the load, so its asymmetry stays put while the shift follows the
 * load; the 75 mmHg buckling of docs/cases.md "Pressure buckling" grows its shift x1.19-1.34 per 4 steps at a
 * constant mean displacement. */
static int diag_lateral(solver *s, la_vec X, solver_diagnosis *d) {
  if (s->diag_nhist < 2) return UTIL_OK;
  double shift = 0, amp = 0;
  UTIL_CHECK(diag_axis(s));
  UTIL_CHECK(fsi_diag_lateral(s->P, &s->diag_axis, fsi_state_field(s->P, X, FSI_DS), &shift, &amp));
  double asym = amp > 0 ? shift / amp : 0, a0 = s->diag_asym[0];
  /* asym -> 1 once the lateral motion dominates (a rigid shift has |d_perp| = shift): then the shift's rise decides */
  int rising = shift > s->diag_shift[s->diag_nhist - 1] && (asym >= 1.1 * a0 || asym >= 0.5);
  for (int k = 1; k < s->diag_nhist; k++) rising = rising && s->diag_shift[k] > s->diag_shift[k - 1];
  if (!(asym >= 0.05 && rising)) return UTIL_OK;
  d->kind = SOLVER_DIAG_LATERAL;
  snprintf(d->text, sizeof d->text,
           "a lateral mode of the wall grows: lateral shift %.3g cm (%.3g %% of the wall's mean displacement "
           "across the axis) at the failed iterate, %.3g cm (%.3g %%) %d step(s) earlier (steps.csv "
           "lateral_shift): the wall buckles; support it ([boundary outer_wall] robin_stiffness), clamp its ends "
           "([boundary wall_inlet] / [boundary wall_outlet] condition = clamped) or reduce the load: the sections load "
           "p - [fluid] reference_pressure (docs/cases.md \"Pressure buckling\")",
           shift, 100 * asym, s->diag_shift[0], 100 * a0, s->diag_nhist);
  return UTIL_OK;
}

int solver_diag_failure(solver *s, const fsi_state *S, const fsi_state *start, const solver_newton_result *nr,
                        double dt, solver_diagnosis *d) {
  memset(d, 0, sizeof *d);
  double norm = 0, t0 = util_wtime();
  UTIL_CHECK(la_vec_norminf(S->X, &norm));
  la_vec X = isfinite(norm) ? S->X : start->X; /* a non-finite iterate: the state the attempt started from */
  UTIL_CHECK(diag_ale(s, X, d));
  if (!d->kind) diag_roundoff(s, nr, d);
  /* a growing lateral mode before the inflow: a buckling wall pumps fluid in through both ends (docs/cases.md
   * "Pressure buckling"), so the inflow is its consequence there */
  if (!d->kind) UTIL_CHECK(diag_lateral(s, X, d));
  if (!d->kind) UTIL_CHECK(diag_inflow(s, X, start->X, dt, d));
  util_log(UTIL_LOG_DEBUG, "diagnosis: kind %d found in %.3f s", d->kind, util_wtime() - t0);
  return UTIL_OK;
}
