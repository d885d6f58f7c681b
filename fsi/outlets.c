/* outlets: the 0D outlets of a problem and their coupling (outlets.h; docs/formulation-fluid.md "0D outlets"). */
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "util/util.h"

void fsi_outlets_free(fsi_outlets *o) {
  for (int k = 0; o->v && k < o->n; k++)
    if (o->v[k]) la_vec_destroy(&o->v[k]);
  free(o->b), free(o->kind), free(o->off), free(o->v), free(o->xn), free(o->xnm1);
  free(o->alpha), free(o->beta), free(o->Q), free(o->P);
  memset(o, 0, sizeof *o);
}

int fsi_outlets_index(const fsi_outlets *o, int tag) {
  for (int k = 0; k < o->n; k++)
    if (o->b[k]->tag == tag) return k;
  return -1;
}

static int outlets_alloc(fsi_outlets *o, int n) {
  UTIL_CALLOC(o->b, n + 1);
  UTIL_CALLOC(o->kind, n + 1);
  UTIL_CALLOC(o->off, n + 1);
  UTIL_CALLOC(o->v, n + 1);
  UTIL_CALLOC(o->alpha, n + 1);
  UTIL_CALLOC(o->beta, n + 1);
  UTIL_CALLOC(o->Q, n + 1);
  UTIL_CALLOC(o->P, n + 1);
  return UTIL_OK;
}

/* v_k += int_f phi_a n_c dA over the local faces of outlet k (the flux quadrature of fsi/flux.c). */
static int outlets_flux_vectors(fsi_problem *P) {
  fsi_outlets *o = &P->zd;
  const dof_mesh *dm = &P->dm;
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(4, &q));
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  if (!T) return UTIL_ERROR(UTIL_ERR_MEMORY, "outlets: no memory for a face table");
  int st = UTIL_OK;
  for (int f = 0; !st && f < dm->nface; f++) {
    int k = fsi_outlets_index(o, dm->face_tag[f]);
    if (k < 0) continue;
    const int *ln = &dm->face_lnode[6 * f];
    double xv[3][3], vals[18] = {0};
    int64_t g[18];
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * ln[a] + c];
    st = fe_tri_p2_eval(xv, &q, T);
    for (int qp = 0; !st && qp < T->npts; qp++)
      for (int a = 0; a < 6; a++)
        for (int c = 0; c < 3; c++) vals[3 * a + c] += T->wda[qp] * T->phi2[qp][a] * T->geom.n[c];
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) g[3 * a + c] = dof_field_gid(&P->field[FSI_U], ln[a], c);
    if (!st) st = la_vec_sum_values(o->v[k], 18, g, vals);
  }
  free(T);
  UTIL_CHECK(util_agree(st));
  for (int k = 0; k < o->n; k++) {
    UTIL_CHECK(la_vec_assemble(o->v[k]));
    double *v = la_vec_data(o->v[k]);
    for (int i = 0; i < P->n_dir_u; i++) v[P->dir_u_lid[i]] = 0.0; /* Dirichlet rows: R = u there */
  }
  return UTIL_OK;
}

int fsi_outlets_create(fsi_problem *P) {
  fsi_outlets *o = &P->zd;
  memset(o, 0, sizeof *o);
  int nb = fsi_registry_nboundary(&P->reg), n = 0;
  for (int i = 0; i < nb; i++) n += fsi_registry_condition_is_zerod(P->reg.boundary[i].condition);
  if (n > FSI_OUTLETS_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%d face groups with a 0D condition (resistance, rcr, coronary); allowed: at most %d "
                      "0D outlets per case", n, FSI_OUTLETS_MAX);
  UTIL_CHECK(outlets_alloc(o, n));
  for (int i = 0; i < nb; i++) {
    const fsi_registry_boundary_info *b = &P->reg.boundary[i];
    if (!fsi_registry_condition_is_zerod(b->condition)) continue;
    o->b[o->n] = b, o->kind[o->n] = fsi_zerod_kind_of_condition(b->condition), o->off[o->n] = o->nstate;
    o->nstate += o->kind[o->n]->nstate;
    UTIL_CHECK(la_vec_create(P->field[FSI_U].owned, &o->v[o->n]));
    o->n++;
  }
  UTIL_CALLOC(o->xn, o->nstate + 1);
  UTIL_CALLOC(o->xnm1, o->nstate + 1);
  UTIL_CHECK(outlets_flux_vectors(P));
  return UTIL_OK;
}

int fsi_outlets_flow(const fsi_problem *P, const double *u_own, double *Q) {
  const fsi_outlets *o = &P->zd;
  int nu = P->field[FSI_U].nowned;
  for (int k = 0; k < o->n; k++) {
    const double *v = la_vec_data(o->v[k]);
    double s = 0;
    for (int i = 0; i < nu; i++) s += v[i] * u_own[i];
    Q[k] = s;
  }
  if (o->n) UTIL_CHECK(util_allreduce_sum_double(Q, o->n));
  return UTIL_OK;
}

/* The driving pressure of outlet k at time t: its waveform for kinds that use one (coronary: Pim(t)). */
static double outlets_drive(const fsi_outlets *o, int k, double t) {
  return o->kind[k]->uses_waveform ? fsi_waveform_eval(&o->b[k]->pressure, t) : 0.0;
}

void fsi_outlets_prepare(fsi_problem *P) {
  fsi_outlets *o = &P->zd;
  for (int k = 0; k < o->n; k++)
    fsi_zerod_step(o->kind[k], &o->b[k]->zerod, &P->bdf, outlets_drive(o, k, P->time), o->xn + o->off[k],
                   o->xnm1 + o->off[k], &o->alpha[k], &o->beta[k]);
}

