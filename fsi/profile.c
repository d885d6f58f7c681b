/* profile: the Dirichlet velocity profile of flow-rate sections (profile.h; docs/formulation-fluid.md
 * "Flow-rate sections"). */
#include "profile.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe/fe.h"
#include "fsi.h"
#include "util/util.h"

#define PROFILE_TRI_DOUBLES 25 /* gathered per triangle: face gid, 6 node gids, 18 coordinates */

/* ---- the section from a triangle soup ----------------------------------------------------------- */

void fsi_profile_face_free(fsi_profile_face *F) {
  free(F->gid), free(F->xyz), free(F->tri);
  memset(F, 0, sizeof *F);
}

static int profile_cmp_i64(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

/* Index of gid in the sorted F->gid, -1 if absent. */
static int profile_node(const fsi_profile_face *F, int64_t gid) {
  const int64_t *p = bsearch(&gid, F->gid, (size_t)F->nnode, sizeof *F->gid, profile_cmp_i64);
  return p ? (int)(p - F->gid) : -1;
}

static int profile_face_fill(int ntri, const int64_t *tri_gid, const double *tri_xyz, fsi_profile_face *F) {
  size_t m = 6 * (size_t)ntri;
  UTIL_ALLOC(F->gid, m + 1);
  memcpy(F->gid, tri_gid, m * sizeof *F->gid);
  qsort(F->gid, m, sizeof *F->gid, profile_cmp_i64);
  size_t n = 0;
  for (size_t i = 0; i < m; i++)
    if (n == 0 || F->gid[i] != F->gid[n - 1]) F->gid[n++] = F->gid[i];
  F->nnode = (int)n, F->ntri = ntri;
  UTIL_ALLOC(F->xyz, 3 * n + 1);
  UTIL_ALLOC(F->tri, m + 1);
  for (size_t i = 0; i < m; i++) {
    int k = profile_node(F, tri_gid[i]);
    F->tri[i] = k;
    for (int c = 0; c < 3; c++) F->xyz[3 * k + c] = tri_xyz[3 * i + c];
  }
  return UTIL_OK;
}

int fsi_profile_face_build(int ntri, const int64_t *tri_gid, const double *tri_xyz, fsi_profile_face *F) {
  memset(F, 0, sizeof *F);
  int st = profile_face_fill(ntri, tri_gid, tri_xyz, F);
  if (st) fsi_profile_face_free(F);
  return st;
}

/* ---- geometry: area, centroid, mean normal, rim, circularity -------------------------------------- */

static void profile_vertices(const fsi_profile_face *F, int t, double xv[3][3]) {
  for (int a = 0; a < 3; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = F->xyz[3 * F->tri[6 * t + a] + c];
}

/* Area, area centroid and nbar (profile.h). */
static int profile_geometry(const fsi_profile_face *F, const char *name, fsi_profile_info *info) {
  double A = 0, c[3] = {0, 0, 0}, nv[3] = {0, 0, 0};
  for (int t = 0; t < F->ntri; t++) {
    double x[3][3], e1[3], e2[3];
    profile_vertices(F, t, x);
    for (int k = 0; k < 3; k++) e1[k] = x[1][k] - x[0][k], e2[k] = x[2][k] - x[0][k];
    double av[3] = {0.5 * (e1[1] * e2[2] - e1[2] * e2[1]), 0.5 * (e1[2] * e2[0] - e1[0] * e2[2]),
                    0.5 * (e1[0] * e2[1] - e1[1] * e2[0])};
    double a = sqrt(av[0] * av[0] + av[1] * av[1] + av[2] * av[2]);
    A += a;
    for (int k = 0; k < 3; k++) nv[k] += av[k], c[k] += a * (x[0][k] + x[1][k] + x[2][k]) / 3.0;
  }
  double nn = sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
  if (!(A > 0) || !(nn > 1e-12 * A))
    return UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s': the flow_rate section has %d triangles of area %g cm^2 and no "
                      "mean normal; allowed: a (nearly) flat fluid section", name, F->ntri, A);
  info->area = A;
  for (int k = 0; k < 3; k++) info->centre[k] = c[k] / A, info->normal[k] = nv[k] / nn;
  return UTIL_OK;
}

/* rim[k] = 1 for the nodes of the section's boundary edges: an edge whose midpoint node belongs to one
 * triangle only. */
static int profile_rim(const fsi_profile_face *F, char *rim, fsi_profile_info *info) {
  static const int EDGE[3][3] = {{3, 0, 1}, {4, 1, 2}, {5, 0, 2}}; /* midpoint, its two vertices */
  int *count;
  UTIL_CALLOC(count, F->nnode + 1);
  for (int t = 0; t < F->ntri; t++)
    for (int e = 0; e < 3; e++) count[F->tri[6 * t + EDGE[e][0]]]++;
  memset(rim, 0, (size_t)F->nnode);
  for (int t = 0; t < F->ntri; t++)
    for (int e = 0; e < 3; e++)
      if (count[F->tri[6 * t + EDGE[e][0]]] == 1)
        for (int j = 0; j < 3; j++) rim[F->tri[6 * t + EDGE[e][j]]] = 1;
  free(count);
  info->nrim = 0;
  for (int k = 0; k < F->nnode; k++) info->nrim += rim[k];
  return UTIL_OK;
}

/* In-plane distance of node k to the centroid. */
static double profile_dist(const fsi_profile_face *F, int k, const fsi_profile_info *info) {
  double d[3], dn = 0, r2 = 0;
  for (int c = 0; c < 3; c++) d[c] = F->xyz[3 * k + c] - info->centre[c], dn += d[c] * info->normal[c];
  for (int c = 0; c < 3; c++) r2 += (d[c] - dn * info->normal[c]) * (d[c] - dn * info->normal[c]);
  return sqrt(r2);
}

/* radius = mean rim-vertex distance, spread = max |distance - radius| / radius. */
static void profile_circle(const fsi_profile_face *F, const char *rim, fsi_profile_info *info) {
  double sum = 0, dmin = INFINITY, dmax = 0;
  int n = 0;
  for (int t = 0; t < F->ntri; t++)
    for (int a = 0; a < 3; a++) {
      int k = F->tri[6 * t + a];
      if (!rim[k]) continue;
      double d = profile_dist(F, k, info); /* a vertex shared by two rim edges counts twice: equal weights */
      sum += d, n++, dmin = fmin(dmin, d), dmax = fmax(dmax, d);
    }
  info->radius = n ? sum / n : 0;
  info->spread = info->radius > 0 ? fmax(dmax - info->radius, info->radius - dmin) / info->radius : INFINITY;
}

/* ---- the Poisson face problem (profile.h): -Lap_Gamma phi = 1, phi = 0 on the rim ---------------------- */

typedef struct {
  int n;
  int *start, *col; /* CSR */
  double *val;
} profile_csr;

typedef struct {
  int i, j;
  double v;
} profile_entry;

static int profile_entry_cmp(const void *a, const void *b) {
  const profile_entry *x = a, *y = b;
  return x->i != y->i ? (x->i > y->i) - (x->i < y->i) : (x->j > y->j) - (x->j < y->j);
}

/* Triplets of the P2 stiffness on free (non-rim) rows and columns, unit diagonal on rim rows, and the load
 * b_a = int psi_a (zero on the rim). */
static int profile_triplets(const fsi_profile_face *F, const char *rim, profile_entry *e, int *ne, double *b) {
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(4, &q));
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  if (!T) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for a face table");
  int m = 0, st = UTIL_OK;
  for (int t = 0; !st && t < F->ntri; t++) {
    double xv[3][3];
    profile_vertices(F, t, xv);
    st = fe_tri_p2_eval(xv, &q, T);
    const int *nd = &F->tri[6 * t];
    for (int a = 0; !st && a < 6; a++) {
      if (rim[nd[a]]) continue;
      for (int k = 0; k < T->npts; k++) b[nd[a]] += T->wda[k] * T->phi2[k][a];
      for (int c = 0; c < 6; c++) {
        if (rim[nd[c]]) continue;
        double v = 0;
        for (int k = 0; k < T->npts; k++)
          v += T->wda[k] * (T->dphi2[k][a][0] * T->dphi2[k][c][0] + T->dphi2[k][a][1] * T->dphi2[k][c][1] +
                            T->dphi2[k][a][2] * T->dphi2[k][c][2]);
        e[m++] = (profile_entry){nd[a], nd[c], v};
      }
    }
  }
  free(T);
  for (int k = 0; k < F->nnode; k++)
    if (rim[k]) e[m++] = (profile_entry){k, k, 1.0};
  *ne = m;
  return st;
}

