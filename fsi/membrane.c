/* membrane: thin membrane element kernels on interface triangles (membrane.h, paper eqs. 11-13). */
#include "membrane.h"

#include <math.h>
#include <string.h>

#include "util/util.h"

int membrane_material_init(double E, double nu, double rho, double h, int model, membrane_material *m) {
  if (!(h >= 0.0) || !isfinite(h))
    return UTIL_ERROR(UTIL_ERR_INPUT, "membrane thickness h = %g must be >= 0", h);
  if (!(E > 0.0 || (h == 0.0 && E == 0.0)) || !isfinite(E))
    return UTIL_ERROR(UTIL_ERR_INPUT, "membrane Young's modulus E = %g must be positive", E);
  if (!(nu > -1.0 && nu < 1.0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "membrane Poisson ratio nu = %g must lie in (-1, 1)", nu);
  if (!(rho >= 0.0) || !isfinite(rho))
    return UTIL_ERROR(UTIL_ERR_INPUT, "membrane density rho = %g must be >= 0", rho);
  if (model != MEMBRANE_PAPER && model != MEMBRANE_INPLANE)
    return UTIL_ERROR(UTIL_ERR_INPUT, "membrane model %d unknown (0 = paper, 1 = in-plane)", model);
  m->E = E;
  m->nu = nu;
  m->rho = rho;
  m->h = h;
  m->model = model;
  m->mu = E / (2.0 * (1.0 + nu));     /* 2 mu_m = E/(1+nu): the plane-stress shear term (not 1+nu^2) */
  m->lambda = E * nu / (1.0 - nu * nu); /* plane-stress lambda, eq. 13 */
  return UTIL_OK;
}

int membrane_quadrature(fe_quad *q) {
  UTIL_CHECK(fe_quad_tri(MEMBRANE_QUAD_DEGREE, q));
  return UTIL_OK;
}

/* Projection used on the displacement component side: I (paper) or I − n⊗n (in-plane model). */
static void component_projector(const membrane_material *m, const double n[3], double P[3][3]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      P[i][j] = (i == j ? 1.0 : 0.0) - (m->model == MEMBRANE_INPLANE ? n[i] * n[j] : 0.0);
}

/* The per-triangle kernels below: every quadrature point of the triangle rule gets the material m. */
static void uniform_points(const fe_tri_p2_table *t, const membrane_material *m, const membrane_material *mq[FE_QUAD_MAX]) {
  for (int q = 0; q < t->npts; q++) mq[q] = m;
}

/* K[3a+i][3b+j] = h ∫ mu (P_ij ga.gb + ga_j gb_i) + lambda ga_i gb_j  (g = surface gradients; eq. 24's
 * a^m, h, mu, lambda and P those of point q's material). */
void membrane_stiffness_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                            double K[MEMBRANE_NDOF][MEMBRANE_NDOF]) {
  double P[3][3];
  memset(K, 0, sizeof(double) * MEMBRANE_NDOF * MEMBRANE_NDOF);
  for (int q = 0; q < t->npts; q++) {
    const membrane_material *m = mq[q];
    if (m->h == 0.0) continue;
    component_projector(m, t->geom.n, P);
    const double mu = m->h * m->mu, lam = m->h * m->lambda;
    const double w = t->wda[q];
    const double(*g)[3] = t->dphi2[q];
    for (int a = 0; a < 6; a++)
      for (int b = a; b < 6; b++) {
        const double gg = mu * w * (g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2]);
        for (int i = 0; i < 3; i++)
          for (int j = 0; j < 3; j++)
            K[3 * a + i][3 * b + j] += gg * P[i][j] + w * (mu * g[a][j] * g[b][i] + lam * g[a][i] * g[b][j]);
      }
  }
  for (int a = 0; a < 6; a++)
    for (int b = a + 1; b < 6; b++)
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) K[3 * b + j][3 * a + i] = K[3 * a + i][3 * b + j];
}

void membrane_stiffness(const fe_tri_p2_table *t, const membrane_material *m,
                        double K[MEMBRANE_NDOF][MEMBRANE_NDOF]) {
  const membrane_material *mq[FE_QUAD_MAX];
  uniform_points(t, m, mq);
  membrane_stiffness_pts(t, mq, K);
}

