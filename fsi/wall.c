/* wall: P2 linear elasticity element kernels (wall.h, docs/formulation-structure.md). */
#include "wall.h"

#include <math.h>
#include <string.h>

#include "util/util.h"

int wall_material_init(double E, double nu, double rho, wall_material *m) {
  if (!(E > 0.0) || !isfinite(E))
    return UTIL_ERROR(UTIL_ERR_INPUT, "wall Young's modulus E = %g must be positive", E);
  if (!(nu > -1.0 && nu < 0.5))
    return UTIL_ERROR(UTIL_ERR_INPUT, "wall Poisson ratio nu = %g must lie in (-1, 0.5)", nu);
  if (!(rho >= 0.0) || !isfinite(rho))
    return UTIL_ERROR(UTIL_ERR_INPUT, "wall density rho = %g must be >= 0", rho);
  m->E = E;
  m->nu = nu;
  m->rho = rho;
  m->mu = E / (2.0 * (1.0 + nu));                      /* eq. 8 */
  m->lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)); /* eq. 8 */
  return UTIL_OK;
}

int wall_quadrature(fe_quad *q) {
  UTIL_CHECK(fe_quad_tet(WALL_QUAD_DEGREE, q));
  return UTIL_OK;
}

/* K[3a+i][3b+j] = ∫ mu dij ga.gb + mu ga_j gb_i + lambda ga_i gb_j  (a^s(phi_b e_j, phi_a e_i)). */
void wall_stiffness(const fe_tet_p2_table *t, const wall_material *m, double K[WALL_NDOF][WALL_NDOF]) {
  const double mu = m->mu, lam = m->lambda;
  memset(K, 0, sizeof(double) * WALL_NDOF * WALL_NDOF);
  for (int q = 0; q < t->npts; q++) {
    const double w = t->wdx[q];
    const double(*g)[3] = t->dphi2[q];
    for (int a = 0; a < 10; a++) {
      for (int b = a; b < 10; b++) {
        const double gg = mu * w * (g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2]);
        for (int i = 0; i < 3; i++)
          for (int j = 0; j < 3; j++)
            K[3 * a + i][3 * b + j] += w * (mu * g[a][j] * g[b][i] + lam * g[a][i] * g[b][j]) +
                                       (i == j ? gg : 0.0);
      }
    }
  }
  for (int a = 0; a < 10; a++) /* symmetric: copy the upper node blocks down */
    for (int b = a + 1; b < 10; b++)
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) K[3 * b + j][3 * a + i] = K[3 * a + i][3 * b + j];
}

void wall_mass(const fe_tet_p2_table *t, double rho, double M[WALL_NDOF][WALL_NDOF]) {
  double m[10][10] = {{0}};
  for (int q = 0; q < t->npts; q++)
    for (int a = 0; a < 10; a++)
      for (int b = 0; b < 10; b++) m[a][b] += rho * t->wdx[q] * t->phi2[q][a] * t->phi2[q][b];
  memset(M, 0, sizeof(double) * WALL_NDOF * WALL_NDOF);
  for (int a = 0; a < 10; a++)
    for (int b = 0; b < 10; b++)
      for (int i = 0; i < 3; i++) M[3 * a + i][3 * b + i] = m[a][b];
}

void wall_jacobian(const fe_tet_p2_table *t, const wall_material *m, double c_a,
                   double A[WALL_NDOF][WALL_NDOF]) {
  double M[WALL_NDOF][WALL_NDOF];
  wall_stiffness(t, m, A);
  wall_mass(t, m->rho, M);
  for (int r = 0; r < WALL_NDOF; r++)
    for (int c = 0; c < WALL_NDOF; c++) A[r][c] += c_a * M[r][c];
}

/* Gradient G[i][l] = ∂_l d_i of the nodal field d at quadrature point q. */
static void field_grad(const double (*g)[3], const double d[WALL_NDOF], double G[3][3]) {
  memset(G, 0, sizeof(double) * 9);
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++)
      for (int l = 0; l < 3; l++) G[i][l] += d[3 * a + i] * g[a][l];
}

