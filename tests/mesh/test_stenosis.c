#define _POSIX_C_SOURCE 200809L
/* Stenosis and stented generators (core/mesh/mesh_stenosis.c, docs/mesh.md "Stenosis and stented
 * generators"); argv[1] selects the group:
 *   stenosis: refinements 1, 2, 4: mesh_check (orientation, conformity), tags and face groups, atheroma
 *             volume -> exact integral at observed order >= 1.9, achieved area stenosis -> exact value
 *             with an error that shrinks, Gamma area -> the lateral area of r = R - b (quadrature),
 *             default keys give about 60 % area stenosis, two wall layers, bad parameters rejected;
 *   stented:  the same volume convergence, Gamma on the circle r = R to 1e-12, fluid volume = the
 *             inscribed N-gon prism (-> pi R^2 L at second order), outer wall bulges by b;
 *   gmsh:     meshes data/meshes/stenosis.geo (coarse) and reads it: region atheroma (tag, kind) with the
 *             volume of the ellipsoid-in-lumen to 5 %, the five face groups. */
#include "mesh/mesh.h"
#include "util/util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "lamina_test.h"
#include "test_must.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const char *src_dir(void) { return lamina_test_src_dir(".."); }

static double radius_xy(const double *x) { return sqrt(x[0] * x[0] + x[1] * x[1]); }

/* Convergence set-up: the atheroma volume and Gamma depend on the circumferential and axial resolution
 * only (one cell across each radial layer). The plaque's kinks (C^1 profile: plateau ends, support ends)
 * lie on mesh nodes at every refinement (Theta = 315 deg: a / 2 = 78.75 deg, a = 157.5 deg are multiples
 * of 360 / 16 from theta = 90 deg; support [0.3, 2.1] on planes 0.15 k), so the errors are smooth in h.
 * At the default 314 deg with n_axial 20 the axial and angular h^2 terms of the volume nearly cancel
 * (relative errors 5.0e-3, 6.6e-6, 7.2e-5 at refinement 1, 2, 4): an observed order is meaningless there. */
static void params(mesh_stenosis_params *p, int shape, int ref) {
  mesh_stenosis_params_default(p);
  p->shape = shape;
  p->tube.length = 2.4;
  p->plaque_center = 1.2;
  p->plaque_length = 1.8;
  p->plaque_angle = 315;
  p->tube.n_circ = 16;
  p->tube.n_axial = 16;
  p->tube.n_radial_lumen = 1;
  p->tube.n_radial_layer = 1;
  p->n_radial_plaque = 1;
  p->tube.refinement = ref;
}

/* Lateral area of r = R - s b(z, theta) (s = 1 inward, 0 outward): dA = sqrt(r^2 (1 + r_z^2) + r_th^2)
 * dtheta dz, midpoint rule on the plaque support (n x n) plus 2 pi R (L - lz) outside it. */
static double lateral_area(const mesh_stenosis_params *p) {
  double R = p->tube.radius, s = p->shape == MESH_STENOSIS_INWARD ? 1 : 0, lz = p->plaque_length;
  double z0 = p->plaque_center - 0.5 * lz, a = 0, h = 1e-6;
  int n = 1500;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      double z = z0 + lz * (i + 0.5) / n, th = 2 * M_PI * (j + 0.5) / n;
      double r = R - s * mesh_stenosis_bump(p, z, th);
      double rz = -s * (mesh_stenosis_bump(p, z + h, th) - mesh_stenosis_bump(p, z - h, th)) / (2 * h);
      double rt = -s * (mesh_stenosis_bump(p, z, th + h) - mesh_stenosis_bump(p, z, th - h)) / (2 * h);
      a += sqrt(r * r * (1 + rz * rz) + rt * rt);
    }
  return a * (lz / n) * (2 * M_PI / n) + 2 * M_PI * R * (p->tube.length - lz);
}

static double iface_area(const mesh *m) {
  double a = 0;
  for (int64_t f = 0; f < m->niface; f++) {
    const double *x = m->xyz + 3 * m->iface[3 * f], *y = m->xyz + 3 * m->iface[3 * f + 1], *z = m->xyz + 3 * m->iface[3 * f + 2];
    double u[3], v[3];
    for (int k = 0; k < 3; k++) u[k] = y[k] - x[k], v[k] = z[k] - x[k];
    double c0 = u[1] * v[2] - u[2] * v[1], c1 = u[2] * v[0] - u[0] * v[2], c2 = u[0] * v[1] - u[1] * v[0];
    a += 0.5 * sqrt(c0 * c0 + c1 * c1 + c2 * c2);
  }
  return a;
}

