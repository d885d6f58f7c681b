/* Unit tests of the ALE Navier–Stokes element kernels (fsi/fluid.h, docs/formulation-fluid.md).
 * Every check compares against an independent value: central finite differences of the residual,
 * the fixed-domain kernel on the explicitly deformed tet, closed-form integrals of linear fields over
 * a tet, a separately written fixed-domain Oseen matrix, invariances. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fe/fe.h"
#include "fluid.h"
#include "util/util.h"

static int n_pass = 0, n_fail = 0;

#define CHECK(cond, ...)                                   \
  do {                                                     \
    if (cond) {                                            \
      n_pass++;                                            \
    } else {                                               \
      n_fail++;                                            \
      printf("FAIL %s:%d: ", __FILE__, __LINE__);          \
      printf(__VA_ARGS__);                                 \
      printf("\n");                                        \
    }                                                      \
  } while (0)

#define CHECK_OK(call)                                                          \
  do {                                                                          \
    int st_ = (call);                                                           \
    CHECK(st_ == 0, "%s failed: %s", #call, util_error_message());              \
  } while (0)

/* ---- deterministic random numbers (xorshift64*) ---- */
static unsigned long long rng_state = 0x2545F4914F6CDD1Dull;
static double rnd(void) { /* uniform in [-1, 1) */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return 2.0 * ((double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0) - 1.0;
}

typedef struct {
  double u[10][3], p[4], df[10][3], uh[10][3], dh[10][3];
} state;

static fe_quad quad;
static fe_tet_p2_table ref, def; /* reference tet, explicitly deformed tet */
static double xv[4][3];          /* reference vertices */
static double X[10][3];          /* reference P2 node coordinates */
static fluid_elem_jac jac, jac2, fdj;
static const fluid_params prm = {1.2, 0.7, 1.5, 0.2};

static double maxabs(const double *a, int n) {
  double m = 0.0;
  for (int i = 0; i < n; i++) m = fmax(m, fabs(a[i]));
  return m;
}
static double maxdiff(const double *a, const double *b, int n) {
  double m = 0.0;
  for (int i = 0; i < n; i++) m = fmax(m, fabs(a[i] - b[i]));
  return m;
}
static double reldiff(const double *a, const double *b, int n) {
  const double s = maxabs(a, n);
  return maxdiff(a, b, n) / (s > 0 ? s : 1.0);
}

static void setup_reference(void) {
  const double base[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int v = 0; v < 4; v++)
    for (int i = 0; i < 3; i++) xv[v][i] = 0.8 * base[v][i] + 0.15 * rnd() + (i == 0 ? 0.3 : 0.0);
  CHECK_OK(fluid_quadrature(&quad));
  CHECK(quad.degree >= FLUID_QUAD_DEGREE, "quadrature degree %d", quad.degree);
  CHECK_OK(fe_tet_p2_eval(xv, &quad, &ref));
  for (int a = 0; a < 10; a++) fe_tet_map(&ref.geom, fe_tet_p2_nodes[a], X[a]);
}

static void random_state(state *s, double damp) {
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) {
      s->u[a][i] = rnd();
      s->uh[a][i] = rnd();
      s->df[a][i] = damp * rnd();
      s->dh[a][i] = rnd() * 0.3;
    }
  for (int a = 0; a < 4; a++) s->p[a] = rnd();
}

static int eval(const fe_tet_p2_table *t, const state *s, double Ru[30], double Rp[4], fluid_elem_jac *j,
                int sd) {
  return fluid_element(&prm, t, s->u, s->p, s->df, s->uh, s->dh, Ru, Rp, j, sd);
}

