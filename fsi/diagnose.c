/* diagnose: the failure indicators (inflow through open sections, smallest ALE Jacobian) and the lateral
 * shift of the wall (diagnose.h; docs/running.md "Failure diagnosis", docs/output.md "steps.csv: lateral
 * shift"). */
#include "diagnose.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fluid.h"
#include "util/util.h"

int fsi_diag_is_open(const fsi_registry_boundary_info *b) {
  return b->kind == MESH_KIND_FLUID && fsi_registry_condition_is_fluid(b->condition) &&
         b->condition != CONFIG_COND_FLOW_RATE;
}

/* Field f of X imported to its overlap view P->ovl[f]. */
static int diag_import(fsi_problem *P, la_vec X, int f) {
  UTIL_CHECK(fsi_mono_get(P, X, f, P->own[f]));
  UTIL_CHECK(la_vec_import(P->ovl[f], P->own[f], P->field[f].import));
  return UTIL_OK;
}

/* The P2 values of field f (3 components) at the nn local nodes ln from the overlap view P->ovl[f]. */
static void diag_gather(const fsi_problem *P, int f, const int *ln, int nn, double (*v)[3]) {
  const double *o = la_vec_data(P->ovl[f]);
  for (int a = 0; a < nn; a++)
    for (int c = 0; c < 3; c++) {
      int lid = dof_field_lid(&P->field[f], ln[a], c);
      v[a][c] = lid >= 0 ? o[lid] : 0.0;
    }
}

static void diag_xv(const dof_mesh *dm, const int *ln, int nv, double (*xv)[3]) {
  for (int a = 0; a < nv; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * ln[a] + c];
}

/* Over local face f (reference geometry; n outward, diagnose.h): *w = int_face (u.n)_- |u|^2 dA and *wt = its
 * tangential part int_face (u.n)_- (|u|^2 - (u.n)^2) dA; T->area is the face's area. */
static int diag_face_inflow_parts(const fsi_problem *P, int f, const fe_quad *q, fe_tri_p2_table *T, double *w,
                                  double *wt) {
  const int *ln = &P->dm.face_lnode[6 * f];
  double xv[3][3], ue[6][3];
  diag_xv(&P->dm, ln, 3, xv);
  diag_gather(P, FSI_U, ln, 6, ue);
  UTIL_CHECK(fe_tri_p2_eval(xv, q, T));
  const double *n = T->geom.n;
  *w = 0, *wt = 0;
  for (int k = 0; k < T->npts; k++) {
    double u[3] = {0, 0, 0};
    for (int a = 0; a < 6; a++)
      for (int c = 0; c < 3; c++) u[c] += T->phi2[k][a] * ue[a][c];
    double un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2], u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    if (un < 0) *w -= T->wda[k] * un * u2, *wt -= T->wda[k] * un * (u2 - un * un);
  }
  return UTIL_OK;
}

/* Adds int_face (u.n)_- |u|^2 dA of local face f to *w. */
static int diag_face_inflow(const fsi_problem *P, int f, const fe_quad *q, fe_tri_p2_table *T, double *w) {
  double wf, wt;
  UTIL_CHECK(diag_face_inflow_parts(P, f, q, T, &wf, &wt));
  *w += wf;
  return UTIL_OK;
}

/* int |u|^2 dx over the local fluid tets (reference configuration). */
static int diag_local_kinetic(const fsi_problem *P, const fe_quad *q, fe_tet_p2_table *T, double *s) {
  const dof_mesh *dm = &P->dm;
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    const int *ln = &dm->tet_lnode[10 * t];
    double xv[4][3], ue[10][3];
    diag_xv(dm, ln, 4, xv);
    diag_gather(P, FSI_U, ln, 10, ue);
    UTIL_CHECK(fe_tet_p2_eval(xv, q, T));
    for (int k = 0; k < T->npts; k++) {
      double u[3] = {0, 0, 0};
      for (int a = 0; a < 10; a++)
        for (int c = 0; c < 3; c++) u[c] += T->phi2[k][a] * ue[a][c];
      *s += T->wdx[k] * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    }
  }
  return UTIL_OK;
}

