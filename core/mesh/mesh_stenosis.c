/* mesh_stenosis: stenosed (paper section 4.2, figure 5) and stented (section 4.3, figure 11) artery,
 * docs/mesh.md "Stenosis and stented generators".
 *
 * Lumen: the tube's O-grid cross-section (core square blended to the circle, mesh_tube.c) built for the
 * unit circle, scaled in every plane z_k along each ray by the local lumen radius
 *   r_l(z, theta) = R - b(z, theta) (stenosis) or R (stented),
 * so the boundary ring lies exactly on r = r_l(z_k, theta_j); extruded along z, prisms split into 3 tets.
 * Wall: "columns" above every lumen-surface node (z_k, theta_j) with levels q = 0..nlev (q = 0 is the
 * lumen boundary node itself, shared with the fluid):
 *   plaque levels q = 0..np:   r = r_l + b q / np   (atheroma between r_l and r_l + b),
 *   healthy levels:            r = r_l + b + t_0 + .. + t_k l / nw  (wall layer k).
 * The surface quads (k, j) are split into 2 triangles by the diagonal through the lowest-index vertex
 * of the lumen surface (the same diagonal the fluid prisms use, so Gamma is conforming) and every
 * triangle x [level q, q + 1] is a prism split into 3 tets by the minimum-index rule (Dompierre et al.
 * 1999). Where b = 0 the plaque levels of a column coincide: their nodes are merged into the q = 0 node.
 * Every tet of a prism contains exactly one vertical (column) edge, so a collapsed column removes exactly
 * the tets with a repeated vertex and every remaining tet keeps a column edge of positive height: no flat
 * slivers. Orientation is decided on a reference geometry (b replaced by T / 2 everywhere, a tube) and
 * then checked on the real geometry by mesh_check (an inverted tet is an error, never silently fixed).
 * Resolved stent (docs/mesh.md "Resolved stent"): the axial planes may be graded (fine over
 * [refine_z0, refine_z1]) and the outermost lumen_coarsening ring intervals of the cross-section are 2:1
 * transitions, so the core square has N / 2^lumen_coarsening cells around and only the near-wall rings, Γ
 * and the wall columns carry N. */
#include "mesh/mesh.h"

#include "util/util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Core square and side-node blend of the O-grid: the tube's values (mesh_tube.c, docs/mesh.md). */
#define STEN_CORE 0.35355339059327373
#define STEN_BETA 0.25
/* A column with b < STEN_BTOL * T is treated as b = 0 (its plaque levels are merged): avoids plaque
 * tets of height ~1e-16 where cos^2 is not exactly 0 at the edge of the support. */
#define STEN_BTOL 1e-6

void mesh_stenosis_params_default(mesh_stenosis_params *p) {
  memset(p, 0, sizeof *p);
  mesh_tube_params_default(&p->tube);
  p->tube.radius = 0.18;
  p->tube.length = 6.0;
  p->tube.thickness[0] = 0.07;
  p->shape = MESH_STENOSIS_INWARD;
  p->plaque_center = 3.0;
  p->plaque_length = 2.0;
  p->plaque_theta = 90.0;
  p->plaque_angle = 314.0;
  p->plaque_thickness = 0.118;
  p->n_radial_plaque = 2;
}

/* Axial profile f(s) = cos^2(pi s), |s| <= 1/2 (docs/mesh.md, bump formula). */
static double sten_f(double s) {
  if (fabs(s) >= 0.5) return 0;
  double c = cos(M_PI * s);
  return c * c;
}

/* Angular profile g(s): plateau 1 for |s| <= 1/2, C^1 cosine flank cos^2(pi (|s| - 1/2)) to 0 at |s| = 1. */
static double sten_g(double s) {
  s = fabs(s);
  if (s >= 1) return 0;
  if (s <= 0.5) return 1;
  double c = cos(M_PI * (s - 0.5));
  return c * c;
}

double mesh_stenosis_bump(const mesh_stenosis_params *p, double z, double theta) {
  double half = 0.5 * p->plaque_angle * M_PI / 180.0;
  double d = remainder(theta - p->plaque_theta * M_PI / 180.0, 2 * M_PI); /* in [-pi, pi] */
  return p->plaque_thickness * sten_f((z - p->plaque_center) / p->plaque_length) * sten_g(d / half);
}

/* Integrals of the profiles: int f = lz / 2, int f^2 = 3 lz / 8, int g = 1.5 a, int g^2 = 1.375 a
 * (a = Theta / 2 in radians). */