/* ---- 1. every Jacobian block vs central finite differences of the residual ---- */
static void test_fd_jacobian(void) {
  state s;
  random_state(&s, 0.03);
  double Ru[30], Rp[4], Rup[30], Rpp[4], Rum[30], Rpm[4];
  CHECK_OK(eval(&ref, &s, Ru, Rp, &jac, 1));
  /* size of ∇̂d_f at the quadrature points */
  double gd = 0.0;
  for (int q = 0; q < ref.npts; q++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        double g = 0.0;
        for (int a = 0; a < 10; a++) g += s.df[a][i] * ref.dphi2[q][a][j];
        gd = fmax(gd, fabs(g));
      }
  CHECK(gd > 0.05 && gd < 0.5, "max |grad d_f| = %g not moderate", gd);
  memset(&fdj, 0, sizeof(fdj));
  const double h = 1e-6;
  double dRp_dp = 0.0;
  for (int col = 0; col < 30 + 4 + 30; col++) {
    double *x = col < 30 ? &s.u[col / 3][col % 3] : col < 34 ? &s.p[col - 30] : &s.df[(col - 34) / 3][(col - 34) % 3];
    const double x0 = *x;
    *x = x0 + h;
    CHECK_OK(eval(&ref, &s, Rup, Rpp, NULL, 0));
    *x = x0 - h;
    CHECK_OK(eval(&ref, &s, Rum, Rpm, NULL, 0));
    *x = x0;
    for (int r = 0; r < 30; r++) {
      const double d = (Rup[r] - Rum[r]) / (2 * h);
      if (col < 30) fdj.F[r][col] = d;
      else if (col < 34) fdj.Bt[r][col - 30] = d;
      else fdj.SDu[r][col - 34] = d;
    }
    for (int r = 0; r < 4; r++) {
      const double d = (Rpp[r] - Rpm[r]) / (2 * h);
      if (col < 30) fdj.B[r][col] = d;
      else if (col < 34) dRp_dp = fmax(dRp_dp, fabs(d));
      else fdj.SDp[r][col - 34] = d;
    }
  }
  const double eF = reldiff(&jac.F[0][0], &fdj.F[0][0], 900);
  const double eBt = reldiff(&jac.Bt[0][0], &fdj.Bt[0][0], 120);
  const double eB = reldiff(&jac.B[0][0], &fdj.B[0][0], 120);
  const double eSu = reldiff(&jac.SDu[0][0], &fdj.SDu[0][0], 900);
  const double eSp = reldiff(&jac.SDp[0][0], &fdj.SDp[0][0], 120);
  printf("  FD (max |grad d_f| = %.3f): rel err F %.2e, Bt %.2e, B %.2e, SDu %.2e, SDp %.2e\n", gd, eF, eBt, eB,
         eSu, eSp);
  CHECK(eF <= 1e-6, "F vs FD rel error %g", eF);
  CHECK(eBt <= 1e-6, "Bt vs FD rel error %g", eBt);
  CHECK(eB <= 1e-6, "B vs FD rel error %g", eB);
  CHECK(eSu <= 1e-6, "SDu vs FD rel error %g", eSu);
  CHECK(eSp <= 1e-6, "SDp vs FD rel error %g", eSp);
  CHECK(dRp_dp == 0.0, "continuity residual depends on p: %g", dRp_dp);
  /* the blocks are not trivially small */
  CHECK(maxabs(&jac.SDu[0][0], 900) > 1e-2 * maxabs(&jac.F[0][0], 900), "SDu suspiciously small");
  CHECK(maxabs(&jac.SDp[0][0], 120) > 1e-3, "SDp suspiciously small");

  /* B = Btᵀ on the deformed configuration */
  double eT = 0.0;
  for (int a = 0; a < 4; a++)
    for (int r = 0; r < 30; r++) eT = fmax(eT, fabs(jac.B[a][r] - jac.Bt[r][a]));
  CHECK(eT <= 1e-15 * maxabs(&jac.B[0][0], 120), "B != Bt^T: %g", eT);

  /* shape_derivatives = 0 leaves SDu, SDp zero and the other blocks identical */
  CHECK_OK(eval(&ref, &s, Rup, Rpp, &jac2, 0));
  CHECK(maxabs(&jac2.SDu[0][0], 900) == 0.0 && maxabs(&jac2.SDp[0][0], 120) == 0.0, "SD not zero when off");
  CHECK(maxdiff(&jac2.F[0][0], &jac.F[0][0], 900) == 0.0, "F differs with shape derivatives off");
  CHECK(maxdiff(Rup, Ru, 30) == 0.0 && maxdiff(Rpp, Rp, 4) == 0.0, "residual depends on jac request");

  /* dependence through the domain velocity: translating d_f by T changes nothing but w, so
   * SDu·T = a0 ∂R_u/∂d_hist·T (both move w along T/Δt, with factor a0 resp. 1), and SDp·T = 0 */
  const double T[3] = {0.3, -0.7, 0.5};
  double sdT[30] = {0}, spT[4] = {0}, fdT[30];
  for (int r = 0; r < 30; r++)
    for (int a = 0; a < 10; a++)
      for (int k = 0; k < 3; k++) sdT[r] += jac.SDu[r][3 * a + k] * T[k];
  for (int r = 0; r < 4; r++)
    for (int a = 0; a < 10; a++)
      for (int k = 0; k < 3; k++) spT[r] += jac.SDp[r][3 * a + k] * T[k];
  state sp = s, sm = s;
  for (int a = 0; a < 10; a++)
    for (int k = 0; k < 3; k++) {
      sp.dh[a][k] += h * T[k];
      sm.dh[a][k] -= h * T[k];
    }
  CHECK_OK(eval(&ref, &sp, Rup, Rpp, NULL, 0));
  CHECK_OK(eval(&ref, &sm, Rum, Rpm, NULL, 0));
  for (int r = 0; r < 30; r++) fdT[r] = prm.a0 * (Rup[r] - Rum[r]) / (2 * h);
  const double eW = reldiff(sdT, fdT, 30);
  printf("  SDu.T vs a0 dR/dd_hist.T: rel err %.2e; |SDp.T| = %.2e\n", eW, maxabs(spT, 4));
  CHECK(eW <= 1e-6 && maxabs(sdT, 30) > 1e-3, "SDu.T vs a0 dR/dd_hist.T rel error %g", eW);
  CHECK(maxabs(spT, 4) <= 1e-13 * maxabs(&jac.SDp[0][0], 120), "SDp.T = %g", maxabs(spT, 4));
}