int fsi_outlets_pressures(fsi_problem *P) {
  fsi_outlets *o = &P->zd;
  if (!o->n) return UTIL_OK;
  UTIL_CHECK(fsi_outlets_flow(P, la_vec_data(P->own[FSI_U]), o->Q));
  for (int k = 0; k < o->n; k++) o->P[k] = o->alpha[k] * o->Q[k] + o->beta[k]; /* (Z2) */
  return UTIL_OK;
}

int fsi_outlets_apply(fsi_problem *P, la_vec X, la_vec Y) {
  const fsi_outlets *o = &P->zd;
  if (!o->n) return UTIL_OK;
  double w[FSI_OUTLETS_MAX];
  UTIL_CHECK(fsi_outlets_flow(P, fsi_state_field(P, X, FSI_U), w));
  double *y = fsi_state_field(P, Y, FSI_U);
  for (int k = 0; k < o->n; k++) {
    const double *v = la_vec_data(o->v[k]);
    for (int i = 0; i < P->field[FSI_U].nowned; i++) y[i] += o->alpha[k] * w[k] * v[i];
  }
  return UTIL_OK;
}

int fsi_outlets_initial(const fsi_problem *P, fsi_state *S) {
  const fsi_outlets *o = &P->zd;
  if (!o->n) return UTIL_OK;
  double Q[FSI_OUTLETS_MAX];
  UTIL_CHECK(fsi_outlets_flow(P, fsi_state_field(P, S->X, FSI_U), Q));
  for (int k = 0; k < o->n; k++)
    fsi_zerod_initial(o->kind[k], &o->b[k]->zerod, outlets_drive(o, k, 0.0), Q[k], S->zd[0] + o->off[k]);
  memcpy(S->zd[1], S->zd[0], sizeof(double) * (size_t)o->nstate);
  return UTIL_OK;
}

/* After the step converged (P->bdf, P->time of that step): x^{n+1} from the flow of S->X, history shifted. */
int fsi_outlets_advance(const fsi_problem *P, fsi_state *S) {
  const fsi_outlets *o = &P->zd;
  if (!o->n) return UTIL_OK;
  double Q[FSI_OUTLETS_MAX], x[FSI_OUTLETS_MAX * FSI_ZEROD_MAX_STATE];
  UTIL_CHECK(fsi_outlets_flow(P, fsi_state_field(P, S->X, FSI_U), Q));
  for (int k = 0; k < o->n; k++)
    fsi_zerod_advance(o->kind[k], &o->b[k]->zerod, &P->bdf, outlets_drive(o, k, P->time), S->zd[0] + o->off[k],
                      S->zd[1] + o->off[k], Q[k], x + o->off[k]);
  timeint_shift((size_t)o->nstate, x, S->zd[0], S->zd[1]);
  return UTIL_OK;
}

int fsi_outlets_energy(const fsi_problem *P, const fsi_state *S, double e[3]) {
  const fsi_outlets *o = &P->zd;
  e[0] = e[1] = e[2] = 0;
  if (!o->n) return UTIL_OK;
  double Q[FSI_OUTLETS_MAX];
  UTIL_CHECK(fsi_outlets_flow(P, la_vec_data(S->h[FSI_H_U][0]), Q));
  for (int k = 0; k < o->n; k++) {
    double w = outlets_drive(o, k, S->time);
    e[0] += fsi_zerod_stored(o->kind[k], &o->b[k]->zerod, w, S->zd[0] + o->off[k]);
    e[1] += fsi_zerod_dissipation(o->kind[k], &o->b[k]->zerod, w, S->zd[0] + o->off[k], Q[k]);
    e[2] += fsi_zerod_pressure(o->kind[k], &o->b[k]->zerod, w, S->zd[0] + o->off[k], Q[k]) * Q[k];
  }
  return UTIL_OK;
}

/* ---- steps.csv columns: P0d_<name> and the states <STATE>_<name> per outlet ---------------------------- */
int fsi_outlets_ncols(const fsi_problem *P) { return P->zd.n + P->zd.nstate; }

int fsi_outlets_header(const fsi_problem *P, char *buf, size_t size) {
  const fsi_outlets *o = &P->zd;
  size_t len = strlen(buf);
  for (int k = 0; k < o->n; k++)
    for (int j = -1; j < o->kind[k]->nstate; j++) {
      int w = j < 0 ? snprintf(buf + len, size - len, ",P0d_%s", o->b[k]->name)
                    : snprintf(buf + len, size - len, ",%s_%s", o->kind[k]->state[j], o->b[k]->name);
      if (w < 0 || (size_t)w >= size - len)
        return UTIL_ERROR(UTIL_ERR_INPUT, "steps.csv header: %d 0D outlets do not fit in %zu characters", o->n, size);
      len += (size_t)w;
    }
  return UTIL_OK;
}

int fsi_outlets_row(const fsi_problem *P, const fsi_state *S, double *vals) {
  const fsi_outlets *o = &P->zd;
  if (!o->n) return UTIL_OK;
  double Q[FSI_OUTLETS_MAX];
  UTIL_CHECK(fsi_outlets_flow(P, la_vec_data(S->h[FSI_H_U][0]), Q));
  for (int k = 0, c = 0; k < o->n; k++) {
    const double *x = S->zd[0] + o->off[k];
    vals[c++] = fsi_zerod_pressure(o->kind[k], &o->b[k]->zerod, outlets_drive(o, k, S->time), x, Q[k]);
    for (int j = 0; j < o->kind[k]->nstate; j++) vals[c++] = x[j];
  }
  return UTIL_OK;
}
