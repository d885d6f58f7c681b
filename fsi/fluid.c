/* fluid: ALE Navier–Stokes element kernels, P2–P1 Taylor–Hood (fluid.h, docs/formulation-fluid.md). */
#include "fluid.h"

#include <math.h>
#include <string.h>

#include "util/util.h"

int fluid_quadrature(fe_quad *q) {
  UTIL_CHECK(fe_quad_tet(FLUID_QUAD_DEGREE, q));
  return UTIL_OK;
}

static int check_params(const fluid_params *prm) {
  if (!(prm->dt > 0.0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "fluid element: time step dt = %g must be > 0", prm->dt);
  if (!(prm->rho >= 0.0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "fluid element: density rho = %g must be >= 0", prm->rho);
  if (!(prm->mu >= 0.0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "fluid element: viscosity mu = %g must be >= 0", prm->mu);
  return UTIL_OK;
}

/* ALE geometry at quadrature point q (docs section "ALE quantities"):
 *   F = I + Σ_a d_a ⊗ ∇̂φ_a,  J = det F,  G_a = F⁻ᵀ ∇̂φ_a (physical gradients on the deformed tet).
 * Returns J; *ok = 0 if J <= 0 (inverted ALE map). */
static double qp_geometry(const fe_tet_p2_table *ref, int q, const double df[10][3], double G[10][3],
                          int *ok) {
  const double(*Gh)[3] = ref->dphi2[q];
  double F[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) F[i][j] += df[a][i] * Gh[a][j];
  /* cofactor matrix C (F⁻¹ = Cᵀ/J, so F⁻ᵀ = C/J) */
  double C[3][3];
  C[0][0] = F[1][1] * F[2][2] - F[1][2] * F[2][1];
  C[0][1] = F[1][2] * F[2][0] - F[1][0] * F[2][2];
  C[0][2] = F[1][0] * F[2][1] - F[1][1] * F[2][0];
  C[1][0] = F[0][2] * F[2][1] - F[0][1] * F[2][2];
  C[1][1] = F[0][0] * F[2][2] - F[0][2] * F[2][0];
  C[1][2] = F[0][1] * F[2][0] - F[0][0] * F[2][1];
  C[2][0] = F[0][1] * F[1][2] - F[0][2] * F[1][1];
  C[2][1] = F[0][2] * F[1][0] - F[0][0] * F[1][2];
  C[2][2] = F[0][0] * F[1][1] - F[0][1] * F[1][0];
  const double J = F[0][0] * C[0][0] + F[0][1] * C[0][1] + F[0][2] * C[0][2];
  *ok = J > 0.0;
  if (!*ok) return J;
  const double iJ = 1.0 / J;
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++)
      G[a][i] = iJ * (C[i][0] * Gh[a][0] + C[i][1] * Gh[a][1] + C[i][2] * Gh[a][2]);
  return J;
}

/* ∇u_ij = Σ_a u_a,i G_a,j */
static void nodal_gradient(const double u[10][3], const double G[10][3], double gu[3][3]) {
  memset(gu, 0, 9 * sizeof(double));
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) gu[i][j] += u[a][i] * G[a][j];
}

static void nodal_value(const double *phi, const double v[10][3], double x[3]) {
  x[0] = x[1] = x[2] = 0.0;
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) x[i] += phi[a] * v[a][i];
}

static int inverted(int elem_q, double J) {
  return UTIL_ERROR(UTIL_ERR_SOLVER, "fluid element: ALE map inverted (J = %.6g at quadrature point %d)", J,
                    elem_q);
}

/* Quantities of the residual at one quadrature point (docs "Residual"):
 *   f = ρ[(a0 u + u_hist)/Δt + ∇u (u − w)]  (multiplies φ_b),   σ' = 2μ ε(u) − p I  (multiplies G_b),
 * so that the integrand of R_u for test φ_b e_i is φ_b f_i + (σ' G_b)_i. */
typedef struct {
  double J, wJ;
  double gu[3][3]; /* ∇u */
  double c[3];     /* u − w */
  double f[3];
  double sig[3][3];
  double divu;
  double p;
} qp_state;