/* Σ(d) = 2 mu ε + lambda tr(ε) I from the displacement gradient G (eq. 8). */
static void stress(const wall_material *m, const double G[3][3], double S[3][3]) {
  const double tr = G[0][0] + G[1][1] + G[2][2];
  for (int i = 0; i < 3; i++)
    for (int l = 0; l < 3; l++) S[i][l] = m->mu * (G[i][l] + G[l][i]) + (i == l ? m->lambda * tr : 0.0);
}

void wall_residual(const fe_tet_p2_table *t, const wall_material *m, double c_a, const double d[WALL_NDOF],
                   const double a_hist[WALL_NDOF], double R[WALL_NDOF]) {
  memset(R, 0, sizeof(double) * WALL_NDOF);
  for (int q = 0; q < t->npts; q++) {
    const double w = t->wdx[q];
    const double(*g)[3] = t->dphi2[q];
    const double *phi = t->phi2[q];
    double G[3][3], S[3][3], acc[3] = {0, 0, 0};
    field_grad(g, d, G);
    stress(m, G, S);
    for (int a = 0; a < 10; a++)
      for (int i = 0; i < 3; i++)
        acc[i] += phi[a] * (c_a * d[3 * a + i] + (a_hist ? a_hist[3 * a + i] : 0.0));
    for (int a = 0; a < 10; a++)
      for (int i = 0; i < 3; i++)
        R[3 * a + i] += w * (m->rho * acc[i] * phi[a] + S[i][0] * g[a][0] + S[i][1] * g[a][1] +
                             S[i][2] * g[a][2]);
  }
}

double wall_elastic_energy(const fe_tet_p2_table *t, const wall_material *m, const double d[WALL_NDOF]) {
  double e = 0.0;
  for (int q = 0; q < t->npts; q++) {
    double G[3][3], S[3][3], s = 0.0;
    field_grad(t->dphi2[q], d, G);
    stress(m, G, S);
    for (int i = 0; i < 3; i++)
      for (int l = 0; l < 3; l++) s += S[i][l] * 0.5 * (G[i][l] + G[l][i]);
    e += 0.5 * t->wdx[q] * s;
  }
  return e;
}

double wall_kinetic_energy(const fe_tet_p2_table *t, double rho, const double v[WALL_NDOF]) {
  double e = 0.0;
  for (int q = 0; q < t->npts; q++) {
    double vq[3] = {0, 0, 0};
    for (int a = 0; a < 10; a++)
      for (int i = 0; i < 3; i++) vq[i] += t->phi2[q][a] * v[3 * a + i];
    e += 0.5 * rho * t->wdx[q] * (vq[0] * vq[0] + vq[1] * vq[1] + vq[2] * vq[2]);
  }
  return e;
}

void wall_strain_at(const fe_tet_geom *g, const double xi[3], const double d[WALL_NDOF], double eps[3][3]) {
  double phi[10], ref[10][3], grad[10][3], G[3][3];
  fe_tet_p2_basis(xi, phi, ref);
  for (int a = 0; a < 10; a++) fe_tet_grad(g, ref[a], grad[a]);
  field_grad((const double(*)[3])grad, d, G);
  for (int i = 0; i < 3; i++)
    for (int l = 0; l < 3; l++) eps[i][l] = 0.5 * (G[i][l] + G[l][i]);
}

void wall_stress_at(const fe_tet_geom *g, const wall_material *m, const double xi[3], const double d[WALL_NDOF],
                    double sigma[3][3]) {
  double eps[3][3];
  wall_strain_at(g, xi, d, eps); /* Σ depends on sym ∇d only */
  stress(m, (const double(*)[3])eps, sigma);
}

/* Eigenvalues of a symmetric 3x3 matrix, closed form (O. K. Smith, CACM 4(4), 1961):
 * A = p B + q I with q = tr A / 3, p = sqrt(tr((A − qI)²)/6), eigenvalues q + 2p cos(φ + 2πk/3),
 * φ = acos(det B / 2) / 3. Returned descending. */