/* Local sums: s[i] = int (u.n)_- |u|^2 over the faces of open entry i, s[nb] = int |u|^2 dx. */
static int diag_inflow_local(const fsi_problem *P, double *s) {
  const int nb = fsi_registry_nboundary(&P->reg);
  fe_quad qt, qf;
  UTIL_CHECK(fe_quad_tri(4, &qt));
  UTIL_CHECK(fluid_quadrature(&qf));
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  fe_tet_p2_table *V = util_calloc(1, sizeof *V);
  int st = T && V ? UTIL_OK : UTIL_ERROR(UTIL_ERR_MEMORY, "diagnose: no memory for the element tables");
  for (int f = 0; !st && f < P->dm.nface; f++) {
    const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, P->dm.face_tag[f]);
    if (b && fsi_diag_is_open(b)) st = diag_face_inflow(P, f, &qt, T, &s[b - P->reg.boundary]);
  }
  if (!st) st = diag_local_kinetic(P, &qf, V, &s[nb]);
  free(T), free(V);
  return st;
}

int fsi_diag_inflow(fsi_problem *P, la_vec X, double *W, double *ekin) {
  const int nb = fsi_registry_nboundary(&P->reg);
  UTIL_CHECK(diag_import(P, X, FSI_U));
  double *s = util_calloc((size_t)nb + 1, sizeof *s);
  int st = s ? diag_inflow_local(P, s) : UTIL_ERROR(UTIL_ERR_MEMORY, "diagnose: no memory for %d sums", nb + 1);
  st = util_agree(st);
  if (!st) st = util_allreduce_sum_double(s, nb + 1);
  const double half_rho = 0.5 * P->cfg.fluid.density;
  for (int i = 0; !st && i < nb; i++) W[i] = half_rho * s[i];
  if (!st) *ekin = half_rho * s[nb];
  free(s);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Face f: acc[0] += int (u.n)_- |u_t|^2 (u_t = u - (u.n) n), acc[1] += area; *dmax = max(*dmax, the face mean
 * of (u.n)_- |u|^2). */
static int diag_face_peak(const fsi_problem *P, int f, const fe_quad *q, fe_tri_p2_table *T, double acc[2],
                          double *dmax) {
  double w, wt;
  UTIL_CHECK(diag_face_inflow_parts(P, f, q, T, &w, &wt));
  acc[0] += wt;
  acc[1] += T->area;
  if (T->area > 0) *dmax = fmax(*dmax, w / T->area);
  return UTIL_OK;
}

int fsi_diag_inflow_peak(fsi_problem *P, la_vec X, double *Wt, double *A, double *D) {
  const int nb = fsi_registry_nboundary(&P->reg);
  UTIL_CHECK(diag_import(P, X, FSI_U));
  double *s = util_calloc(3 * (size_t)nb + 1, sizeof *s); /* Wt, A (sums), D (max) */
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  fe_quad q;
  int st = s && T ? fe_quad_tri(4, &q) : UTIL_ERROR(UTIL_ERR_MEMORY, "diagnose: no memory for %d sums", 3 * nb);
  for (int f = 0; !st && f < P->dm.nface; f++) {
    const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, P->dm.face_tag[f]);
    if (!b || !fsi_diag_is_open(b)) continue;
    int i = (int)(b - P->reg.boundary);
    st = diag_face_peak(P, f, &q, T, &s[2 * i], &s[2 * nb + i]);
  }
  free(T);
  st = util_agree(st);
  if (!st) st = util_allreduce_sum_double(s, 2 * nb);
  if (!st) st = util_allreduce_max_double(s + 2 * nb, nb);
  const double half_rho = 0.5 * P->cfg.fluid.density;
  for (int i = 0; !st && i < nb; i++) Wt[i] = half_rho * s[2 * i], A[i] = s[2 * i + 1], D[i] = half_rho * s[2 * nb + i];
  free(s);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ---- ALE ------------------------------------------------------------------------------------------ */
/* J = det(I + sum_a d_a (x) grad phi_a) at quadrature point k of T (grad on the reference tet). */
static double diag_ale_j(const fe_tet_p2_table *T, int k, const double de[10][3]) {
  double F[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) F[i][j] += de[a][i] * T->dphi2[k][a][j];
  return F[0][0] * (F[1][1] * F[2][2] - F[1][2] * F[2][1]) - F[0][1] * (F[1][0] * F[2][2] - F[1][2] * F[2][0]) +
         F[0][2] * (F[1][0] * F[2][1] - F[1][1] * F[2][0]);
}

/* The local minimum: a->jmin and the local index of its tet (*tmin, -1 if no fluid tet). */
static int diag_ale_local(const fsi_problem *P, fsi_diag_ale *a, int *tmin) {
  const dof_mesh *dm = &P->dm;
  fe_quad q;
  UTIL_CHECK(fluid_quadrature(&q));
  fe_tet_p2_table *T = util_calloc(1, sizeof *T);
  if (!T) return UTIL_ERROR(UTIL_ERR_MEMORY, "diagnose: no memory for a tet table");
  int st = UTIL_OK;
  *tmin = -1;
  for (int t = 0; !st && t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    const int *ln = &dm->tet_lnode[10 * t];
    double xv[4][3], de[10][3];
    diag_xv(dm, ln, 4, xv);
    diag_gather(P, FSI_DF, ln, 10, de);
    st = fe_tet_p2_eval(xv, &q, T);
    for (int k = 0; !st && k < T->npts; k++) {
      double J = diag_ale_j(T, k, de);
      if (*tmin < 0 || J < a->jmin || !isfinite(J)) a->jmin = isfinite(J) ? J : -INFINITY, *tmin = t;
    }
  }
  free(T);
  return st;
}

int fsi_diag_ale_min(fsi_problem *P, la_vec X, fsi_diag_ale *a) {
  const dof_mesh *dm = &P->dm;
  memset(a, 0, sizeof *a);
  a->jmin = 1.0, a->tet_gid = -1;
  UTIL_CHECK(diag_import(P, X, FSI_DF));
  int t = -1;
  UTIL_CHECK(util_agree(diag_ale_local(P, a, &t)));
  double m = t >= 0 ? -a->jmin : -INFINITY;
  UTIL_CHECK(util_allreduce_max_double(&m, 1));
  if (!(m > -INFINITY)) { /* no fluid tet anywhere */
    a->jmin = 1.0;
    return UTIL_OK;
  }
  double who = t >= 0 && -a->jmin == m ? util_rank() : -1; /* the highest rank holding the minimum */
  UTIL_CHECK(util_allreduce_max_double(&who, 1));
  double v[5] = {0, 0, 0, 0, 0};
  if (who == util_rank()) {
    v[0] = (double)dm->tet_gid[t], v[1] = dm->tet_region[t];
    for (int c = 0; c < 3; c++)
      for (int k = 0; k < 4; k++) v[2 + c] += 0.25 * dm->node_xyz[3 * dm->tet_lnode[10 * t + k] + c];
  }
  UTIL_CHECK(util_allreduce_sum_double(v, 5));
  a->jmin = -m, a->tet_gid = (int64_t)v[0], a->region_tag = (int)v[1];
  memcpy(a->centroid, v + 2, sizeof a->centroid);
  return UTIL_OK;
}

/* ---- lateral shift ------------------------------------------------------------------------------- */
/* Area centroids of the fluid groups named inlet (c[0..2]) and outlet (c[4..6]), areas c[3], c[7]. */
static int diag_section_centroids(fsi_problem *P, double c[8]) {
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(1, &q));
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  int st = T ? UTIL_OK : UTIL_ERROR(UTIL_ERR_MEMORY, "diagnose: no memory for a face table");
  memset(c, 0, 8 * sizeof *c);
  for (int f = 0; !st && f < P->dm.nface; f++) {
    const fsi_registry_boundary_info *b = fsi_registry_boundary(&P->reg, P->dm.face_tag[f]);
    int g = !b || b->kind != MESH_KIND_FLUID ? -1 : !strcmp(b->name, "inlet") ? 0 : !strcmp(b->name, "outlet") ? 4 : -1;
    if (g < 0) continue;
    double xv[3][3];
    diag_xv(&P->dm, &P->dm.face_lnode[6 * f], 3, xv);
    st = fe_tri_p2_eval(xv, &q, T);
    for (int k = 0; !st && k < 3; k++) c[g + k] += T->area * (xv[0][k] + xv[1][k] + xv[2][k]) / 3.0;
    if (!st) c[g + 3] += T->area;
  }
  free(T);
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(util_allreduce_sum_double(c, 8));
  return UTIL_OK;
}

