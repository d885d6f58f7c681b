/* geometry: harmonic and Jacobian-stiffened elastic extension kernels (geometry.h). */
#include "geometry.h"

#include <math.h>
#include <string.h>

#include "util/util.h"
#include "wall.h"

int geometry_params_init(int kind, double E, double nu, double chi, double v0, geometry_params *p) {
  memset(p, 0, sizeof *p);
  if (kind == GEOMETRY_HARMONIC) {
    p->kind = kind;
    return UTIL_OK;
  }
  if (kind != GEOMETRY_ELASTIC)
    return UTIL_ERROR(UTIL_ERR_INPUT, "geometry extension kind %d unknown (0 = harmonic, 1 = elastic)", kind);
  wall_material w;
  UTIL_CHECK(wall_material_init(E, nu, 0.0, &w));
  if (!(chi >= 0.0) || !isfinite(chi))
    return UTIL_ERROR(UTIL_ERR_INPUT, "geometry stiffening power chi = %g must be >= 0", chi);
  if (!(v0 > 0.0) || !isfinite(v0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "geometry reference volume v0 = %g must be positive", v0);
  p->kind = kind;
  p->E = E;
  p->nu = nu;
  p->chi = chi;
  p->v0 = v0;
  p->mu = w.mu;
  p->lambda = w.lambda;
  return UTIL_OK;
}

int geometry_quadrature(fe_quad *q) {
  UTIL_CHECK(fe_quad_tet(GEOMETRY_QUAD_DEGREE, q));
  return UTIL_OK;
}

void geometry_harmonic_matrix(const fe_tet_p2_table *t, double G[GEOMETRY_NDOF][GEOMETRY_NDOF]) {
  double L[10][10] = {{0}};
  for (int q = 0; q < t->npts; q++) {
    const double(*g)[3] = t->dphi2[q];
    for (int a = 0; a < 10; a++)
      for (int b = 0; b < 10; b++)
        L[a][b] += t->wdx[q] * (g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2]);
  }
  memset(G, 0, sizeof(double) * GEOMETRY_NDOF * GEOMETRY_NDOF);
  for (int a = 0; a < 10; a++)
    for (int b = 0; b < 10; b++)
      for (int i = 0; i < 3; i++) G[3 * a + i][3 * b + i] = L[a][b];
}

double geometry_stiffening(const geometry_params *p, double ve) {
  return p->chi == 0.0 ? 1.0 : pow(p->v0 / ve, p->chi);
}

void geometry_elastic_matrix(const fe_tet_p2_table *t, const geometry_params *p,
                             double G[GEOMETRY_NDOF][GEOMETRY_NDOF]) {
  const wall_material w = {.E = p->E, .nu = p->nu, .rho = 0.0, .mu = p->mu, .lambda = p->lambda};
  const double s = geometry_stiffening(p, t->volume);
  wall_stiffness(t, &w, G);
  for (int r = 0; r < GEOMETRY_NDOF; r++)
    for (int c = 0; c < GEOMETRY_NDOF; c++) G[r][c] *= s;
}

void geometry_matrix(const fe_tet_p2_table *t, const geometry_params *p, double G[GEOMETRY_NDOF][GEOMETRY_NDOF]) {
  if (p->kind == GEOMETRY_ELASTIC)
    geometry_elastic_matrix(t, p, G);
  else
    geometry_harmonic_matrix(t, G);
}

void geometry_residual(const fe_tet_p2_table *t, const geometry_params *p, const double df[GEOMETRY_NDOF],
                       double R[GEOMETRY_NDOF]) {
  double G[GEOMETRY_NDOF][GEOMETRY_NDOF];
  geometry_matrix(t, p, G);
  for (int r = 0; r < GEOMETRY_NDOF; r++) {
    double s = 0.0;
    for (int c = 0; c < GEOMETRY_NDOF; c++) s += G[r][c] * df[c];
    R[r] = s;
  }
}
