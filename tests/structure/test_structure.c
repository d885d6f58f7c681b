/* Unit tests of the structure kernels: wall (P2 elasticity, Robin), membrane, geometry extensions and the
 * wall's first-order BDF form (docs/formulation-structure.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe/fe.h"
#include "geometry.h"
#include "membrane.h"
#include "timeint.h"
#include "util/util.h"
#include "wall.h"

static int failures = 0;
#define CHECK(cond, ...)                                            \
  do {                                                              \
    if (!(cond)) {                                                  \
      failures++;                                                   \
      printf("FAIL %s:%d: ", __FILE__, __LINE__);                   \
      printf(__VA_ARGS__);                                          \
      printf("\n");                                                 \
    }                                                               \
  } while (0)
#define OK(call)                                                                   \
  do {                                                                             \
    if ((call) != 0) {                                                             \
      printf("FAIL %s:%d: %s\n  %s\n", __FILE__, __LINE__, #call, util_error_message()); \
      exit(1);                                                                     \
    }                                                                              \
  } while (0)

#define N 30
#define NF 18

/* A generic positively oriented tet (not aligned with the axes). */
static const double tet_xv[4][3] = {{0.1, -0.2, 0.05}, {1.3, 0.1, -0.1}, {0.2, 0.9, 0.15}, {0.35, 0.25, 1.1}};

static double frob(int n, const double *A) {
  double s = 0.0;
  for (int i = 0; i < n * n; i++) s += A[i] * A[i];
  return sqrt(s);
}
static double norm(int n, const double *v) {
  double s = 0.0;
  for (int i = 0; i < n; i++) s += v[i] * v[i];
  return sqrt(s);
}
static void matvec(int n, const double *A, const double *x, double *y) {
  for (int i = 0; i < n; i++) {
    y[i] = 0.0;
    for (int j = 0; j < n; j++) y[i] += A[i * n + j] * x[j];
  }
}
static double dot(int n, const double *a, const double *b) {
  double s = 0.0;
  for (int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}
static double max_asym(int n, const double *A) {
  double m = 0.0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) m = fmax(m, fabs(A[i * n + j] - A[j * n + i]));
  return m;
}
static double urand(unsigned *s) {
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffffff) / (double)0xffffff - 0.5;
}

/* Physical coordinates of the 10 P2 nodes of tet xv. */
static void tet_nodes(const fe_tet_geom *g, double x[10][3]) {
  for (int a = 0; a < 10; a++) fe_tet_map(g, fe_tet_p2_nodes[a], x[a]);
}

/* The 6 rigid-body modes (3 translations, 3 infinitesimal rotations about the centroid) at nodes x. */
static void rigid_modes(int nn, const double (*x)[3], double r[6][N]) {
  double c[3] = {0, 0, 0};
  for (int a = 0; a < nn; a++)
    for (int i = 0; i < 3; i++) c[i] += x[a][i] / nn;
  memset(r, 0, sizeof(double) * 6 * N);
  for (int a = 0; a < nn; a++) {
    const double y[3] = {x[a][0] - c[0], x[a][1] - c[1], x[a][2] - c[2]};
    for (int i = 0; i < 3; i++) r[i][3 * a + i] = 1.0;
    for (int k = 0; k < 3; k++) { /* omega = e_k: r = e_k x y */
      const double e[3] = {k == 0, k == 1, k == 2};
      double w[3];
      fe_vec3_cross(e, y, w);
      for (int i = 0; i < 3; i++) r[3 + k][3 * a + i] = w[i];
    }
  }
}

/* ================================ wall ========================================================== */

