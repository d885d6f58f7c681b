/* stent: strut pattern on the unrolled lumen surface and the per-quadrature-point membrane materials
 * (stent.h; paper section 4.3; docs/formulation-structure.md "Stent"). */
#include "stent.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- pattern ------------------------------------------------------------------------------------- */
static int stent_check(const config_stent *c, double radius) {
  if (!(radius > 0) || !isfinite(radius))
    return UTIL_ERROR(UTIL_ERR_INPUT, "[stent] needs a lumen radius mesh.radius > 0 (got %g)", radius);
  if (!(c->length > 0) || !isfinite(c->length) || !isfinite(c->start))
    return UTIL_ERROR(UTIL_ERR_INPUT, "[stent] start = %g, length = %g: length must be > 0", c->start, c->length);
  if (c->rings < 1 || c->crowns < 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[stent] rings = %d, crowns = %d: both must be >= 1", c->rings, c->crowns);
  if (c->links < 0 || c->links > c->crowns)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[stent] links = %d: allowed 0 .. crowns = %d (one link per facing crown at most)",
                      c->links, c->crowns);
  if (!(c->gap >= 0) || !((c->rings - 1) * c->gap < c->length))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "[stent] gap = %g: must be >= 0 and (rings - 1) * gap = %g less than length = %g (ring height > 0)",
                      c->gap, (c->rings - 1) * c->gap, c->length);
  if (!(c->strut_width > 0) || !isfinite(c->strut_width))
    return UTIL_ERROR(UTIL_ERR_INPUT, "[stent] strut_width = %g must be > 0", c->strut_width);
  if ((double)c->rings * 2.0 * c->crowns + (double)(c->rings - 1) * c->links > FSI_STENT_MAX_SEGMENTS)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[stent] rings = %d, crowns = %d, links = %d: more than %d strut segments",
                      c->rings, c->crowns, c->links, FSI_STENT_MAX_SEGMENTS);
  return UTIL_OK;
}

/* Ring i: the 2·crowns struts of the zig-zag (stent.h): vertex j at s = (j + i mod 2) p/2, z alternating
 * between the ring's proximal and distal edge. */
static void stent_ring(fsi_stent *st, int i) {
  const double p = st->period / st->crowns, z0 = st->start + i * (st->height + st->gap);
  for (int j = 0; j < 2 * st->crowns; j++) {
    fsi_stent_segment *g = &st->seg[st->nseg++];
    for (int e = 0; e < 2; e++) {
      g->s[e] = (j + e + (i % 2)) * 0.5 * p;
      g->z[e] = z0 + ((j + e) % 2 ? st->height : 0.0);
    }
  }
}

/* Gap i (between rings i and i+1): `links` axial links from the distal crowns of ring i (s = (c + 1/2 +
 * (i mod 2)/2) p, c = floor(l crowns / links)) to the facing proximal crowns of ring i+1. */
static void stent_links(fsi_stent *st, int i) {
  const double p = st->period / st->crowns, z1 = st->start + i * (st->height + st->gap) + st->height;
  for (int l = 0; l < st->links; l++) {
    const int c = (int)(((long long)l * st->crowns) / st->links);
    fsi_stent_segment *g = &st->seg[st->nseg++];
    g->s[0] = g->s[1] = (c + 0.5 + 0.5 * (i % 2)) * p;
    g->z[0] = z1;
    g->z[1] = z1 + st->gap;
  }
}

int fsi_stent_init(const config_stent *c, double radius, fsi_stent *st) {
  memset(st, 0, sizeof *st);
  if (!c->enabled) return UTIL_OK;
  UTIL_CHECK(stent_check(c, radius));
  st->enabled = 1;
  st->radius = radius;
  st->period = 2.0 * M_PI * radius;
  st->start = c->start, st->length = c->length, st->gap = c->gap, st->width = c->strut_width;
  st->rings = c->rings, st->crowns = c->crowns, st->links = c->links;
  st->height = (c->length - (c->rings - 1) * c->gap) / c->rings;
  UTIL_ALLOC(st->seg, (size_t)c->rings * 2 * c->crowns + (size_t)(c->rings - 1) * c->links + 1);
  for (int i = 0; i < st->rings; i++) stent_ring(st, i);
  st->nstrut = st->nseg;
  for (int i = 0; i + 1 < st->rings; i++) stent_links(st, i);
  st->zmin = st->start - 0.5 * st->width;
  st->zmax = st->start + st->length + 0.5 * st->width;
  return UTIL_OK;
}

void fsi_stent_free(fsi_stent *st) {
  free(st->seg);
  memset(st, 0, sizeof *st);
}