/* ---- 2. affine d_f: the ALE kernel equals the fixed-domain kernel on the deformed tet ---- */
static void affine_df(double A[3][3], const double t0[3], double df[10][3]) {
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) df[a][i] = t0[i] + A[i][0] * X[a][0] + A[i][1] * X[a][1] + A[i][2] * X[a][2];
}

static void deformed_table(const double df[10][3]) {
  double xd[4][3];
  for (int v = 0; v < 4; v++)
    for (int i = 0; i < 3; i++) xd[v][i] = xv[v][i] + df[v][i];
  CHECK_OK(fe_tet_p2_eval(xd, &quad, &def));
}

static void test_affine_equivalence(void) {
  state s, s0;
  random_state(&s, 0.0);
  double A[3][3], t0[3];
  for (int i = 0; i < 3; i++) {
    t0[i] = rnd();
    for (int j = 0; j < 3; j++) A[i][j] = 0.2 * rnd();
  }
  affine_df(A, t0, s.df);
  deformed_table(s.df);
  s0 = s;
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) {
      s0.df[a][i] = 0.0;
      s0.dh[a][i] = s.dh[a][i] + prm.a0 * s.df[a][i]; /* same w */
    }
  double Ru[30], Rp[4], Ru0[30], Rp0[4];
  CHECK_OK(eval(&ref, &s, Ru, Rp, &jac, 1));
  CHECK_OK(eval(&def, &s0, Ru0, Rp0, &jac2, 0));
  const double eR = fmax(reldiff(Ru0, Ru, 30), reldiff(Rp0, Rp, 4));
  const double eJ = fmax(reldiff(&jac2.F[0][0], &jac.F[0][0], 900), reldiff(&jac2.Bt[0][0], &jac.Bt[0][0], 120));
  printf("  affine d_f vs deformed tet: residual %.2e, F/Bt %.2e\n", eR, eJ);
  CHECK(eR <= 1e-12, "affine ALE residual vs deformed tet: %g", eR);
  CHECK(eJ <= 1e-12, "affine ALE Jacobian vs deformed tet: %g", eJ);
}