static void test_wall(void) {
  fe_quad q, q9;
  static fe_tet_p2_table t, t9;
  wall_material m;
  OK(wall_quadrature(&q));
  OK(fe_quad_tet(9, &q9));
  OK(fe_tet_p2_eval(tet_xv, &q, &t));
  OK(fe_tet_p2_eval(tet_xv, &q9, &t9));
  OK(wall_material_init(3e6, 0.3, 1.2, &m));
  CHECK(fabs(m.mu - 3e6 / 2.6) < 1e-9 && fabs(m.lambda - 3e6 * 0.3 / (1.3 * 0.4)) < 1e-6, "Lame constants");
  CHECK(wall_material_init(3e6, 0.5, 1.2, &(wall_material){0}) == UTIL_ERR_INPUT, "nu = 0.5 accepted");
  CHECK(wall_material_init(-1.0, 0.3, 1.2, &(wall_material){0}) == UTIL_ERR_INPUT, "E < 0 accepted");
  util_error_clear();

  double K[N][N], M[N][N], A[N][N], x[10][3];
  wall_stiffness(&t, &m, K);
  const double kn = frob(N, &K[0][0]);
  CHECK(max_asym(N, &K[0][0]) <= 1e-14 * kn, "K not symmetric: %g", max_asym(N, &K[0][0]) / kn);

  /* rigid-body modes in the null space */
  double r[6][N], Kr[N];
  tet_nodes(&t.geom, x);
  rigid_modes(10, (const double(*)[3])x, r);
  double worst = 0.0;
  for (int k = 0; k < 6; k++) {
    matvec(N, &K[0][0], r[k], Kr);
    worst = fmax(worst, norm(N, Kr) / (kn * norm(N, r[k])));
  }
  CHECK(worst <= 1e-10, "rigid mode not in null space of K: %g", worst);
  printf("wall: K symmetric, max |K r|/(|K||r|) over 6 rigid modes = %.2e\n", worst);

  /* patch test: d = B x + b (B general) gives K d = sum over faces of ∫ Σ(B) n · φ */
  const double B[3][3] = {{0.3, -0.1, 0.25}, {0.05, -0.2, 0.15}, {-0.3, 0.12, 0.4}};
  const double b[3] = {0.1, -0.05, 0.2};
  double d[N], R[N], Rb[N] = {0}, S[3][3];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) d[3 * a + i] = b[i] + B[i][0] * x[a][0] + B[i][1] * x[a][1] + B[i][2] * x[a][2];
  const double tr = B[0][0] + B[1][1] + B[2][2];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) S[i][j] = m.mu * (B[i][j] + B[j][i]) + (i == j ? m.lambda * tr : 0.0);
  fe_quad qf;
  OK(fe_quad_tri(4, &qf));
  static fe_tet_face_table ft;
  for (int f = 0; f < 4; f++) {
    OK(fe_tet_face_p2_eval(tet_xv, f, &qf, &ft));
    double Sn[3];
    fe_mat3_vec((const double(*)[3])S, ft.n, Sn);
    for (int k = 0; k < ft.npts; k++)
      for (int a = 0; a < 10; a++)
        for (int i = 0; i < 3; i++) Rb[3 * a + i] += ft.wda[k] * Sn[i] * ft.phi2[k][a];
  }
  double Sq[3][3], smax = 0.0;
  wall_stress_at(&t.geom, &m, (const double[3]){0.1, 0.2, 0.3}, d, Sq);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) smax = fmax(smax, fabs(Sq[i][j] - S[i][j]));
  CHECK(smax <= 1e-12 * m.E, "wall stress of a linear field off by %g", smax);
  wall_residual(&t, &m, 0.0, d, NULL, R);
  double dmax = 0.0;
  for (int i = 0; i < N; i++) dmax = fmax(dmax, fabs(R[i] - Rb[i]));
  CHECK(dmax <= 1e-10 * norm(N, Rb), "patch test: |R - boundary traction| = %g (|Rb| %g)", dmax, norm(N, Rb));
  printf("wall: patch test max |R - ∫Σn·ζ| / |Rb| = %.2e\n", dmax / norm(N, Rb));

  /* mass: sum = 3 rho V; vertex diagonal rho V/70; degree-4 rule exact (= degree-9 rule) */
  wall_mass(&t, m.rho, M);
  double msum = 0.0;
  for (int i = 0; i < N; i++)
    for (int j = 0; j < N; j++) msum += M[i][j];
  CHECK(fabs(msum - 3.0 * m.rho * t.volume) <= 1e-13 * msum, "mass sum %g vs 3 rho V %g", msum, 3 * m.rho * t.volume);
  CHECK(fabs(M[0][0] - m.rho * t.volume / 70.0) <= 1e-13 * M[0][0], "vertex mass %g vs rho V/70 %g", M[0][0],
        m.rho * t.volume / 70.0);
  double M9[N][N], mdiff = 0.0;
  wall_mass(&t9, m.rho, M9);
  for (int i = 0; i < N; i++)
    for (int j = 0; j < N; j++) mdiff = fmax(mdiff, fabs(M9[i][j] - M[i][j]));
  CHECK(mdiff <= 1e-14 * frob(N, &M[0][0]), "mass degree 4 vs degree 9 differ by %g", mdiff);

  /* energies: ½ dᵀKd and ½ vᵀMv for random fields */
  unsigned seed = 7;
  double v[N], ah[N], Kd[N], Mv[N];
  for (int i = 0; i < N; i++) d[i] = urand(&seed), v[i] = urand(&seed), ah[i] = urand(&seed);
  matvec(N, &K[0][0], d, Kd);
  matvec(N, &M[0][0], v, Mv);
  const double ee = wall_elastic_energy(&t, &m, d), ek = wall_kinetic_energy(&t, m.rho, v);
  CHECK(fabs(ee - 0.5 * dot(N, d, Kd)) <= 1e-12 * ee, "elastic energy %.15g vs ½dKd %.15g", ee, 0.5 * dot(N, d, Kd));
  CHECK(fabs(ek - 0.5 * dot(N, v, Mv)) <= 1e-12 * ek, "kinetic energy %.15g vs ½vMv %.15g", ek, 0.5 * dot(N, v, Mv));

  /* residual = M (c_a d + a_hist) + K d and Jacobian = c_a M + K */
  const double ca = 9.0 / (4.0 * 1e-6);
  double acc[N], Ma[N], Ad[N];
  for (int i = 0; i < N; i++) acc[i] = ca * d[i] + ah[i];
  matvec(N, &M[0][0], acc, Ma);
  wall_residual(&t, &m, ca, d, ah, R);
  wall_jacobian(&t, &m, ca, A);
  matvec(N, &A[0][0], d, Ad);
  double rdiff = 0.0, jdiff = 0.0, Mah[N];
  matvec(N, &M[0][0], ah, Mah);
  for (int i = 0; i < N; i++) {
    rdiff = fmax(rdiff, fabs(R[i] - Ma[i] - Kd[i]));
    jdiff = fmax(jdiff, fabs(R[i] - Ad[i] - Mah[i]));
  }
  CHECK(rdiff <= 1e-12 * norm(N, R), "residual vs M a + K d: %g", rdiff / norm(N, R));
  CHECK(jdiff <= 1e-12 * norm(N, R), "residual vs Jacobian: %g", jdiff / norm(N, R));

  /* strain and principal strains: d = Q diag(e) Qᵀ x */
  const double e[3] = {0.02, -0.005, -0.013};
  const double c = cos(0.7), s = sin(0.7), c2 = cos(-0.4), s2 = sin(-0.4);
  const double Q1[3][3] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}}, Q2[3][3] = {{1, 0, 0}, {0, c2, -s2}, {0, s2, c2}};
  double Q[3][3], E3[3][3], eps[3][3];
  fe_mat3_mul(Q1, Q2, Q);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) E3[i][j] = Q[i][0] * e[0] * Q[j][0] + Q[i][1] * e[1] * Q[j][1] + Q[i][2] * e[2] * Q[j][2];
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) d[3 * a + i] = E3[i][0] * x[a][0] + E3[i][1] * x[a][1] + E3[i][2] * x[a][2];
  wall_strain_at(&t.geom, (const double[3]){0.2, 0.3, 0.1}, d, eps);
  double ediff = 0.0, pe[3], gmax;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) ediff = fmax(ediff, fabs(eps[i][j] - E3[i][j]));
  wall_principal_strains((const double(*)[3])eps, pe, &gmax);
  CHECK(ediff <= 1e-14, "strain of a linear field off by %g", ediff);
  CHECK(fabs(pe[0] - e[0]) < 1e-14 && fabs(pe[1] - e[1]) < 1e-14 && fabs(pe[2] - e[2]) < 1e-14,
        "principal strains %g %g %g vs %g %g %g", pe[0], pe[1], pe[2], e[0], e[1], e[2]);
  CHECK(fabs(gmax - 0.5 * (e[0] - e[2])) < 1e-14, "max shear %g", gmax);
  const double iso[3][3] = {{0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}};
  wall_principal_strains(iso, pe, &gmax);
  CHECK(pe[0] == 0.01 && pe[2] == 0.01 && gmax == 0.0, "isotropic strain principal values");

  /* Robin face: ∫ φ_a = 0 at vertices and area/3 at edge midpoints (P2 on a triangle) */
  fe_tri_p2_table ftri;
  double xf[3][3];
  for (int k = 0; k < 3; k++) memcpy(xf[k], tet_xv[fe_tet_face[0][k]], sizeof xf[k]);
  OK(fe_tri_p2_eval((const double(*)[3])xf, &qf, &ftri));
  const double ks = 2e5, cs = 30.0, cv = 1.5 / 1e-3;
  double Af[NF][NF], df[NF], vh[NF], Rf[NF], Rf0[NF];
  for (int a = 0; a < 6; a++)
    for (int i = 0; i < 3; i++) df[3 * a + i] = b[i];
  wall_robin_residual(&ftri, ks, 0.0, cv, df, NULL, Rf);
  double rmax = 0.0;
  for (int a = 0; a < 6; a++)
    for (int i = 0; i < 3; i++) rmax = fmax(rmax, fabs(Rf[3 * a + i] - ks * b[i] * (a < 3 ? 0.0 : ftri.area / 3.0)));
  CHECK(rmax <= 1e-12 * ks * ftri.area, "Robin spring load of a constant displacement off by %g", rmax);
  for (int i = 0; i < NF; i++) df[i] = urand(&seed), vh[i] = urand(&seed);
  wall_robin_jacobian(&ftri, ks, cs, cv, Af);
  wall_robin_residual(&ftri, ks, cs, cv, df, vh, Rf);
  wall_robin_residual(&ftri, cs, 0.0, 0.0, vh, NULL, Rf0); /* = c_s ∫ v_hist·ζ (a spring of stiffness c_s) */
  double Afd[NF], fdiff = 0.0;
  matvec(NF, &Af[0][0], df, Afd);
  for (int i = 0; i < NF; i++) fdiff = fmax(fdiff, fabs(Rf[i] - Afd[i] - Rf0[i]));
  CHECK(fdiff <= 1e-12 * norm(NF, Rf), "Robin residual vs Jacobian: %g", fdiff);
  double fsum = 0.0;
  for (int i = 0; i < NF; i++)
    for (int j = 0; j < NF; j++) fsum += Af[i][j];
  CHECK(fabs(fsum - 3.0 * (ks + cs * cv) * ftri.area) <= 1e-12 * fsum, "Robin matrix sum %g", fsum);

  /* normal-only Robin (robin_components = normal): R(d) = A d + c_s ∫ (v_hist·n)(ζ·n), A symmetric; a
   * tangential field gives no traction; for d = (d·n) n it equals the all-components kernel */
  const double *nf = ftri.geom.n;
  double An[NF][NF], Rn[NF], Rn0[NF], Rt[NF], dt[NF], dnn[NF], Ra[NF];
  wall_robin_normal_jacobian(&ftri, ks, cs, cv, An);
  wall_robin_normal_residual(&ftri, ks, cs, cv, df, vh, Rn);
  wall_robin_normal_residual(&ftri, cs, 0.0, 0.0, vh, NULL, Rn0);
  matvec(NF, &An[0][0], df, Afd);
  double ndiff = 0.0, nsym = 0.0, tmax = 0.0, pdiff = 0.0;
  for (int i = 0; i < NF; i++) ndiff = fmax(ndiff, fabs(Rn[i] - Afd[i] - Rn0[i]));
  for (int i = 0; i < NF; i++)
    for (int j = 0; j < NF; j++) nsym = fmax(nsym, fabs(An[i][j] - An[j][i]));
  CHECK(ndiff <= 1e-12 * norm(NF, Rn), "normal Robin residual vs Jacobian: %g", ndiff);
  CHECK(nsym <= 1e-12 * (ks + cs * cv) * ftri.area, "normal Robin Jacobian not symmetric: %g", nsym);
  for (int a = 0; a < 6; a++) { /* dt = tangential part of df, dnn = normal part */
    double dn = 0.0, vn = 0.0;
    for (int i = 0; i < 3; i++) dn += df[3 * a + i] * nf[i], vn += vh[3 * a + i] * nf[i];
    for (int i = 0; i < 3; i++) dt[3 * a + i] = df[3 * a + i] - dn * nf[i], dnn[3 * a + i] = dn * nf[i];
    for (int i = 0; i < 3; i++) vh[3 * a + i] = vn * nf[i]; /* normal history: kernels must agree below */
  }
  wall_robin_normal_residual(&ftri, ks, cs, cv, dt, NULL, Rt);
  for (int i = 0; i < NF; i++) tmax = fmax(tmax, fabs(Rt[i]));
  CHECK(tmax <= 1e-12 * norm(NF, Rn), "normal Robin: tangential displacement gives traction %g", tmax);
  wall_robin_normal_residual(&ftri, ks, cs, cv, dnn, vh, Rn);
  wall_robin_residual(&ftri, ks, cs, cv, dnn, vh, Ra);
  for (int i = 0; i < NF; i++) pdiff = fmax(pdiff, fabs(Rn[i] - Ra[i]));
  CHECK(pdiff <= 1e-12 * norm(NF, Ra), "normal Robin vs all components on a normal field: %g", pdiff);
  printf("Robin normal-only: |R - A d - R_hist| %.2e, asymmetry %.2e, tangential traction %.2e, vs all on a "
         "normal field %.2e\n", ndiff, nsym, tmax, pdiff);
}

