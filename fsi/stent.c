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
#define STENT_BAD "invalid configuration: [stent] "
static int stent_check(const config_stent *c, double radius) {
  if (!(radius > 0) || !isfinite(radius))
    return UTIL_ERROR(UTIL_ERR_INPUT, STENT_BAD "needs the lumen radius [mesh] radius > 0 (got %g)", radius);
  if (!(c->length > 0) || !isfinite(c->length) || !isfinite(c->start))
    return UTIL_ERROR(UTIL_ERR_INPUT, STENT_BAD "start = %g, length = %g; allowed: finite start, length > 0",
                      c->start, c->length);
  if (c->rings < 1 || c->crowns < 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, STENT_BAD "rings = %d, crowns = %d; allowed: both >= 1", c->rings, c->crowns);
  if (c->links < 0 || c->links > c->crowns)
    return UTIL_ERROR(UTIL_ERR_INPUT, STENT_BAD "links = %d; allowed: 0 .. crowns = %d (at most one link per facing "
                      "crown pair)", c->links, c->crowns);
  if (!(c->gap >= 0) || !((c->rings - 1) * c->gap < c->length))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      STENT_BAD "gap = %g with rings = %d leaves no ring height: (rings - 1) * gap = %g >= length = %g; "
                      "allowed: 0 <= gap < length / (rings - 1)", c->gap, c->rings, (c->rings - 1) * c->gap, c->length);
  if (!(c->strut_width > 0) || !isfinite(c->strut_width))
    return UTIL_ERROR(UTIL_ERR_INPUT, STENT_BAD "strut_width = %g; allowed: > 0", c->strut_width);
  if ((double)c->rings * 2.0 * c->crowns + (double)(c->rings - 1) * c->links > FSI_STENT_MAX_SEGMENTS)
    return UTIL_ERROR(UTIL_ERR_INPUT, STENT_BAD "rings = %d, crowns = %d, links = %d give more than %d strut segments; "
                      "allowed: rings * 2 * crowns + (rings - 1) * links <= %d", c->rings, c->crowns, c->links,
                      FSI_STENT_MAX_SEGMENTS, FSI_STENT_MAX_SEGMENTS);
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

/* Same test as fsi_stent_distance(st, z, s) <= width/2, with the segments that cannot be that close in z
 * skipped and an early exit. */
int fsi_stent_contains_zs(const fsi_stent *st, double z, double s) {
  const double r = 0.5 * st->width;
  if (!st->enabled || z < st->zmin || z > st->zmax) return 0;
  for (int k = 0; k < st->nseg; k++) {
    const fsi_stent_segment *g = &st->seg[k];
    if (z < fmin(g->z[0], g->z[1]) - r || z > fmax(g->z[0], g->z[1]) + r) continue;
    const double mid = 0.5 * (g->s[0] + g->s[1]);
    const double sr = s - st->period * floor((s - mid) / st->period + 0.5);
    for (int img = -1; img <= 1; img++)
      if (segment_distance(g, z, sr + img * st->period) <= r) return 1;
  }
  return 0;
}

int fsi_stent_contains(const fsi_stent *st, const double x[3]) {
  double z, s;
  if (!st->enabled) return 0;
  fsi_stent_unroll(st, x, &z, &s);
  return fsi_stent_contains_zs(st, z, s);
}

/* ---- exact union area (reporting) ---------------------------------------------------------------- */
typedef struct {
  double lo, hi;
} stent_interval;

static int stent_cmp_interval(const void *a, const void *b) {
  const double x = ((const stent_interval *)a)->lo, y = ((const stent_interval *)b)->lo;
  return (x > y) - (x < y);
}

/* s-range where alpha + beta s lies in [lo, hi], intersected into *I (empty: hi < lo). */
static void stent_clip(double alpha, double beta, double lo, double hi, stent_interval *I) {
  if (beta == 0) {
    if (alpha < lo || alpha > hi) I->hi = -HUGE_VAL, I->lo = HUGE_VAL;
    return;
  }
  double a = (lo - alpha) / beta, b = (hi - alpha) / beta;
  if (a > b) {
    const double t = a;
    a = b, b = t;
  }
  I->lo = fmax(I->lo, a), I->hi = fmin(I->hi, b);
}

/* The chord {s : dist((z, s), g) <= r} of the capsule of segment g (convex, so an interval): the hull of
 * the chords of its two end disks and of its rectangle. */
static stent_interval stent_chord(const fsi_stent_segment *g, double r, double z) {
  stent_interval out = {HUGE_VAL, -HUGE_VAL}, rect = {-HUGE_VAL, HUGE_VAL};
  for (int e = 0; e < 2; e++) {
    const double dz = z - g->z[e];
    if (fabs(dz) > r) continue;
    const double h = sqrt(r * r - dz * dz);
    out.lo = fmin(out.lo, g->s[e] - h), out.hi = fmax(out.hi, g->s[e] + h);
  }
  const double tz = g->z[1] - g->z[0], ts = g->s[1] - g->s[0], L = hypot(tz, ts);
  if (L > 0) {
    stent_clip((z - g->z[0]) * tz / L - g->s[0] * ts / L, ts / L, 0.0, L, &rect);
    stent_clip(-(z - g->z[0]) * ts / L - g->s[0] * tz / L, tz / L, -r, r, &rect);
    if (rect.lo <= rect.hi) out.lo = fmin(out.lo, rect.lo), out.hi = fmax(out.hi, rect.hi);
  }
  return out;
}