/* ---- 3. fixed domain (d_f = 0, w = 0): a separately written Stokes/Oseen element ---- */
static void test_fixed_domain(void) {
  state s;
  random_state(&s, 0.0);
  memset(s.dh, 0, sizeof(s.dh));
  double Ru[30], Rp[4];
  CHECK_OK(eval(&ref, &s, Ru, Rp, &jac, 1));
  static double Fo[30][30], Bo[4][30], Ro[30], Rpo[4];
  memset(Fo, 0, sizeof(Fo));
  memset(Bo, 0, sizeof(Bo));
  memset(Ro, 0, sizeof(Ro));
  memset(Rpo, 0, sizeof(Rpo));
  const double r = prm.rho, m = prm.mu, sig = prm.a0 / prm.dt;
  for (int q = 0; q < ref.npts; q++) {
    const double *phi = ref.phi2[q], *psi = ref.phi1[q], w = ref.wdx[q];
    const double(*D)[3] = ref.dphi2[q];
    double U[3] = {0}, UH[3] = {0}, GU[3][3] = {{0}}, P = 0;
    for (int a = 0; a < 10; a++)
      for (int i = 0; i < 3; i++) {
        U[i] += phi[a] * s.u[a][i];
        UH[i] += phi[a] * s.uh[a][i];
        for (int j = 0; j < 3; j++) GU[i][j] += s.u[a][i] * D[a][j];
      }
    for (int a = 0; a < 4; a++) P += psi[a] * s.p[a];
    for (int b = 0; b < 10; b++)
      for (int i = 0; i < 3; i++) {
        /* test function v = φ_b e_i: ∇v = e_i ⊗ ∇φ_b, ε(v) = sym */
        double ev[3][3] = {{0}};
        for (int j = 0; j < 3; j++) {
          ev[i][j] += 0.5 * D[b][j];
          ev[j][i] += 0.5 * D[b][j];
        }
        double visc = 0.0, conv = 0.0;
        for (int k = 0; k < 3; k++)
          for (int l = 0; l < 3; l++) visc += 2 * m * 0.5 * (GU[k][l] + GU[l][k]) * ev[k][l];
        for (int k = 0; k < 3; k++) conv += GU[i][k] * U[k];
        Ro[3 * b + i] += w * (r * (sig * U[i] + UH[i] / prm.dt) * phi[b] + r * conv * phi[b] + visc - P * D[b][i]);
        for (int a = 0; a < 10; a++)
          for (int k = 0; k < 3; k++) {
            double eu[3][3] = {{0}};
            for (int j = 0; j < 3; j++) {
              eu[k][j] += 0.5 * D[a][j];
              eu[j][k] += 0.5 * D[a][j];
            }
            double vv = 0.0;
            for (int x = 0; x < 3; x++)
              for (int y = 0; y < 3; y++) vv += 2 * m * eu[x][y] * ev[x][y];
            double cc = (i == k ? sig * phi[a] : 0.0) + phi[a] * GU[i][k];
            if (i == k) cc += U[0] * D[a][0] + U[1] * D[a][1] + U[2] * D[a][2];
            Fo[3 * b + i][3 * a + k] += w * (r * cc * phi[b] + vv);
          }
        for (int a = 0; a < 4; a++) Bo[a][3 * b + i] -= w * psi[a] * D[b][i];
      }
    const double div = GU[0][0] + GU[1][1] + GU[2][2];
    for (int a = 0; a < 4; a++) Rpo[a] -= w * psi[a] * div;
  }
  const double eR = fmax(reldiff(Ro, Ru, 30), reldiff(Rpo, Rp, 4));
  const double eF = reldiff(&Fo[0][0], &jac.F[0][0], 900);
  const double eB = reldiff(&Bo[0][0], &jac.B[0][0], 120);
  printf("  fixed-domain Oseen element: residual %.2e, F %.2e, B %.2e\n", eR, eF, eB);
  CHECK(eR <= 1e-13, "fixed-domain residual %g", eR);
  CHECK(eF <= 1e-13, "fixed-domain F %g", eF);
  CHECK(eB <= 1e-13, "fixed-domain B %g", eB);
}

