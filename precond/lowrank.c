/* lowrank: the rank-k term of FaCSI's u-u block and the Woodbury correction of the fluid solve (lowrank.h). */
#include "lowrank.h"

#include <math.h>
#include <string.h>

#include "facsi.h"
#include "util/util.h"

int facsi_lowrank_create(facsi_lowrank *lr, int k, const la_map maps[FACSI_LOWRANK_NF]) {
  memset(lr, 0, sizeof *lr);
  if (k < 0 || k > FACSI_LOWRANK_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi: %d low-rank terms (0D outlets); allowed: at most %d", k, FACSI_LOWRANK_MAX);
  lr->k = k;
  for (int j = 0; j < k; j++)
    for (int f = 0; f < FACSI_LOWRANK_NF; f++) UTIL_CHECK(la_vec_create(maps[f], &lr->z[j][f]));
  return UTIL_OK;
}

void facsi_lowrank_free(facsi_lowrank *lr) {
  for (int j = 0; j < lr->k; j++)
    for (int f = 0; f < FACSI_LOWRANK_NF; f++)
      if (lr->z[j][f]) la_vec_destroy(&lr->z[j][f]);
  memset(lr, 0, sizeof *lr);
}

int facsi_lowrank_dots(int k, const la_vec *v, la_vec x, double *d) {
  const double *xd = la_vec_data(x);
  int n = la_vec_local_size(x);
  for (int j = 0; j < k; j++) {
    const double *vd = la_vec_data(v[j]);
    double s = 0;
    for (int i = 0; i < n; i++) s += vd[i] * xd[i];
    d[j] = s;
  }
  if (k) UTIL_CHECK(util_allreduce_sum_double(d, k));
  return UTIL_OK;
}

int facsi_lowrank_add(int k, const la_vec *v, const double *alpha, la_vec x, la_vec y) {
  double d[FACSI_LOWRANK_MAX];
  UTIL_CHECK(facsi_lowrank_dots(k, v, x, d));
  for (int j = 0; j < k; j++) UTIL_CHECK(la_vec_axpby(y, alpha[j] * d[j], v[j], 1.0));
  return UTIL_OK;
}

int facsi_lowrank_setup(facsi_lowrank *lr, const la_vec *v, facsi_lowrank_solve_fn solve, void *ctx, la_vec *x) {
  lr->ready = 0;
  for (int j = 0; j < lr->k; j++) {
    UTIL_CHECK(la_vec_copy(x[0], v[j]));
    for (int f = 1; f < FACSI_LOWRANK_NF; f++) UTIL_CHECK(la_vec_set(x[f], 0.0));
    UTIL_CHECK(solve(ctx, x, lr->z[j]));
  }
  for (int j = 0; j < lr->k; j++) {
    double d[FACSI_LOWRANK_MAX];
    UTIL_CHECK(facsi_lowrank_dots(lr->k, v, lr->z[j][0], d));
    for (int i = 0; i < lr->k; i++) lr->W[i * lr->k + j] = d[i];
  }
  lr->ready = 1;
  return UTIL_OK;
}

int facsi_lowrank_correct(const facsi_lowrank *lr, const la_vec *v, const double *alpha, la_vec *y) {
  if (!lr->ready || !lr->k) return UTIL_OK;
  double w[FACSI_LOWRANK_MAX], c[FACSI_LOWRANK_MAX];
  UTIL_CHECK(facsi_lowrank_dots(lr->k, v, y[0], w));
  UTIL_CHECK(facsi_woodbury_coeffs(lr->k, alpha, lr->W, w, c));
  for (int j = 0; j < lr->k; j++)
    for (int f = 0; f < FACSI_LOWRANK_NF; f++) UTIL_CHECK(la_vec_axpby(y[f], -c[j], lr->z[j][f], 1.0));
  return UTIL_OK;
}

/* (I + diag(alpha) W) c = diag(alpha) w by Gaussian elimination with partial pivoting. */
int facsi_woodbury_coeffs(int k, const double *alpha, const double *W, const double *w, double *c) {
  if (k < 0 || k > FACSI_LOWRANK_MAX) return UTIL_ERROR(UTIL_ERR_INPUT, "woodbury: k = %d outside 0..%d", k, FACSI_LOWRANK_MAX);
  double a[FACSI_LOWRANK_MAX][FACSI_LOWRANK_MAX + 1];
  for (int i = 0; i < k; i++) {
    for (int j = 0; j < k; j++) a[i][j] = (i == j) + alpha[i] * W[i * k + j];
    a[i][k] = alpha[i] * w[i];
  }
  for (int p = 0; p < k; p++) {
    int piv = p;
    for (int i = p + 1; i < k; i++)
      if (fabs(a[i][p]) > fabs(a[piv][p])) piv = i;
    if (!(fabs(a[piv][p]) > 0))
      return UTIL_ERROR(UTIL_ERR_SOLVER, "woodbury: singular %d x %d system (column %d)", k, k, p);
    for (int j = 0; j <= k; j++) {
      double t = a[p][j];
      a[p][j] = a[piv][j], a[piv][j] = t;
    }
    for (int i = p + 1; i < k; i++) {
      double m = a[i][p] / a[p][p];
      for (int j = p; j <= k; j++) a[i][j] -= m * a[p][j];
    }
  }
  for (int i = k - 1; i >= 0; i--) {
    double s = a[i][k];
    for (int j = i + 1; j < k; j++) s -= a[i][j] * c[j];
    c[i] = s / a[i][i];
  }
  return UTIL_OK;
}
