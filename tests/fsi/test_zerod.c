/* 0D outlet models (fsi/zerod.h, docs/formulation-fluid.md "0D outlets") against analytic and independent
 * solutions, driven by a prescribed flow Q(t) with the solver's time scheme (BDF1 for the first step, then
 * BDF2, fsi/timeint.h):
 *   1. resistance: P = R Q + Pd exactly (alpha = R, beta = Pd to 1e-14);
 *   2. rcr with constant Q from Pc(0) = P0: P(t) = Q (Rp + Rd) + Pd + (P0 - Pd - Q Rd) exp(-t/(Rd C)); the error at
 *      T = 2 Rd C for dt = T/20 .. T/320 has order >= 1.9; P^{n+1} = alpha Q + beta equals c.x^{n+1} + r Q + s
 *      (the elimination is exact, 1e-12); without p0 the initial state is the steady state Pd + Rd Q0;
 *   3. coronary (Kim et al. 2010) with Pim(t) = A sin^2(pi t / T) and Q(t) = Q0 (1 + sin(2 pi t / T)) against an
 *      RK4 integration of the circuit's own equations (written here from the circuit, not from zerod.c's
 *      matrices) with 20000 steps: order >= 1.9 in dt, and the steady state for Q0 with Pim = 0 balances all
 *      flows (P1 - P2 = Ram Q0, P2 - Pv = Rv Q0);
 *   4. energy: with Pd = Pv = Pim = 0 the discrete energy law of BDF1 and BDF2 (G-norm) holds step by step to 1e-10
 *      (test_energy: work = stored change + resistor dissipation + the scheme's numerical dissipation >= 0);
 *   5. Woodbury (precond/facsi.h facsi_woodbury_coeffs): (M + U A U^T)^-1 x = M^-1 x - M^-1 U c for a random
 *      5 x 5 M and rank 2, to 1e-12 relative. */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi/zerod.h"
#include "lamina_test.h"
#include "precond/facsi.h"
#include "test_must.h"
#include "util/util.h"

/* BDF1 first step, then BDF2 (the solver's default scheme). */
static void bdf_of_step(int n, double dt, timeint_bdf *b) { TEST_MUST(timeint_bdf_init(n == 0 ? 1 : 2, dt, b)); }

typedef double (*flow_fn)(double t);
typedef double (*drive_fn)(double t);

/* March kind k from x0 with flow Q(t) and drive w(t) to T in nsteps; returns P(T); optional energy sums. */
static double march(const fsi_zerod_kind *k, const fsi_zerod_params *p, const double *x0, flow_fn Q, drive_fn w,
                    double T, int nsteps, double *x_end, double *work, double *diss) {
  double xn[2] = {x0[0], x0[1]}, xnm1[2] = {x0[0], x0[1]}, xnew[2] = {0, 0}, dt = T / nsteps, P = 0;
  if (work) *work = 0, *diss = 0;
  for (int n = 0; n < nsteps; n++) {
    timeint_bdf b;
    bdf_of_step(n, dt, &b);
    double t = (n + 1) * dt, q = Q(t), wv = w ? w(t) : 0.0, alpha, beta;
    fsi_zerod_step(k, p, &b, wv, xn, xnm1, &alpha, &beta);
    fsi_zerod_advance(k, p, &b, wv, xn, xnm1, q, xnew);
    P = alpha * q + beta;
    double Pc = fsi_zerod_pressure(k, p, wv, xnew, q);
    EXPECT(fabs(P - Pc) <= 1e-12 * fmax(1.0, fabs(P)), "%s step %d: alpha Q + beta = %.15g, c.x + r Q + s = %.15g",
           k->name, n, P, Pc);
    if (work) *work += dt * P * q, *diss += dt * fsi_zerod_dissipation(k, p, wv, xnew, q);
    for (int i = 0; i < 2; i++) xnm1[i] = xn[i], xn[i] = xnew[i];
  }
  if (x_end) x_end[0] = xn[0], x_end[1] = xn[1];
  return P;
}

static double order(double e1, double e2) { return log(e1 / e2) / log(2.0); }