/* ---- 4. rigid translation of the mesh with matching history (w unchanged) changes nothing ---- */
static void test_translation(void) {
  state s, st;
  random_state(&s, 0.03);
  st = s;
  const double T[3] = {0.4, 1.3, -0.9};
  for (int a = 0; a < 10; a++)
    for (int k = 0; k < 3; k++) {
      st.df[a][k] += T[k];
      st.dh[a][k] -= prm.a0 * T[k];
    }
  double Ru[30], Rp[4], Rt[30], Rpt[4];
  CHECK_OK(eval(&ref, &s, Ru, Rp, &jac, 1));
  CHECK_OK(eval(&ref, &st, Rt, Rpt, &jac2, 1));
  const double eR = fmax(reldiff(Ru, Rt, 30), reldiff(Rp, Rpt, 4));
  const double eJ = fmax(reldiff(&jac.SDu[0][0], &jac2.SDu[0][0], 900), reldiff(&jac.F[0][0], &jac2.F[0][0], 900));
  printf("  rigid translation: residual change %.2e, Jacobian change %.2e\n", eR, eJ);
  CHECK(eR <= 1e-12, "residual not translation invariant: %g", eR);
  CHECK(eJ <= 1e-12, "Jacobian not translation invariant: %g", eJ);
}

/* ---- 5. linear fields on the deformed configuration vs closed-form integrals ---- */
/* Deformed vertices, volume V, centroid c and second moments M = ∫ x xᵀ = V/20 (Σ v vᵀ + s sᵀ). */
static void tet_moments(const double x[4][3], double *V, double c[3], double M[3][3]) {
  double Jm[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) Jm[i][j] = x[j + 1][i] - x[0][i];
  *V = fe_mat3_det(Jm) / 6.0;
  double sum[3] = {0};
  for (int v = 0; v < 4; v++)
    for (int i = 0; i < 3; i++) sum[i] += x[v][i];
  for (int i = 0; i < 3; i++) c[i] = sum[i] / 4.0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double t = sum[i] * sum[j];
      for (int v = 0; v < 4; v++) t += x[v][i] * x[v][j];
      M[i][j] = *V / 20.0 * t;
    }
}