/* The CSR matrix from the sorted, summed triplets. */
static int profile_csr_build(int n, profile_entry *e, int ne, profile_csr *A) {
  qsort(e, (size_t)ne, sizeof *e, profile_entry_cmp);
  A->n = n;
  UTIL_CALLOC(A->start, n + 1);
  UTIL_ALLOC(A->col, ne + 1);
  UTIL_ALLOC(A->val, ne + 1);
  int m = 0;
  for (int k = 0; k < ne; k++) {
    if (m > 0 && e[k].i == e[m - 1].i && e[k].j == e[m - 1].j) {
      e[m - 1].v += e[k].v;
      continue;
    }
    e[m++] = e[k];
  }
  for (int k = 0; k < m; k++) A->start[e[k].i + 1]++, A->col[k] = e[k].j, A->val[k] = e[k].v;
  for (int i = 0; i < n; i++) A->start[i + 1] += A->start[i];
  return UTIL_OK;
}

static void profile_csr_free(profile_csr *A) {
  free(A->start), free(A->col), free(A->val);
  memset(A, 0, sizeof *A);
}

static void profile_matvec(const profile_csr *A, const double *x, double *y) {
  for (int i = 0; i < A->n; i++) {
    double s = 0;
    for (int k = A->start[i]; k < A->start[i + 1]; k++) s += A->val[k] * x[A->col[k]];
    y[i] = s;
  }
}