static void qp_fields(const fluid_params *prm, const double *phi, const double *psi, const double u[10][3],
                      const double p[4], const double df[10][3], const double uh[10][3],
                      const double dh[10][3], const double G[10][3], qp_state *s) {
  const double idt = 1.0 / prm->dt;
  double uq[3], uhq[3], dq[3], dhq[3];
  nodal_value(phi, u, uq);
  nodal_value(phi, uh, uhq);
  nodal_value(phi, df, dq);
  nodal_value(phi, dh, dhq);
  nodal_gradient(u, G, s->gu);
  s->p = psi[0] * p[0] + psi[1] * p[1] + psi[2] * p[2] + psi[3] * p[3];
  s->divu = s->gu[0][0] + s->gu[1][1] + s->gu[2][2];
  for (int i = 0; i < 3; i++) s->c[i] = uq[i] - (prm->a0 * dq[i] + dhq[i]) * idt; /* u − w */
  for (int i = 0; i < 3; i++) {
    const double conv = s->gu[i][0] * s->c[0] + s->gu[i][1] * s->c[1] + s->gu[i][2] * s->c[2];
    s->f[i] = prm->rho * ((prm->a0 * uq[i] + uhq[i]) * idt + conv);
    for (int j = 0; j < 3; j++) s->sig[i][j] = prm->mu * (s->gu[i][j] + s->gu[j][i]);
    s->sig[i][i] -= s->p;
  }
}

/* Momentum Jacobian F, pressure blocks B, Bt at one quadrature point (docs "Jacobian blocks"):
 *   F_(bi)(ak) = wJ [ φ_b ρ( a0/Δt φ_a δ_ik + φ_a ∇u_ik + δ_ik c·G_a ) + μ( δ_ik G_a·G_b + G_a,i G_b,k ) ]
 *   Bt_(bi)(a) = B_(a)(bi) = −wJ ψ_a G_b,i */
static void add_jac_u(const fluid_params *prm, const double *phi, const double *psi, const double G[10][3],
                      const qp_state *s, fluid_elem_jac *jac) {
  const double wJ = s->wJ, rho = prm->rho, mu = prm->mu, mass = prm->a0 / prm->dt;
  double cG[10];
  for (int a = 0; a < 10; a++) cG[a] = s->c[0] * G[a][0] + s->c[1] * G[a][1] + s->c[2] * G[a][2];
  for (int b = 0; b < 10; b++) {
    const double rb = wJ * rho * phi[b], mb = wJ * mu;
    for (int a = 0; a < 10; a++) {
      const double GG = G[a][0] * G[b][0] + G[a][1] * G[b][1] + G[a][2] * G[b][2];
      const double diag = rb * (mass * phi[a] + cG[a]) + mb * GG;
      const double rba = rb * phi[a];
      for (int i = 0; i < 3; i++) {
        double *row = &jac->F[3 * b + i][3 * a];
        for (int k = 0; k < 3; k++) row[k] += rba * s->gu[i][k] + mb * G[a][i] * G[b][k];
        row[i] += diag;
      }
    }
    for (int a = 0; a < 4; a++)
      for (int i = 0; i < 3; i++) {
        const double v = -wJ * psi[a] * G[b][i];
        jac->Bt[3 * b + i][a] += v;
        jac->B[a][3 * b + i] += v;
      }
  }
}

/* Shape derivatives at one quadrature point, δd = φ_a e_k (docs "Shape derivatives"):
 *   δJ = J G_a,k,  δG_b = −G_a G_b,k,  δ∇u = −(∇u e_k) ⊗ G_a,  δw = a0/Δt φ_a e_k.
 *   SDu_(bi)(ak) = wJ [ G_a,k (φ_b f_i + (σ'G_b)_i) − ρ φ_b ∇u_ik (c·G_a + a0/Δt φ_a)
 *                       − μ( ∇u_ik G_a·G_b + G_a,i (∇uᵀG_b)_k ) − (σ'G_a)_i G_b,k ]
 *   SDp_(a')(ak) = −wJ ψ_a' [ G_a,k div u − (∇uᵀ G_a)_k ] */
