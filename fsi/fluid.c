/* fluid: ALE Navier–Stokes element kernels, P2–P1 Taylor–Hood (fluid.h, docs/formulation-fluid.md). */
#include "fluid.h"

#include <math.h>
#include <stddef.h>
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

/* The momentum Jacobian F and the shape derivatives SDu (docs "Jacobian blocks", "Shape derivatives"):
 *   F_(bi)(ak)   = Σ_q wJ [ φ_b ρ( a0/Δt φ_a δ_ik + φ_a ∇u_ik + δ_ik c·G_a ) + μ( δ_ik G_a·G_b + G_a,i G_b,k ) ]
 *   SDu_(bi)(ak) = Σ_q wJ [ G_a,k (φ_b f_i + (σ'G_b)_i) − ρ φ_b ∇u_ik (c·G_a + a0/Δt φ_a)
 *                           − μ( ∇u_ik G_a·G_b + G_a,i (∇uᵀG_b)_k ) − (σ'G_a)_i G_b,k ]
 * (δd = φ_a e_k: δJ = J G_a,k, δG_b = −G_a G_b,k, δ∇u = −(∇u e_k) ⊗ G_a, δw = a0/Δt φ_a e_k).
 * Each term is summed over the quadrature points on its own, in a layout whose inner loop is contiguous
 * (30 columns, or the 9 entries ik of ∇u), and the blocks are put together once per element (jac_finish).
 * With conv_ab = ρ φ_b (c·G_a + a0/Δt φ_a) + μ G_a·G_b the δ_ik part of F is Σ wJ conv_ab and the ∇u_ik part
 * of SDu is −Σ wJ conv_ab ∇u_ik. */
typedef struct {
  double K[30][30];  /* Σ wJ μ G_a,i G_b,k at [3a+i][3b+k] (F) */
  double P[100][9];  /* Σ wJ ρ φ_b φ_a ∇u_ik at [10b+a][3i+k] (F) */
  double D[10][10];  /* Σ wJ conv_ab at [b][a] (F, δ_ik) */
  double M[30][30];  /* Σ wJ (φ_b f_i + (σ'G_b)_i) G_a,k at [3b+i][3a+k] (SDu) */
  double L[30][30];  /* −Σ wJ (μ G_a,i (∇uᵀG_b)_k + (σ'G_a)_i G_b,k) at [3a+i][3b+k] (SDu) */
  double E[100][9];  /* Σ wJ conv_ab ∇u_ik at [10b+a][3i+k] (SDu) */
} jac_acc;

/* The per-point Jacobian work is compiled twice, for x86-64-v3 (AVX2) and the default target, and the
 * loader picks the clone the CPU can run (GCC/clang target_clones, glibc ifunc); elsewhere it is plain C.
 * The build is ISO C (no FMA contraction), so both clones give the same numbers. */
#if defined(__x86_64__) && defined(__GNUC__) && defined(__linux__)
#define FLUID_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FLUID_SIMD_CLONES
#endif

/* acc[p][r] += x[p] y[r] over 30 x 30 */
static void rank1_30(double acc[30][30], const double x[30], const double y[30]) {
  for (int p = 0; p < 30; p++) {
    const double xp = x[p];
    for (int r = 0; r < 30; r++) acc[p][r] += xp * y[r];
  }
}

/* acc[10b+a][ik] += c[b][a] g[ik] over 100 x 9 */
static void outer_100x9(double acc[100][9], const double c[100], const double g[9]) {
  for (int ba = 0; ba < 100; ba++) {
    const double cb = c[ba];
    for (int ik = 0; ik < 9; ik++) acc[ba][ik] += cb * g[ik];
  }
}