/* ================================ membrane ====================================================== */

static void tri_nodes(const fe_tri_geom *g, double x[6][3]) {
  for (int a = 0; a < 6; a++) fe_tri_map(g, fe_tri_p2_nodes[a], x[a]);
}

/* ∫_T ∇φ_a by the divergence theorem, by hand: ∫_T ∇φ_a = Σ_edges n_e ∫_e φ_a ds with Simpson's
 * weights on each edge (L/6 at the end nodes, 2L/3 at the midpoint), for a triangle in the xy plane. */
static void tri_grad_integrals_by_hand(const double x[6][3], double gi[6][3]) {
  memset(gi, 0, sizeof(double) * 18);
  const int mid[3] = {3, 4, 5}; /* edges (0,1), (1,2), (0,2) */
  const int ends[3][2] = {{0, 1}, {1, 2}, {2, 0}};
  const int midnode[3] = {mid[0], mid[1], mid[2]};
  for (int e = 0; e < 3; e++) {
    const double *p = x[ends[e][0]], *q = x[ends[e][1]];
    const double t[2] = {q[0] - p[0], q[1] - p[1]};
    const double L = hypot(t[0], t[1]);
    const double n[2] = {t[1] / L, -t[0] / L}; /* outward for counter-clockwise vertex order */
    const int nodes[3] = {ends[e][0], ends[e][1], midnode[e]};
    const double w[3] = {L / 6.0, L / 6.0, 2.0 * L / 3.0};
    for (int k = 0; k < 3; k++)
      for (int i = 0; i < 2; i++) gi[nodes[k]][i] += w[k] * n[i];
  }
}