/* The unit eigenvector of the largest eigenvalue of the symmetric 3x3 C (power iteration from the
 * column of the largest diagonal entry). */
static void diag_principal(const double C[3][3], double a[3]) {
  int j = C[1][1] > C[0][0] ? 1 : 0;
  if (C[2][2] > C[j][j]) j = 2;
  for (int i = 0; i < 3; i++) a[i] = i == j ? 1.0 : 0.0;
  for (int it = 0; it < 200; it++) {
    double b[3], n = 0;
    for (int i = 0; i < 3; i++) b[i] = C[i][0] * a[0] + C[i][1] * a[1] + C[i][2] * a[2];
    for (int i = 0; i < 3; i++) n += b[i] * b[i];
    if (!(n > 0)) return;
    n = sqrt(n);
    for (int i = 0; i < 3; i++) a[i] = b[i] / n;
  }
}

/* 1 if owned d_s node i lies on the interface Gamma (the nodes the lateral shift bins). */
static int diag_on_gamma(const fsi_problem *P, int i) {
  return (P->dm.node_flags[P->field[FSI_DS].owned_lnode[i]] & DOF_NODE_FACE(MESH_FACE_INTERFACE)) != 0;
}

/* The principal axis of the interface nodes through their mean (diagnose.h). */
static int diag_axis_principal(const fsi_problem *P, fsi_diag_axis *ax) {
  const dof_field *fs = &P->field[FSI_DS];
  double m[10] = {0}; /* count, sum x (3), sum x_i x_j (i <= j, 6) */
  for (int i = 0; i < fs->nowned_nodes; i++) {
    if (!diag_on_gamma(P, i)) continue;
    const double *x = &fs->owned_xyz[3 * i];
    m[0] += 1, m[1] += x[0], m[2] += x[1], m[3] += x[2];
    m[4] += x[0] * x[0], m[5] += x[0] * x[1], m[6] += x[0] * x[2], m[7] += x[1] * x[1], m[8] += x[1] * x[2];
    m[9] += x[2] * x[2];
  }
  UTIL_CHECK(util_allreduce_sum_double(m, 10));
  double n = m[0] > 0 ? m[0] : 1;
  for (int k = 0; k < 3; k++) ax->x0[k] = m[1 + k] / n;
  const double *x0 = ax->x0;
  double C[3][3] = {{m[4] / n - x0[0] * x0[0], m[5] / n - x0[0] * x0[1], m[6] / n - x0[0] * x0[2]},
                    {0, m[7] / n - x0[1] * x0[1], m[8] / n - x0[1] * x0[2]},
                    {0, 0, m[9] / n - x0[2] * x0[2]}};
  C[1][0] = C[0][1], C[2][0] = C[0][2], C[2][1] = C[1][2];
  diag_principal(C, ax->a);
  ax->from = FSI_DIAG_AXIS_PRINCIPAL;
  return UTIL_OK;
}