double mesh_stenosis_volume_exact(const mesh_stenosis_params *p) {
  double R = p->tube.radius, T = p->plaque_thickness, a = 0.5 * p->plaque_angle * M_PI / 180.0;
  double lz = p->plaque_length, sgn = p->shape == MESH_STENOSIS_INWARD ? -1.0 : 1.0;
  /* int int (R b -+ b^2 / 2) dtheta dz */
  return R * T * (0.5 * lz) * (1.5 * a) + sgn * 0.5 * T * T * (0.375 * lz) * (1.375 * a);
}

double mesh_stenosis_area_exact(const mesh_stenosis_params *p) {
  if (p->shape != MESH_STENOSIS_INWARD) return 0;
  double R = p->tube.radius, T = p->plaque_thickness, a = 0.5 * p->plaque_angle * M_PI / 180.0;
  /* at z = zc (f = 1): pi R^2 - A = int (R b - b^2 / 2) dtheta */
  return (R * T * 1.5 * a - 0.5 * T * T * 1.375 * a) / (M_PI * R * R);
}

/* The resolved-stent keys (docs/mesh.md "Resolved stent"): an axial range inside the tube, a growth ratio
 * in (1, 2], and a lumen coarsening that leaves a core of >= 4 cells around, a multiple of 4, with one
 * lumen ring interval per halving. */
static int sten_validate_grading(const mesh_stenosis_params *p) {
  const mesh_tube_params *t = &p->tube;
  if (p->refine_h < 0 || !isfinite(p->refine_h))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: axial refinement size %g, allowed: 0 (off) or > 0 cm", p->refine_h);
  if (p->refine_h > 0 && !(p->refine_z0 < p->refine_z1 && p->refine_z1 > 0 && p->refine_z0 < t->length))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: axial refinement range [%g, %g] must overlap the tube (0, %g)",
                      p->refine_z0, p->refine_z1, t->length);
  if (p->refine_h > 0 && !(p->refine_ratio > 1 && p->refine_ratio <= 2))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: axial grading ratio %g, allowed: (1, 2]", p->refine_ratio);
  int k = p->lumen_coarsening, N = t->n_circ * t->refinement;
  if (k < 0 || k > 16 || (N >> k) < 4 || (N >> k) % 4 || (N >> k) << k != N)
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: lumen_coarsening = %d with n_circ x refinement = %d; allowed: "
                      "n_circ x refinement / 2^lumen_coarsening a multiple of 4 and >= 4", k, N);
  if (k > t->n_radial_lumen * t->refinement)
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: lumen_coarsening = %d needs n_radial_lumen x refinement >= %d "
                      "(one lumen ring interval per halving; got %d)", k, k, t->n_radial_lumen * t->refinement);
  return UTIL_OK;
}

static int sten_validate(const mesh_stenosis_params *p) {
  const mesh_tube_params *t = &p->tube;
  if (!(t->radius > 0) || !(t->length > 0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: radius (%g) and length (%g) must be > 0", t->radius, t->length);
  if (t->nlayers < 1 || t->nlayers > 8)
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: nlayers = %d, must be in 1..8", t->nlayers);
  for (int k = 0; k < t->nlayers; k++)
    if (!(t->thickness[k] > 0))
      return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: thickness[%d] = %g, must be > 0", k, t->thickness[k]);
  if (t->n_circ < 4 || t->n_circ % 4)
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: n_circ = %d, must be a positive multiple of 4", t->n_circ);
  if (t->n_axial < 1 || t->n_radial_lumen < 1 || t->n_radial_layer < 1 || t->refinement < 1 || p->n_radial_plaque < 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: n_axial (%d), n_radial_lumen (%d), n_radial_layer (%d), "
                      "n_radial_plaque (%d) and refinement (%d) must be >= 1", t->n_axial, t->n_radial_lumen,
                      t->n_radial_layer, p->n_radial_plaque, t->refinement);
  double z0 = p->plaque_center - 0.5 * p->plaque_length, z1 = p->plaque_center + 0.5 * p->plaque_length;
  if (!(p->plaque_length > 0) || !(z0 > 0) || !(z1 < t->length))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: plaque support [%g, %g] (plaque_center %g, plaque_length %g) "
                      "must lie strictly inside the tube (0, %g)", z0, z1, p->plaque_center, p->plaque_length,
                      t->length);
  if (!(p->plaque_angle > 0) || !(p->plaque_angle <= 360))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: plaque_angle = %g, allowed: (0, 360] degrees", p->plaque_angle);
  if (!(p->plaque_thickness > 0) || (p->shape == MESH_STENOSIS_INWARD && !(p->plaque_thickness < t->radius)))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: plaque_thickness = %g, allowed: > 0%s (radius %g)",
                      p->plaque_thickness, p->shape == MESH_STENOSIS_INWARD ? " and < radius" : "", t->radius);
  if (!isfinite(p->plaque_theta))
    return UTIL_ERROR(UTIL_ERR_INPUT, "stenosis: plaque_theta = %g must be finite", p->plaque_theta);
  return sten_validate_grading(p);
}

