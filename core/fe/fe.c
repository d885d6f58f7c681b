/* fe: quadrature, P1/P2 bases, affine geometry (fe.h, docs/fe.md). */
#include "fe/fe.h"

#include <math.h>
#include <string.h>

#include "util/util.h"

static const double fe_pi = 3.14159265358979323846;

/* ================================ topology ======================================================= */

const int fe_tet_edge[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
const int fe_tet_face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
/* face vertices, then P2 edge nodes (t0,t1),(t1,t2),(t0,t2) as 4 + index in fe_tet_edge */
const int fe_tet_face_nodes[4][6] = {
    {1, 2, 3, 5, 9, 8}, {0, 3, 2, 7, 9, 6}, {0, 1, 3, 4, 8, 7}, {0, 2, 1, 6, 5, 4}};
const int fe_tri_edge[3][2] = {{0, 1}, {1, 2}, {0, 2}};
const double fe_tet_p2_nodes[10][3] = {{0, 0, 0},     {1, 0, 0},     {0, 1, 0},     {0, 0, 1},
                                       {0.5, 0, 0},   {0.5, 0.5, 0}, {0, 0.5, 0},   {0, 0, 0.5},
                                       {0.5, 0, 0.5}, {0, 0.5, 0.5}};
const double fe_tri_p2_nodes[6][2] = {{0, 0}, {1, 0}, {0, 1}, {0.5, 0}, {0.5, 0.5}, {0, 0.5}};

static const double tet_vertex[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

/* xi = sum_k lambda_k(s) v_{face[k]} with triangle barycentrics (1-s0-s1, s0, s1). */
void fe_tet_face_point(int f, const double s[2], double xi[3]) {
  const double l[3] = {1.0 - s[0] - s[1], s[0], s[1]};
  for (int d = 0; d < 3; d++) {
    xi[d] = 0.0;
    for (int k = 0; k < 3; k++) xi[d] += l[k] * tet_vertex[fe_tet_face[f][k]][d];
  }
}

/* ================================ 1D Gauss-Jacobi ================================================ */

/* P_n^{(a,0)}(x) and P_{n-1}^{(a,0)}(x) by the three-term recurrence (beta = 0). */
static void jacobi_eval(int n, double a, double x, double *pn, double *pnm1) {
  double p0 = 1.0, p1 = 0.5 * (a + (a + 2.0) * x);
  if (n == 0) {
    *pn = 1.0;
    *pnm1 = 0.0;
    return;
  }
  for (int k = 2; k <= n; k++) {
    const double c = 2.0 * k + a;
    const double c1 = 2.0 * k * (k + a) * (c - 2.0);
    const double c2 = (c - 1.0) * (c * (c - 2.0) * x + a * a);
    const double c3 = 2.0 * (k + a - 1.0) * (k - 1.0) * c;
    const double p2 = (c2 * p1 - c3 * p0) / c1;
    p0 = p1;
    p1 = p2;
  }
  *pn = p1;
  *pnm1 = p0;
}

/* Derivative from (2n+a)(1-x^2) P_n' = n (a - (2n+a) x) P_n + 2 (n+a) n P_{n-1}  (beta = 0). */
static double jacobi_deriv(int n, double a, double x, double pn, double pnm1) {
  const double c = 2.0 * n + a;
  return (n * (a - c * x) * pn + 2.0 * (n + a) * n * pnm1) / (c * (1.0 - x * x));
}

/* n-point Gauss-Jacobi rule on [0,1] for the weight (1-u)^a: sum w_i f(u_i) = int_0^1 (1-u)^a f du,
 * exact for deg f <= 2n-1. Roots of P_n^{(a,0)} by Newton with deflation; weights
 * w = 2^{a+1} / ((1-x^2) P_n'(x)^2) on [-1,1], then mapped (u = (1+x)/2, w /= 2^{a+1}). */
static void gauss_jacobi01(int n, double a, double *u, double *w) {
  double x[FE_QUAD_MAX];
  for (int i = 0; i < n; i++) {
    double r = cos(fe_pi * (i + 0.75) / (n + 0.5));
    for (int it = 0; it < 100; it++) {
      double pn, pm;
      jacobi_eval(n, a, r, &pn, &pm);
      const double dp = jacobi_deriv(n, a, r, pn, pm);
      double s = 0.0;
      for (int j = 0; j < i; j++) s += 1.0 / (r - x[j]);
      const double dr = pn / (dp - pn * s);
      r -= dr;
      if (fabs(dr) < 1e-16) break;
    }
    x[i] = r;
  }
  for (int i = 0; i < n; i++) {
    double pn, pm;
    jacobi_eval(n, a, x[i], &pn, &pm);
    double dp = jacobi_deriv(n, a, x[i], pn, pm);
    x[i] -= pn / dp; /* one polishing step without deflation */
    jacobi_eval(n, a, x[i], &pn, &pm);
    dp = jacobi_deriv(n, a, x[i], pn, pm);
    u[i] = 0.5 * (1.0 + x[i]);
    w[i] = 1.0 / ((1.0 - x[i] * x[i]) * dp * dp); /* 2^{a+1}/(...) / 2^{a+1} */
  }
}

/* ================================ quadrature rules =============================================== */

static int points_per_dir(int degree) { return degree < 1 ? 1 : (degree + 2) / 2; }

/* Duffy map of the cube: xi0 = u, xi1 = v (1-u), xi2 = s (1-u)(1-v), dxi = (1-u)^2 (1-v) du dv ds. */
int fe_quad_tet_collapsed(int degree, fe_quad *q) {
  if (degree > FE_QUAD_TET_MAXDEG)
    return UTIL_ERROR(UTIL_ERR_INPUT, "tet quadrature degree %d exceeds the maximum %d", degree,
                      FE_QUAD_TET_MAXDEG);
  const int n = points_per_dir(degree);
  double u[FE_QUAD_MAX], wu[FE_QUAD_MAX], v[FE_QUAD_MAX], wv[FE_QUAD_MAX], s[FE_QUAD_MAX],
      ws[FE_QUAD_MAX];
  gauss_jacobi01(n, 2.0, u, wu);
  gauss_jacobi01(n, 1.0, v, wv);
  gauss_jacobi01(n, 0.0, s, ws);
  q->dim = 3;
  q->degree = 2 * n - 1;
  q->npts = 0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      for (int k = 0; k < n; k++) {
        double *p = q->xi[q->npts];
        p[0] = u[i];
        p[1] = v[j] * (1.0 - u[i]);
        p[2] = s[k] * (1.0 - u[i]) * (1.0 - v[j]);
        q->w[q->npts++] = wu[i] * wv[j] * ws[k];
      }
  return UTIL_OK;
}

/* xi0 = u, xi1 = v (1-u), dxi = (1-u) du dv. */
int fe_quad_tri_collapsed(int degree, fe_quad *q) {
  if (degree > FE_QUAD_TRI_MAXDEG)
    return UTIL_ERROR(UTIL_ERR_INPUT, "triangle quadrature degree %d exceeds the maximum %d", degree,
                      FE_QUAD_TRI_MAXDEG);
  const int n = points_per_dir(degree);
  double u[FE_QUAD_MAX], wu[FE_QUAD_MAX], v[FE_QUAD_MAX], wv[FE_QUAD_MAX];
  gauss_jacobi01(n, 1.0, u, wu);
  gauss_jacobi01(n, 0.0, v, wv);
  q->dim = 2;
  q->degree = 2 * n - 1;
  q->npts = 0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      double *p = q->xi[q->npts];
      p[0] = u[i];
      p[1] = v[j] * (1.0 - u[i]);
      p[2] = 0.0;
      q->w[q->npts++] = wu[i] * wv[j];
    }
  return UTIL_OK;
}

/* Symmetric rules are given by orbits of barycentric coordinates. */
typedef struct {
  int kind;      /* tet: 1 = (1/4,..), 4 = (a,a,a,1-3a), 6 = (a,a,b,b) b=1/2-a, 12 = (a,a,b,1-2a-b);
                    tri: 1 = centroid, 3 = (a,a,1-2a), 6 = (a,b,1-a-b) */
  double a, b;
  double w;      /* weight of each point of the orbit (already scaled to the reference measure) */
} orbit;

/* Append the point with barycentrics l (l[0] = 1 - sum of the others) and weight w. */
static void add_point(fe_quad *q, double l1, double l2, double l3, double w) {
  double *p = q->xi[q->npts];
  p[0] = l1;
  p[1] = l2;
  p[2] = l3;
  q->w[q->npts++] = w;
}

/* All distinct permutations of a barycentric 4-tuple (at most 24; duplicates skipped). */
static void add_tet_perms(fe_quad *q, const double l[4], double w) {
  static const int perm[24][4] = {
      {0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 1, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {0, 3, 2, 1},
      {1, 0, 2, 3}, {1, 0, 3, 2}, {1, 2, 0, 3}, {1, 2, 3, 0}, {1, 3, 0, 2}, {1, 3, 2, 0},
      {2, 0, 1, 3}, {2, 0, 3, 1}, {2, 1, 0, 3}, {2, 1, 3, 0}, {2, 3, 0, 1}, {2, 3, 1, 0},
      {3, 0, 1, 2}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 1, 2, 0}, {3, 2, 0, 1}, {3, 2, 1, 0}};
  const int first = q->npts;
  for (int p = 0; p < 24; p++) {
    const double m[4] = {l[perm[p][0]], l[perm[p][1]], l[perm[p][2]], l[perm[p][3]]};
    int dup = 0;
    for (int k = first; k < q->npts && !dup; k++)
      dup = q->xi[k][0] == m[1] && q->xi[k][1] == m[2] && q->xi[k][2] == m[3];
    if (!dup) add_point(q, m[1], m[2], m[3], w);
  }
}

static void add_tri_perms(fe_quad *q, const double l[3], double w) {
  static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const int first = q->npts;
  for (int p = 0; p < 6; p++) {
    const double m[3] = {l[perm[p][0]], l[perm[p][1]], l[perm[p][2]]};
    int dup = 0;
    for (int k = first; k < q->npts && !dup; k++) dup = q->xi[k][0] == m[1] && q->xi[k][1] == m[2];
    if (!dup) add_point(q, m[1], m[2], 0.0, w);
  }
}

static void build_tet(fe_quad *q, int degree, const orbit *o, int norb) {
  q->dim = 3;
  q->degree = degree;
  q->npts = 0;
  for (int i = 0; i < norb; i++) {
    const double a = o[i].a, b = o[i].b;
    double l[4];
    switch (o[i].kind) {
      case 1: l[0] = l[1] = l[2] = l[3] = 0.25; break;
      case 4: l[0] = l[1] = l[2] = a; l[3] = 1.0 - 3.0 * a; break;
      case 6: l[0] = l[1] = a; l[2] = l[3] = 0.5 - a; break;
      default: l[0] = l[1] = a; l[2] = b; l[3] = 1.0 - 2.0 * a - b; break;
    }
    add_tet_perms(q, l, o[i].w);
  }
}

static void build_tri(fe_quad *q, int degree, const orbit *o, int norb) {
  q->dim = 2;
  q->degree = degree;
  q->npts = 0;
  for (int i = 0; i < norb; i++) {
    const double a = o[i].a, b = o[i].b;
    double l[3];
    switch (o[i].kind) {
      case 1: l[0] = l[1] = l[2] = 1.0 / 3.0; break;
      case 3: l[0] = l[1] = a; l[2] = 1.0 - 2.0 * a; break;
      default: l[0] = a; l[1] = b; l[2] = 1.0 - a - b; break;
    }
    add_tri_perms(q, l, o[i].w);
  }
}

/* Tet rules (weights for volume 1/6):
 *  degree 1: centroid, 1 point.
 *  degree 2: 4 points, a = (5 - sqrt 5)/20 (Keast #1).
 *  degree 5: 14 points, positive weights (Walkington / Keast family).
 *  degree 6: 24 points, Keast #6, positive weights.
 *  degree 3, 7, 8, 9: collapsed Gauss-Jacobi (8, 64, 125, 125 points). */
int fe_quad_tet(int degree, fe_quad *q) {
  if (degree <= 1) {
    const orbit o[] = {{1, 0, 0, 1.0 / 6.0}};
    build_tet(q, 1, o, 1);
  } else if (degree == 2) {
    const orbit o[] = {{4, (5.0 - sqrt(5.0)) / 20.0, 0, 1.0 / 24.0}};
    build_tet(q, 2, o, 1);
  } else if (degree == 4 || degree == 5) {
    const orbit o[] = {{4, 0.0927352503108912264, 0, 0.01224884051939365826},
                       {4, 0.3108859192633006097, 0, 0.01878132095300264180},
                       {6, 0.0455037041256496494, 0, 0.007091003462846911073}};
    build_tet(q, 5, o, 3);
  } else if (degree == 6) {
    const orbit o[] = {{4, 0.214602871259151684, 0, 0.00665379170969464506},
                       {4, 0.0406739585346113397, 0, 0.00167953517588677620},
                       {4, 0.322337890142275646, 0, 0.00922619692394239843},
                       {12, 0.0636610018750175299, 0.269672331458315867, 0.00803571428571428248}};
    build_tet(q, 6, o, 4);
  } else {
    UTIL_CHECK(fe_quad_tet_collapsed(degree, q));
  }
  return UTIL_OK;
}

/* Triangle rules (weights for area 1/2), Dunavant (1985):
 *  degree 1: centroid; degree 2: 3 points (1/6,1/6,2/3); degree 3-4: 6 points; degree 5: 7 points
 *  (closed form with sqrt 15); degree 6: 12 points; degree >= 7: collapsed Gauss-Jacobi. */
int fe_quad_tri(int degree, fe_quad *q) {
  if (degree <= 1) {
    const orbit o[] = {{1, 0, 0, 0.5}};
    build_tri(q, 1, o, 1);
  } else if (degree == 2) {
    const orbit o[] = {{3, 1.0 / 6.0, 0, 1.0 / 6.0}};
    build_tri(q, 2, o, 1);
  } else if (degree <= 4) {
    const orbit o[] = {{3, 0.44594849091596488632, 0, 0.5 * 0.22338158967801146570},
                       {3, 0.091576213509770743460, 0, 0.5 * 0.10995174365532186764}};
    build_tri(q, 4, o, 2);
  } else if (degree == 5) {
    const double r = sqrt(15.0);
    const orbit o[] = {{1, 0, 0, 0.5 * 0.225},
                       {3, (6.0 - r) / 21.0, 0, 0.5 * (155.0 - r) / 1200.0},
                       {3, (6.0 + r) / 21.0, 0, 0.5 * (155.0 + r) / 1200.0}};
    build_tri(q, 5, o, 3);
  } else if (degree == 6) {
    const orbit o[] = {{3, 0.24928674517091042129, 0, 0.5 * 0.116786275726379366030},
                       {3, 0.06308901449150222834, 0, 0.5 * 0.050844906370206816921},
                       {6, 0.05314504984481694735, 0.31035245103378440542,
                        0.5 * 0.082851075618373575194}};
    build_tri(q, 6, o, 3);
  } else {
    UTIL_CHECK(fe_quad_tri_collapsed(degree, q));
  }
  return UTIL_OK;
}

/* ================================ bases ========================================================== */

/* Reference gradients of the barycentrics l0..l3 of the tet. */
static const double tet_dl[4][3] = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
static const double tri_dl[3][2] = {{-1, -1}, {1, 0}, {0, 1}};

void fe_tet_p1_basis(const double xi[3], double phi[4], double dphi[4][3]) {
  phi[0] = 1.0 - xi[0] - xi[1] - xi[2];
  phi[1] = xi[0];
  phi[2] = xi[1];
  phi[3] = xi[2];
  if (dphi) memcpy(dphi, tet_dl, sizeof tet_dl);
}

/* phi_i = l_i (2 l_i - 1), grad = (4 l_i - 1) grad l_i; phi_{4+e} = 4 l_a l_b,
 * grad = 4 (l_a grad l_b + l_b grad l_a). */
void fe_tet_p2_basis(const double xi[3], double phi[10], double dphi[10][3]) {
  const double l[4] = {1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]};
  for (int i = 0; i < 4; i++) {
    phi[i] = l[i] * (2.0 * l[i] - 1.0);
    if (dphi)
      for (int d = 0; d < 3; d++) dphi[i][d] = (4.0 * l[i] - 1.0) * tet_dl[i][d];
  }
  for (int e = 0; e < 6; e++) {
    const int a = fe_tet_edge[e][0], b = fe_tet_edge[e][1];
    phi[4 + e] = 4.0 * l[a] * l[b];
    if (dphi)
      for (int d = 0; d < 3; d++) dphi[4 + e][d] = 4.0 * (l[a] * tet_dl[b][d] + l[b] * tet_dl[a][d]);
  }
}