static void test_linear_fields(void) {
  state s;
  random_state(&s, 0.0);
  double B[3][3], t0[3], A[3][3];
  for (int i = 0; i < 3; i++) {
    t0[i] = 0.2 * rnd();
    for (int j = 0; j < 3; j++) {
      B[i][j] = 0.15 * rnd();
      A[i][j] = rnd();
    }
  }
  affine_df(B, t0, s.df);
  double xd[10][3], xvd[4][3];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) xd[a][i] = X[a][i] + s.df[a][i];
  memcpy(xvd, xd, sizeof(xvd));
  double V, c[3], M[3][3];
  tet_moments(xvd, &V, c, M);
  /* u = A x, w = 0, mass part cancelled (u_hist = −a0 u), p = p0 */
  const double p0 = 0.8;
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) {
      s.u[a][i] = A[i][0] * xd[a][0] + A[i][1] * xd[a][1] + A[i][2] * xd[a][2];
      s.uh[a][i] = -prm.a0 * s.u[a][i];
      s.dh[a][i] = -prm.a0 * s.df[a][i];
    }
  for (int a = 0; a < 4; a++) s.p[a] = p0;
  double Ru[30], Rp[4];
  CHECK_OK(eval(&ref, &s, Ru, Rp, NULL, 0));
  /* R_u(x_j e_i) = ρ ∫ (A A x)_i x_j + 2μ sym(A)_ij V − p0 δ_ij V;  R_u(e_i) = ρ (A A c)_i V */
  double AA[3][3];
  fe_mat3_mul(A, A, AA);
  double e1 = 0.0, ex = 0.0, scale = 0.0;
  for (int i = 0; i < 3; i++) {
    double sum = 0.0, ref1 = 0.0;
    for (int b = 0; b < 10; b++) sum += Ru[3 * b + i];
    for (int k = 0; k < 3; k++) ref1 += prm.rho * AA[i][k] * c[k] * V;
    e1 = fmax(e1, fabs(sum - ref1));
    for (int j = 0; j < 3; j++) {
      double sx = 0.0, rx = 0.0;
      for (int b = 0; b < 10; b++) sx += xd[b][j] * Ru[3 * b + i];
      for (int k = 0; k < 3; k++) rx += prm.rho * AA[i][k] * M[k][j];
      rx += prm.mu * (A[i][j] + A[j][i]) * V - (i == j ? p0 * V : 0.0);
      ex = fmax(ex, fabs(sx - rx));
      scale = fmax(scale, fabs(rx));
    }
  }
  printf("  linear u on affine-deformed tet: |R(e_i) - exact| %.2e, |R(x_j e_i) - exact| %.2e (scale %.2e)\n", e1,
         ex, scale);
  CHECK(e1 <= 1e-12 * scale, "R_u(e_i) vs closed form: %g", e1);
  CHECK(ex <= 1e-12 * scale, "R_u(x_j e_i) vs closed form: %g", ex);
  /* Σ_a R_p = −tr A · V */
  const double trA = A[0][0] + A[1][1] + A[2][2];
  const double sp = Rp[0] + Rp[1] + Rp[2] + Rp[3];
  CHECK(fabs(sp + trA * V) <= 1e-13 * fabs(trA * V) + 1e-15, "sum Rp = %.15g, expected %.15g", sp, -trA * V);

  /* energies: ½ρ ∫|Ax|² = ½ρ tr(A M Aᵀ), 2μ |sym A|² V */
  double ek, ed, ekx = 0.0, edx = 0.0;
  CHECK_OK(fluid_element_energy(&prm, &ref, s.u, s.df, &ek, &ed));
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++) {
      for (int l = 0; l < 3; l++) ekx += 0.5 * prm.rho * A[i][k] * M[k][l] * A[i][l];
      const double e = 0.5 * (A[i][k] + A[k][i]);
      edx += 2 * prm.mu * e * e * V;
    }
  printf("  energy: kinetic rel err %.2e, dissipation rel err %.2e\n", fabs(ek - ekx) / ekx, fabs(ed - edx) / edx);
  CHECK(fabs(ek - ekx) <= 1e-12 * ekx, "kinetic energy %.15g vs %.15g", ek, ekx);
  CHECK(fabs(ed - edx) <= 1e-12 * edx, "dissipation %.15g vs %.15g", ed, edx);

  /* divergence-free linear u on a curved (quadratic d_f) configuration: R_p = 0 */
  random_state(&s, 0.03);
  A[2][2] = -A[0][0] - A[1][1];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) xd[a][i] = X[a][i] + s.df[a][i];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) s.u[a][i] = A[i][0] * xd[a][0] + A[i][1] * xd[a][1] + A[i][2] * xd[a][2];
  CHECK_OK(eval(&ref, &s, Ru, Rp, NULL, 0));
  printf("  divergence-free linear u, curved element: max |Rp| %.2e\n", maxabs(Rp, 4));
  CHECK(maxabs(Rp, 4) <= 1e-14 * ref.volume * maxabs(&A[0][0], 9) * 10, "Rp = %g for div u = 0", maxabs(Rp, 4));
  /* and a constant u with w = 0, u_hist = −a0 u, p = 0 gives R_u = 0 on the curved element */
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) {
      s.u[a][i] = t0[i] + 1.0;
      s.uh[a][i] = -prm.a0 * s.u[a][i];
      s.dh[a][i] = -prm.a0 * s.df[a][i];
    }
  for (int a = 0; a < 4; a++) s.p[a] = 0.0;
  CHECK_OK(eval(&ref, &s, Ru, Rp, NULL, 0));
  printf("  constant u, w = 0: max |Ru| %.2e, max |Rp| %.2e\n", maxabs(Ru, 30), maxabs(Rp, 4));
  CHECK(maxabs(Ru, 30) <= 1e-13 && maxabs(Rp, 4) <= 1e-13, "constant u: Ru %g Rp %g", maxabs(Ru, 30),
        maxabs(Rp, 4));
}

