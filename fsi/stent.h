/* stent: a strut pattern in the membrane (paper section 4.3, figure 11(b), Table 7;
 * docs/formulation-structure.md "Stent").
 *
 * The pattern lives on the unrolled lumen surface, coordinates (z, s = R θ), θ = atan2(y, x) of the
 * REFERENCE position, R = mesh.radius, periodic in s with period 2πR. `rings` zig-zag rings of axial
 * height H = (length − (rings − 1) gap) / rings; ring i covers z in [z0_i, z0_i + H],
 * z0_i = start + i (H + gap). Its centre-line is the polyline through the 2·crowns + 1 vertices
 *   s_j = (j + (i mod 2)) p/2,  z_j = z0_i (j even: proximal crown) or z0_i + H (j odd: distal crown),
 * p = 2πR / crowns, so odd rings are shifted by p/2 and every distal crown of ring i faces a proximal
 * crown of ring i+1 across the gap. `links` straight axial links per gap join such facing crowns, at the
 * crowns c_l = floor(l crowns / links), l = 0 .. links−1. A point is on the stent if its distance in the
 * unrolled plane (minimal periodic image) to any strut or link centre-line segment is <= strut_width/2.
 *
 * The membrane kernels take one material per quadrature point (membrane.h, *_pts); fsi_stent_setup fills
 * them from fsi_stent_contains at each Γ quadrature point: the strut material on the stent, the [membrane]
 * material elsewhere. */
#ifndef LAMINA_STENT_H
#define LAMINA_STENT_H

#include "io/config.h"

#define FSI_STENT_MAX_SEGMENTS 100000 /* rings·2·crowns + (rings−1)·links, checked by fsi_stent_init */

typedef struct {
  double z[2], s[2]; /* end points in the unrolled plane (cm) */
} fsi_stent_segment;

typedef struct fsi_stent {
  int enabled;
  double radius, period;          /* R and 2πR */
  double start, length, gap, height, width;
  int rings, crowns, links;
  int nseg, nstrut;               /* all segments; the first nstrut are ring struts, then the links */
  fsi_stent_segment *seg;
  double zmin, zmax;              /* axial extent of the stent including the half width */
} fsi_stent;

/* Build the pattern from [stent] and the lumen radius R (mesh.radius). Disabled: an empty pattern (no
 * segment; fsi_stent_contains is always 0). Bad keys -> UTIL_ERR_INPUT naming the key and value. */
__attribute__((warn_unused_result)) int fsi_stent_init(const config_stent *c, double radius, fsi_stent *st);
void fsi_stent_free(fsi_stent *st);
/* Unrolled coordinates of a reference point x: z = x[2], s = R atan2(x[1], x[0]) in (−πR, πR]. */
void fsi_stent_unroll(const fsi_stent *st, const double x[3], double *z, double *s);
/* Distance in the unrolled plane from (z, s) to the nearest strut/link centre-line (periodic in s);
 * a huge value if the pattern is empty. */
double fsi_stent_distance(const fsi_stent *st, double z, double s);
/* 1 if the unrolled point (z, s) is on the stent (distance <= width/2), else 0. */
int fsi_stent_contains_zs(const fsi_stent *st, double z, double s);
/* 1 if the reference point x (3D) is on the stent. */
int fsi_stent_contains(const fsi_stent *st, const double x[3]);

/* Exact area of the union of the strut capsules on the unrolled surface (cm^2): at each z the union of
 * the capsule chords in s is exact (interval union, one period); integrated in z by the midpoint rule on nz
 * cells over [zmin, zmax] (error O(nz^-2) away from the crowns' tangent points; 1e5 cells: < 1e-7 relative
 * for the data/stented.ini pattern). 0 for a disabled pattern. docs/formulation-structure.md "Stent". */
__attribute__((warn_unused_result)) int fsi_stent_union_area(const fsi_stent *st, int nz, double *area);

/* Problem set-up (called by fsi_problem_create, after P->membrane_tri): the per-quadrature-point
 * membrane materials P->membrane_qp (strut material P->stent_material where the point is on the stent,
 * else P->membrane_tri[e]) and the per-triangle strut weight fraction P->stent_frac (NULL when the stent
 * is disabled). Collective (the status is agreed). */
struct fsi_problem;
__attribute__((warn_unused_result)) int fsi_stent_setup(const config *c, struct fsi_problem *P);
void fsi_stent_problem_free(struct fsi_problem *P);

#endif