/* Regions fluid, wall0 .. wall<nl-1>, atheroma with positive volume; the five face groups with kinds. */
static void check_tags(const mesh *m, int nlayers) {
  EXPECT_TRUE(m->nregion == 2 + nlayers);
  EXPECT_TRUE(mesh_region_find(m->region, m->nregion, "fluid") >= 0);
  EXPECT_TRUE(mesh_region_find(m->region, m->nregion, "wall0") >= 0);
  EXPECT_TRUE(mesh_region_find(m->region, m->nregion, "atheroma") >= 0);
  EXPECT_TRUE(mesh_region_kind(m, MESH_REGION_ATHEROMA) == MESH_KIND_SOLID);
  EXPECT_TRUE(mesh_region_volume(m, MESH_REGION_FLUID) > 0 && mesh_region_volume(m, MESH_REGION_ATHEROMA) > 0);
  for (int k = 0; k < nlayers; k++) EXPECT_TRUE(mesh_region_volume(m, MESH_REGION_WALL + k) > 0);
  const char *names[5] = {"inlet", "outlet", "wall_inlet", "wall_outlet", "outer_wall"};
  const int kinds[5] = {MESH_KIND_FLUID, MESH_KIND_FLUID, MESH_KIND_SOLID, MESH_KIND_SOLID, MESH_KIND_SOLID};
  EXPECT_TRUE(m->nboundary == 5);
  for (int i = 0; i < 5; i++) {
    int b = mesh_boundary_find(m->boundary, m->nboundary, names[i]);
    EXPECT_TRUE(b >= 0 && m->boundary[b].tag == i + 1 && m->boundary[b].kind == kinds[i] && m->boundary[b].nface > 0);
  }
  int64_t neg = 0;
  for (int64_t t = 0; t < m->ntet; t++) neg += mesh_tet_volume(m, t) <= 0;
  EXPECT_TRUE(neg == 0);
  EXPECT_TRUE(m->niface > 0);
}

/* Build the mesh of p (a failure is counted; nonzero: no mesh), then mesh_check and check_tags with
 * nlayers wall layers. */
static int create_checked(const mesh_stenosis_params *p, int nlayers, mesh *m, mesh_stenosis_info *info) {
  int st = mesh_stenosis_create(p, m, info);
  EXPECT_OK(st);
  if (st) return st;
  EXPECT_OK(mesh_check(m));
  check_tags(m, nlayers);
  return UTIL_OK;
}

static void expect_order(const char *what, const double *err) {
  double o1 = log2(err[0] / err[1]), o2 = log2(err[1] / err[2]);
  printf("%s: errors %.3e %.3e %.3e, observed orders %.2f %.2f\n", what, err[0], err[1], err[2], o1, o2);
  EXPECT_TRUE(o1 >= 1.9 && o2 >= 1.9);
}