static void test_membrane_element(void) {
  fe_quad q;
  fe_tri_p2_table t, tt;
  membrane_material mp, mi, m0;
  OK(membrane_quadrature(&q));
  const double E = 1e6, nu = 0.3, rho = 1.1, h = 0.02;
  OK(membrane_material_init(E, nu, rho, h, MEMBRANE_PAPER, &mp));
  OK(membrane_material_init(E, nu, rho, h, MEMBRANE_INPLANE, &mi));
  OK(membrane_material_init(E, nu, rho, 0.0, MEMBRANE_PAPER, &m0));
  CHECK(membrane_material_init(E, nu, rho, -0.1, 0, &(membrane_material){0}) == UTIL_ERR_INPUT, "h < 0 accepted");
  util_error_clear();
  /* flat triangle in the xy plane (counter-clockwise) and a tilted one */
  const double xflat[3][3] = {{0.1, 0.05, 0.0}, {0.9, 0.2, 0.0}, {0.3, 0.7, 0.0}};
  const double xtilt[3][3] = {{0.1, 0.05, 0.3}, {0.9, 0.2, -0.1}, {0.3, 0.7, 0.5}};
  OK(fe_tri_p2_eval(xflat, &q, &t));
  OK(fe_tri_p2_eval(xtilt, &q, &tt));
  double xf[6][3], xt[6][3];
  tri_nodes(&t.geom, xf);
  tri_nodes(&tt.geom, xt);

  /* rigid modes: translations + rotation about the normal for both models; all 6 for the in-plane
   * model; the paper's one-sided ∇_γ resists a tilting rotation (transverse-shear-like terms) */
  double K[NF][NF], Ki[NF][NF], M[NF][NF], r[6][N], Kr[NF];
  for (int model = 0; model < 2; model++) {
    const membrane_material *m = model ? &mi : &mp;
    membrane_stiffness(&tt, m, K);
    const double kn = frob(NF, &K[0][0]);
    CHECK(max_asym(NF, &K[0][0]) <= 1e-14 * kn, "membrane K not symmetric");
    rigid_modes(6, (const double(*)[3])xt, r);
    double rn[NF]; /* rotation about the normal n: n x (x - c) = sum_k n_k (e_k x y) */
    for (int i = 0; i < NF; i++) rn[i] = tt.geom.n[0] * r[3][i] + tt.geom.n[1] * r[4][i] + tt.geom.n[2] * r[5][i];
    double worst = 0.0;
    for (int k = 0; k < 4; k++) {
      const double *mode = k < 3 ? r[k] : rn;
      matvec(NF, &K[0][0], mode, Kr);
      worst = fmax(worst, norm(NF, Kr) / (kn * norm(NF, mode)));
    }
    CHECK(worst <= 1e-10, "model %d: translation / normal rotation not in null space: %g", model, worst);
    /* tilting rotation: axis t1 = first tangent (in the plane) */
    double t1[3], rt[NF];
    for (int i = 0; i < 3; i++) t1[i] = tt.geom.t[0][i] / sqrt(fe_vec3_dot(tt.geom.t[0], tt.geom.t[0]));
    for (int i = 0; i < NF; i++) rt[i] = t1[0] * r[3][i] + t1[1] * r[4][i] + t1[2] * r[5][i];
    matvec(NF, &K[0][0], rt, Kr);
    const double tilt = norm(NF, Kr) / (kn * norm(NF, rt));
    if (model == MEMBRANE_INPLANE)
      CHECK(tilt <= 1e-10, "in-plane model: tilting rotation not in null space: %g", tilt);
    else
      CHECK(tilt >= 1e-3, "paper model: tilting rotation unexpectedly free: %g", tilt);
    printf("membrane model %d: max |K r|/(|K||r|) translations+normal rotation %.2e, tilting rotation %.2e\n", model,
           worst, tilt);
  }

  /* uniform in-plane strain η = (exx x, eyy y, 0) on the flat triangle: Π by hand (plane stress) and
   * R_a = h Π ∫ ∇φ_a with ∫∇φ_a from the edge integrals */
  const double exx = 1e-3, eyy = -4e-4;
  double eta[NF], R[NF], gi[6][3], Pi[3][3];
  for (int a = 0; a < 6; a++) eta[3 * a] = exx * xf[a][0], eta[3 * a + 1] = eyy * xf[a][1], eta[3 * a + 2] = 0.0;
  tri_grad_integrals_by_hand((const double(*)[3])xf, gi);
  const double Pxx = E / (1 - nu * nu) * (exx + nu * eyy), Pyy = E / (1 - nu * nu) * (eyy + nu * exx);
  for (int model = 0; model < 2; model++) {
    const membrane_material *m = model ? &mi : &mp;
    membrane_residual(&t, m, 0.0, eta, NULL, R);
    double rmax = 0.0;
    for (int a = 0; a < 6; a++) {
      rmax = fmax(rmax, fabs(R[3 * a] - h * Pxx * gi[a][0]));
      rmax = fmax(rmax, fabs(R[3 * a + 1] - h * Pyy * gi[a][1]));
      rmax = fmax(rmax, fabs(R[3 * a + 2]));
    }
    CHECK(rmax <= 1e-10 * norm(NF, R), "model %d: uniform strain residual off by %g (|R| %g)", model, rmax,
          norm(NF, R));
    membrane_stress_at(&t.geom, m, (const double[2]){0.3, 0.2}, eta, Pi);
    CHECK(fabs(Pi[0][0] - Pxx) <= 1e-10 * fabs(Pxx) && fabs(Pi[1][1] - Pyy) <= 1e-10 * fabs(Pxx) &&
              fabs(Pi[0][1]) <= 1e-10 * fabs(Pxx),
          "model %d: Pi_xx %.10g (plane stress %.10g), Pi_yy %.10g (%.10g), Pi_xy %g", model, Pi[0][0], Pxx,
          Pi[1][1], Pyy, Pi[0][1]);
    if (model == 0)
      printf("membrane: uniform strain Pi_xx = %.6g (plane stress E/(1-nu^2)(exx+nu eyy) = %.6g; with the paper's "
             "1+nu^2 it would be %.6g)\n",
             Pi[0][0], Pxx, E / (1 + nu * nu) * exx + E * nu / (1 - nu * nu) * (exx + eyy));
  }

  /* normal displacement of the flat membrane: the in-plane model has exactly zero stiffness; the paper's
   * model has only the transverse term h μ_m ∫ ∇w·∇ζ_z, uncoupled from the in-plane components */
  membrane_stiffness(&t, &mi, Ki);
  membrane_stiffness(&t, &mp, K);
  double zmax = 0.0, couple = 0.0, lapdiff = 0.0;
  for (int a = 0; a < 6; a++)
    for (int bb = 0; bb < NF; bb++) {
      zmax = fmax(zmax, fabs(Ki[3 * a + 2][bb]));
      if (bb % 3 != 2) couple = fmax(couple, fabs(K[3 * a + 2][bb]));
    }
  for (int a = 0; a < 6; a++)
    for (int bb = 0; bb < 6; bb++) {
      double lap = 0.0;
      for (int k = 0; k < t.npts; k++) lap += t.wda[k] * fe_vec3_dot(t.dphi2[k][a], t.dphi2[k][bb]);
      lapdiff = fmax(lapdiff, fabs(K[3 * a + 2][3 * bb + 2] - h * mp.mu * lap));
    }
  CHECK(zmax == 0.0, "in-plane model: normal rows of a flat membrane not zero: %g", zmax);
  CHECK(couple <= 1e-12 * frob(NF, &K[0][0]), "paper model: normal/in-plane coupling %g on a flat membrane", couple);
  CHECK(lapdiff <= 1e-12 * frob(NF, &K[0][0]), "paper model: normal block is not h mu_m Laplacian: %g", lapdiff);
  /* w = c x: energy (h/2) μ_m c² area for the paper model, 0 for the in-plane model */
  for (int a = 0; a < 6; a++) eta[3 * a] = eta[3 * a + 1] = 0.0, eta[3 * a + 2] = 0.01 * xf[a][0];
  const double ew = membrane_elastic_energy(&t, &mp, eta), ewi = membrane_elastic_energy(&t, &mi, eta);
  CHECK(fabs(ew - 0.5 * h * mp.mu * 1e-4 * t.area) <= 1e-12 * ew, "normal-slope energy %g vs %g", ew,
        0.5 * h * mp.mu * 1e-4 * t.area);
  CHECK(ewi == 0.0, "in-plane model: normal-slope energy %g", ewi);

  /* h = 0: exact zeros */
  membrane_stiffness(&tt, &m0, K);
  membrane_mass(&tt, &m0, M);
  unsigned seed = 11;
  double ah[NF];
  for (int i = 0; i < NF; i++) eta[i] = urand(&seed), ah[i] = urand(&seed);
  membrane_residual(&tt, &m0, 1e6, eta, ah, R);
  int nz = 0;
  for (int i = 0; i < NF; i++) {
    nz += R[i] != 0.0;
    for (int j = 0; j < NF; j++) nz += (K[i][j] != 0.0) + (M[i][j] != 0.0);
  }
  CHECK(nz == 0 && membrane_elastic_energy(&tt, &m0, eta) == 0.0 && membrane_kinetic_energy(&tt, &m0, eta) == 0.0,
        "h = 0 gives %d non-zero entries", nz);

  /* energies and residual consistency on the tilted triangle */
  for (int model = 0; model < 2; model++) {
    const membrane_material *m = model ? &mi : &mp;
    double Ke[NF], Me[NF], A[NF][NF], acc[NF], Ma[NF], Ad[NF], Mah[NF];
    membrane_stiffness(&tt, m, K);
    membrane_mass(&tt, m, M);
    matvec(NF, &K[0][0], eta, Ke);
    matvec(NF, &M[0][0], ah, Me);
    const double ee = membrane_elastic_energy(&tt, m, eta), ek = membrane_kinetic_energy(&tt, m, ah);
    CHECK(fabs(ee - 0.5 * dot(NF, eta, Ke)) <= 1e-12 * ee, "membrane energy %g vs ½ηKη %g", ee, 0.5 * dot(NF, eta, Ke));
    CHECK(fabs(ek - 0.5 * dot(NF, ah, Me)) <= 1e-12 * ek, "membrane kinetic %g vs ½vMv %g", ek, 0.5 * dot(NF, ah, Me));
    double msum = 0.0;
    for (int i = 0; i < NF; i++)
      for (int j = 0; j < NF; j++) msum += M[i][j];
    CHECK(fabs(msum - 3 * rho * h * tt.area) <= 1e-13 * msum, "membrane mass sum %g", msum);
    const double ca = 4e6;
    for (int i = 0; i < NF; i++) acc[i] = ca * eta[i] + ah[i];
    matvec(NF, &M[0][0], acc, Ma);
    membrane_residual(&tt, m, ca, eta, ah, R);
    membrane_jacobian(&tt, m, ca, A);
    matvec(NF, &A[0][0], eta, Ad);
    matvec(NF, &M[0][0], ah, Mah);
    double d1 = 0.0, d2 = 0.0;
    for (int i = 0; i < NF; i++) {
      d1 = fmax(d1, fabs(R[i] - Ma[i] - Ke[i]));
      d2 = fmax(d2, fabs(R[i] - Ad[i] - Mah[i]));
    }
    CHECK(d1 <= 1e-12 * norm(NF, R) && d2 <= 1e-12 * norm(NF, R), "membrane residual vs matrices: %g %g", d1, d2);
  }
}

