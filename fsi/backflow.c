/* backflow: the backflow stabilisation term and its Jacobian (backflow.h, docs/formulation-fluid.md
 * "Backflow stabilisation"). */
#include "backflow.h"

/* u at quadrature point q and u·n. */
static double backflow_u(const fe_tri_p2_table *tri, int q, const double ue[6][3], double u[3]) {
  u[0] = u[1] = u[2] = 0.0;
  for (int b = 0; b < 6; b++)
    for (int j = 0; j < 3; j++) u[j] += tri->phi2[q][b] * ue[b][j];
  const double *n = tri->geom.n;
  return u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
}

/* R[3a+c] += −(β ρ/2) Σ_q w_q min(u·n, 0) u_c φ_a;
 * A[3a+c][3b+j] += −(β ρ/2) Σ_q w_q H(−u·n) (n_j u_c + (u·n) δ_cj) φ_b φ_a. */
void fsi_backflow_face(const fe_tri_p2_table *tri, double beta, double rho, const double ue[6][3], double Rf[18],
                       double (*A)[18]) {
  const double *n = tri->geom.n;
  for (int q = 0; q < tri->npts; q++) {
    double u[3];
    double un = backflow_u(tri, q, ue, u);
    if (!(un < 0.0)) continue; /* outflow: min(u·n, 0) = 0 and H(−u·n) = 0 */
    const double w = 0.5 * beta * rho * tri->wda[q];
    for (int a = 0; a < 6; a++) {
      const double wa = w * tri->phi2[q][a];
      for (int c = 0; c < 3; c++) {
        Rf[3 * a + c] -= wa * un * u[c];
        for (int b = 0; A && b < 6; b++) {
          const double wab = wa * tri->phi2[q][b];
          for (int j = 0; j < 3; j++) A[3 * a + c][3 * b + j] -= wab * (n[j] * u[c] + (c == j ? un : 0.0));
        }
      }
    }
  }
}

double fsi_backflow_dissipation(const fe_tri_p2_table *tri, double beta, double rho, const double ue[6][3]) {
  double d = 0.0;
  for (int q = 0; q < tri->npts; q++) {
    double u[3];
    double un = backflow_u(tri, q, ue, u);
    if (un < 0.0) d -= 0.5 * beta * rho * tri->wda[q] * un * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  }
  return d;
}