void fe_tri_p1_basis(const double xi[2], double phi[3], double dphi[3][2]) {
  phi[0] = 1.0 - xi[0] - xi[1];
  phi[1] = xi[0];
  phi[2] = xi[1];
  if (dphi) memcpy(dphi, tri_dl, sizeof tri_dl);
}

void fe_tri_p2_basis(const double xi[2], double phi[6], double dphi[6][2]) {
  const double l[3] = {1.0 - xi[0] - xi[1], xi[0], xi[1]};
  for (int i = 0; i < 3; i++) {
    phi[i] = l[i] * (2.0 * l[i] - 1.0);
    if (dphi)
      for (int d = 0; d < 2; d++) dphi[i][d] = (4.0 * l[i] - 1.0) * tri_dl[i][d];
  }
  for (int e = 0; e < 3; e++) {
    const int a = fe_tri_edge[e][0], b = fe_tri_edge[e][1];
    phi[3 + e] = 4.0 * l[a] * l[b];
    if (dphi)
      for (int d = 0; d < 2; d++) dphi[3 + e][d] = 4.0 * (l[a] * tri_dl[b][d] + l[b] * tri_dl[a][d]);
  }
}

/* ================================ 3x3 algebra ==================================================== */

double fe_mat3_det(const double a[3][3]) {
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
         a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

/* inv = adj(a)^T / det a. */
int fe_mat3_inv(const double a[3][3], double inv[3][3], double *det) {
  const double d = fe_mat3_det(a);
  double nrm2 = 0.0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) nrm2 += a[i][j] * a[i][j];
  const double nrm = sqrt(nrm2);
  if (det) *det = d;
  if (!(fabs(d) > 1e-14 * nrm * nrm * nrm))
    return UTIL_ERROR(UTIL_ERR_INPUT, "singular 3x3 matrix: det = %g, Frobenius norm = %g", d, nrm);
  const double s = 1.0 / d;
  inv[0][0] = s * (a[1][1] * a[2][2] - a[1][2] * a[2][1]);
  inv[0][1] = s * (a[0][2] * a[2][1] - a[0][1] * a[2][2]);
  inv[0][2] = s * (a[0][1] * a[1][2] - a[0][2] * a[1][1]);
  inv[1][0] = s * (a[1][2] * a[2][0] - a[1][0] * a[2][2]);
  inv[1][1] = s * (a[0][0] * a[2][2] - a[0][2] * a[2][0]);
  inv[1][2] = s * (a[0][2] * a[1][0] - a[0][0] * a[1][2]);
  inv[2][0] = s * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  inv[2][1] = s * (a[0][1] * a[2][0] - a[0][0] * a[2][1]);
  inv[2][2] = s * (a[0][0] * a[1][1] - a[0][1] * a[1][0]);
  return UTIL_OK;
}