/* Everything that is measured on one shape at refinements 1, 2, 4. */
static void test_shape(int shape) {
  const char *name = shape == MESH_STENOSIS_INWARD ? "stenosis" : "stented";
  double ev[3], ea[3], eg[3], ef[3];
  for (int l = 0; l < 3; l++) {
    int ref = 1 << l;
    mesh_stenosis_params p;
    params(&p, shape, ref);
    mesh m;
    mesh_stenosis_info info;
    if (create_checked(&p, 1, &m, &info)) return;
    double R = p.tube.radius, L = p.tube.length, N = p.tube.n_circ * ref;
    double vol = mesh_region_volume(&m, MESH_REGION_ATHEROMA), vex = mesh_stenosis_volume_exact(&p);
    EXPECT_TRUE(fabs(vol - info.atheroma_volume) <= 1e-12 * vex && vex == info.atheroma_volume_exact);
    ev[l] = fabs(vol / vex - 1);
    ea[l] = fabs(info.area_stenosis - info.area_stenosis_exact);
    double gam = iface_area(&m), gex = lateral_area(&p);
    eg[l] = fabs(gam / gex - 1);
    double vf = mesh_region_volume(&m, MESH_REGION_FLUID);
    ef[l] = fabs(vf / (M_PI * R * R * L) - 1);
    printf("%s refinement %d: %lld vertices, %lld tets, atheroma volume %.6e (exact %.6e), area stenosis "
           "%.4f (exact %.4f), diameter stenosis %.4f, Gamma area %.6e (exact %.6e), fluid volume %.6e\n",
           name, ref, (long long)m.nv, (long long)m.ntet, vol, vex, info.area_stenosis, info.area_stenosis_exact,
           info.diameter_stenosis, gam, gex, vf);
    if (shape == MESH_STENOSIS_OUTWARD) {
      double worst = 0;
      for (int64_t i = 0; i < 3 * m.niface; i++) worst = fmax(worst, fabs(radius_xy(m.xyz + 3 * m.iface[i]) - R));
      printf("stented refinement %d: Gamma vertices within %.2e of r = R\n", ref, worst);
      EXPECT_TRUE(worst <= 1e-12);
      /* the lumen is exactly the inscribed N-gon prism */
      EXPECT_TRUE(fabs(vf - 0.5 * N * R * R * sin(2 * M_PI / N) * L) <= 1e-10 * vf);
      EXPECT_TRUE(fabs(info.area_stenosis) < 1e-12 && info.area_stenosis_exact == 0);
      /* the outer wall follows the bump: max radius = R + T + H (a column at the plaque centre) */
      double rmax = 0;
      for (int64_t v = 0; v < m.nv; v++) rmax = fmax(rmax, radius_xy(m.xyz + 3 * v));
      EXPECT_TRUE(fabs(rmax - (R + p.plaque_thickness + p.tube.thickness[0])) < 1e-12);
    } else {
      double rmin = INFINITY; /* deepest Gamma point: r = R - T at the plaque centre (a node at every refinement) */
      for (int64_t i = 0; i < 3 * m.niface; i++) rmin = fmin(rmin, radius_xy(m.xyz + 3 * m.iface[i]));
      EXPECT_TRUE(fabs(rmin - (R - p.plaque_thickness)) < 1e-12);
    }
    mesh_free(&m);
  }
  char what[64];
  snprintf(what, sizeof what, "%s atheroma volume", name);
  expect_order(what, ev);
  snprintf(what, sizeof what, "%s Gamma area", name);
  expect_order(what, eg);
  if (shape == MESH_STENOSIS_INWARD) {
    expect_order("stenosis area stenosis", ea);
    EXPECT_TRUE(ea[0] < 0.01 && ea[2] < ea[1] && ea[1] < ea[0]);
  } else {
    expect_order("stented fluid volume", ef);
  }
}

static void test_defaults(void) {
  mesh_stenosis_params p;
  mesh_stenosis_params_default(&p);
  double a = mesh_stenosis_area_exact(&p);
  printf("default stenosis: exact area stenosis %.4f, exact atheroma volume %.6e\n", a, mesh_stenosis_volume_exact(&p));
  EXPECT_TRUE(fabs(a - 0.60) < 0.005); /* default keys: about 60 % area stenosis (paper section 4.2) */
  EXPECT_TRUE(fabs(mesh_stenosis_bump(&p, 3.0, M_PI / 2) - 0.118) < 1e-15);
  EXPECT_TRUE(mesh_stenosis_bump(&p, 1.99, M_PI / 2) == 0 && mesh_stenosis_bump(&p, 3.0, -M_PI / 2) == 0);
  /* default counts, two wall layers, refinement 1: checked, tags wall0, wall1, atheroma */
  p.tube.nlayers = 2;
  p.tube.thickness[0] = 0.04, p.tube.thickness[1] = 0.03;
  mesh m;
  mesh_stenosis_info info;
  if (create_checked(&p, 2, &m, &info)) return;
  mesh_stats s;
  EXPECT_OK(mesh_compute_stats(&m, &s));
  printf("default stenosis, 2 layers: %lld vertices, %lld tets, quality [%.3f, %.3f], area stenosis %.4f\n",
         (long long)m.nv, (long long)m.ntet, s.quality_min, s.quality_max, info.area_stenosis);
  EXPECT_TRUE(fabs(info.area_stenosis - a) < 0.02);
  mesh_free(&m);
}

static void expect_rejected(mesh_stenosis_params *p, const char *want) {
  mesh m;
  int st = mesh_stenosis_create(p, &m, NULL);
  EXPECT_TRUE(st == UTIL_ERR_INPUT && strstr(util_error_message(), want));
  if (st != UTIL_ERR_INPUT) printf("expected an error containing '%s', got %d\n", want, st);
  if (!st) mesh_free(&m);
  util_error_clear();
}