/* ---- index spaces ------------------------------------------------------------------------------ */

typedef struct {
  const mesh_stenosis_params *p;
  int N, m, nr, np, nw, nl, nz, nlev; /* nlev: wall levels above the lumen surface */
  int *nq;         /* nr + 1: nodes of lumen ring q (q = 0: the core square's boundary, 4 m; q = nr: N) */
  int64_t *roff;   /* nr + 1: index of the first node of ring q >= 1 after the core */
  double *zs;      /* nz + 1: the axial planes */
  int64_t n2d;     /* fluid cross-section nodes: core (m+1)^2 + rings 1..nr (ring nr = lumen boundary) */
  int64_t nfluid;  /* (nz + 1) n2d */
  int64_t ns;      /* wall nodes per level: (nz + 1) N */
  int64_t nvirt;   /* nfluid + nlev ns: all nodes before merging */
  double *sec;     /* 2 n2d: unit O-grid cross-section */
  int64_t ntri, *tri; /* fluid cross-section triangles (counter-clockwise) */
  double *b;       /* (nz + 1) N: bump at the surface nodes (0 where merged) */
  double *ref;     /* 3 nvirt reference coordinates (orientation) */
  int64_t *map;    /* nvirt -> compact vertex index */
} sten;

static int64_t sten_core(const sten *g, int i, int j) { return i + (int64_t)(g->m + 1) * j; }

/* Node j (mod nq[q]) of ring q of the cross-section (q = 0: core square boundary), as mesh_tube_ring. */
static int64_t sten_ring(const sten *g, int q, int j) {
  j = ((j % g->nq[q]) + g->nq[q]) % g->nq[q];
  if (q > 0) return (int64_t)(g->m + 1) * (g->m + 1) + g->roff[q] + j;
  int e = j / g->m, s = j % g->m, m = g->m;
  switch (e) {
  case 0: return sten_core(g, m, s);
  case 1: return sten_core(g, m - s, m);
  case 2: return sten_core(g, 0, m - s);
  default: return sten_core(g, s, 0);
  }
}

/* Virtual index of level q of the column (k, j); q = 0 is the fluid's lumen-boundary node. */
static int64_t sten_col(const sten *g, int q, int k, int j) {
  j = ((j % g->N) + g->N) % g->N;
  if (q == 0) return (int64_t)k * g->n2d + sten_ring(g, g->nr, j);
  return g->nfluid + (int64_t)(q - 1) * g->ns + (int64_t)k * g->N + j;
}

static double sten_theta(const sten *g, int j) { return -M_PI / 4 + 2 * M_PI * j / g->N; }
static double sten_z(const sten *g, int k) { return g->zs[k]; }

/* Point of the (unit or scaled) core square's boundary under node j of ring q: the core node itself when
 * ring q has the core's count, else the linear interpolation along the core boundary edge (rings
 * refined 2:1 outward, docs/mesh.md "Resolved stent"). */
static void sten_core_point(const sten *g, int q, int j, double P[2]) {
  const int ratio = g->nq[q] / g->nq[0], j0 = j / ratio, r = j % ratio;
  const double *a = g->sec + 2 * sten_ring(g, 0, j0), *b = g->sec + 2 * sten_ring(g, 0, j0 + 1), f = (double)r / ratio;
  P[0] = (1 - f) * a[0] + f * b[0], P[1] = (1 - f) * a[1] + f * b[1];
}

/* ---- axial planes (docs/mesh.md "Resolved stent") ---------------------------------------------- */

/* Cells covering a side interval of length len next to the fine range: h ratio^i (i = 1, 2, ..) capped at
 * H, as few as cover len, then all scaled to sum exactly to len; stored nearest-first in out (if not NULL). */
static int sten_side_cells(double h, double H, double ratio, double len, double *out) {
  if (!(len > 0)) return 0;
  int n = 0;
  double sum = 0, c = h;
  while (sum < len * (1 - 1e-12)) {
    c = fmin(H, c * ratio);
    if (out) out[n] = c;
    sum += c, n++;
  }
  for (int i = 0; out && i < n; i++) out[i] *= len / sum;
  return n;
}

/* The nz + 1 axial planes: uniform L k / nz without refinement (bit-identical to the generator before the
 * grading), else refine_h / refinement over [refine_z0, refine_z1] (clipped to the tube) and graded cells
 * outside. Sets g->nz and g->zs. */