/* Hoop stiffness on a polygonal cylinder of straight P2 triangles, periodic in θ: apply η = δ e_r at every
 * node, assemble F = K η element by element, return Σ_nodes F·e_r / (2πRLδ). */
static double cylinder_hoop(const membrane_material *m, int nth, int nzc, double R, double L) {
  const int np = 2 * nth, nq = 2 * nzc + 1;
  const double pi = 3.14159265358979323846, dth = 2 * pi / nth, dz = L / nzc, delta = 1e-3;
  double *F = calloc((size_t)np * nq * 3, sizeof(double));
  fe_quad q;
  static fe_tri_p2_table t;
  OK(membrane_quadrature(&q));
  /* node (p, qz): even p on the circle, odd p at the chord midpoints (radius R cos(dth/2)) */
#define NODE_POS(p, qz, x)                                                   \
  do {                                                                       \
    const double ang_ = 0.5 * (p) * dth, rr_ = ((p) % 2) ? R * cos(0.5 * dth) : R; \
    (x)[0] = rr_ * cos(ang_), (x)[1] = rr_ * sin(ang_), (x)[2] = 0.5 * (qz) * dz; \
  } while (0)
  for (int i = 0; i < nth; i++)
    for (int j = 0; j < nzc; j++)
      for (int half = 0; half < 2; half++) {
        /* quad corners A=(2i,2j) B=(2i+2,2j) C=(2i+2,2j+2) D=(2i,2j+2); triangles ABC and ACD */
        const int P[4] = {2 * i, 2 * i + 2, 2 * i + 2, 2 * i}, Z[4] = {2 * j, 2 * j, 2 * j + 2, 2 * j + 2};
        const int v[3] = {0, half ? 2 : 1, half ? 3 : 2};
        int pp[6], zz[6];
        for (int k = 0; k < 3; k++) pp[k] = P[v[k]], zz[k] = Z[v[k]];
        for (int e = 0; e < 3; e++) {
          const int a = fe_tri_edge[e][0], b = fe_tri_edge[e][1];
          pp[3 + e] = (pp[a] + pp[b]) / 2, zz[3 + e] = (zz[a] + zz[b]) / 2;
        }
        double xv[3][3], eta[NF], K[NF][NF], f[NF];
        for (int k = 0; k < 3; k++) NODE_POS(pp[k], zz[k], xv[k]);
        OK(fe_tri_p2_eval((const double(*)[3])xv, &q, &t));
        for (int a = 0; a < 6; a++) {
          const double ang = 0.5 * pp[a] * dth;
          eta[3 * a] = delta * cos(ang), eta[3 * a + 1] = delta * sin(ang), eta[3 * a + 2] = 0.0;
        }
        membrane_stiffness(&t, m, K);
        matvec(NF, &K[0][0], eta, f);
        for (int a = 0; a < 6; a++) {
          const int id = (pp[a] % np) + np * zz[a];
          for (int c = 0; c < 3; c++) F[3 * id + c] += f[3 * a + c];
        }
      }
#undef NODE_POS
  double fr = 0.0;
  for (int qz = 0; qz < nq; qz++)
    for (int p = 0; p < np; p++) {
      const double ang = 0.5 * p * dth;
      const int id = p + np * qz;
      fr += F[3 * id] * cos(ang) + F[3 * id + 1] * sin(ang);
    }
  free(F);
  return fr / (2 * pi * R * L * delta);
}