void fe_mat3_mul(const double a[3][3], const double b[3][3], double c[3][3]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
}

void fe_mat3_tmul(const double a[3][3], const double b[3][3], double c[3][3]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) c[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
}

void fe_mat3_transpose(const double a[3][3], double at[3][3]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) at[j][i] = a[i][j];
}

void fe_mat3_vec(const double a[3][3], const double v[3], double y[3]) {
  for (int i = 0; i < 3; i++) y[i] = a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2];
}

void fe_mat3_tvec(const double a[3][3], const double v[3], double y[3]) {
  for (int i = 0; i < 3; i++) y[i] = a[0][i] * v[0] + a[1][i] * v[1] + a[2][i] * v[2];
}

void fe_vec3_cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

double fe_vec3_dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* ================================ geometry ======================================================= */

int fe_tet_geometry(const double xv[4][3], fe_tet_geom *g) {
  /* locals, copied at the end (also avoids a GCC -fsanitize stringop-overflow false positive) */
  double J[3][3], Jinv[3][3], hmax = 0.0;
  for (int j = 0; j < 3; j++)
    for (int i = 0; i < 3; i++) J[i][j] = xv[j + 1][i] - xv[0][i];
  for (int e = 0; e < 6; e++) {
    const double *p = xv[fe_tet_edge[e][0]], *r = xv[fe_tet_edge[e][1]];
    const double h = sqrt((p[0] - r[0]) * (p[0] - r[0]) + (p[1] - r[1]) * (p[1] - r[1]) +
                          (p[2] - r[2]) * (p[2] - r[2]));
    if (h > hmax) hmax = h;
  }
  const double det = fe_mat3_det((const double(*)[3])J);
  if (!(det > 1e-13 * hmax * hmax * hmax))
    return UTIL_ERROR(UTIL_ERR_MESH,
                      "inverted or degenerate tet: det J = %g (max edge %g), vertex 0 = (%g, %g, %g)",
                      det, hmax, xv[0][0], xv[0][1], xv[0][2]);
  UTIL_CHECK(fe_mat3_inv((const double(*)[3])J, Jinv, NULL));
  memcpy(g->x0, xv[0], sizeof g->x0);
  memcpy(g->J, J, sizeof J);
  memcpy(g->Jinv, Jinv, sizeof Jinv);
  g->detJ = det;
  return UTIL_OK;
}