static int sten_axial(sten *g) {
  const mesh_stenosis_params *p = g->p;
  const double L = p->tube.length, H = L / g->nz, h = p->refine_h / p->tube.refinement;
  if (!(p->refine_h > 0) || h >= H) {
    UTIL_ALLOC(g->zs, g->nz + 1);
    for (int k = 0; k <= g->nz; k++) g->zs[k] = k == g->nz ? L : L * k / g->nz;
    return UTIL_OK;
  }
  const double a = fmax(0.0, p->refine_z0), b = fmin(L, p->refine_z1), rho = p->refine_ratio;
  const int nf = (int)ceil((b - a) / h - 1e-9), nl = sten_side_cells(h, H, rho, a, NULL),
            nrt = sten_side_cells(h, H, rho, L - b, NULL);
  double *side;
  UTIL_ALLOC(side, (size_t)(nl > nrt ? nl : nrt) + 1);
  g->nz = nl + nf + nrt;
  UTIL_ALLOC(g->zs, g->nz + 1);
  g->zs[0] = 0;
  (void)sten_side_cells(h, H, rho, a, side);
  for (int i = 0; i < nl; i++) g->zs[i + 1] = g->zs[i] + side[nl - 1 - i];
  for (int i = 0; i < nf; i++) g->zs[nl + i] = a + (b - a) * i / nf;
  (void)sten_side_cells(h, H, rho, L - b, side);
  g->zs[nl + nf] = b;
  for (int i = 0; i < nrt; i++) g->zs[nl + nf + i + 1] = g->zs[nl + nf + i] + side[i];
  g->zs[g->nz] = L;
  free(side);
  return UTIL_OK;
}

/* ---- cross-section (unit circle), as mesh_tube_nodes / mesh_tube_triangles ---------------------- */

static void sten_section_nodes(sten *g) {
  double S = STEN_CORE, beta = STEN_BETA;
  for (int j = 0; j <= g->m; j++)
    for (int i = 0; i <= g->m; i++) {
      double ui = 2.0 * i / g->m - 1.0, uj = 2.0 * j / g->m - 1.0;
      int64_t n = sten_core(g, i, j);
      g->sec[2 * n] = S * ((1 - beta) * ui + beta * tan(M_PI * ui / 4));
      g->sec[2 * n + 1] = S * ((1 - beta) * uj + beta * tan(M_PI * uj / 4));
    }
  for (int q = 1; q <= g->nr; q++)
    for (int j = 0; j < g->nq[q]; j++) {
      double th = -M_PI / 4 + 2 * M_PI * j / g->nq[q], c = cos(th), s = sin(th), t = (double)q / g->nr, P[2];
      sten_core_point(g, q, j, P);
      double *X = g->sec + 2 * sten_ring(g, q, j);
      X[0] = q == g->nr ? c : (1 - t) * P[0] + t * c;
      X[1] = q == g->nr ? s : (1 - t) * P[1] + t * s;
    }
}

static double sten_dist2(const sten *g, int64_t a, int64_t b) {
  double dx = g->sec[2 * a] - g->sec[2 * b], dy = g->sec[2 * a + 1] - g->sec[2 * b + 1];
  return dx * dx + dy * dy;
}

static void sten_quad(sten *g, int64_t v0, int64_t v1, int64_t v2, int64_t v3) {
  int64_t *t = g->tri + 3 * g->ntri;
  int64_t a[6] = {v0, v1, v2, v0, v2, v3}, b[6] = {v0, v1, v3, v1, v2, v3};
  memcpy(t, sten_dist2(g, v0, v2) <= sten_dist2(g, v1, v3) ? a : b, sizeof a);
  g->ntri += 2;
}

/* The 2:1 transition cell j between ring q (coarse nodes j, j + 1) and ring q + 1 (fine nodes 2j .. 2j + 2):
 * three triangles fanned from the fine middle node. */
static void sten_transition(sten *g, int q, int j) {
  int64_t c0 = sten_ring(g, q, j), c1 = sten_ring(g, q, j + 1), f0 = sten_ring(g, q + 1, 2 * j),
          f1 = sten_ring(g, q + 1, 2 * j + 1), f2 = sten_ring(g, q + 1, 2 * j + 2);
  int64_t t[9] = {c0, f0, f1, c0, f1, c1, c1, f1, f2};
  memcpy(g->tri + 3 * g->ntri, t, sizeof t);
  g->ntri += 3;
}

static int sten_section(sten *g) {
  UTIL_ALLOC(g->sec, 2 * g->n2d);
  int64_t ncell = (int64_t)g->m * g->m;
  for (int q = 1; q <= g->nr; q++) ncell += g->nq[q];
  UTIL_ALLOC(g->tri, 6 * ncell);
  sten_section_nodes(g);
  g->ntri = 0;
  for (int j = 0; j < g->m; j++)
    for (int i = 0; i < g->m; i++)
      sten_quad(g, sten_core(g, i, j), sten_core(g, i + 1, j), sten_core(g, i + 1, j + 1), sten_core(g, i, j + 1));
  for (int q = 0; q < g->nr; q++)
    for (int j = 0; j < g->nq[q]; j++)
      if (g->nq[q + 1] == g->nq[q])
        sten_quad(g, sten_ring(g, q, j), sten_ring(g, q + 1, j), sten_ring(g, q + 1, j + 1), sten_ring(g, q, j + 1));
      else
        sten_transition(g, q, j);
  return UTIL_OK;
}