static void test_membrane_cylinder(void) {
  const double E = 3e6, nu = 0.3, h = 0.02, R = 0.5, L = 1.0;
  const double exact = h * E / ((1 - nu * nu) * R * R);
  for (int model = 0; model < 2; model++) {
    membrane_material m;
    OK(membrane_material_init(E, nu, 1.2, h, model, &m));
    double err[3];
    const int nth[3] = {32, 64, 128};
    for (int k = 0; k < 3; k++) {
      const double k_h = cylinder_hoop(&m, nth[k], 4, R, L);
      err[k] = fabs(k_h - exact) / exact;
      printf("membrane model %d: cylinder R=%.2f n_theta=%3d n_z=4: hoop stiffness %.6e (exact hE/((1-nu^2)R^2) = "
             "%.6e), rel. error %.3e\n",
             model, R, nth[k], k_h, exact, err[k]);
    }
    CHECK(err[1] < 0.01, "model %d: hoop stiffness error %.3e at n_theta = 64 exceeds 1%%", model, err[1]);
    CHECK(err[1] < err[0] && err[2] < err[1], "model %d: hoop error does not decrease with n_theta", model);
    if (err[2] > 0) printf("membrane model %d: observed order in dtheta: %.2f, %.2f\n", model, log2(err[0] / err[1]),
                           log2(err[1] / err[2]));
  }
}