void fe_tet_map(const fe_tet_geom *g, const double xi[3], double x[3]) {
  fe_mat3_vec(g->J, xi, x);
  for (int d = 0; d < 3; d++) x[d] += g->x0[d];
}

/* grad = J^{-T} ghat, i.e. grad_i = sum_j Jinv[j][i] ghat_j. */
void fe_tet_grad(const fe_tet_geom *g, const double ghat[3], double grad[3]) {
  fe_mat3_tvec(g->Jinv, ghat, grad);
}

/* P = J G^{-1} with G = J^T J the metric of the 3x2 Jacobian J = [t1 t2]. */
int fe_tri_geometry(const double xv[3][3], fe_tri_geom *g) {
  double c[3];
  for (int d = 0; d < 3; d++) {
    g->x0[d] = xv[0][d];
    g->t[0][d] = xv[1][d] - xv[0][d];
    g->t[1][d] = xv[2][d] - xv[0][d];
  }
  fe_vec3_cross(g->t[0], g->t[1], c);
  const double g11 = fe_vec3_dot(g->t[0], g->t[0]), g22 = fe_vec3_dot(g->t[1], g->t[1]);
  const double g12 = fe_vec3_dot(g->t[0], g->t[1]);
  g->dA = sqrt(fe_vec3_dot(c, c));
  if (!(g->dA > 1e-14 * sqrt(g11 * g22)))
    return UTIL_ERROR(UTIL_ERR_MESH, "degenerate triangle: |t1 x t2| = %g, vertex 0 = (%g, %g, %g)",
                      g->dA, xv[0][0], xv[0][1], xv[0][2]);
  for (int d = 0; d < 3; d++) g->n[d] = c[d] / g->dA;
  const double det = g11 * g22 - g12 * g12;
  const double Gi[2][2] = {{g22 / det, -g12 / det}, {-g12 / det, g11 / det}};
  for (int i = 0; i < 3; i++)
    for (int a = 0; a < 2; a++) g->P[i][a] = g->t[0][i] * Gi[0][a] + g->t[1][i] * Gi[1][a];
  return UTIL_OK;
}