/* ---- coordinates ----------------------------------------------------------------------------- */

/* Radius of level q of a column with bump b: r_l + b q / np on the plaque, then the healthy layers. */
static double sten_level_radius(const sten *g, int q, double b) {
  const mesh_tube_params *t = &g->p->tube;
  double rl = t->radius - (g->p->shape == MESH_STENOSIS_INWARD ? b : 0.0);
  if (q <= g->np) return rl + b * q / g->np;
  int l = q - g->np, k = (l - 1) / g->nw, i = l - k * g->nw;
  double r = rl + b;
  for (int c = 0; c < k; c++) r += t->thickness[c];
  return r + t->thickness[k] * i / g->nw;
}

/* Lumen node i of plane k: the core square scaled by s_k = min_j r_l(z_k, theta_j) / R (a uniform
 * scaling: the core keeps the tube's shape), ring q blending linearly from the scaled square boundary
 * point P_j to the boundary point r_l(z_k, theta_j) (cos theta_j, sin theta_j), as in the tube. Since
 * s_k R <= r_l on every ray, the rings move outward monotonically (no fold). */
static void sten_lumen(const sten *g, int k, const double *b, double *x) {
  double R = g->p->tube.radius, inward = g->p->shape == MESH_STENOSIS_INWARD ? 1.0 : 0.0, s = R;
  for (int j = 0; j < g->N; j++) s = fmin(s, R - inward * b[j]);
  int64_t ncore = (int64_t)(g->m + 1) * (g->m + 1);
  for (int64_t i = 0; i < ncore; i++) {
    double *X = x + 3 * (k * g->n2d + i);
    X[0] = s * g->sec[2 * i], X[1] = s * g->sec[2 * i + 1];
  }
  for (int q = 1; q <= g->nr; q++)
    for (int j = 0; j < g->nq[q]; j++) {
      const int J = j * (g->N / g->nq[q]); /* the lumen-surface column at the same angle */
      double th = sten_theta(g, J), rl = R - inward * b[J], t = (double)q / g->nr, P[2];
      sten_core_point(g, q, j, P);
      double *X = x + 3 * (k * g->n2d + sten_ring(g, q, j));
      X[0] = (1 - t) * s * P[0] + t * rl * cos(th);
      X[1] = (1 - t) * s * P[1] + t * rl * sin(th);
    }
}

/* Coordinates of every virtual node, with the column bumps b[] or, if ref, with b = T / 2 everywhere. */
static int sten_coords(const sten *g, int ref, double *x) {
  double *bref;
  UTIL_ALLOC(bref, g->N);
  for (int j = 0; j < g->N; j++) bref[j] = 0.5 * g->p->plaque_thickness;
  for (int k = 0; k <= g->nz; k++) {
    double z = sten_z(g, k);
    const double *bk = ref ? bref : g->b + (int64_t)k * g->N;
    for (int64_t i = 0; i < g->n2d; i++) x[3 * (k * g->n2d + i) + 2] = z;
    sten_lumen(g, k, bk, x);
    for (int j = 0; j < g->N; j++) {
      double th = sten_theta(g, j);
      for (int q = 0; q <= g->nlev; q++) {
        double r = sten_level_radius(g, q, bk[j]), *X = x + 3 * sten_col(g, q, k, j);
        X[0] = r * cos(th), X[1] = r * sin(th), X[2] = z;
      }
    }
  }
  free(bref);
  return UTIL_OK;
}

/* b at the columns (0 below STEN_BTOL T: merged), the merge map and the compact vertices. */
static int sten_vertices(sten *g, mesh *m) {
  UTIL_ALLOC(g->b, (int64_t)(g->nz + 1) * g->N);
  for (int k = 0; k <= g->nz; k++)
    for (int j = 0; j < g->N; j++) {
      double b = mesh_stenosis_bump(g->p, sten_z(g, k), sten_theta(g, j));
      g->b[(int64_t)k * g->N + j] = b < STEN_BTOL * g->p->plaque_thickness ? 0.0 : b;
    }
  UTIL_ALLOC(g->ref, 3 * g->nvirt); /* freed by mesh_stenosis_create */
  UTIL_ALLOC(g->map, g->nvirt);
  double *x;
  UTIL_ALLOC(x, 3 * g->nvirt);
  int st = sten_coords(g, 1, g->ref);
  if (!st) st = sten_coords(g, 0, x);
  for (int64_t v = 0; v < g->nvirt; v++) g->map[v] = v;
  for (int k = 0; k <= g->nz; k++)
    for (int j = 0; j < g->N; j++)
      if (g->b[(int64_t)k * g->N + j] == 0)
        for (int q = 1; q <= g->np; q++) g->map[sten_col(g, q, k, j)] = sten_col(g, 0, k, j);
  int64_t n = 0;
  for (int64_t v = 0; v < g->nvirt; v++) g->map[v] = g->map[v] == v ? n++ : g->map[g->map[v]];
  m->nv = n;
  if (!st) m->xyz = util_malloc((size_t)(3 * n), sizeof *m->xyz);
  if (!st && !m->xyz) st = UTIL_ERROR(UTIL_ERR_MEMORY, "stenosis: %lld vertices", (long long)n);
  for (int64_t v = 0, c = 0; !st && v < g->nvirt; v++)
    if (g->map[v] == c) memcpy(m->xyz + 3 * c++, x + 3 * v, 3 * sizeof *x);
  free(x);
  return st;
}