/* ---- 6. errors ---- */
static void test_errors(void) {
  state s;
  random_state(&s, 0.0);
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) s.df[a][i] = -2.0 * X[a][i]; /* x = −x̂: F = −I, J = −1 */
  double Ru[30], Rp[4];
  int st = eval(&ref, &s, Ru, Rp, NULL, 0);
  CHECK(st == UTIL_ERR_SOLVER, "inverted map: status %d", st);
  CHECK(strstr(util_error_message(), "ALE map inverted (J = -1") != NULL, "message: %s", util_error_message());
  double ek, ed;
  st = fluid_element_energy(&prm, &ref, s.u, s.df, &ek, &ed);
  CHECK(st == UTIL_ERR_SOLVER, "energy on inverted map: status %d", st);
  fluid_params bad = prm;
  bad.dt = 0.0;
  memset(s.df, 0, sizeof(s.df));
  st = fluid_element(&bad, &ref, s.u, s.p, s.df, s.uh, s.dh, Ru, Rp, NULL, 0);
  CHECK(st == UTIL_ERR_INPUT && strstr(util_error_message(), "dt") != NULL, "dt = 0: status %d (%s)", st,
        util_error_message());
  util_error_clear();
}

/* ---- 7. Neumann face load ---- */
static void test_neumann(void) {
  fe_quad qt;
  fe_tri_p2_table tri;
  CHECK_OK(fe_quad_tri(FLUID_QUAD_DEGREE, &qt));
  const double p_in = 2.5;
  double maxv = 0.0, maxe = 0.0, etot = 0.0, eout = 1e300;
  for (int f = 0; f < 4; f++) {
    double xf[3][3];
    for (int v = 0; v < 3; v++) memcpy(xf[v], xv[fe_tet_face[f][v]], sizeof(xf[v]));
    CHECK_OK(fe_tri_p2_eval(xf, &qt, &tri));
    double Rf[18];
    fluid_neumann_face(&tri, p_in, Rf);
    const double *n = tri.geom.n;
    for (int c = 0; c < 3; c++) {
      double tot = 0.0;
      for (int a = 0; a < 6; a++) tot += Rf[3 * a + c];
      etot = fmax(etot, fabs(tot - p_in * tri.area * n[c]));
      for (int a = 0; a < 3; a++) maxv = fmax(maxv, fabs(Rf[3 * a + c])); /* ∫ vertex P2 = 0 */
      for (int a = 3; a < 6; a++) maxe = fmax(maxe, fabs(Rf[3 * a + c] - p_in * tri.area / 3.0 * n[c]));
    }
    /* the load pushes outward: Rf·(face centroid − opposite vertex) > 0 */
    double out = 0.0;
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) out += Rf[3 * a + c] * (tri.x[0][c] - xv[f][c]);
    eout = fmin(eout, out);
  }
  printf("  Neumann: |total - p A n| %.2e, vertex loads %.2e, edge loads - pAn/3 %.2e\n", etot, maxv, maxe);
  CHECK(etot <= 1e-14, "total face force error %g", etot);
  CHECK(maxv <= 1e-14, "vertex loads not zero: %g", maxv);
  CHECK(maxe <= 1e-14, "edge loads error %g", maxe);
  CHECK(eout > 0, "face load not along the outward normal");
}

/* ---- 8. stress, traction and wall shear stress ---- */
/* x(xi) = x̂(xi) + d_f(x̂(xi)) */
static void deformed_point(const double df[10][3], const double xi[3], double x[3]) {
  double phi[10];
  fe_tet_p2_basis(xi, phi, NULL);
  fe_tet_map(&ref.geom, xi, x);
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) x[i] += phi[a] * df[a][i];
}