/* ================================ geometry ====================================================== */

static void test_geometry(void) {
  fe_quad q;
  static fe_tet_p2_table t;
  geometry_params ph, pe, pe0;
  OK(geometry_quadrature(&q));
  OK(fe_tet_p2_eval(tet_xv, &q, &t));
  OK(geometry_params_init(GEOMETRY_HARMONIC, 0, 0, 0, 0, &ph));
  OK(geometry_params_init(GEOMETRY_ELASTIC, 1.0, 0.3, 1.0, 0.05, &pe));
  OK(geometry_params_init(GEOMETRY_ELASTIC, 1.0, 0.3, 0.0, 0.05, &pe0));
  CHECK(geometry_params_init(GEOMETRY_ELASTIC, 1.0, 0.3, -1.0, 0.05, &(geometry_params){0}) == UTIL_ERR_INPUT,
        "chi < 0 accepted");
  util_error_clear();
  double G[N][N], G0[N][N], Kw[N][N], x[10][3], r[6][N], Gr[N];
  geometry_harmonic_matrix(&t, G);
  const double gn = frob(N, &G[0][0]);
  CHECK(max_asym(N, &G[0][0]) <= 1e-14 * gn, "harmonic matrix not symmetric");
  tet_nodes(&t.geom, x);
  rigid_modes(10, (const double(*)[3])x, r);
  double worst = 0.0;
  for (int k = 0; k < 3; k++) {
    matvec(N, &G[0][0], r[k], Gr);
    worst = fmax(worst, norm(N, Gr) / (gn * norm(N, r[k])));
  }
  CHECK(worst <= 1e-10, "constants not in the harmonic null space: %g", worst);
  /* d = x e_x: dᵀGd = ∫ |∇x|² = V */
  double d[N] = {0}, Gd[N];
  for (int a = 0; a < 10; a++) d[3 * a] = x[a][0];
  matvec(N, &G[0][0], d, Gd);
  CHECK(fabs(dot(N, d, Gd) - t.volume) <= 1e-13 * t.volume, "harmonic energy of x e_x %g vs V %g", dot(N, d, Gd),
        t.volume);
  /* unlike elasticity, the vector Laplacian resists rotations: r = e_x × y has |∇r|² = 2, energy 2V */
  matvec(N, &G[0][0], r[3], Gr);
  CHECK(fabs(dot(N, r[3], Gr) - 2.0 * t.volume) <= 1e-13 * t.volume, "harmonic energy of a rotation %g vs 2V %g",
        dot(N, r[3], Gr), 2.0 * t.volume);

  geometry_elastic_matrix(&t, &pe, G);
  geometry_elastic_matrix(&t, &pe0, G0);
  wall_material w;
  OK(wall_material_init(1.0, 0.3, 0.0, &w));
  wall_stiffness(&t, &w, Kw);
  const double en = frob(N, &G[0][0]);
  worst = 0.0;
  for (int k = 0; k < 6; k++) {
    matvec(N, &G[0][0], r[k], Gr);
    worst = fmax(worst, norm(N, Gr) / (en * norm(N, r[k])));
  }
  CHECK(worst <= 1e-10, "rigid modes not in the elastic-extension null space: %g", worst);
  const double s = 0.05 / t.volume;
  double sdiff = 0.0, wdiff = 0.0;
  for (int i = 0; i < N; i++)
    for (int j = 0; j < N; j++) {
      sdiff = fmax(sdiff, fabs(G[i][j] - s * Kw[i][j]));
      wdiff = fmax(wdiff, fabs(G0[i][j] - Kw[i][j]));
    }
  CHECK(sdiff <= 1e-13 * en && wdiff == 0.0, "stiffened elastic extension off: %g %g", sdiff, wdiff);
  double Rg[N];
  geometry_residual(&t, &pe, d, Rg);
  matvec(N, &G[0][0], d, Gd);
  double rd = 0.0;
  for (int i = 0; i < N; i++) rd = fmax(rd, fabs(Rg[i] - Gd[i]));
  CHECK(rd <= 1e-14 * norm(N, Gd), "geometry residual vs matrix %g", rd);
  printf("geometry: harmonic/elastic null-space residuals %.2e, stiffening (V0/Ve)^1 = %.4f\n", worst, s);
}

/* ================================ BDF first-order form ========================================== */

static double poly(int k, double tt, int deriv) { /* d = t^k and its derivatives */
  if (deriv == 0) return pow(tt, k);
  if (deriv == 1) return k * pow(tt, k - 1);
  return k * (k - 1) * pow(tt, k - 2);
}

/* Integrate d'' = f = (t^k)'' on (0, T] with n steps by the wall's first-order form, exact history at
 * t = 0 and t = -dt. Returns max |d - t^k| over the steps. */