/* The extent [smin, smax] of the interface nodes along the axis. */
static int diag_axis_extent(const fsi_problem *P, fsi_diag_axis *ax) {
  const dof_field *fs = &P->field[FSI_DS];
  double e[2] = {-INFINITY, -INFINITY};
  for (int i = 0; i < fs->nowned_nodes; i++) {
    if (!diag_on_gamma(P, i)) continue;
    const double *x = &fs->owned_xyz[3 * i];
    double s = (x[0] - ax->x0[0]) * ax->a[0] + (x[1] - ax->x0[1]) * ax->a[1] + (x[2] - ax->x0[2]) * ax->a[2];
    e[0] = fmax(e[0], s), e[1] = fmax(e[1], -s);
  }
  UTIL_CHECK(util_allreduce_max_double(e, 2));
  ax->smax = e[0] > -INFINITY ? e[0] : 0, ax->smin = e[1] > -INFINITY ? -e[1] : 0;
  return UTIL_OK;
}

int fsi_diag_axis_setup(fsi_problem *P, fsi_diag_axis *ax) {
  memset(ax, 0, sizeof *ax);
  int type = P->cfg.mesh.type;
  double c[8];
  UTIL_CHECK(diag_section_centroids(P, c));
  if (type == CONFIG_MESH_TUBE || type == CONFIG_MESH_STENOSIS || type == CONFIG_MESH_STENTED) {
    ax->a[2] = 1.0, ax->from = FSI_DIAG_AXIS_TUBE;
  } else if (c[3] > 0 && c[7] > 0) {
    double d[3], n = 0;
    for (int k = 0; k < 3; k++) ax->x0[k] = c[k] / c[3], d[k] = c[4 + k] / c[7] - ax->x0[k], n += d[k] * d[k];
    n = sqrt(n);
    if (n > 0) {
      for (int k = 0; k < 3; k++) ax->a[k] = d[k] / n;
      ax->from = FSI_DIAG_AXIS_SECTIONS;
    } else UTIL_CHECK(diag_axis_principal(P, ax));
  } else UTIL_CHECK(diag_axis_principal(P, ax));
  UTIL_CHECK(diag_axis_extent(P, ax));
  return UTIL_OK;
}