void fe_tri_map(const fe_tri_geom *g, const double s[2], double x[3]) {
  for (int d = 0; d < 3; d++) x[d] = g->x0[d] + g->t[0][d] * s[0] + g->t[1][d] * s[1];
}

void fe_tri_surface_grad(const fe_tri_geom *g, const double ghat[2], double grad[3]) {
  for (int i = 0; i < 3; i++) grad[i] = g->P[i][0] * ghat[0] + g->P[i][1] * ghat[1];
}

/* ================================ element tables ================================================= */

int fe_tet_p2_eval(const double xv[4][3], const fe_quad *q, fe_tet_p2_table *t) {
  if (q->dim != 3 || q->npts < 1 || q->npts > FE_QUAD_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "fe_tet_p2_eval needs a tet rule (got dim %d, %d points)",
                      q->dim, q->npts);
  fe_tet_geom *g = &t->geom;
  UTIL_CHECK(fe_tet_geometry(xv, g));
  t->npts = q->npts;
  t->volume = g->detJ / 6.0;
  for (int i = 0; i < 4; i++) fe_tet_grad(g, tet_dl[i], t->dphi1[i]);
  for (int k = 0; k < q->npts; k++) {
    double ref[10][3];
    fe_tet_map(g, q->xi[k], t->x[k]);
    t->wdx[k] = g->detJ * q->w[k];
    fe_tet_p1_basis(q->xi[k], t->phi1[k], NULL);
    fe_tet_p2_basis(q->xi[k], t->phi2[k], ref);
    for (int i = 0; i < 10; i++) fe_tet_grad(g, ref[i], t->dphi2[k][i]);
  }
  return UTIL_OK;
}