void wall_principal_strains(const double eps[3][3], double e[3], double *max_shear) {
  const double pi = 3.14159265358979323846;
  const double p1 = eps[0][1] * eps[0][1] + eps[0][2] * eps[0][2] + eps[1][2] * eps[1][2];
  const double q = (eps[0][0] + eps[1][1] + eps[2][2]) / 3.0;
  const double d0 = eps[0][0] - q, d1 = eps[1][1] - q, d2 = eps[2][2] - q;
  const double p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
  if (p2 <= 1e-300) { /* multiple of the identity */
    e[0] = e[1] = e[2] = q;
  } else {
    const double p = sqrt(p2 / 6.0);
    double B[3][3];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) B[i][j] = (eps[i][j] - (i == j ? q : 0.0)) / p;
    double r = 0.5 * fe_mat3_det((const double(*)[3])B);
    r = r < -1.0 ? -1.0 : (r > 1.0 ? 1.0 : r);
    const double phi = acos(r) / 3.0;
    e[0] = q + 2.0 * p * cos(phi);
    e[2] = q + 2.0 * p * cos(phi + 2.0 * pi / 3.0);
    e[1] = 3.0 * q - e[0] - e[2];
  }
  if (max_shear) *max_shear = 0.5 * (e[0] - e[2]);
}

/* Scalar face mass m[a][b] = ∫ phi_a phi_b dΓ (triangle P2 order). */
static void face_mass(const fe_tri_p2_table *f, double m[6][6]) {
  memset(m, 0, sizeof(double) * 36);
  for (int q = 0; q < f->npts; q++)
    for (int a = 0; a < 6; a++)
      for (int b = 0; b < 6; b++) m[a][b] += f->wda[q] * f->phi2[q][a] * f->phi2[q][b];
}

void wall_robin_jacobian(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                         double A[WALL_FACE_NDOF][WALL_FACE_NDOF]) {
  double m[6][6];
  const double c = k_s + c_s * c_v;
  face_mass(f, m);
  memset(A, 0, sizeof(double) * WALL_FACE_NDOF * WALL_FACE_NDOF);
  for (int a = 0; a < 6; a++)
    for (int b = 0; b < 6; b++)
      for (int i = 0; i < 3; i++) A[3 * a + i][3 * b + i] = c * m[a][b];
}

void wall_robin_residual(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                         const double d[WALL_FACE_NDOF], const double v_hist[WALL_FACE_NDOF],
                         double R[WALL_FACE_NDOF]) {
  double m[6][6];
  face_mass(f, m);
  for (int a = 0; a < 6; a++)
    for (int i = 0; i < 3; i++) {
      double s = 0.0;
      for (int b = 0; b < 6; b++) {
        const double v = c_v * d[3 * b + i] + (v_hist ? v_hist[3 * b + i] : 0.0);
        s += m[a][b] * (k_s * d[3 * b + i] + c_s * v);
      }
      R[3 * a + i] = s;
    }
}

/* Normal-only Robin support (Moireau et al. 2012, docs/formulation-structure.md "Robin support"):
 *   t = −(k_s d·n + c_s v·n) n  ⇒  ∫ (k_s d·n + c_s v·n)(ζ·n) dΓ,  v = c_v d + v_hist,
 * with n the (constant) unit normal of the straight face; A[3a+i][3b+j] = (k_s + c_s c_v) m_ab n_i n_j. */
void wall_robin_normal_jacobian(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                                double A[WALL_FACE_NDOF][WALL_FACE_NDOF]) {
  double m[6][6];
  const double c = k_s + c_s * c_v, *n = f->geom.n;
  face_mass(f, m);
  for (int a = 0; a < 6; a++)
    for (int b = 0; b < 6; b++)
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) A[3 * a + i][3 * b + j] = c * m[a][b] * n[i] * n[j];
}

void wall_robin_normal_residual(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                                const double d[WALL_FACE_NDOF], const double v_hist[WALL_FACE_NDOF],
                                double R[WALL_FACE_NDOF]) {
  double m[6][6], dn[6], vn[6];
  const double *n = f->geom.n;
  face_mass(f, m);
  for (int b = 0; b < 6; b++) { /* nodal normal components d·n and v·n */
    dn[b] = vn[b] = 0.0;
    for (int j = 0; j < 3; j++) {
      dn[b] += d[3 * b + j] * n[j];
      vn[b] += (c_v * d[3 * b + j] + (v_hist ? v_hist[3 * b + j] : 0.0)) * n[j];
    }
  }
  for (int a = 0; a < 6; a++) {
    double s = 0.0;
    for (int b = 0; b < 6; b++) s += m[a][b] * (k_s * dn[b] + c_s * vn[b]);
    for (int i = 0; i < 3; i++) R[3 * a + i] = s * n[i];
  }
}
