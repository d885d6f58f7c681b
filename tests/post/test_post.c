/* Tests of the derived outputs (fsi/post.h, docs/output.md "Derived fields", docs/verification-physics.md
 * "Derived outputs").
 *
 *   test_post input    output.cycle not a multiple of time.dt: UTIL_ERR_INPUT naming the key and values
 *   test_post eig      symmetric 3x3 eigen-solver: 2000 random matrices over 12 decades of scale,
 *                      ||Q L Q^T - A||_F <= 1e-12 ||A||_F, ||Q^T Q - I|| <= 1e-12, descending order; matrices
 *                      with known double / triple / near-double eigenvalues to 1e-12 ||A||
 *   test_post cycle    TAWSS/OSI of a prescribed tau(t) = (a + b cos 2 pi t / T) e against the closed form,
 *                      error within the trapezoid bound at 50, 200, 800 steps per cycle; OSI = 0 for a
 *                      steady tau, OSI = 1/2 for a zero-mean tau; the second cycle equals the first
 *   test_post strain   the Lame displacement u_r = A r + B / r interpolated into d_s on the tube mesh
 *                      (refinement 1, 2, 3): eps_rr, eps_tt, eps_zz and gamma_max = 2B/r^2 at the tet
 *                      centroids, max error / max eps_tt decreasing with order >= 1.8
 *   test_post wss      Poiseuille u_z = U (1 - r^2/R^2), p = p0 - 4 mu U z / R^2 interpolated into u, p on the
 *                      tube (refinement 1, 2, 3, 4): |tau_w| = (2 mu U / R) cos(pi / n_circ) on every triangle
 *                      (the polygonal Gamma; 1e-9), within 1% of 2 mu U / R at the finest level, error order
 *                      >= 1.9, tau_w along +e_z (the flow); d_f = s x scales tau_w by 1/(1+s) and d_f = const leaves it
 *                      unchanged (ALE, 1e-10); on 2 ranks with partition.method=block (fluid and wall
 *                      tets on different ranks) the same numbers through the cross-rank exchange */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi/post.h"
#include "util/util.h"
#include "lamina_test.h"
#include "test_must.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return ((double)(*s >> 11) / 9007199254740992.0) * 2 - 1;
}

/* ---- eigen-solver --------------------------------------------------------------------------------- */
static double frob(const double a[3][3]) {
  double s = 0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) s += a[i][j] * a[i][j];
  return sqrt(s);
}

/* Random rotation: Gram-Schmidt of three random vectors. */
static void random_rotation(unsigned long long *seed, double q[3][3]) {
  double v[3][3];
  for (;;) {
    for (int k = 0; k < 3; k++)
      for (int i = 0; i < 3; i++) v[k][i] = urand(seed);
    int ok = 1;
    for (int k = 0; k < 3 && ok; k++) {
      for (int j = 0; j < k; j++) {
        double d = fe_vec3_dot(v[k], v[j]);
        for (int i = 0; i < 3; i++) v[k][i] -= d * v[j][i];
      }
      double n = sqrt(fe_vec3_dot(v[k], v[k]));
      if (n < 1e-3) ok = 0;
      for (int i = 0; i < 3; i++) v[k][i] /= n;
    }
    if (ok) break;
  }
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++) q[i][k] = v[k][i];
}

/* Reconstruction and orthogonality errors of the decomposition of a (relative to ||a||_F). */
static void eig_errors(const double a[3][3], const double lam[3], const double q[3][3], double *rec, double *orth) {
  double r[3][3], o[3][3], na = frob(a);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      r[i][j] = -a[i][j];
      o[i][j] = i == j ? -1 : 0;
      for (int k = 0; k < 3; k++) r[i][j] += q[i][k] * lam[k] * q[j][k], o[i][j] += q[k][i] * q[k][j];
    }
  *rec = na > 0 ? frob(r) / na : frob(r);
  *orth = frob(o);
}