void fsi_stent_unroll(const fsi_stent *st, const double x[3], double *z, double *s) {
  *z = x[2];
  *s = st->radius * atan2(x[1], x[0]);
}

/* Euclidean distance from (z, s) to the segment g in the plane. */
static double segment_distance(const fsi_stent_segment *g, double z, double s) {
  const double dz = g->z[1] - g->z[0], ds = g->s[1] - g->s[0], l2 = dz * dz + ds * ds;
  double t = l2 > 0 ? ((z - g->z[0]) * dz + (s - g->s[0]) * ds) / l2 : 0.0;
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  const double ez = z - (g->z[0] + t * dz), es = s - (g->s[0] + t * ds);
  return sqrt(ez * ez + es * es);
}

double fsi_stent_distance(const fsi_stent *st, double z, double s) {
  double d = HUGE_VAL;
  for (int k = 0; k < st->nseg; k++) {
    const fsi_stent_segment *g = &st->seg[k];
    /* minimal periodic image: shift s into [mid − πR, mid + πR) around the segment's midpoint, and check
     * the neighbouring images too (a segment may span up to half a period when crowns = 1) */
    const double mid = 0.5 * (g->s[0] + g->s[1]);
    const double sr = s - st->period * floor((s - mid) / st->period + 0.5);
    for (int img = -1; img <= 1; img++) {
      const double di = segment_distance(g, z, sr + img * st->period);
      if (di < d) d = di;
    }
  }
  return d;
}

int fsi_stent_contains_zs(const fsi_stent *st, double z, double s) {
  if (!st->enabled || z < st->zmin || z > st->zmax) return 0;
  return fsi_stent_distance(st, z, s) <= 0.5 * st->width;
}

int fsi_stent_contains(const fsi_stent *st, const double x[3]) {
  double z, s;
  if (!st->enabled) return 0;
  fsi_stent_unroll(st, x, &z, &s);
  return fsi_stent_contains_zs(st, z, s);
}

/* ---- problem set-up ------------------------------------------------------------------------------ */
/* Materials of the quadrature points of the local Γ triangles and their strut fractions. */
static int stent_fill_points(fsi_problem *P, const fe_quad *q) {
  const dof_mesh *dm = &P->dm;
  fe_tri_p2_table t;
  for (int e = 0; e < dm->niface; e++) {
    const membrane_material **mq = &P->membrane_qp[(size_t)e * P->membrane_npts];
    for (int k = 0; k < q->npts; k++) mq[k] = &P->membrane_tri[e];
    if (!P->stent.enabled) continue;
    double xv[3][3], on = 0.0, all = 0.0;
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->iface_lnode[6 * e + a] + c];
    UTIL_CHECK(fe_tri_p2_eval(xv, q, &t));
    for (int k = 0; k < t.npts; k++) {
      all += t.wda[k];
      if (!fsi_stent_contains(&P->stent, t.x[k])) continue;
      mq[k] = &P->stent_material;
      on += t.wda[k];
    }
    P->stent_frac[e] = all > 0 ? on / all : 0.0;
  }
  return UTIL_OK;
}

static int stent_setup_local(const config *c, fsi_problem *P) {
  fe_quad q;
  UTIL_CHECK(membrane_quadrature(&q));
  P->membrane_npts = q.npts;
  UTIL_CHECK(fsi_stent_init(&c->stent, c->mesh.radius, &P->stent));
  if (P->stent.enabled) {
    if (!(c->membrane.thickness > 0))
      return UTIL_ERROR(UTIL_ERR_INPUT, "stent.enabled = true needs membrane.thickness > 0 (got %g): the struts "
                        "are membrane material of that thickness (paper Table 7: 0.012 cm)", c->membrane.thickness);
    UTIL_CHECK(membrane_material_init(c->stent.young, c->stent.poisson, c->stent.density, c->membrane.thickness,
                                      P->membrane.model, &P->stent_material));
    UTIL_CALLOC(P->stent_frac, (size_t)P->dm.niface + 1);
  }
  UTIL_ALLOC(P->membrane_qp, (size_t)P->dm.niface * q.npts + 1);
  UTIL_CHECK(stent_fill_points(P, &q));
  return UTIL_OK;
}

int fsi_stent_setup(const config *c, fsi_problem *P) {
  UTIL_CHECK(util_agree(stent_setup_local(c, P)));
  return UTIL_OK;
}

void fsi_stent_problem_free(fsi_problem *P) {
  free(P->membrane_qp);
  free(P->stent_frac);
  P->membrane_qp = NULL;
  P->stent_frac = NULL;
  fsi_stent_free(&P->stent);
}