/* M = ∫ ρ_m h φa φb I, ρ_m h of point q's material (eq. 24's m^m). */
void membrane_mass_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                       double M[MEMBRANE_NDOF][MEMBRANE_NDOF]) {
  double s[6][6] = {{0}};
  memset(M, 0, sizeof(double) * MEMBRANE_NDOF * MEMBRANE_NDOF);
  for (int q = 0; q < t->npts; q++) {
    const double c = mq[q]->rho * mq[q]->h;
    if (c == 0.0) continue;
    for (int a = 0; a < 6; a++)
      for (int b = 0; b < 6; b++) s[a][b] += c * t->wda[q] * t->phi2[q][a] * t->phi2[q][b];
  }
  for (int a = 0; a < 6; a++)
    for (int b = 0; b < 6; b++)
      for (int i = 0; i < 3; i++) M[3 * a + i][3 * b + i] = s[a][b];
}

void membrane_mass(const fe_tri_p2_table *t, const membrane_material *m, double M[MEMBRANE_NDOF][MEMBRANE_NDOF]) {
  const membrane_material *mq[FE_QUAD_MAX];
  uniform_points(t, m, mq);
  membrane_mass_pts(t, mq, M);
}

void membrane_jacobian_pts(const fe_tri_p2_table *t, const membrane_material *const *mq, double c_a,
                           double A[MEMBRANE_NDOF][MEMBRANE_NDOF]) {
  double M[MEMBRANE_NDOF][MEMBRANE_NDOF];
  membrane_stiffness_pts(t, mq, A);
  membrane_mass_pts(t, mq, M);
  for (int r = 0; r < MEMBRANE_NDOF; r++)
    for (int c = 0; c < MEMBRANE_NDOF; c++) A[r][c] += c_a * M[r][c];
}

void membrane_jacobian(const fe_tri_p2_table *t, const membrane_material *m, double c_a,
                       double A[MEMBRANE_NDOF][MEMBRANE_NDOF]) {
  const membrane_material *mq[FE_QUAD_MAX];
  uniform_points(t, m, mq);
  membrane_jacobian_pts(t, mq, c_a, A);
}

/* Surface displacement gradient G = P (sum_a eta_a ⊗ g_a): the paper's ∇η(I − n⊗n) (P = I) or
 * P∇ηP (in-plane model); g_a are tangent, so the right projection is already applied. */
static void surface_grad(const double P[3][3], const double (*g)[3], const double eta[MEMBRANE_NDOF],
                         double G[3][3]) {
  double H[3][3] = {{0}};
  for (int a = 0; a < 6; a++)
    for (int i = 0; i < 3; i++)
      for (int l = 0; l < 3; l++) H[i][l] += eta[3 * a + i] * g[a][l];
  for (int i = 0; i < 3; i++)
    for (int l = 0; l < 3; l++) G[i][l] = P[i][0] * H[0][l] + P[i][1] * H[1][l] + P[i][2] * H[2][l];
}

/* Π = 2 mu_m ε + lambda_m tr(ε) P with ε = sym G (P = I for the paper's law, eq. 13 with 1+nu). */
static void membrane_law(const membrane_material *m, const double P[3][3], const double G[3][3],
                         double Pi[3][3]) {
  const double tr = G[0][0] + G[1][1] + G[2][2];
  for (int i = 0; i < 3; i++)
    for (int l = 0; l < 3; l++) Pi[i][l] = m->mu * (G[i][l] + G[l][i]) + m->lambda * tr * P[i][l];
}