static double profile_dot(int n, const double *x, const double *y) {
  double s = 0;
  for (int i = 0; i < n; i++) s += x[i] * y[i];
  return s;
}

/* Jacobi-preconditioned CG for the SPD A x = b from x = 0, to |r| <= 1e-13 |b|; w: 5 n scratch. */
static int profile_cg(const profile_csr *A, const double *b, double *x, double *w, const char *name, int *iters) {
  int n = A->n;
  double *r = w, *z = w + n, *p = w + 2 * n, *Ap = w + 3 * n, *dinv = w + 4 * n;
  double bn = sqrt(profile_dot(n, b, b));
  for (int i = 0; i < n; i++) {
    x[i] = 0, r[i] = b[i], dinv[i] = 1.0;
    for (int k = A->start[i]; k < A->start[i + 1]; k++)
      if (A->col[k] == i && A->val[k] > 0) dinv[i] = 1.0 / A->val[k];
    z[i] = p[i] = dinv[i] * r[i];
  }
  double rz = profile_dot(n, r, z);
  int it = 0, maxit = 10 * n + 100;
  while (it < maxit && sqrt(profile_dot(n, r, r)) > 1e-13 * bn) {
    profile_matvec(A, p, Ap);
    double alpha = rz / profile_dot(n, p, Ap);
    for (int i = 0; i < n; i++) x[i] += alpha * p[i], r[i] -= alpha * Ap[i];
    for (int i = 0; i < n; i++) z[i] = dinv[i] * r[i];
    double rz1 = profile_dot(n, r, z);
    for (int i = 0; i < n; i++) p[i] = z[i] + (rz1 / rz) * p[i];
    rz = rz1, it++;
  }
  *iters = it;
  if (sqrt(profile_dot(n, r, r)) > 1e-13 * bn)
    return UTIL_ERROR(UTIL_ERR_SOLVER, "face group '%s': the Poisson profile's CG did not converge in %d iterations "
                      "(%d unknowns)", name, it, n);
  return UTIL_OK;
}

/* f = phi of the face problem (profile.h "poisson"). */
static int profile_poisson(const fsi_profile_face *F, const char *rim, const char *name, double *f, int *iters) {
  int n = F->nnode, ne = 0, st;
  profile_entry *e = util_calloc(36 * (size_t)F->ntri + (size_t)n + 1, sizeof *e);
  double *b = util_calloc((size_t)n + 1, sizeof *b), *w = util_calloc(5 * (size_t)n + 1, sizeof *w);
  profile_csr A = {0};
  st = e && b && w ? UTIL_OK : UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for the %d-node face problem", n);
  if (!st) st = profile_triplets(F, rim, e, &ne, b);
  if (!st) st = profile_csr_build(n, e, ne, &A);
  if (!st) st = profile_cg(&A, b, f, w, name, iters);
  profile_csr_free(&A);
  free(e), free(b), free(w);
  return st;
}

/* ---- the profile ------------------------------------------------------------------------------------ */

