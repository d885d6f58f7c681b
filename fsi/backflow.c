/* backflow: the backflow stabilisation term and its Jacobian (backflow.h, docs/formulation-fluid.md
 * "Backflow stabilisation"). */
#include "backflow.h"

#include <math.h>

/* The normal the form uses: n, or −n for FSI_BACKFLOW_INERTIAL_FLIPPED (backflow.h). */
static void backflow_normal(const fe_tri_p2_table *tri, int form, double n[3]) {
  const double s = form == FSI_BACKFLOW_INERTIAL_FLIPPED ? -1.0 : 1.0;
  for (int j = 0; j < 3; j++) n[j] = s * tri->geom.n[j];
}

/* u at quadrature point q, its projection pu = P u of the form (backflow.h) and u·n (n of the form). */
static double backflow_u(const fe_tri_p2_table *tri, int form, int q, const double ue[6][3], double pu[3]) {
  double u[3] = {0.0, 0.0, 0.0}, n[3];
  for (int b = 0; b < 6; b++)
    for (int j = 0; j < 3; j++) u[j] += tri->phi2[q][b] * ue[b][j];
  backflow_normal(tri, form, n);
  const double un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2], t = form == FSI_BACKFLOW_TANGENTIAL ? un : 0.0;
  for (int j = 0; j < 3; j++) pu[j] = u[j] - t * n[j];
  return un;
}

/* R[3a+c] += −(β ρ/2) Σ_q w_q min(u·n, 0) (P u)_c φ_a;
 * A[3a+c][3b+j] += −(β ρ/2) Σ_q w_q H(−u·n) (n_j (P u)_c + (u·n) P_cj) φ_b φ_a,
 * with P_cj = δ_cj (inertial) or δ_cj − n_c n_j (tangential), n → −n for the flipped form. */
void fsi_backflow_face(const fe_tri_p2_table *tri, int form, double beta, double rho, const double ue[6][3],
                       double Rf[18], double (*A)[18]) {
  const double tn = form == FSI_BACKFLOW_TANGENTIAL ? 1.0 : 0.0;
  double n[3];
  backflow_normal(tri, form, n);
  for (int q = 0; q < tri->npts; q++) {
    double pu[3];
    double un = backflow_u(tri, form, q, ue, pu);
    if (!(un < 0.0)) continue; /* outflow: min(u·n, 0) = 0 and H(−u·n) = 0 */
    const double w = 0.5 * beta * rho * tri->wda[q];
    for (int a = 0; a < 6; a++) {
      const double wa = w * tri->phi2[q][a];
      for (int c = 0; c < 3; c++) {
        Rf[3 * a + c] -= wa * un * pu[c];
        for (int b = 0; A && b < 6; b++) {
          const double wab = wa * tri->phi2[q][b];
          for (int j = 0; j < 3; j++)
            A[3 * a + c][3 * b + j] -= wab * (n[j] * pu[c] + un * ((c == j ? 1.0 : 0.0) - tn * n[c] * n[j]));
        }
      }
    }
  }
}

int fsi_backflow_section_form(int form, double Q) {
  if (form != FSI_BACKFLOW_REVERSED) return form;
  return Q >= 0.0 ? FSI_BACKFLOW_INERTIAL : FSI_BACKFLOW_INERTIAL_FLIPPED;
}

double fsi_backflow_face_flow(const fe_tri_p2_table *tri, const double ue[6][3]) {
  double Q = 0.0, pu[3];
  for (int q = 0; q < tri->npts; q++) Q += tri->wda[q] * backflow_u(tri, FSI_BACKFLOW_INERTIAL, q, ue, pu);
  return Q;
}

double fsi_backflow_dissipation(const fe_tri_p2_table *tri, int form, double beta, double rho,
                                const double ue[6][3]) {
  double d = 0.0;
  for (int q = 0; q < tri->npts; q++) {
    double pu[3];
    double un = backflow_u(tri, form, q, ue, pu);
    if (un < 0.0) d -= 0.5 * beta * rho * tri->wda[q] * un * (pu[0] * pu[0] + pu[1] * pu[1] + pu[2] * pu[2]);
  }
  return d;
}

/* γ/(c ρ h²) = (−u·n)₊ at point q, the surface gradient G[c][k] = Σ_b ue[b][c] ∇_Γφ_b[k] and the face's h²
 * (backflow.h fsi_backflow_gradient_face). */
static double gradient_point(const fe_tri_p2_table *tri, int q, const double ue[6][3], double G[3][3]) {
  double pu[3];
  const double un = backflow_u(tri, FSI_BACKFLOW_INERTIAL, q, ue, pu);
  for (int c = 0; c < 3; c++)
    for (int k = 0; k < 3; k++) {
      G[c][k] = 0.0;
      for (int b = 0; b < 6; b++) G[c][k] += ue[b][c] * tri->dphi2[q][b][k];
    }
  return un < 0.0 ? -un : 0.0;
}
static double gradient_h2(const fe_tri_p2_table *tri) { return 4.0 * tri->area / sqrt(3.0); }

/* R[3a+c] += Σ_q w_q γ_q G_c·∇φ_a;  A[3a+c][3b+j] += Σ_q w_q [γ_q δ_cj ∇φ_b·∇φ_a − c ρ h² H_q n_j φ_b G_c·∇φ_a]. */
void fsi_backflow_gradient_face(const fe_tri_p2_table *tri, double c, double rho, const double ue[6][3],
                                double Rf[18], double (*A)[18]) {
  const double k0 = c * rho * gradient_h2(tri), *n = tri->geom.n;
  for (int q = 0; q < tri->npts; q++) {
    double G[3][3];
    const double m = gradient_point(tri, q, ue, G);
    if (!(m > 0.0)) continue; /* outflow: γ = 0 and dγ/du = 0 */
    const double w = tri->wda[q] * k0, g = w * m;
    for (int a = 0; a < 6; a++) {
      const double *da = tri->dphi2[q][a];
      for (int cc = 0; cc < 3; cc++) {
        const double Gda = G[cc][0] * da[0] + G[cc][1] * da[1] + G[cc][2] * da[2];
        Rf[3 * a + cc] += g * Gda;
        for (int b = 0; A && b < 6; b++) {
          const double *db = tri->dphi2[q][b], dd = db[0] * da[0] + db[1] * da[1] + db[2] * da[2];
          const double wb = w * tri->phi2[q][b] * Gda;
          A[3 * a + cc][3 * b + cc] += g * dd;
          for (int j = 0; j < 3; j++) A[3 * a + cc][3 * b + j] -= wb * n[j];
        }
      }
    }
  }
}

double fsi_backflow_gradient_dissipation(const fe_tri_p2_table *tri, double c, double rho, const double ue[6][3]) {
  const double k0 = c * rho * gradient_h2(tri);
  double d = 0.0;
  for (int q = 0; q < tri->npts; q++) {
    double G[3][3], g2 = 0.0;
    const double m = gradient_point(tri, q, ue, G);
    for (int i = 0; i < 3; i++)
      for (int k = 0; k < 3; k++) g2 += G[i][k] * G[i][k];
    d += tri->wda[q] * k0 * m * g2;
  }
  return d;
}