/* One quadrature point's share of F (K, P, D), of B and Bt, and with shape derivatives of SDu (M, L, E). */
FLUID_SIMD_CLONES static void add_jac(const fluid_params *prm, const double *phi, const double *psi, const double G[10][3],
                    const qp_state *s, int sd, jac_acc *A, fluid_elem_jac *jac) {
  const double wJ = s->wJ, wr = wJ * prm->rho, wm = wJ * prm->mu, mass = prm->a0 / prm->dt;
  const double *g = &G[0][0]; /* g[3a+i] = G_a,i */
  double x[30], h[10], conv[100], pp[100], wg[9];
  for (int p = 0; p < 30; p++) x[p] = wm * g[p];
  rank1_30(A->K, x, g);
  for (int a = 0; a < 10; a++)
    h[a] = mass * phi[a] + s->c[0] * G[a][0] + s->c[1] * G[a][1] + s->c[2] * G[a][2];
  for (int b = 0; b < 10; b++)
    for (int a = 0; a < 10; a++) {
      const double GG = G[a][0] * G[b][0] + G[a][1] * G[b][1] + G[a][2] * G[b][2];
      conv[10 * b + a] = wr * phi[b] * h[a] + wm * GG;
      pp[10 * b + a] = wr * phi[b] * phi[a];
      A->D[b][a] += conv[10 * b + a];
    }
  for (int ik = 0; ik < 9; ik++) wg[ik] = s->gu[ik / 3][ik % 3];
  outer_100x9(A->P, pp, wg);
  for (int b = 0; b < 10; b++)
    for (int a = 0; a < 4; a++)
      for (int i = 0; i < 3; i++) {
        const double v = -wJ * psi[a] * G[b][i];
        jac->Bt[3 * b + i][a] += v;
        jac->B[a][3 * b + i] += v;
      }
  if (!sd) return;
  double sb[30], sG[30], uTG[30], nx[30];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) {
      sG[3 * a + i] = s->sig[i][0] * G[a][0] + s->sig[i][1] * G[a][1] + s->sig[i][2] * G[a][2];
      uTG[3 * a + i] = s->gu[0][i] * G[a][0] + s->gu[1][i] * G[a][1] + s->gu[2][i] * G[a][2];
      sb[3 * a + i] = wJ * (phi[a] * s->f[i] + sG[3 * a + i]);
    }
  rank1_30(A->M, sb, g);
  for (int p = 0; p < 30; p++) nx[p] = -x[p], sG[p] *= -wJ;
  rank1_30(A->L, nx, uTG);
  rank1_30(A->L, sG, g);
  outer_100x9(A->E, conv, wg);
  /* SDp_(a')(ak) = −wJ ψ_a' [ G_a,k div u − (∇uᵀ G_a)_k ] */
  for (int ap = 0; ap < 4; ap++) {
    const double wp = -wJ * psi[ap];
    for (int a = 0; a < 30; a++) jac->SDp[ap][a] += wp * (g[a] * s->divu - uTG[a]);
  }
}

/* F and SDu from the accumulators (the formulas above add_jac). */
static void jac_finish(const jac_acc *A, int sd, fluid_elem_jac *jac) {
  for (int b = 0; b < 10; b++)
    for (int i = 0; i < 3; i++)
      for (int a = 0; a < 10; a++)
        for (int k = 0; k < 3; k++) {
          const int ik = 3 * i + k, ba = 10 * b + a;
          jac->F[3 * b + i][3 * a + k] = A->K[3 * a + i][3 * b + k] + A->P[ba][ik] + (i == k ? A->D[b][a] : 0.0);
          if (sd) jac->SDu[3 * b + i][3 * a + k] = A->M[3 * b + i][3 * a + k] + A->L[3 * a + i][3 * b + k] - A->E[ba][ik];
        }
}

int fluid_element(const fluid_params *prm, const fe_tet_p2_table *ref, const double u[10][3],
                  const double p[4], const double df[10][3], const double u_hist[10][3],
                  const double d_hist[10][3], double Ru[30], double Rp[4], fluid_elem_jac *jac,
                  int shape_derivatives) {
  UTIL_CHECK(check_params(prm));
  memset(Ru, 0, 30 * sizeof(double));
  memset(Rp, 0, 4 * sizeof(double));
  jac_acc acc, *A = &acc;
  if (jac) memset(jac, 0, sizeof(*jac)), memset(A, 0, shape_derivatives ? sizeof *A : offsetof(jac_acc, M));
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
    if (jac) add_jac(prm, phi, psi, G, &s, shape_derivatives, A, jac);
  }
  if (jac) jac_finish(A, shape_derivatives, jac);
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