static double bdf_error(int order, int k, int n, double T) {
  timeint_bdf b;
  const double dt = T / n;
  OK(timeint_bdf_init(order, dt, &b));
  double dn = poly(k, 0, 0), dnm1 = poly(k, -dt, 0), vn = poly(k, 0, 1), vnm1 = poly(k, -dt, 1), err = 0.0;
  const double ca = timeint_accel_coeff(&b);
  for (int s = 1; s <= n; s++) {
    const double tn = s * dt;
    double ah, dnew, vnew;
    timeint_accel_history(&b, 1, &dn, &dnm1, &vn, &vnm1, &ah);
    dnew = (poly(k, tn, 2) - ah) / ca; /* c_a d + a_hist = f */
    timeint_velocity(&b, 1, &dnew, &dn, &dnm1, &vnew);
    timeint_shift(1, &dnew, &dn, &dnm1);
    timeint_shift(1, &vnew, &vn, &vnm1);
    err = fmax(err, fabs(dnew - poly(k, tn, 0)));
  }
  return err;
}

/* Undamped oscillator d'' + ω² d = 0 (d(0) = 1, v(0) = 0, exact history at -dt) with the first-order form:
 * returns the largest ratio E_n/E_0 of E = ½v² + ½ω²d² over the steps and the final ratio. */
static void bdf_oscillator(int order, double wdt, int n, double *emax, double *efinal) {
  const double w = 1.0, dt = wdt / w;
  timeint_bdf b;
  OK(timeint_bdf_init(order, dt, &b));
  double dn = 1.0, dnm1 = cos(-w * dt), vn = 0.0, vnm1 = -w * sin(-w * dt);
  const double e0 = 0.5 * w * w, ca = timeint_accel_coeff(&b);
  *emax = 0.0;
  for (int s = 0; s < n; s++) {
    double ah, dnew, vnew;
    timeint_accel_history(&b, 1, &dn, &dnm1, &vn, &vnm1, &ah);
    dnew = -ah / (ca + w * w);
    timeint_velocity(&b, 1, &dnew, &dn, &dnm1, &vnew);
    timeint_shift(1, &dnew, &dn, &dnm1);
    timeint_shift(1, &vnew, &vn, &vnm1);
    *efinal = (0.5 * vn * vn + 0.5 * w * w * dn * dn) / e0;
    if (s > 2) *emax = fmax(*emax, *efinal);
  }
}

static void test_bdf(void) {
  timeint_bdf b;
  OK(timeint_bdf_init(2, 1e-3, &b));
  CHECK(timeint_accel_coeff(&b) == 9.0 / (4.0 * 1e-6) && timeint_velocity_coeff(&b) == 1.5 / 1e-3,
        "BDF2 coefficients c_a %g c_v %g", timeint_accel_coeff(&b), timeint_velocity_coeff(&b));
  CHECK(timeint_bdf_init(3, 1e-3, &b) == UTIL_ERR_INPUT && timeint_bdf_init(1, 0.0, &b) == UTIL_ERR_INPUT,
        "bad BDF order / dt accepted");
  util_error_clear();
  /* velocity history: v = c_v d_new + v_hist */
  OK(timeint_bdf_init(2, 0.1, &b));
  const double dn[2] = {1.0, 2.0}, dm[2] = {0.5, 1.0}, dnew[2] = {1.7, 2.1};
  double vh[2], v[2];
  timeint_velocity_history(&b, 2, dn, dm, vh);
  timeint_velocity(&b, 2, dnew, dn, dm, v);
  CHECK(fabs(v[0] - (1.5 * 1.7 - 2.0 + 0.25) / 0.1) < 1e-12 && fabs(v[1] - (timeint_velocity_coeff(&b) * 2.1 + vh[1])) < 1e-12,
        "BDF2 velocity %g %g", v[0], v[1]);

  const double e2 = bdf_error(2, 2, 50, 1.0);
  CHECK(e2 <= 1e-10, "BDF2 first-order form not exact for d = t^2: %g", e2);
  double e3[3], e1[3];
  for (int k = 0; k < 3; k++) e3[k] = bdf_error(2, 3, 20 << k, 1.0), e1[k] = bdf_error(1, 2, 20 << k, 1.0);
  const double p3 = log2(e3[1] / e3[2]), p1 = log2(e1[1] / e1[2]);
  printf("BDF2 d=t^2: max error %.2e (exact); BDF2 d=t^3: errors %.3e %.3e %.3e order %.2f; BDF1 d=t^2: errors %.3e "
         "%.3e %.3e order %.2f\n",
         e2, e3[0], e3[1], e3[2], p3, e1[0], e1[1], e1[2], p1);
  CHECK(p3 > 1.8 && p3 < 2.2, "BDF2 order %.2f on d = t^3", p3);
  CHECK(p1 > 0.8 && p1 < 1.2 && e1[2] > 1e-6, "BDF1 order %.2f on d = t^2", p1);
  /* energy of the free oscillator must not grow (the discrete stability the FSI energy test relies on) */
  for (int order = 1; order <= 2; order++) {
    double emax, efin;
    bdf_oscillator(order, 0.3, 400, &emax, &efin);
    printf("BDF%d oscillator w dt = 0.3, 400 steps: max E_n/E_0 (n > 3) = %.6f, final %.6f\n", order, emax, efin);
    CHECK(emax <= 1.0 + 1e-12 && efin < 1.0 && efin > 0.0, "BDF%d oscillator energy grows: %g", order, emax);
  }
}

int main(void) {
  test_bdf();
  test_wall();
  test_membrane_element();
  test_membrane_cylinder();
  test_geometry();
  if (failures) {
    printf("%d check(s) FAILED\n", failures);
    return 1;
  }
  printf("all structure checks passed\n");
  return 0;
}