static void add_jac_shape(const fluid_params *prm, const double *phi, const double *psi, const double G[10][3],
                          const qp_state *s, fluid_elem_jac *jac) {
  const double wJ = s->wJ, rho = prm->rho, mu = prm->mu, mass = prm->a0 / prm->dt;
  double cG[10], sG[10][3], uTG[10][3];
  for (int a = 0; a < 10; a++) {
    cG[a] = s->c[0] * G[a][0] + s->c[1] * G[a][1] + s->c[2] * G[a][2];
    for (int i = 0; i < 3; i++) {
      sG[a][i] = s->sig[i][0] * G[a][0] + s->sig[i][1] * G[a][1] + s->sig[i][2] * G[a][2];
      uTG[a][i] = s->gu[0][i] * G[a][0] + s->gu[1][i] * G[a][1] + s->gu[2][i] * G[a][2];
    }
  }
  for (int b = 0; b < 10; b++) {
    double sb[3]; /* integrand of R_u for test φ_b e_i */
    for (int i = 0; i < 3; i++) sb[i] = phi[b] * s->f[i] + sG[b][i];
    for (int a = 0; a < 10; a++) {
      const double GG = G[a][0] * G[b][0] + G[a][1] * G[b][1] + G[a][2] * G[b][2];
      const double conv = rho * phi[b] * (cG[a] + mass * phi[a]) + mu * GG;
      for (int i = 0; i < 3; i++) {
        double *row = &jac->SDu[3 * b + i][3 * a];
        for (int k = 0; k < 3; k++)
          row[k] += wJ * (G[a][k] * sb[i] - conv * s->gu[i][k] - mu * G[a][i] * uTG[b][k] - sG[a][i] * G[b][k]);
      }
    }
  }
  for (int ap = 0; ap < 4; ap++) {
    const double wp = -wJ * psi[ap];
    for (int a = 0; a < 10; a++)
      for (int k = 0; k < 3; k++) jac->SDp[ap][3 * a + k] += wp * (G[a][k] * s->divu - uTG[a][k]);
  }
}

int fluid_element(const fluid_params *prm, const fe_tet_p2_table *ref, const double u[10][3],
                  const double p[4], const double df[10][3], const double u_hist[10][3],
                  const double d_hist[10][3], double Ru[30], double Rp[4], fluid_elem_jac *jac,
                  int shape_derivatives) {
  UTIL_CHECK(check_params(prm));
  memset(Ru, 0, 30 * sizeof(double));
  memset(Rp, 0, 4 * sizeof(double));
  if (jac) memset(jac, 0, sizeof(*jac));
  for (int q = 0; q < ref->npts; q++) {
    double G[10][3];
    int ok;
    qp_state s;
    s.J = qp_geometry(ref, q, df, G, &ok);
    if (!ok) return inverted(q, s.J);
    s.wJ = ref->wdx[q] * s.J;
    const double *phi = ref->phi2[q], *psi = ref->phi1[q];
    qp_fields(prm, phi, psi, u, p, df, u_hist, d_hist, G, &s);
    /* R_u(φ_b e_i) += wJ (φ_b f_i + (σ' G_b)_i),  R_p(ψ_a) += −wJ ψ_a div u */
    for (int b = 0; b < 10; b++)
      for (int i = 0; i < 3; i++)
        Ru[3 * b + i] +=
            s.wJ * (phi[b] * s.f[i] + s.sig[i][0] * G[b][0] + s.sig[i][1] * G[b][1] + s.sig[i][2] * G[b][2]);
    for (int a = 0; a < 4; a++) Rp[a] -= s.wJ * psi[a] * s.divu;
    if (jac) {
      add_jac_u(prm, phi, psi, G, &s, jac);
      if (shape_derivatives) add_jac_shape(prm, phi, psi, G, &s, jac);
    }
  }
  return UTIL_OK;
}

/* Rf[3a+c] = ∫ p_in n_c φ_a dΓ: the boundary term −∫ σn·v of (20) moved to the residual, σn = −p_in n. */
void fluid_neumann_face(const fe_tri_p2_table *tri, double p_in, double Rf[18]) {
  memset(Rf, 0, 18 * sizeof(double));
  const double *n = tri->geom.n;
  for (int q = 0; q < tri->npts; q++) {
    const double w = tri->wda[q] * p_in;
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) Rf[3 * a + c] += w * tri->phi2[q][a] * n[c];
  }
}

int fluid_element_energy(const fluid_params *prm, const fe_tet_p2_table *ref, const double u[10][3],
                         const double df[10][3], double *kinetic, double *dissipation) {
  UTIL_CHECK(check_params(prm));
  double ek = 0.0, ed = 0.0;
  for (int q = 0; q < ref->npts; q++) {
    double G[10][3], gu[3][3], uq[3];
    int ok;
    const double J = qp_geometry(ref, q, df, G, &ok);
    if (!ok) return inverted(q, J);
    const double wJ = ref->wdx[q] * J;
    nodal_value(ref->phi2[q], u, uq);
    nodal_gradient(u, G, gu);
    double ee = 0.0; /* ε:ε */
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        const double e = 0.5 * (gu[i][j] + gu[j][i]);
        ee += e * e;
      }
    ek += wJ * 0.5 * prm->rho * (uq[0] * uq[0] + uq[1] * uq[1] + uq[2] * uq[2]);
    ed += wJ * 2.0 * prm->mu * ee;
  }
  *kinetic = ek;
  *dissipation = ed;
  return UTIL_OK;
}