static void test_eig(void) {
  unsigned long long seed = 12345;
  double worst_rec = 0, worst_orth = 0;
  int worst_sweeps = 0, order_bad = 0;
  for (int n = 0; n < 2000; n++) {
    double scale = pow(10.0, -6 + 12.0 * (n % 13) / 12.0), a[3][3], lam[3], q[3][3], rec, orth;
    for (int i = 0; i < 3; i++)
      for (int j = i; j < 3; j++) a[i][j] = a[j][i] = scale * urand(&seed);
    int sw = fsi_post_eig_sym3(a, lam, q);
    eig_errors(a, lam, q, &rec, &orth);
    worst_rec = fmax(worst_rec, rec), worst_orth = fmax(worst_orth, orth);
    if (sw > worst_sweeps) worst_sweeps = sw;
    order_bad += !(lam[0] >= lam[1] && lam[1] >= lam[2]);
  }
  printf("eig: 2000 random symmetric matrices: max ||QLQ^T - A||/||A|| %.3e, max ||Q^TQ - I|| %.3e, sweeps <= %d\n",
         worst_rec, worst_orth, worst_sweeps);
  EXPECT(worst_rec <= 1e-12, "reconstruction error %.3e > 1e-12", worst_rec);
  EXPECT(worst_orth <= 1e-12, "orthogonality error %.3e > 1e-12", worst_orth);
  EXPECT(order_bad == 0, "%d decompositions not in descending order", order_bad);
  EXPECT(worst_sweeps < 50, "Jacobi did not converge (%d sweeps)", worst_sweeps);
  /* known spectra, including repeated and nearly repeated eigenvalues, in random bases */
  static const double spec[][3] = {{2, 1, 1},    {1, 1, -3},  {5, 5, 5},          {0, 0, 0},
                                   {1, 0, 0},    {1e-8, 0, -1e-8}, {1 + 1e-10, 1, -2}, {3, -1e-14, -1e-14}};
  double worst = 0;
  for (size_t s = 0; s < sizeof spec / sizeof spec[0]; s++)
    for (int rep = 0; rep < 20; rep++) {
      double q0[3][3], a[3][3] = {{0}}, lam[3], q[3][3], rec, orth, na = 0;
      random_rotation(&seed, q0);
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
          for (int k = 0; k < 3; k++) a[i][j] += q0[i][k] * spec[s][k] * q0[j][k];
      (void)fsi_post_eig_sym3(a, lam, q);
      eig_errors(a, lam, q, &rec, &orth);
      for (int k = 0; k < 3; k++) na = fmax(na, fabs(spec[s][k]));
      double e = 0;
      for (int k = 0; k < 3; k++) e = fmax(e, fabs(lam[k] - spec[s][k]));
      e = na > 0 ? e / na : e;
      worst = fmax(worst, fmax(e, fmax(rec, orth)));
      EXPECT(e <= 1e-12 && rec <= 1e-12 && orth <= 1e-12,
             "spectrum (%g, %g, %g): eigenvalue error %.3e, reconstruction %.3e, orthogonality %.3e", spec[s][0],
             spec[s][1], spec[s][2], e, rec, orth);
    }
  printf("eig: repeated / near-repeated spectra: worst relative error %.3e\n", worst);
  double gm, pr[3], eps[3][3] = {{0.01, 0.002, 0}, {0.002, -0.003, 0}, {0, 0, 0.004}};
  fsi_post_principal(eps, pr, &gm);
  double c = 0.5 * (0.01 - 0.003), r = sqrt(0.25 * 0.013 * 0.013 + 0.002 * 0.002);
  EXPECT(fabs(pr[0] - (c + r)) < 1e-15 && fabs(pr[1] - 0.004) < 1e-15 && fabs(pr[2] - (c - r)) < 1e-15 &&
             fabs(gm - 2 * r) < 1e-15,
         "principal strains (%.17g %.17g %.17g), gamma %.17g vs (%.17g 0.004 %.17g), %.17g", pr[0], pr[1], pr[2], gm,
         c + r, c - r, 2 * r);
}

/* ---- cycle accumulator -------------------------------------------------------------------------- */
/* int_0^T |a + b cos(2 pi t/T)| dt for 0 < a < b: the positive part |phi| < phi0 = acos(-a/b). */
static double abs_integral(double a, double b, double T) {
  double phi0 = acos(-a / b);
  return T / (2 * M_PI) * (4 * a * phi0 + 4 * b * sin(phi0) - 2 * M_PI * a);
}