/* ---- tets and faces ------------------------------------------------------------------------ */

static double sten_det(const double *x, const int64_t *t) {
  const double *a = x + 3 * t[0], *b = x + 3 * t[1], *c = x + 3 * t[2], *d = x + 3 * t[3];
  double u[3], v[3], w[3];
  for (int i = 0; i < 3; i++) u[i] = b[i] - a[i], v[i] = c[i] - a[i], w[i] = d[i] - a[i];
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/* Append the tet of virtual vertices (a, b, c, d): oriented on the reference geometry, mapped to the
 * compact vertices, dropped if two of them were merged. */
static void sten_tet(const sten *g, mesh *m, int64_t a, int64_t b, int64_t c, int64_t d, int region) {
  int64_t t[4] = {a, b, c, d};
  if (sten_det(g->ref, t) < 0) t[2] = d, t[3] = c;
  for (int i = 0; i < 4; i++) t[i] = g->map[t[i]];
  for (int i = 0; i < 4; i++)
    for (int j = i + 1; j < 4; j++)
      if (t[i] == t[j]) return;
  memcpy(m->tet + 4 * m->ntet, t, sizeof t);
  m->tet_region[m->ntet++] = region;
}

/* Prism with bottom (v0, v1, v2) and top (v3, v4, v5) (v3 above v0, ...; any numbering): 3 tets by the
 * minimum-index rule (every quadrilateral side cut by the diagonal through its lowest vertex). */
static void sten_prism(const sten *g, mesh *m, const int64_t *bot, const int64_t *top, int region) {
  int imin = 0;
  for (int i = 1; i < 6; i++)
    if ((i < 3 ? bot[i] : top[i - 3]) < (imin < 3 ? bot[imin] : top[imin - 3])) imin = i;
  const int64_t *lo = imin < 3 ? bot : top, *hi = imin < 3 ? top : bot;
  int r = imin % 3;
  int64_t v[6];
  for (int k = 0; k < 3; k++) v[k] = lo[(r + k) % 3], v[k + 3] = hi[(r + k) % 3];
  int64_t m15 = v[1] < v[5] ? v[1] : v[5], m24 = v[2] < v[4] ? v[2] : v[4];
  if (m15 < m24) {
    sten_tet(g, m, v[0], v[1], v[2], v[5], region);
    sten_tet(g, m, v[0], v[1], v[5], v[4], region);
  } else {
    sten_tet(g, m, v[0], v[1], v[2], v[4], region);
    sten_tet(g, m, v[0], v[4], v[2], v[5], region);
  }
  sten_tet(g, m, v[0], v[4], v[5], v[3], region);
}

/* The two triangles of the surface quad (k, j): corners (k, j), (k, j+1), (k+1, j+1), (k+1, j) at
 * level 0, cut by the diagonal through the lowest-index corner (as the fluid prisms cut it). */
static void sten_surface_tris(const sten *g, int k, int j, int tk[2][3], int tj[2][3]) {
  int ck[4] = {k, k, k + 1, k + 1}, cj[4] = {j, j + 1, j + 1, j};
  int lo = 0;
  for (int c = 1; c < 4; c++)
    if (sten_col(g, 0, ck[c], cj[c]) < sten_col(g, 0, ck[lo], cj[lo])) lo = c;
  int d = lo % 2; /* diagonal 0-2 (d = 0) or 1-3 (d = 1) */
  int tri[2][3] = {{d, d + 1, d + 2}, {d, d + 2, (d + 3) % 4}};
  for (int a = 0; a < 2; a++)
    for (int c = 0; c < 3; c++) tk[a][c] = ck[tri[a][c]], tj[a][c] = cj[tri[a][c]];
}

static void sten_tets(const sten *g, mesh *m) {
  for (int k = 0; k < g->nz; k++)
    for (int64_t i = 0; i < g->ntri; i++) {
      int64_t bot[3], top[3];
      for (int c = 0; c < 3; c++) bot[c] = g->tri[3 * i + c] + k * g->n2d, top[c] = bot[c] + g->n2d;
      sten_prism(g, m, bot, top, MESH_REGION_FLUID);
    }
  for (int k = 0; k < g->nz; k++)
    for (int j = 0; j < g->N; j++) {
      int tk[2][3], tj[2][3];
      sten_surface_tris(g, k, j, tk, tj);
      for (int q = 0; q < g->nlev; q++) {
        int region = q < g->np ? MESH_REGION_ATHEROMA : MESH_REGION_WALL + (q - g->np) / g->nw;
        for (int a = 0; a < 2; a++) {
          int64_t bot[3], top[3];
          for (int c = 0; c < 3; c++) bot[c] = sten_col(g, q, tk[a][c], tj[a][c]), top[c] = sten_col(g, q + 1, tk[a][c], tj[a][c]);
          sten_prism(g, m, bot, top, region);
        }
      }
    }
}

/* Append a face of virtual vertices unless two of them were merged. */
static void sten_face(const sten *g, mesh *m, int64_t a, int64_t b, int64_t c, int tag) {
  int64_t f[3] = {g->map[a], g->map[b], g->map[c]};
  if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return;
  memcpy(m->face + 3 * m->nface, f, sizeof f);
  m->face_tag[m->nface++] = tag;
}

/* Inlet/outlet (fluid sections), wall annuli at z = 0, L (quads cut through their lowest vertex, as the
 * prisms cut them) and the outer surface; orientation fixed afterwards by mesh_orient_faces. */
static void sten_faces(const sten *g, mesh *m) {
  int64_t top = (int64_t)g->nz * g->n2d;
  for (int64_t i = 0; i < g->ntri; i++) {
    const int64_t *t = g->tri + 3 * i;
    sten_face(g, m, t[0], t[1], t[2], MESH_FACE_INLET);
    sten_face(g, m, t[0] + top, t[1] + top, t[2] + top, MESH_FACE_OUTLET);
  }
  for (int e = 0; e < 2; e++) {
    int k = e ? g->nz : 0, tag = e ? MESH_FACE_WALL_OUTLET : MESH_FACE_WALL_INLET;
    for (int q = 0; q < g->nlev; q++)
      for (int j = 0; j < g->N; j++) {
        int64_t v[4] = {sten_col(g, q, k, j), sten_col(g, q, k, j + 1), sten_col(g, q + 1, k, j + 1), sten_col(g, q + 1, k, j)};
        int lo = 0;
        for (int c = 1; c < 4; c++)
          if (v[c] < v[lo]) lo = c;
        int d = lo % 2;
        sten_face(g, m, v[d], v[d + 1], v[d + 2], tag);
        sten_face(g, m, v[d], v[d + 2], v[(d + 3) % 4], tag);
      }
  }
  for (int k = 0; k < g->nz; k++)
    for (int j = 0; j < g->N; j++) {
      int tk[2][3], tj[2][3];
      sten_surface_tris(g, k, j, tk, tj);
      for (int a = 0; a < 2; a++)
        sten_face(g, m, sten_col(g, g->nlev, tk[a][0], tj[a][0]), sten_col(g, g->nlev, tk[a][1], tj[a][1]),
                  sten_col(g, g->nlev, tk[a][2], tj[a][2]), MESH_FACE_OUTER);
    }
}

static int sten_regions(mesh *m, int nlayers) {
  UTIL_CHECK(mesh_add_region(m, MESH_REGION_FLUID, MESH_KIND_FLUID, "fluid"));
  for (int k = 0; k < nlayers; k++) {
    char name[32];
    snprintf(name, sizeof name, "wall%d", k);
    UTIL_CHECK(mesh_add_region(m, MESH_REGION_WALL + k, MESH_KIND_SOLID, name));
  }
  UTIL_CHECK(mesh_add_region(m, MESH_REGION_ATHEROMA, MESH_KIND_SOLID, "atheroma"));
  return UTIL_OK;
}

static int sten_elements(sten *g, mesh *m) {
  int64_t ntet = 3 * (g->ntri * g->nz + 2 * (int64_t)g->N * g->nz * g->nlev);
  UTIL_ALLOC(m->tet, 4 * ntet);
  UTIL_ALLOC(m->tet_region, ntet);
  m->ntet = 0;
  sten_tets(g, m);
  int64_t nface = 2 * g->ntri + 4 * (int64_t)g->N * g->nlev + 2 * (int64_t)g->N * g->nz;
  UTIL_ALLOC(m->face, 3 * nface);
  UTIL_ALLOC(m->face_tag, nface);
  m->nface = 0;
  sten_faces(g, m);
  UTIL_CHECK(mesh_orient_faces(m, NULL));
  UTIL_CHECK(mesh_derive_interface(m));
  return UTIL_OK;
}

/* Achieved stenosis: lumen boundary polygon area per plane, A_k = 1/2 sum_j r_j r_{j+1} sin(2 pi / N),
 * relative to the healthy section of the same mesh, the inscribed N-gon A_0 = N R^2 sin(2 pi / N) / 2
 * (so a plaque-free plane has stenosis 0 exactly; A_0 -> pi R^2 at second order). */
static void sten_info(const sten *g, const mesh *m, mesh_stenosis_info *info) {
  const mesh_stenosis_params *p = g->p;
  double R = p->tube.radius, amin = INFINITY;
  for (int k = 0; k <= g->nz; k++) {
    double a = 0;
    for (int j = 0; j < g->N; j++) {
      double r0 = sten_level_radius(g, 0, g->b[(int64_t)k * g->N + j]);
      double r1 = sten_level_radius(g, 0, g->b[(int64_t)k * g->N + (j + 1) % g->N]);
      a += 0.5 * r0 * r1 * sin(2 * M_PI / g->N);
    }
    amin = fmin(amin, a);
  }
  double a0 = 0.5 * g->N * R * R * sin(2 * M_PI / g->N);
  info->area_stenosis = 1 - amin / a0;
  if (fabs(info->area_stenosis) < 1e-12) info->area_stenosis = 0; /* no plaque in some plane: exactly 0 */
  info->diameter_stenosis = 1 - sqrt(amin / a0);
  info->atheroma_volume = mesh_region_volume(m, MESH_REGION_ATHEROMA);
  info->area_stenosis_exact = mesh_stenosis_area_exact(p);
  info->atheroma_volume_exact = mesh_stenosis_volume_exact(p);
}

static int sten_build(sten *g, mesh *m, mesh_stenosis_info *info) {
  const mesh_stenosis_params *p = g->p;
  int r = p->tube.refinement;
  g->N = p->tube.n_circ * r;
  g->m = (g->N >> p->lumen_coarsening) / 4;
  g->nr = p->tube.n_radial_lumen * r;
  g->np = p->n_radial_plaque * r;
  g->nw = p->tube.n_radial_layer * r;
  g->nl = p->tube.nlayers;
  g->nz = p->tube.n_axial * r;
  g->nlev = g->np + g->nl * g->nw;
  UTIL_CHECK(sten_axial(g));
  UTIL_ALLOC(g->nq, g->nr + 1);
  UTIL_ALLOC(g->roff, g->nr + 1);
  g->n2d = (int64_t)(g->m + 1) * (g->m + 1);
  for (int q = 0; q <= g->nr; q++) { /* the outermost lumen_coarsening intervals double the count */
    const int half = g->nr - q < p->lumen_coarsening ? g->nr - q : p->lumen_coarsening;
    g->nq[q] = g->N >> half;
    g->roff[q] = g->n2d - (int64_t)(g->m + 1) * (g->m + 1);
    if (q > 0) g->n2d += g->nq[q];
  }
  g->nfluid = (int64_t)(g->nz + 1) * g->n2d;
  g->ns = (int64_t)(g->nz + 1) * g->N;
  g->nvirt = g->nfluid + (int64_t)g->nlev * g->ns;
  UTIL_CHECK(sten_regions(m, g->nl));
  UTIL_CHECK(sten_section(g));
  UTIL_CHECK(sten_vertices(g, m));
  UTIL_CHECK(sten_elements(g, m));
  sten_info(g, m, info);
  util_log(UTIL_LOG_INFO, "%s mesh: area stenosis %.2f %% (exact %.2f %%), diameter stenosis %.2f %%, atheroma "
           "volume %.6g cm^3 (exact %.6g cm^3)", p->shape == MESH_STENOSIS_INWARD ? "stenosis" : "stented",
           100 * info->area_stenosis, 100 * info->area_stenosis_exact, 100 * info->diameter_stenosis,
           info->atheroma_volume, info->atheroma_volume_exact);
  return UTIL_OK;
}

int mesh_stenosis_create(const mesh_stenosis_params *p, mesh *m, mesh_stenosis_info *info) {
  memset(m, 0, sizeof *m);
  UTIL_CHECK(sten_validate(p));
  sten g = {.p = p};
  mesh_stenosis_info tmp;
  int st;
  UTIL_CHECK_GOTO(st, sten_build(&g, m, info ? info : &tmp), done);
done:
  free(g.sec);
  free(g.tri);
  free(g.nq);
  free(g.roff);
  free(g.zs);
  free(g.b);
  free(g.ref);
  free(g.map);
  if (st) mesh_free(m);
  return st;
}