/* Axial section of the coordinate s (a node within 1e-6 of a section's width below a boundary goes to
 * the upper section, so a ring of nodes at one axial position is never split by round-off). */
static int diag_section(const fsi_diag_axis *ax, double s) {
  double w = (ax->smax - ax->smin) / FSI_DIAG_SECTIONS;
  if (!(w > 0)) return 0;
  int k = (int)floor((s - ax->smin) / w + 1e-6);
  return k < 0 ? 0 : k >= FSI_DIAG_SECTIONS ? FSI_DIAG_SECTIONS - 1 : k;
}

int fsi_diag_lateral(const fsi_problem *P, const fsi_diag_axis *ax, const double *ds_own, double *shift,
                     double *amp) {
  enum { NS = FSI_DIAG_SECTIONS };
  double s[5 * NS] = {0}; /* per section: sum of d_perp (3), sum of |d_perp|, count */
  const dof_field *fs = &P->field[FSI_DS];
  const double *a = ax->a;
  for (int i = 0; i < fs->nowned_nodes; i++) {
    if (!diag_on_gamma(P, i)) continue;
    const double *x = &fs->owned_xyz[3 * i], *d = &ds_own[3 * i];
    double z = (x[0] - ax->x0[0]) * a[0] + (x[1] - ax->x0[1]) * a[1] + (x[2] - ax->x0[2]) * a[2];
    double da = d[0] * a[0] + d[1] * a[1] + d[2] * a[2], p[3], *b = &s[5 * diag_section(ax, z)];
    for (int c = 0; c < 3; c++) p[c] = d[c] - da * a[c], b[c] += p[c];
    b[3] += sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]), b[4] += 1;
  }
  UTIL_CHECK(util_allreduce_sum_double(s, 5 * NS));
  *shift = *amp = 0;
  for (int k = 0; k < NS; k++) {
    const double *b = &s[5 * k];
    if (!(b[4] > 0)) continue;
    double m = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) / b[4];
    *shift = fmax(*shift, m), *amp = fmax(*amp, b[3] / b[4]);
  }
  return UTIL_OK;
}