/* ---- 1. resistance ---- */
static double q_const(double t) {
  (void)t;
  return 5.0;
}
static void test_resistance(void) {
  const fsi_zerod_kind *k = fsi_zerod_kind_find("resistance");
  EXPECT_TRUE(k && k->nstate == 0);
  fsi_zerod_params p = {.r = 1200, .pd = 80};
  timeint_bdf b;
  TEST_MUST(timeint_bdf_init(2, 1e-3, &b));
  double alpha, beta, x[2] = {0, 0};
  fsi_zerod_step(k, &p, &b, 0, x, x, &alpha, &beta);
  EXPECT(fabs(alpha - 1200) <= 1e-14 * 1200 && fabs(beta - 80) <= 1e-14 * 80, "alpha %.17g beta %.17g", alpha, beta);
  printf("resistance: alpha %.17g (R 1200), beta %.17g (Pd 80)\n", alpha, beta);
}

/* ---- 2. rcr ---- */
static const double RP = 100, C = 1e-3, RD = 1000, PD = 40, P0 = 900, QC = 5.0;
static void test_rcr(void) {
  const fsi_zerod_kind *k = fsi_zerod_kind_find("rcr");
  fsi_zerod_params p = {.rp = RP, .c = C, .rd = RD, .pd = PD, .p0 = P0, .given = CONFIG_BOUNDARY_P0};
  double tau = RD * C, T = 2 * tau, err[5];
  double exact = QC * (RP + RD) + PD + (P0 - PD - QC * RD) * exp(-T / tau);
  double x0[2];
  fsi_zerod_initial(k, &p, 0, 0, x0);
  EXPECT(x0[0] == P0, "p0 given: Pc(0) = %g, want %g", x0[0], P0);
  for (int l = 0; l < 5; l++) {
    int n = 20 << l;
    double P = march(k, &p, x0, q_const, NULL, T, n, NULL, NULL, NULL);
    err[l] = fabs(P - exact);
    printf("rcr: dt = T/%d: P(T) = %.12g (exact %.12g), error %.3e%s", n, P, exact, err[l], l ? "" : "\n");
    if (l) printf(", order %.3f\n", order(err[l - 1], err[l]));
  }
  for (int l = 2; l < 5; l++) EXPECT(order(err[l - 1], err[l]) >= 1.9, "rcr order %.3f at level %d", order(err[l - 1], err[l]), l);
  fsi_zerod_params q = p;
  q.given = 0; /* initialise from flow: the steady state for Q0 */
  fsi_zerod_initial(k, &q, 0, QC, x0);
  EXPECT(fabs(x0[0] - (PD + RD * QC)) <= 1e-12 * x0[0], "steady Pc %.15g, want %.15g", x0[0], PD + RD * QC);
}

/* ---- 3. coronary ---- */
static const double RA = 300, RAM = 500, RV = 800, CA = 2e-4, CIM = 8e-4, PV = 30, TC = 1.0, Q0 = 4.0, AIM = 2000;
static double q_cor(double t) { return Q0 * (1 + sin(2 * M_PI * t / TC)); }
static double pim(double t) { return AIM * pow(sin(M_PI * t / TC), 2); }
static double dpim(double t) { return AIM * 2 * sin(M_PI * t / TC) * cos(M_PI * t / TC) * M_PI / TC; }