static void test_cycle(void) {
  const double a = 1.0, b = 2.0, T = 0.8, w = 2 * M_PI / T;
  const double e[3][3] = {{0, 0, 1}, {1, 0, 0}, {0.70710678118654752, 0.70710678118654752, 0}};
  const double tawss = abs_integral(a, b, T) / T, osi = 0.5 * (1 - a * T / abs_integral(a, b, T));
  printf("cycle: a = %g, b = %g, T = %g: TAWSS %.10f, OSI %.10f (closed form)\n", a, b, T, tawss, osi);
  EXPECT(osi > 0.05 && osi < 0.45, "the test case should have OSI inside (0, 1/2): %g", osi);
  double prev[2] = {0, 0};
  for (int lev = 0; lev < 3; lev++) {
    int n = 50 << (2 * lev);
    double dt = T / n;
    fsi_post_cycle c;
    TEST_MUST(fsi_post_cycle_create(5, &c));
    double tau[15];
    for (int cyc = 0; cyc < 2; cyc++)
      for (int k = 0; k <= n; k++) {
        if (cyc == 1 && k == 0) continue; /* the second cycle starts at the first one's last sample */
        double t = (cyc * n + k) * dt, g = a + b * cos(w * t);
        for (int j = 0; j < 3; j++)
          for (int i = 0; i < 3; i++) tau[3 * j + i] = g * e[j][i];
        tau[9] = 3, tau[10] = -4, tau[11] = 0;                          /* steady: OSI = 0 */
        tau[12] = b * cos(w * t), tau[13] = b * sin(w * t), tau[14] = 0; /* rotating, |int tau| = 0: OSI = 1/2 */
        if (cyc == 0 && k == 0) fsi_post_cycle_begin(&c, tau);
        else fsi_post_cycle_add(&c, tau, dt);
        if (k == n) {
          fsi_post_cycle_finish(&c, T);
          /* trapezoid bound: smooth part T dt^2 max|g''| / 12, each of the 2 sign changes dt^2 max|g'| / 4 */
          double bound = (T * dt * dt * b * w * w / 12 + 2 * dt * dt * b * w / 4) / T, ebound = 2 * bound;
          double eosi = 0.5 * a / (tawss * tawss) * ebound;
          for (int j = 0; j < 3; j++) {
            double et = fabs(c.tawss[j] - tawss), eo = fabs(c.osi[j] - osi);
            if (j == 0 && cyc == 1) {
              printf("cycle: %4d steps: |TAWSS error| %.3e (bound %.3e), |OSI error| %.3e (bound %.3e)\n", n, et,
                     ebound, eo, eosi);
              /* 4x the steps: the trapezoid error drops by 16 (order 2; >= 12 asserted, order >= 1.8) */
              if (lev > 0)
                EXPECT(prev[0] / et >= 12 && prev[1] / eo >= 12, "%d steps: error ratios %.2f (TAWSS), %.2f (OSI) < 12",
                       n, prev[0] / et, prev[1] / eo);
              prev[0] = et, prev[1] = eo;
            }
            EXPECT(et <= ebound, "%d steps, cycle %d, direction %d: TAWSS error %.3e > bound %.3e", n, cyc, j, et,
                   ebound);
            EXPECT(eo <= eosi, "%d steps, cycle %d, direction %d: OSI error %.3e > bound %.3e", n, cyc, j, eo, eosi);
          }
          EXPECT(fabs(c.tawss[3] - 5) < 1e-13 && c.osi[3] < 1e-15, "steady tau: TAWSS %.17g (5), OSI %.3e (0)",
                 c.tawss[3], c.osi[3]);
          EXPECT(fabs(c.tawss[4] - b) < 1e-12 && fabs(c.osi[4] - 0.5) < 1e-12,
                 "rotating tau: TAWSS %.17g (%g), OSI %.17g (0.5)", c.tawss[4], b, c.osi[4]);
        }
      }
    fsi_post_cycle_free(&c);
  }
}

/* ---- strain and WSS on the tube through an fsi_problem ------------------------------------------ */
static const double TB_R = 0.5, TB_H = 0.2;
static const char *EXTRA = NULL; /* a setting from the command line (e.g. partition.method=block) */