/* The discrete flux int (I_h g) . n dA of fsi/flux.c (degree-4 rule, P2 interpolant, face normals). */
static int profile_flux(const fsi_profile_face *F, const double *g, double *flux) {
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(4, &q));
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  if (!T) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for a face table");
  int st = UTIL_OK;
  *flux = 0;
  for (int t = 0; !st && t < F->ntri; t++) {
    double xv[3][3];
    profile_vertices(F, t, xv);
    st = fe_tri_p2_eval(xv, &q, T);
    const double *n = T->geom.n;
    for (int k = 0; !st && k < T->npts; k++)
      for (int a = 0; a < 6; a++) {
        const double *ga = &g[3 * F->tri[6 * t + a]];
        *flux += T->wda[k] * T->phi2[k][a] * (ga[0] * n[0] + ga[1] * n[1] + ga[2] * n[2]);
      }
  }
  free(T);
  return st;
}

/* The kind to use: auto resolves by circularity; parabolic on a non-circular section is an input error. */
static int profile_kind(int kind, double tol, const char *name, const fsi_profile_info *info, int *out) {
  int round = info->spread <= tol;
  if (kind == CONFIG_PROFILE_AUTO) kind = round ? CONFIG_PROFILE_PARABOLIC : CONFIG_PROFILE_POISSON;
  if (kind == CONFIG_PROFILE_PARABOLIC && !round)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] profile = parabolic needs a circular section, but the rim vertices "
                      "lie %.4g cm from the centroid within +-%.3g %% (circle_tolerance = %.3g %%); allowed: profile = "
                      "poisson (any section shape) or auto, or a larger circle_tolerance", name, info->radius,
                      100 * info->spread, 100 * tol);
  *out = kind;
  return UTIL_OK;
}

/* f per node (0 on the rim), then g = -c f nbar normalised to the discrete flux -1. */
static int profile_values(const fsi_profile_face *F, const char *rim, const char *name, fsi_profile_info *info,
                          double *g) {
  double *f = util_calloc((size_t)F->nnode + 1, sizeof *f);
  if (!f) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d nodes", F->nnode);
  int st = UTIL_OK;
  if (info->kind == CONFIG_PROFILE_POISSON) st = profile_poisson(F, rim, name, f, &info->cg_iterations);
  for (int k = 0; !st && k < F->nnode; k++) {
    if (info->kind == CONFIG_PROFILE_PARABOLIC) {
      double r = profile_dist(F, k, info) / info->radius;
      f[k] = fmax(0.0, 1.0 - r * r);
    }
    if (info->kind == CONFIG_PROFILE_PLUG) f[k] = 1.0;
    if (rim[k]) f[k] = 0.0;
    for (int c = 0; c < 3; c++) g[3 * k + c] = -f[k] * info->normal[c];
  }
  free(f);
  double flux = 0;
  if (!st) st = profile_flux(F, g, &flux);
  if (!st && !(flux < -1e-12 * info->area))
    st = UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s': the flow_rate profile carries no flow (flux %g): every node of the "
                    "section lies on its rim (%d of %d nodes); allowed: a section with interior nodes (refine the mesh)",
                    name, flux, info->nrim, F->nnode);
  for (int k = 0; !st && k < 3 * F->nnode; k++) g[k] /= -flux;
  return st;
}