/* The circuit in its node pressures P1, P2: Ca P1' = Q - (P1 - P2)/Ram, Cim (P2 - Pim)' = (P1 - P2)/Ram - (P2 - Pv)/Rv. */
static void circuit(double t, const double y[2], double dy[2]) {
  double qm = (y[0] - y[1]) / RAM, qv = (y[1] - PV) / RV;
  dy[0] = (q_cor(t) - qm) / CA;
  dy[1] = (qm - qv) / CIM + dpim(t);
}
static void rk4(double T, int n, double y[2]) {
  double h = T / n;
  for (int i = 0; i < n; i++) {
    double t = i * h, k1[2], k2[2], k3[2], k4[2], z[2];
    circuit(t, y, k1);
    for (int j = 0; j < 2; j++) z[j] = y[j] + 0.5 * h * k1[j];
    circuit(t + 0.5 * h, z, k2);
    for (int j = 0; j < 2; j++) z[j] = y[j] + 0.5 * h * k2[j];
    circuit(t + 0.5 * h, z, k3);
    for (int j = 0; j < 2; j++) z[j] = y[j] + h * k3[j];
    circuit(t + h, z, k4);
    for (int j = 0; j < 2; j++) y[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
  }
}

static void test_coronary(void) {
  const fsi_zerod_kind *k = fsi_zerod_kind_find("coronary");
  EXPECT_TRUE(k && k->nstate == 2 && k->uses_waveform);
  fsi_zerod_params p = {.ra = RA, .ram = RAM, .rv = RV, .ca = CA, .cim = CIM, .pv = PV, .p0 = 600,
                        .given = CONFIG_BOUNDARY_P0};
  double x0[2];
  fsi_zerod_initial(k, &p, pim(0), 0, x0); /* P1 = P2 = p0 */
  double y[2] = {600, 600}, T = 0.8 * TC;
  rk4(T, 20000, y);
  double exact = y[0] + RA * q_cor(T), err[5];
  for (int l = 0; l < 5; l++) {
    int n = 25 << l;
    double xe[2];
    double P = march(k, &p, x0, q_cor, pim, T, n, xe, NULL, NULL);
    err[l] = fabs(P - exact) + fabs(xe[1] + pim(T) - y[1]);
    printf("coronary: dt = T/%d: P(T) = %.10g (RK4 %.10g), P2 %.10g (RK4 %.10g), error %.3e%s", n, P, exact,
           xe[1] + pim(T), y[1], err[l], l ? "" : "\n");
    if (l) printf(", order %.3f\n", order(err[l - 1], err[l]));
  }
  for (int l = 2; l < 5; l++)
    EXPECT(order(err[l - 1], err[l]) >= 1.9, "coronary order %.3f at level %d", order(err[l - 1], err[l]), l);
  fsi_zerod_params q = p;
  q.given = 0;
  fsi_zerod_initial(k, &q, 0.0, Q0, x0);
  double P1 = x0[0], P2 = x0[1]; /* Pim = 0 */
  EXPECT(fabs(P1 - P2 - RAM * Q0) <= 1e-10 * P1 && fabs(P2 - PV - RV * Q0) <= 1e-10 * P1,
         "steady state P1 %.12g P2 %.12g: P1-P2 %.12g (Ram Q0 %g), P2-Pv %.12g (Rv Q0 %g)", P1, P2, P1 - P2, RAM * Q0,
         P2 - PV, RV * Q0);
}

/* ---- 4. energy ---- */
/* With Pd = Pv = Pim = 0 every kind satisfies, step by step, P Q = x.M dx/dt + D(x, Q) (zerod.h (Z1): c = e and
 * D = r Q^2 - x.A x), so with the BDF derivative the discrete energy law is exact:
 *   BDF1: dt P Q = E(x^{n+1}) - E(x^n) + dt D + 1/2 |x^{n+1} - x^n|_M^2,
 *   BDF2: dt P Q = E_G^{n+1} - E_G^n + dt D + 1/4 |x^{n+1} - 2 x^n + x^{n-1}|_M^2,
 *         E_G^{n+1} = 1/2 [E(x^{n+1}) + E(2 x^{n+1} - x^n)]  (the G-norm, docs/verification-physics.md). */
static double energy_of(const fsi_zerod_kind *k, const fsi_zerod_params *p, const double *a, const double *b, int g) {
  if (!g) return fsi_zerod_stored(k, p, 0, a);
  double c[2] = {2 * a[0] - b[0], 2 * a[1] - b[1]};
  return 0.5 * (fsi_zerod_stored(k, p, 0, a) + fsi_zerod_stored(k, p, 0, c));
}
static void test_energy(void) {
  const char *names[2] = {"rcr", "coronary"};
  for (int i = 0; i < 2; i++) {
    const fsi_zerod_kind *k = fsi_zerod_kind_find(names[i]);
    fsi_zerod_params p = {.rp = RP, .c = C, .rd = RD, .ra = RA, .ram = RAM, .rv = RV, .ca = CA, .cim = CIM, .p0 = 500,
                          .given = CONFIG_BOUNDARY_P0};
    double xn[2], xnm1[2], x[2], dt = 0.01, worst = 0, work = 0;
    fsi_zerod_initial(k, &p, 0, 0, xn);
    memcpy(xnm1, xn, sizeof xn);
    for (int n = 0; n < 100; n++) {
      timeint_bdf b;
      bdf_of_step(n, dt, &b);
      double q = q_cor((n + 1) * dt), alpha, beta;
      fsi_zerod_step(k, &p, &b, 0, xn, xnm1, &alpha, &beta);
      fsi_zerod_advance(k, &p, &b, 0, xn, xnm1, q, x);
      int g = n > 0;
      double w = dt * (alpha * q + beta) * q, D = dt * fsi_zerod_dissipation(k, &p, 0, x, q);
      double dE = energy_of(k, &p, x, xn, g) - energy_of(k, &p, xn, xnm1, g);
      double d[2] = {g ? x[0] - 2 * xn[0] + xnm1[0] : x[0] - xn[0], g ? x[1] - 2 * xn[1] + xnm1[1] : x[1] - xn[1]};
      double N = (g ? 0.5 : 1.0) * fsi_zerod_stored(k, &p, 0, d); /* 1/2 |d|_M^2 (BDF1), 1/4 |d|_M^2 (BDF2) */
      double r = fabs(w - dE - D - N) / (fabs(w) + fabs(dE) + D + N);
      worst = fmax(worst, r), work += w;
      memcpy(xnm1, xn, sizeof xn);
      memcpy(xn, x, sizeof x);
    }
    printf("%s energy: 100 steps, work %.6e; largest |work - dE - dissipated - numerical| / (sum of their sizes) of a step %.3e\n",
           names[i], work, worst);
    EXPECT(worst <= 1e-10, "%s discrete energy law violated by %.3e", names[i], worst);
  }
}

/* ---- 5. Woodbury ---- */
static void solve5(double M[5][5], const double *b, double *x) {
  double a[5][6];
  for (int i = 0; i < 5; i++) {
    for (int j = 0; j < 5; j++) a[i][j] = M[i][j];
    a[i][5] = b[i];
  }
  for (int p = 0; p < 5; p++)
    for (int i = p + 1; i < 5; i++) {
      double m = a[i][p] / a[p][p];
      for (int j = p; j < 6; j++) a[i][j] -= m * a[p][j];
    }
  for (int i = 4; i >= 0; i--) {
    double s = a[i][5];
    for (int j = i + 1; j < 5; j++) s -= a[i][j] * x[j];
    x[i] = s / a[i][i];
  }
}
static void test_woodbury(void) {
  double M[5][5], U[2][5], alpha[2] = {3.0, 0.7}, x[5], Mx[5], Z[2][5], W[4], w[2], c[2];
  srand(5);
  for (int i = 0; i < 5; i++) {
    x[i] = rand() / (double)RAND_MAX;
    for (int j = 0; j < 5; j++) M[i][j] = (i == j ? 6.0 : 0.0) + rand() / (double)RAND_MAX;
    for (int k = 0; k < 2; k++) U[k][i] = rand() / (double)RAND_MAX - 0.5;
  }
  solve5(M, x, Mx);
  for (int k = 0; k < 2; k++) solve5(M, U[k], Z[k]);
  for (int i = 0; i < 2; i++) {
    w[i] = 0;
    for (int r = 0; r < 5; r++) w[i] += U[i][r] * Mx[r];
    for (int j = 0; j < 2; j++) {
      W[i * 2 + j] = 0;
      for (int r = 0; r < 5; r++) W[i * 2 + j] += U[i][r] * Z[j][r];
    }
  }
  TEST_MUST(facsi_woodbury_coeffs(2, alpha, W, w, c));
  double Mf[5][5], y[5], err = 0, nrm = 0;
  for (int i = 0; i < 5; i++)
    for (int j = 0; j < 5; j++) Mf[i][j] = M[i][j] + alpha[0] * U[0][i] * U[0][j] + alpha[1] * U[1][i] * U[1][j];
  solve5(Mf, x, y);
  for (int i = 0; i < 5; i++) {
    double yi = Mx[i] - Z[0][i] * c[0] - Z[1][i] * c[1];
    err = fmax(err, fabs(yi - y[i])), nrm = fmax(nrm, fabs(y[i]));
  }
  printf("woodbury: max error %.3e (|y| %.3e)\n", err, nrm);
  EXPECT(err <= 1e-12 * nrm, "woodbury error %.3e", err);
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  test_resistance();
  test_rcr();
  test_coronary();
  test_energy();
  test_woodbury();
  if (fails) fprintf(stderr, "%d failure(s)\n", fails);
  util_finalize();
  return fails ? 1 : 0;
}