static void tube(int level, fsi_problem *P, fsi_state *S) {
  char ref[64];
  snprintf(ref, sizeof ref, "mesh.refinement=%d", level);
  const char *sets[] = {"mesh.length=0.5", "mesh.n_circ=8", "mesh.n_axial=1", "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "mesh.wall_thickness=0.2", "mesh.radius=0.5",
                        "output.log_level=warn", "fluid.viscosity=0.035", ref, EXTRA ? EXTRA : ref};
  config c;
  CHECK(config_init(NULL, 11, sets, &c));
  CHECK(fsi_problem_create(&c, P));
  CHECK(fsi_state_create(P, S));
}

/* Lame: u_r = A r + B / r (plane strain; A, B of E = 3e6, nu = 0.3, p = 1.33e4 on r = R, free at R + H). */
static void lame_ab(double *A, double *B) {
  double E = 3e6, nu = 0.3, p = 1.33e4, a2 = TB_R * TB_R, b2 = (TB_R + TB_H) * (TB_R + TB_H), den = E * (b2 - a2);
  *A = p * a2 * (1 + nu) * (1 - 2 * nu) / den, *B = p * a2 * b2 * (1 + nu) / den;
}

static void strain_level(int level, double err[2]) {
  static fsi_problem P;
  fsi_state S;
  tube(level, &P, &S);
  double A, B;
  lame_ab(&A, &B);
  const dof_field *fs = &P.field[FSI_DS];
  double *d = fsi_state_field(&P, S.X, FSI_DS);
  for (int i = 0; i < fs->nowned_nodes; i++) {
    const double *x = &fs->owned_xyz[3 * i];
    double r = hypot(x[0], x[1]), ur = A * r + B / r;
    d[3 * i] = ur * x[0] / r, d[3 * i + 1] = ur * x[1] / r, d[3 * i + 2] = 0;
  }
  int nc = 0;
  for (int t = 0; t < P.dm.ntet; t++) nc += P.dm.tet_kind[t] == MESH_KIND_SOLID;
  double *e9 = malloc(sizeof(double) * (size_t)(13 * nc + 1));
  CHECK(fsi_post_wall_strain(&P, S.X, e9, e9 + 9 * nc, e9 + 12 * nc));
  double emax[2] = {0, 0}, scale = A + B / (TB_R * TB_R); /* max eps_tt (at r = R) */
  int ntot = nc;
  nc = 0;
  for (int t = 0; t < P.dm.ntet; t++) {
    if (P.dm.tet_kind[t] != MESH_KIND_SOLID) continue;
    double xc[3] = {0, 0, 0};
    for (int a = 0; a < 4; a++)
      for (int c = 0; c < 3; c++) xc[c] += 0.25 * P.dm.node_xyz[3 * P.dm.tet_lnode[10 * t + a] + c];
    double r = hypot(xc[0], xc[1]), er[3] = {xc[0] / r, xc[1] / r, 0}, et[3] = {-er[1], er[0], 0}, ez[3] = {0, 0, 1};
    const double(*eps)[3] = (const double(*)[3]) & e9[9 * nc];
    double v[3], err_rr, err_tt, err_zz;
    fe_mat3_vec(eps, er, v);
    err_rr = fabs(fe_vec3_dot(er, v) - (A - B / (r * r)));
    fe_mat3_vec(eps, et, v);
    err_tt = fabs(fe_vec3_dot(et, v) - (A + B / (r * r)));
    fe_mat3_vec(eps, ez, v);
    err_zz = fabs(fe_vec3_dot(ez, v));
    emax[0] = fmax(emax[0], fmax(err_rr, fmax(err_tt, err_zz)));
    /* principal strains eps_tt > eps_zz = 0 > eps_rr: gamma_max = eps_tt - eps_rr = 2 B / r^2 */
    emax[1] = fmax(emax[1], fabs(e9[12 * ntot + nc] - 2 * B / (r * r)));
    nc++;
  }
  err[0] = emax[0] / scale, err[1] = emax[1] / (2 * B / (TB_R * TB_R));
  CHECK(util_allreduce_max_double(err, 2));
  free(e9);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

static void test_strain(void) {
  double e[3][2];
  for (int k = 0; k < 3; k++) {
    strain_level(k + 1, e[k]);
    if (util_rank() == 0)
      printf("strain (Lame interpolated): refinement %d: max |eps_h - eps| / max eps_tt %.4e, max |gamma_h - gamma| / "
             "max gamma %.4e\n",
             k + 1, e[k][0], e[k][1]);
  }
  for (int k = 1; k < 3; k++)
    for (int j = 0; j < 2; j++) {
      double o = log(e[k - 1][j] / e[k][j]) / log((k + 1.0) / k);
      if (util_rank() == 0) printf("strain: order %d->%d (%s) %.3f\n", k, k + 1, j ? "gamma_max" : "eps", o);
      EXPECT(o >= 1.8, "strain error order %.3f < 1.8 (refinement %d -> %d)", o, k, k + 1);
    }
  EXPECT(e[2][0] <= 0.02, "finest strain error %.3e > 2%%", e[2][0]);
}

/* Poiseuille in the lumen; d_f = s x + c. Returns per-level errors; checks every triangle. */
static void wss_level(int level, double *err, int *nremote) {
  static fsi_problem P;
  fsi_state S;
  tube(level, &P, &S);
  const double U = 20, mu = P.cfg.fluid.viscosity, R = TB_R, G = 4 * mu * U / (R * R), exact = 2 * mu * U / R;
  const dof_field *fu = &P.field[FSI_U], *fp = &P.field[FSI_P], *fd = &P.field[FSI_DF];
  double *u = fsi_state_field(&P, S.X, FSI_U), *p = fsi_state_field(&P, S.X, FSI_P);
  for (int i = 0; i < fu->nowned_nodes; i++) {
    const double *x = &fu->owned_xyz[3 * i];
    u[3 * i] = u[3 * i + 1] = 0, u[3 * i + 2] = U * (1 - (x[0] * x[0] + x[1] * x[1]) / (R * R));
  }
  for (int i = 0; i < fp->nowned_nodes; i++) p[i] = 1000 - G * fp->owned_xyz[3 * i + 2];
  fsi_post o;
  CHECK(fsi_post_create(&P, &o));
  int n = P.dm.niface, nn = P.cfg.mesh.n_circ * level;
  double *tau0 = malloc(sizeof(double) * (size_t)(3 * n + 1));
  CHECK(fsi_post_eval_wss(&o, &P, S.X));
  memcpy(tau0, o.tau, sizeof(double) * (size_t)(3 * n));
  double poly = exact * cos(M_PI / nn), worst_poly = 0, worst_dir = -1, mean = 0;
  for (int e = 0; e < n; e++) {
    const double *t = &tau0[3 * e];
    double m = sqrt(fe_vec3_dot(t, t));
    worst_poly = fmax(worst_poly, fabs(m - poly) / poly);
    worst_dir = fmax(worst_dir, -t[2] / m); /* tau_w along +e_z: the flow direction */
    mean += m;
  }
  /* ALE: d_f = s x scales the configuration by 1 + s (tau / (1 + s)); d_f = c translates it (tau) */
  const double s = 0.01, cshift[3] = {0.003, -0.002, 0.05};
  double worst_ale[2] = {0, 0};
  for (int k = 0; k < 2; k++) {
    double *df = fsi_state_field(&P, S.X, FSI_DF);
    for (int i = 0; i < fd->nowned_nodes; i++)
      for (int c = 0; c < 3; c++) df[3 * i + c] = k == 0 ? s * fd->owned_xyz[3 * i + c] : cshift[c];
    CHECK(fsi_post_eval_wss(&o, &P, S.X));
    for (int e = 0; e < n; e++)
      for (int c = 0; c < 3; c++) {
        double want = k == 0 ? tau0[3 * e + c] / (1 + s) : tau0[3 * e + c];
        worst_ale[k] = fmax(worst_ale[k], fabs(o.tau[3 * e + c] - want) / exact);
      }
  }
  double v[6] = {worst_poly, worst_dir, mean, n, worst_ale[0], worst_ale[1]}, cnt = 0;
  for (int e = 0; e < n; e++) cnt += P.dm.iface_fluid_tet[e] < 0;
  CHECK(util_allreduce_max_double(v, 2));
  CHECK(util_allreduce_sum_double(v + 2, 2));
  CHECK(util_allreduce_max_double(v + 4, 2));
  CHECK(util_allreduce_sum_double(&cnt, 1));
  *nremote = (int)cnt;
  err[0] = fabs(v[2] / v[3] - exact) / exact;
  if (util_rank() == 0)
    printf("wss (Poiseuille interpolated): refinement %d, %d triangles (%d with a remote fluid tet): mean |tau_w| "
           "%.6f vs 2 mu U / R = %.6f: error %.4e; max | |tau_w| - cos(pi/%d) 2 mu U/R | / that %.2e; max tau.e_z/|tau| "
           "%.6f; ALE scaling %.2e, translation %.2e\n",
           level, (int)v[3], *nremote, v[2] / v[3], exact, err[0], nn, v[0], v[1], v[4], v[5]);
  EXPECT(v[0] <= 1e-9, "refinement %d: |tau_w| differs from the polygonal value by %.3e", level, v[0]);
  EXPECT(v[1] <= -0.999999, "refinement %d: tau_w not along +e_z (min tau_z/|tau| = %.9f)", level, -v[1]);
  EXPECT(v[4] <= 1e-10 && v[5] <= 1e-10, "refinement %d: ALE: scaling %.3e, translation %.3e", level, v[4], v[5]);
  free(tau0);
  fsi_post_free(&o);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

static void test_wss(void) {
  double e[4];
  int nr[4];
  for (int k = 0; k < 4; k++) wss_level(k + 1, &e[k], &nr[k]);
  for (int k = 1; k < 4; k++) {
    double o = log(e[k - 1] / e[k]) / log((k + 1.0) / k);
    if (util_rank() == 0) printf("wss: order %d->%d %.3f\n", k, k + 1, o);
    EXPECT(o >= 1.9, "WSS error order %.3f < 1.9 (refinement %d -> %d)", o, k, k + 1);
  }
  EXPECT(e[3] <= 0.01, "finest WSS error %.3e > 1%%", e[3]);
  int remote = nr[0] + nr[1] + nr[2] + nr[3];
  if (util_size() > 1) EXPECT(remote > 0, "no interface triangle with a remote fluid tet: the exchange is not tested");
}

/* output.cycle must be a whole multiple of time.dt: refused with UTIL_ERR_INPUT naming the key and both values;
 * a multiple is accepted with cycle_steps = T / dt. */
static void test_input(void) {
  static fsi_problem P;
  fsi_state S;
  EXTRA = "output.cycle=0.0013";
  tube(1, &P, &S);
  fsi_post o;
  int st = fsi_post_create(&P, &o);
  const char *cause = util_error_cause();
  if (util_rank() == 0) printf("input: output.cycle = 0.0013 s with time.dt = %g s: status %d: %s\n", P.cfg.time.dt, st, cause);
  EXPECT(st == UTIL_ERR_INPUT, "status %d, expected UTIL_ERR_INPUT (%d)", st, UTIL_ERR_INPUT);
  EXPECT(strstr(cause, "[output] cycle = 0.0013 s") && strstr(cause, "dt = 0.001 s"), "message: %s", cause);
  util_error_clear();
  if (!st) fsi_post_free(&o);
  P.cfg.output.cycle = 0.003;
  CHECK(fsi_post_create(&P, &o));
  EXPECT(o.cycle_steps == 3, "cycle_steps %lld for T = 3 dt", (long long)o.cycle_steps);
  fsi_post_free(&o);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

int main(int argc, char **argv) {
  if (argc != 2 && argc != 3) {
    fprintf(stderr, "usage: test_post eig|cycle|strain|wss [section.key=value]\n");
    return 2;
  }
  CHECK(util_init(&argc, &argv));
  setvbuf(stdout, NULL, _IOLBF, 0);
  if (argc == 3) EXTRA = argv[2];
  if (!strcmp(argv[1], "eig")) test_eig();
  else if (!strcmp(argv[1], "cycle")) test_cycle();
  else if (!strcmp(argv[1], "strain")) test_strain();
  else if (!strcmp(argv[1], "wss")) test_wss();
  else if (!strcmp(argv[1], "input")) test_input();
  else EXPECT(0, "unknown mode %s", argv[1]);
  int total = fails;
  util_finalize();
  if (total == 0) printf("test_post %s: passed\n", argv[1]);
  return total ? 1 : 0;
}
