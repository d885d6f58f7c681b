/* fsi state: the monolithic X and the BDF history as distributed owned vectors (fsi.h;
 * docs/architecture.md "State"). The time-discrete relations are those of fsi/timeint.h:
 *   v_s^{n+1} = (a0 d_s^{n+1} + a1 d_s^n + a2 d_s^{n-1}) / dt   (timeint_velocity)
 * and every history level shifts by one after a converged step. */
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "util/util.h"

/* Field (of P->field) on whose owned map history field k lives. */
static int hist_field(int k) {
  static const int f[FSI_NHIST] = {FSI_U, FSI_DF, FSI_DS, FSI_DS};
  return f[k];
}

int fsi_state_create(const fsi_problem *P, fsi_state *S) {
  memset(S, 0, sizeof *S);
  UTIL_CHECK(la_vec_create(P->mono.map, &S->X));
  UTIL_CHECK(la_vec_create(P->mono.map, &S->X_prev));
  for (int k = 0; k < FSI_NHIST; k++)
    for (int l = 0; l < 2; l++) UTIL_CHECK(la_vec_create(P->field[hist_field(k)].owned, &S->h[k][l]));
  for (int l = 0; l < 2; l++) UTIL_CALLOC(S->zd[l], P->zd.nstate + 1);
  S->nzd = P->zd.nstate;
  UTIL_CHECK(fsi_outlets_initial(P, S)); /* the 0D states at t = 0 (fsi/outlets.h) */
  return UTIL_OK;
}

void fsi_state_free(fsi_state *S) {
  if (S->X) la_vec_destroy(&S->X);
  if (S->X_prev) la_vec_destroy(&S->X_prev);
  for (int k = 0; k < FSI_NHIST; k++)
    for (int l = 0; l < 2; l++)
      if (S->h[k][l]) la_vec_destroy(&S->h[k][l]);
  free(S->zd[0]), free(S->zd[1]);
  memset(S, 0, sizeof *S);
}

int fsi_state_copy(fsi_state *dst, const fsi_state *src) {
  if (dst->nzd != src->nzd)
    return UTIL_ERROR(UTIL_ERR_INTERNAL, "state copy: %d and %d 0D states", dst->nzd, src->nzd);
  for (int l = 0; l < 2; l++) memcpy(dst->zd[l], src->zd[l], sizeof(double) * (size_t)src->nzd);
  UTIL_CHECK(la_vec_copy(dst->X, src->X));
  UTIL_CHECK(la_vec_copy(dst->X_prev, src->X_prev));
  for (int k = 0; k < FSI_NHIST; k++)
    for (int l = 0; l < 2; l++) UTIL_CHECK(la_vec_copy(dst->h[k][l], src->h[k][l]));
  dst->step = src->step;
  dst->time = src->time;
  return UTIL_OK;
}

double *fsi_state_field(const fsi_problem *P, la_vec X, int f) { return la_vec_data(X) + P->mono.offset[f]; }

/* y^{n-1} <- y^n, y^n <- y_new for one history field. */
static void shift(const fsi_problem *P, fsi_state *S, int k, const double *y_new) {
  size_t n = (size_t)P->field[hist_field(k)].nowned;
  timeint_shift(n, y_new, la_vec_data(S->h[k][0]), la_vec_data(S->h[k][1]));
}

int fsi_state_advance(const fsi_problem *P, fsi_state *S) {
  size_t ns = (size_t)P->field[FSI_DS].nowned;
  double *v = util_malloc(ns + 1, sizeof *v);
  if (!v) return UTIL_ERROR(UTIL_ERR_MEMORY, "state: no memory for the wall velocity (%zu values)", ns);
  const double *d = fsi_state_field(P, S->X, FSI_DS);
  timeint_velocity(&P->bdf, ns, d, la_vec_data(S->h[FSI_H_DS][0]), la_vec_data(S->h[FSI_H_DS][1]), v);
  shift(P, S, FSI_H_VS, v);
  free(v);
  shift(P, S, FSI_H_DS, d);
  shift(P, S, FSI_H_U, fsi_state_field(P, S->X, FSI_U));
  shift(P, S, FSI_H_DF, fsi_state_field(P, S->X, FSI_DF));
  UTIL_CHECK(fsi_outlets_advance(P, S));
  S->step++;
  S->time = P->time;
  return UTIL_OK;
}