/* Reference gradients ∇̂φ_a (w.r.t. x̂) at the reference-tet point xi. */
static void point_basis(const fe_tet_geom *g, const double xi[3], double phi[10], double Gh[10][3]) {
  double dxi[10][3];
  fe_tet_p2_basis(xi, phi, dxi);
  for (int a = 0; a < 10; a++) fe_tet_grad(g, dxi[a], Gh[a]);
}

/* F = I + Σ_a d_a ⊗ ∇̂φ_a, its inverse and J at one point; UTIL_ERR_SOLVER if J <= 0. */
static int point_map(const double Gh[10][3], const double df[10][3], double Finv[3][3], double *J) {
  double F[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) F[i][j] += df[a][i] * Gh[a][j];
  *J = fe_mat3_det(F);
  if (!(*J > 0.0)) return UTIL_ERROR(UTIL_ERR_SOLVER, "fluid element: ALE map inverted (J = %.6g)", *J);
  UTIL_CHECK(fe_mat3_inv(F, Finv, NULL));
  return UTIL_OK;
}

int fluid_stress_at(const fluid_params *prm, const fe_tet_geom *g, const double xi[3], const double u[10][3],
                    const double p[4], const double df[10][3], double sigma[3][3]) {
  double phi[10], Gh[10][3], G[10][3], Finv[3][3], J, gu[3][3], psi[4];
  point_basis(g, xi, phi, Gh);
  UTIL_CHECK(point_map(Gh, df, Finv, &J));
  for (int a = 0; a < 10; a++) fe_mat3_tvec(Finv, Gh[a], G[a]); /* G_a = F⁻ᵀ ∇̂φ_a */
  nodal_gradient(u, G, gu);
  fe_tet_p1_basis(xi, psi, NULL);
  const double pq = psi[0] * p[0] + psi[1] * p[1] + psi[2] * p[2] + psi[3] * p[3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) sigma[i][j] = prm->mu * (gu[i][j] + gu[j][i]) - (i == j ? pq : 0.0);
  return UTIL_OK;
}

int fluid_face_traction(const fluid_params *prm, const fe_tet_geom *g, int f, const double s[2],
                        const double u[10][3], const double p[4], const double df[10][3], double n[3],
                        double t[3], double wss[3]) {
  if (f < 0 || f > 3) return UTIL_ERROR(UTIL_ERR_INPUT, "fluid_face_traction: local face %d not in 0..3", f);
  double xi[3], phi[10], Gh[10][3], Finv[3][3], J, sigma[3][3];
  fe_tet_face_point(f, s, xi);
  UTIL_CHECK(fluid_stress_at(prm, g, xi, u, p, df, sigma));
  /* reference outward normal n̂ of face f, then Nanson: n ∝ J F⁻ᵀ n̂ */
  const int *fv = fe_tet_face[f];
  double x[3][3], e1[3], e2[3], nh[3], nd[3];
  for (int v = 0; v < 3; v++) fe_tet_map(g, fe_tet_p2_nodes[fv[v]], x[v]);
  for (int i = 0; i < 3; i++) {
    e1[i] = x[1][i] - x[0][i];
    e2[i] = x[2][i] - x[0][i];
  }
  fe_vec3_cross(e1, e2, nh);
  point_basis(g, xi, phi, Gh);
  UTIL_CHECK(point_map(Gh, df, Finv, &J));
  fe_mat3_tvec(Finv, nh, nd);
  const double len = sqrt(fe_vec3_dot(nd, nd));
  for (int i = 0; i < 3; i++) nd[i] /= len;
  double tr[3];
  fe_mat3_vec(sigma, nd, tr);
  const double tn = fe_vec3_dot(tr, nd);
  for (int i = 0; i < 3; i++) {
    if (n) n[i] = nd[i];
    if (t) t[i] = tr[i];
    if (wss) wss[i] = tr[i] - tn * nd[i];
  }
  return UTIL_OK;
}