int fe_tri_p2_eval(const double xv[3][3], const fe_quad *q, fe_tri_p2_table *t) {
  if (q->dim != 2 || q->npts < 1 || q->npts > FE_QUAD_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "fe_tri_p2_eval needs a triangle rule (got dim %d, %d points)",
                      q->dim, q->npts);
  fe_tri_geom *g = &t->geom;
  UTIL_CHECK(fe_tri_geometry(xv, g));
  t->npts = q->npts;
  t->area = 0.5 * g->dA;
  for (int i = 0; i < 3; i++) fe_tri_surface_grad(g, tri_dl[i], t->dphi1[i]);
  for (int k = 0; k < q->npts; k++) {
    double ref[6][2];
    fe_tri_map(g, q->xi[k], t->x[k]);
    t->wda[k] = g->dA * q->w[k];
    fe_tri_p1_basis(q->xi[k], t->phi1[k], NULL);
    fe_tri_p2_basis(q->xi[k], t->phi2[k], ref);
    for (int i = 0; i < 6; i++) fe_tri_surface_grad(g, ref[i], t->dphi2[k][i]);
  }
  return UTIL_OK;
}

/* Face f: points xi = fe_tet_face_point(f, s_k); n, dA from the face triangle (vertices in
 * fe_tet_face order, so n is outward); gradients are the tet's J^{-T} gradhat phi. */