int fsi_profile_compute(const fsi_profile_face *F, int kind, double tol, const char *name, double *g,
                        fsi_profile_info *info) {
  memset(info, 0, sizeof *info);
  if (F->ntri <= 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s' has no faces: a flow_rate section needs triangles", name);
  UTIL_CHECK(profile_geometry(F, name, info));
  char *rim = util_calloc((size_t)F->nnode + 1, 1);
  if (!rim) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d nodes", F->nnode);
  int st = profile_rim(F, rim, info);
  if (!st) profile_circle(F, rim, info);
  if (!st) st = profile_kind(kind, tol, name, info, &info->kind);
  if (!st) st = profile_values(F, rim, name, info, g);
  free(rim);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ---- the problem's flow_rate rows ---------------------------------------------------------------------- */

/* [collective] Every rank's triangles of face tag `tag` in face gid order: face gid, 6 node gids and 18
 * coordinates per triangle, summed into one zero array over the ranks (util_allreduce_sum_double: each
 * face lives on one rank; gids < 2^53 are exact in a double). */
static int profile_gather(const fsi_problem *P, int tag, double **buf, int *ntri) {
  const dof_mesh *dm = &P->dm;
  int size = util_size(), rank = util_rank(), mine = 0;
  for (int f = 0; f < dm->nface; f++) mine += dm->face_tag[f] == tag;
  double *cnt = util_calloc((size_t)size, sizeof *cnt);
  if (!cnt) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d counts", size);
  cnt[rank] = mine;
  int st = util_allreduce_sum_double(cnt, size);
  int off = 0, total = 0;
  for (int r = 0; r < size; r++) off += r < rank ? (int)cnt[r] : 0, total += (int)cnt[r];
  free(cnt);
  UTIL_CHECK(st);
  *ntri = total;
  *buf = util_calloc((size_t)PROFILE_TRI_DOUBLES * total + 1, sizeof **buf);
  if (!*buf) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d section triangles", total);
  for (int f = 0, k = off; f < dm->nface; f++) {
    if (dm->face_tag[f] != tag) continue;
    double *e = &(*buf)[(size_t)PROFILE_TRI_DOUBLES * k++];
    e[0] = (double)dm->face_gid[f];
    for (int a = 0; a < 6; a++) {
      e[1 + a] = (double)dm->face_node[6 * f + a];
      for (int c = 0; c < 3; c++) e[7 + 3 * a + c] = dm->node_xyz[3 * dm->face_lnode[6 * f + a] + c];
    }
  }
  return util_allreduce_sum_double(*buf, PROFILE_TRI_DOUBLES * total);
}

static int profile_cmp_tri(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* [collective] The section of face tag `tag` on every rank. */
static int profile_section(const fsi_problem *P, int tag, fsi_profile_face *F) {
  double *buf = NULL;
  int ntri = 0;
  int st = profile_gather(P, tag, &buf, &ntri);
  int64_t *gid = st ? NULL : util_calloc(6 * (size_t)ntri + 1, sizeof *gid);
  double *xyz = st ? NULL : util_calloc(18 * (size_t)ntri + 1, sizeof *xyz);
  if (!st && (!gid || !xyz)) st = UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d section triangles", ntri);
  if (!st) {
    qsort(buf, (size_t)ntri, PROFILE_TRI_DOUBLES * sizeof *buf, profile_cmp_tri); /* face gid order */
    for (int k = 0; k < ntri; k++) {
      const double *e = &buf[(size_t)PROFILE_TRI_DOUBLES * k];
      for (int a = 0; a < 6; a++) gid[6 * k + a] = (int64_t)e[1 + a];
      memcpy(&xyz[18 * (size_t)k], e + 7, 18 * sizeof *xyz);
    }
    st = fsi_profile_face_build(ntri, gid, xyz, F);
  }
  free(buf), free(gid), free(xyz);
  return st;
}

static const char *profile_kind_name(int kind) {
  return kind == CONFIG_PROFILE_PARABOLIC ? "parabolic" : kind == CONFIG_PROFILE_POISSON ? "poisson" : "plug";
}

/* Append owned u DoF (node i of the owned list, component c) with profile value v of boundary bi. */
static void profile_push(fsi_problem *P, int i, int c, double v, int bi) {
  const dof_field *fu = &P->field[FSI_U];
  fsi_profile_rows *r = &P->inflow;
  int l = fu->owned_lnode[i];
  P->dir_u_gid[P->n_dir_u] = dof_field_gid(fu, l, c), P->dir_u_lid[P->n_dir_u] = fu->ncomp * i + c, P->n_dir_u++;
  r->lid[r->n] = fu->ncomp * i + c, r->g[r->n] = v, r->bnd[r->n] = bi, r->n++;
}

/* The rows of boundary bi with profile g on section F: owned nodes on the face, not ring, not coupled, not
 * yet taken by an earlier flow_rate group (mark). */
static int profile_rows(fsi_problem *P, int bi, const fsi_profile_face *F, const double *g, char *mark) {
  const dof_field *fu = &P->field[FSI_U];
  const int tag = P->reg.boundary[bi].tag;
  for (int i = 0; i < fu->nowned_nodes; i++) {
    int l = fu->owned_lnode[i];
    if (mark[i] || !dof_mesh_node_on_face(&P->dm, l, tag)) continue;
    if (P->dm.node_flags[l] & (DOF_NODE_RING | DOF_NODE_COUPLED)) continue;
    int k = profile_node(F, P->dm.node_gid[l]);
    if (k < 0)
      return UTIL_ERROR(UTIL_ERR_MESH, "face group '%s': node %lld is flagged on the face but lies on none of its "
                        "triangles", P->reg.boundary[bi].name, (long long)P->dm.node_gid[l]);
    mark[i] = 1;
    for (int c = 0; c < 3; c++) profile_push(P, i, c, g[3 * k + c], bi);
  }
  return UTIL_OK;
}

/* Room for every owned u DoF in dir_u and the rows (the sets are disjoint, so nowned is enough). */
static int profile_alloc(fsi_problem *P) {
  size_t n = (size_t)P->field[FSI_U].nowned + 1;
  int64_t *gid = util_realloc(P->dir_u_gid, n, sizeof *gid);
  if (gid) P->dir_u_gid = gid;
  int *lid = gid ? util_realloc(P->dir_u_lid, n, sizeof *lid) : NULL;
  if (lid) P->dir_u_lid = lid;
  fsi_profile_rows *r = &P->inflow;
  r->lid = util_calloc(n, sizeof *r->lid), r->g = util_calloc(n, sizeof *r->g), r->bnd = util_calloc(n, sizeof *r->bnd);
  if (!gid || !lid || !r->lid || !r->g || !r->bnd)
    return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %zu Dirichlet rows", n);
  return UTIL_OK;
}

/* One flow_rate group: section, profile, log line, rows. */
static int profile_group(fsi_problem *P, int bi, char *mark) {
  const fsi_registry_boundary_info *b = &P->reg.boundary[bi];
  fsi_profile_face F = {0};
  fsi_profile_info info;
  double *g = NULL;
  int st = profile_section(P, b->tag, &F);
  if (!st) g = util_calloc(3 * (size_t)F.nnode + 1, sizeof *g);
  if (!st && !g) st = UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d nodes", F.nnode);
  if (!st) st = fsi_profile_compute(&F, b->profile, b->circle_tolerance, b->name, g, &info);
  if (!st)
    util_log(UTIL_LOG_INFO, "  flow_rate %-11s: profile %s%s, area %.6g cm^2, centre (%.4g, %.4g, %.4g), normal (%.3f, "
             "%.3f, %.3f), rim radius %.6g cm (spread %.3g %%), %d nodes (%d on the rim)%s", b->name,
             profile_kind_name(info.kind), b->profile == CONFIG_PROFILE_AUTO ? " (auto)" : "", info.area, info.centre[0],
             info.centre[1], info.centre[2], info.normal[0], info.normal[1], info.normal[2], info.radius,
             100 * info.spread, F.nnode, info.nrim, info.kind == CONFIG_PROFILE_POISSON ? ", CG converged" : "");
  if (!st) st = profile_rows(P, bi, &F, g, mark);
  free(g);
  fsi_profile_face_free(&F);
  return st;
}

static int profile_setup(fsi_problem *P) {
  int any = 0;
  for (int i = 0; i < P->reg.nboundary; i++) any |= P->reg.boundary[i].condition == CONFIG_COND_FLOW_RATE;
  if (!any) return UTIL_OK;
  UTIL_CHECK(profile_alloc(P));
  char *mark = util_calloc((size_t)P->field[FSI_U].nowned_nodes + 1, 1);
  if (!mark) return UTIL_ERROR(UTIL_ERR_MEMORY, "profile: no memory for %d node marks", P->field[FSI_U].nowned_nodes);
  int st = UTIL_OK;
  for (int i = 0; !st && i < P->reg.nboundary; i++)
    if (P->reg.boundary[i].condition == CONFIG_COND_FLOW_RATE) st = profile_group(P, i, mark);
  free(mark);
  return st;
}

int fsi_profile_setup(fsi_problem *P) {
  memset(&P->inflow, 0, sizeof P->inflow);
  int st = util_agree(profile_setup(P));
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* R = u - Q(t^{n+1}) g on the flow_rate rows (docs/formulation-fluid.md "Flow-rate sections"). */
void fsi_profile_apply(const fsi_profile_rows *r, const fsi_registry *reg, double t, double *ru) {
  for (int k = 0; k < r->n; k++) ru[r->lid[k]] -= fsi_registry_flow(&reg->boundary[r->bnd[k]], t) * r->g[k];
}

void fsi_profile_free(fsi_profile_rows *r) {
  free(r->lid), free(r->g), free(r->bnd);
  memset(r, 0, sizeof *r);
}