static void test_bad(void) {
  mesh_stenosis_params p;
  mesh_stenosis_params_default(&p);
  p.plaque_center = 0.5; /* support [-0.5, 1.5] */
  expect_rejected(&p, "inside the tube");
  mesh_stenosis_params_default(&p);
  p.plaque_angle = 400;
  expect_rejected(&p, "plaque_angle");
  mesh_stenosis_params_default(&p);
  p.plaque_thickness = 0.2; /* > R = 0.18 */
  expect_rejected(&p, "< radius");
  p.shape = MESH_STENOSIS_OUTWARD; /* outward: any positive thickness */
  mesh m;
  p.tube.n_axial = 10;
  EXPECT_OK(mesh_stenosis_create(&p, &m, NULL));
  mesh_free(&m);
}

/* ---- gmsh ---------------------------------------------------------------------------------------- */
/* Volume of the plaque of data/meshes/stenosis.geo: the ellipsoid centred at (0, R, zc) with semi-axes
 * (AX, AY, AZ) inside the cylinder r < R; midpoint rule in (x, z) on the exact y-extent of each column. */
static double ellipsoid_in_lumen(void) {
  const double R = 0.18, AX = 0.15, AY = 0.15, AZ = 0.6; /* as in stenosis.geo */
  int n = 2000;
  double v = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < n; k++) {
      double x = AX * (2.0 * (i + 0.5) / n - 1), z = AZ * (2.0 * (k + 0.5) / n - 1);
      double e = 1 - (x / AX) * (x / AX) - (z / AZ) * (z / AZ);
      if (e <= 0) continue;
      double yc = sqrt(R * R - x * x), lo = fmax(R - AY * sqrt(e), -yc), hi = fmin(R + AY * sqrt(e), yc);
      if (hi > lo) v += hi - lo;
    }
  return v * (2 * AX / n) * (2 * AZ / n);
}

static void test_gmsh(void) {
  char cmd[2048];
  snprintf(cmd, sizeof cmd, "gmsh -3 -format msh41 '%s/data/meshes/stenosis.geo' -o stenosis_geo.msh "
           "> stenosis_geo.log 2>&1", src_dir());
  int rc = system(cmd);
  if (rc) fprintf(stderr, "FAIL: '%s' returned %d (gmsh is a required dependency)\n", cmd, rc);
  EXPECT_TRUE(rc == 0);
  mesh m;
  int st = mesh_read_msh("stenosis_geo.msh", &m);
  EXPECT_OK(st);
  if (st) return;
  EXPECT_OK(mesh_check(&m));
  int ia = mesh_region_find(m.region, m.nregion, "atheroma");
  EXPECT_TRUE(ia >= 0 && m.region[ia].tag == MESH_REGION_ATHEROMA && m.region[ia].kind == MESH_KIND_SOLID);
  EXPECT_TRUE(mesh_region_find(m.region, m.nregion, "fluid") >= 0 &&
              mesh_region_find(m.region, m.nregion, "wall0") >= 0);
  double va = mesh_region_volume(&m, MESH_REGION_ATHEROMA), vex = ellipsoid_in_lumen();
  printf("gmsh stenosis.geo: %lld tets, atheroma volume %.5e (geometry %.5e, relative error %.2e), %lld interface "
         "faces\n", (long long)m.ntet, va, vex, fabs(va / vex - 1), (long long)m.niface);
  /* 16 elements per 2 pi of curvature (stenosis.geo): chord deficit ~ (2 pi / 16)^2 / 6 = 2.6 % (measured 2.7 %) */
  EXPECT_TRUE(fabs(va / vex - 1) < 0.05);
  for (int t = MESH_FACE_INLET; t <= MESH_FACE_OUTER; t++) EXPECT_TRUE(mesh_boundary_area(&m, t) > 0);
  mesh_free(&m);
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  const char *what = argc > 1 ? argv[1] : "all";
  int all = !strcmp(what, "all");
  if (all || !strcmp(what, "stenosis")) {
    test_defaults();
    test_shape(MESH_STENOSIS_INWARD);
    test_bad();
  }
  if (all || !strcmp(what, "stented")) test_shape(MESH_STENOSIS_OUTWARD);
  if (all || !strcmp(what, "gmsh")) test_gmsh();
  printf("%s: %d failure(s)\n", fails ? "FAILED" : "passed", fails);
  util_finalize();
  return fails ? 1 : 0;
}