int fe_tet_face_p2_eval(const double xv[4][3], int f, const fe_quad *q, fe_tet_face_table *t) {
  if (f < 0 || f > 3) return UTIL_ERROR(UTIL_ERR_INPUT, "local face index %d not in 0..3", f);
  if (q->dim != 2 || q->npts < 1 || q->npts > FE_QUAD_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "fe_tet_face_p2_eval needs a triangle rule (got dim %d, %d points)", q->dim,
                      q->npts);
  fe_tet_geom *g = &t->geom;
  UTIL_CHECK(fe_tet_geometry(xv, g));
  double xf[3][3];
  fe_tri_geom tg;
  for (int k = 0; k < 3; k++) memcpy(xf[k], xv[fe_tet_face[f][k]], sizeof xf[k]);
  UTIL_CHECK(fe_tri_geometry((const double(*)[3])xf, &tg));
  t->npts = q->npts;
  t->face = f;
  memcpy(t->n, tg.n, sizeof t->n);
  t->area = 0.5 * tg.dA;
  for (int i = 0; i < 4; i++) fe_tet_grad(g, tet_dl[i], t->dphi1[i]);
  for (int k = 0; k < q->npts; k++) {
    double ref[10][3];
    fe_tet_face_point(f, q->xi[k], t->xi[k]);
    fe_tet_map(g, t->xi[k], t->x[k]);
    t->wda[k] = tg.dA * q->w[k];
    fe_tet_p1_basis(t->xi[k], t->phi1[k], NULL);
    fe_tet_p2_basis(t->xi[k], t->phi2[k], ref);
    for (int i = 0; i < 10; i++) fe_tet_grad(g, ref[i], t->dphi2[k][i]);
  }
  return UTIL_OK;
}