/* R = ∫ ρ_m h (c_a η + a_hist)·ζ + h Π_γ(η):∇_γζ with point q's material (eqs. 11-13). */
void membrane_residual_pts(const fe_tri_p2_table *t, const membrane_material *const *mq, double c_a,
                           const double eta[MEMBRANE_NDOF], const double a_hist[MEMBRANE_NDOF],
                           double R[MEMBRANE_NDOF]) {
  double P[3][3];
  memset(R, 0, sizeof(double) * MEMBRANE_NDOF);
  for (int q = 0; q < t->npts; q++) {
    const membrane_material *m = mq[q];
    if (m->h == 0.0) continue;
    component_projector(m, t->geom.n, P);
    const double w = t->wda[q];
    const double(*g)[3] = t->dphi2[q];
    const double *phi = t->phi2[q];
    double G[3][3], Pi[3][3], acc[3] = {0, 0, 0};
    surface_grad((const double(*)[3])P, g, eta, G);
    membrane_law(m, (const double(*)[3])P, (const double(*)[3])G, Pi);
    for (int a = 0; a < 6; a++)
      for (int i = 0; i < 3; i++)
        acc[i] += phi[a] * (c_a * eta[3 * a + i] + (a_hist ? a_hist[3 * a + i] : 0.0));
    for (int a = 0; a < 6; a++)
      for (int i = 0; i < 3; i++) {
        /* Π : ∇_γ(φ_a e_i) = (P Π g_a)_i; P Π = Π here since Π's rows are already projected or P = I */
        const double pg = Pi[i][0] * g[a][0] + Pi[i][1] * g[a][1] + Pi[i][2] * g[a][2];
        R[3 * a + i] += w * m->h * (m->rho * acc[i] * phi[a] + pg);
      }
  }
}

void membrane_residual(const fe_tri_p2_table *t, const membrane_material *m, double c_a,
                       const double eta[MEMBRANE_NDOF], const double a_hist[MEMBRANE_NDOF],
                       double R[MEMBRANE_NDOF]) {
  const membrane_material *mq[FE_QUAD_MAX];
  uniform_points(t, m, mq);
  membrane_residual_pts(t, mq, c_a, eta, a_hist, R);
}

void membrane_stress_at(const fe_tri_geom *g, const membrane_material *m, const double s[2],
                        const double eta[MEMBRANE_NDOF], double Pi[3][3]) {
  double P[3][3], phi[6], ref[6][2], grad[6][3], G[3][3];
  component_projector(m, g->n, P);
  fe_tri_p2_basis(s, phi, ref);
  for (int a = 0; a < 6; a++) fe_tri_surface_grad(g, ref[a], grad[a]);
  surface_grad((const double(*)[3])P, (const double(*)[3])grad, eta, G);
  membrane_law(m, (const double(*)[3])P, (const double(*)[3])G, Pi);
}

/* (h/2) ∫ Π_γ(η):ε_γ(η) and (ρ_m h/2) ∫ |v|² (eq. 25) with point q's material. */
double membrane_elastic_energy_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                                   const double eta[MEMBRANE_NDOF]) {
  double P[3][3], e = 0.0;
  for (int q = 0; q < t->npts; q++) {
    const membrane_material *m = mq[q];
    if (m->h == 0.0) continue;
    component_projector(m, t->geom.n, P);
    double G[3][3], Pi[3][3], s = 0.0;
    surface_grad((const double(*)[3])P, t->dphi2[q], eta, G);
    membrane_law(m, (const double(*)[3])P, (const double(*)[3])G, Pi);
    for (int i = 0; i < 3; i++)
      for (int l = 0; l < 3; l++) s += Pi[i][l] * 0.5 * (G[i][l] + G[l][i]);
    e += 0.5 * m->h * t->wda[q] * s;
  }
  return e;
}

double membrane_elastic_energy(const fe_tri_p2_table *t, const membrane_material *m,
                               const double eta[MEMBRANE_NDOF]) {
  const membrane_material *mq[FE_QUAD_MAX];
  uniform_points(t, m, mq);
  return membrane_elastic_energy_pts(t, mq, eta);
}

double membrane_kinetic_energy_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                                   const double v[MEMBRANE_NDOF]) {
  double e = 0.0;
  for (int q = 0; q < t->npts; q++) {
    double vq[3] = {0, 0, 0};
    for (int a = 0; a < 6; a++)
      for (int i = 0; i < 3; i++) vq[i] += t->phi2[q][a] * v[3 * a + i];
    e += 0.5 * mq[q]->rho * mq[q]->h * t->wda[q] * (vq[0] * vq[0] + vq[1] * vq[1] + vq[2] * vq[2]);
  }
  return e;
}

double membrane_kinetic_energy(const fe_tri_p2_table *t, const membrane_material *m,
                               const double v[MEMBRANE_NDOF]) {
  const membrane_material *mq[FE_QUAD_MAX];
  uniform_points(t, m, mq);
  return membrane_kinetic_energy_pts(t, mq, v);
}