/* Length, within one period, of the union of the capsule chords at height z (buf: 2 nseg intervals). */
static double stent_union_length(const fsi_stent *st, double z, stent_interval *buf) {
  const double P = st->period, r = 0.5 * st->width;
  int n = 0;
  for (int k = 0; k < st->nseg; k++) {
    stent_interval I = stent_chord(&st->seg[k], r, z);
    if (!(I.lo <= I.hi)) continue;
    if (I.hi - I.lo >= P) return P;
    const double shift = P * floor(I.lo / P);
    I.lo -= shift, I.hi -= shift;
    if (I.hi > P) buf[n++] = (stent_interval){0.0, I.hi - P}, I.hi = P;
    buf[n++] = I;
  }
  qsort(buf, (size_t)n, sizeof *buf, stent_cmp_interval);
  double len = 0, lo = -HUGE_VAL, hi = -HUGE_VAL;
  for (int k = 0; k < n; k++) {
    if (buf[k].lo > hi) {
      if (hi > lo) len += hi - lo;
      lo = buf[k].lo, hi = buf[k].hi;
    } else hi = fmax(hi, buf[k].hi);
  }
  if (hi > lo) len += hi - lo;
  return len;
}

int fsi_stent_union_area(const fsi_stent *st, int nz, double *area) {
  *area = 0;
  if (!st->enabled || st->nseg == 0) return UTIL_OK;
  if (nz < 1) return UTIL_ERROR(UTIL_ERR_INPUT, "fsi_stent_union_area: nz = %d, must be >= 1", nz);
  stent_interval *buf;
  UTIL_ALLOC(buf, 2 * (size_t)st->nseg + 1);
  const double dz = (st->zmax - st->zmin) / nz;
  double a = 0;
  for (int k = 0; k < nz; k++) a += stent_union_length(st, st->zmin + (k + 0.5) * dz, buf) * dz;
  free(buf);
  *area = a;
  return UTIL_OK;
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

/* Strut area seen at the quadrature points and Γ area of the local triangles, added into a[0], a[1]. */
static int stent_local_area(const fsi_problem *P, double a[2]) {
  fe_quad q;
  fe_tri_p2_table t;
  UTIL_CHECK(membrane_quadrature(&q));
  for (int e = 0; e < P->dm.niface; e++) {
    double xv[3][3];
    for (int k = 0; k < 3; k++)
      for (int c = 0; c < 3; c++) xv[k][c] = P->dm.node_xyz[3 * P->dm.iface_lnode[6 * e + k] + c];
    UTIL_CHECK(fe_tri_p2_eval(xv, &q, &t));
    a[0] += P->stent_frac[e] * t.area, a[1] += t.area;
  }
  return UTIL_OK;
}

/* Rank 0 logs the strut area the quadrature points see against the exact union area of the pattern
 * (fsi_stent_union_area; docs/mesh.md "Resolved stent") and the capsule sum (the crown overlaps counted
 * twice); no point on a strut is a warning. */
#define STENT_UNION_NZ 100000
static int stent_report(const fsi_problem *P) {
  const fsi_stent *st = &P->stent;
  double a[2] = {0, 0}, nominal = 0, exact = 0; /* strut area seen, Γ area */
  UTIL_CHECK(util_agree(stent_local_area(P, a)));
  UTIL_CHECK(util_allreduce_sum_double(a, 2));
  UTIL_CHECK(util_agree(fsi_stent_union_area(st, STENT_UNION_NZ, &exact)));
  for (int k = 0; k < st->nseg; k++) {
    const fsi_stent_segment *g = &st->seg[k];
    nominal += st->width * hypot(g->z[1] - g->z[0], g->s[1] - g->s[0]) + 0.25 * M_PI * st->width * st->width;
  }
  util_log(UTIL_LOG_INFO, "stent: %d rings x %d crowns, %d links per gap, %d segments; the membrane quadrature points "
           "put %.4g cm^2 of Gamma (%.3g %%) on struts; exact union area %.4g cm^2 (error %+.2f %%), capsule sum "
           "%.4g cm^2", st->rings, st->crowns, st->links, st->nseg, a[0], a[1] > 0 ? 100.0 * a[0] / a[1] : 0.0, exact,
           exact > 0 ? 100.0 * (a[0] - exact) / exact : 0.0, nominal);
  if (!(a[0] > 0))
    util_log(UTIL_LOG_WARN, "stent: no membrane quadrature point lies on a strut (stent.start = %g, length = %g, "
             "strut_width = %g): the stent has no effect; check its position or refine Gamma", st->start, st->length,
             st->width);
  return UTIL_OK;
}

int fsi_stent_setup(const config *c, fsi_problem *P) {
  UTIL_CHECK(util_agree(stent_setup_local(c, P)));
  if (P->stent.enabled) UTIL_CHECK(stent_report(P));
  return UTIL_OK;
}

void fsi_stent_problem_free(fsi_problem *P) {
  free(P->membrane_qp);
  free(P->stent_frac);
  P->membrane_qp = NULL;
  P->stent_frac = NULL;
  fsi_stent_free(&P->stent);
}