static void test_traction(void) {
  state s;
  random_state(&s, 0.0);
  double B[3][3], t0[3], A[3][3], g[3];
  for (int i = 0; i < 3; i++) {
    t0[i] = 0.2 * rnd();
    g[i] = rnd();
    for (int j = 0; j < 3; j++) {
      B[i][j] = 0.15 * rnd();
      A[i][j] = rnd();
    }
  }
  affine_df(B, t0, s.df);
  double xd[10][3];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) xd[a][i] = X[a][i] + s.df[a][i];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) s.u[a][i] = A[i][0] * xd[a][0] + A[i][1] * xd[a][1] + A[i][2] * xd[a][2];
  for (int a = 0; a < 4; a++) s.p[a] = 0.5 + fe_vec3_dot(g, xd[a]); /* p = 0.5 + g·x */
  double es = 0.0, en = 0.0, et = 0.0, ew = 0.0;
  for (int f = 0; f < 4; f++) {
    double xf[3][3];
    fe_tri_geom tg;
    for (int v = 0; v < 3; v++) memcpy(xf[v], xd[fe_tet_face[f][v]], sizeof(xf[v]));
    CHECK_OK(fe_tri_geometry(xf, &tg));
    const double sp[2] = {0.2 + 0.1 * f, 0.3};
    double xi[3], x[3], n[3], t[3], w[3], sig[3][3];
    fe_tet_face_point(f, sp, xi);
    deformed_point(s.df, xi, x);
    CHECK_OK(fluid_stress_at(&prm, &ref.geom, xi, s.u, s.p, s.df, sig));
    const double px = 0.5 + fe_vec3_dot(g, x);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        es = fmax(es, fabs(sig[i][j] - (prm.mu * (A[i][j] + A[j][i]) - (i == j ? px : 0.0))));
    CHECK_OK(fluid_face_traction(&prm, &ref.geom, f, sp, s.u, s.p, s.df, n, t, w));
    double sn[3];
    fe_mat3_vec(sig, tg.n, sn);
    for (int i = 0; i < 3; i++) {
      en = fmax(en, fabs(n[i] - tg.n[i]));
      et = fmax(et, fabs(t[i] - sn[i]));
      ew = fmax(ew, fabs(w[i] - (sn[i] - fe_vec3_dot(sn, tg.n) * tg.n[i])));
    }
  }
  printf("  stress/traction (affine): sigma %.2e, normal %.2e, traction %.2e, wss %.2e\n", es, en, et, ew);
  CHECK(es <= 1e-13 && en <= 1e-13 && et <= 1e-13 && ew <= 1e-13, "stress %g normal %g traction %g wss %g", es, en,
        et, ew);

  /* curved element: the deformed normal is orthogonal to finite-difference tangents of the deformed face */
  random_state(&s, 0.03);
  double worst = 0.0;
  for (int f = 0; f < 4; f++) {
    const double sp[2] = {0.25, 0.35};
    double n[3], w[3], xi[3], xp[3], xm[3];
    CHECK_OK(fluid_face_traction(&prm, &ref.geom, f, sp, s.u, s.p, s.df, n, NULL, w));
    CHECK(fabs(fe_vec3_dot(n, n) - 1.0) < 1e-14, "normal not unit");
    CHECK(fabs(fe_vec3_dot(w, n)) < 1e-12 * (1 + maxabs(w, 3)), "wss not tangential");
    for (int d = 0; d < 2; d++) {
      double s1[2] = {sp[0], sp[1]}, s2[2] = {sp[0], sp[1]}, tan[3];
      s1[d] += 1e-6;
      s2[d] -= 1e-6;
      fe_tet_face_point(f, s1, xi);
      deformed_point(s.df, xi, xp);
      fe_tet_face_point(f, s2, xi);
      deformed_point(s.df, xi, xm);
      for (int i = 0; i < 3; i++) tan[i] = xp[i] - xm[i];
      worst = fmax(worst, fabs(fe_vec3_dot(n, tan)) / sqrt(fe_vec3_dot(tan, tan)));
    }
    /* outward: n points away from the opposite vertex */
    double xo[3], xc[3];
    deformed_point(s.df, fe_tet_p2_nodes[f], xo);
    fe_tet_face_point(f, sp, xi);
    deformed_point(s.df, xi, xc);
    double dv[3] = {xc[0] - xo[0], xc[1] - xo[1], xc[2] - xo[2]};
    CHECK(fe_vec3_dot(n, dv) > 0, "face %d normal not outward", f);
  }
  printf("  curved face normal vs FD tangents: max |n.t|/|t| %.2e\n", worst);
  CHECK(worst <= 1e-8, "deformed normal not orthogonal to the face: %g", worst);
  CHECK(fluid_face_traction(&prm, &ref.geom, 4, (const double[2]){0.2, 0.2}, s.u, s.p, s.df, NULL, NULL, NULL) ==
            UTIL_ERR_INPUT,
        "face 4 accepted");
  util_error_clear();
}

int main(void) {
  setup_reference();
  test_fd_jacobian();
  test_affine_equivalence();
  test_fixed_domain();
  test_translation();
  test_linear_fields();
  test_errors();
  test_neumann();
  test_traction();
  printf("%d passed, %d failed\n", n_pass, n_fail);
  return n_fail ? 1 : 0;
}
