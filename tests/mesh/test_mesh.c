#define _POSIX_C_SOURCE 200809L
/* mesh tests (argv[1] selects the group):
 *   tube: generator at refinement 1..3 -> mesh_check, exact counts, interface geometry (radius R,
 *         normals fluid -> solid), ring = interface vertices at z = 0, L, face orientation, second-order
 *         convergence of volumes and areas to the circle values, quality, multi-layer tube, mesh_check
 *         catches corrupted meshes, refinement-4 timing;
 *   gmsh: meshes tests/mesh/cylinder.geo with gmsh (P1 and P2), reads it, compares volumes and areas
 *         with the geometry;
 *   bad:  hand-written small_ok.msh (non-contiguous node tags, inward triangles, unused node) and
 *         bad_*.msh variants, each error code and message (file:line, element, name). */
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

static void tri_normal(const mesh *m, const int64_t *v, double n[3], double c[3]) {
  const double *a = m->xyz + 3 * v[0], *b = m->xyz + 3 * v[1], *d = m->xyz + 3 * v[2];
  double u[3], w[3];
  for (int k = 0; k < 3; k++) u[k] = b[k] - a[k], w[k] = d[k] - a[k], c[k] = (a[k] + b[k] + d[k]) / 3;
  n[0] = u[1] * w[2] - u[2] * w[1];
  n[1] = u[2] * w[0] - u[0] * w[2];
  n[2] = u[0] * w[1] - u[1] * w[0];
}

static int region_index(const mesh *m, int tag) {
  for (int i = 0; i < m->nregion; i++)
    if (m->region[i].tag == tag) return i;
  return -1;
}

/* ---- tube ------------------------------------------------------------------------------------ */
/* Interface geometry: every Gamma vertex at radius R, normals point radially out of the fluid,
 * (fluid, solid) owners; ring = Gamma vertices at z = 0 or z = L. */
static void check_interface(const mesh *m, double R, double L) {
  char *gam = calloc((size_t)m->nv, 1);
  double worst = 0;
  int bad_normal = 0, bad_owner = 0;
  for (int64_t i = 0; i < m->niface; i++) {
    double n[3], c[3];
    for (int k = 0; k < 3; k++) {
      int64_t v = m->iface[3 * i + k];
      gam[v] = 1;
      worst = fmax(worst, fabs(radius_xy(m->xyz + 3 * v) - R));
    }
    tri_normal(m, m->iface + 3 * i, n, c);
    if (n[0] * c[0] + n[1] * c[1] <= 0 || fabs(n[2]) > 1e-12) bad_normal++;
    if (mesh_region_kind(m, m->tet_region[m->iface_tet[2 * i]]) != MESH_KIND_FLUID ||
        mesh_region_kind(m, m->tet_region[m->iface_tet[2 * i + 1]]) != MESH_KIND_SOLID)
      bad_owner++;
  }
  EXPECT_TRUE(worst <= 1e-12);
  EXPECT_TRUE(bad_normal == 0);
  EXPECT_TRUE(bad_owner == 0);
  int64_t mismatch = 0;
  for (int64_t v = 0; v < m->nv; v++) {
    double z = m->xyz[3 * v + 2];
    int want = gam[v] && (z == 0.0 || z == L);
    mismatch += want != (m->ring[v] != 0);
  }
  EXPECT_TRUE(mismatch == 0);
  free(gam);
}

/* Tagged faces point out of the domain: inlet/wall_inlet -z, outlet/wall_outlet +z, outer radially. */
static void check_face_orientation(const mesh *m) {
  int bad = 0;
  for (int64_t i = 0; i < m->nface; i++) {
    double n[3], c[3], len;
    tri_normal(m, m->face + 3 * i, n, c);
    len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    switch (m->face_tag[i]) {
    case MESH_FACE_INLET:
    case MESH_FACE_WALL_INLET: bad += !(n[2] < -0.999999 * len); break;
    case MESH_FACE_OUTLET:
    case MESH_FACE_WALL_OUTLET: bad += !(n[2] > 0.999999 * len); break;
    case MESH_FACE_OUTER: bad += !(n[0] * c[0] + n[1] * c[1] > 0); break;
    default: bad++;
    }
  }
  EXPECT_TRUE(bad == 0);
}

/* Errors |computed - exact| of fluid volume, wall volume, interface area, inlet area. */
typedef struct {
  double ef, ew, ei, ein, qmin, qfluid;
} tube_err;

static tube_err tube_level(int ref) {
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.refinement = ref;
  double R = p.radius, L = p.length, H = p.thickness[0];
  mesh m;
  tube_err e = {0};
  EXPECT_OK(mesh_tube_create(&p, &m));
  EXPECT_OK(mesh_check(&m));
  double vmin = INFINITY;
  for (int64_t t = 0; t < m.ntet; t++) vmin = fmin(vmin, mesh_tet_volume(&m, t));
  EXPECT_TRUE(vmin > 0);
  /* exact counts of the structured mesh */
  int64_t N = 16 * ref, nz = 20 * ref, q = N / 4, nr = 3 * ref, nw = 2 * ref;
  mesh_stats s;
  EXPECT_OK(mesh_compute_stats(&m, &s));
  EXPECT_TRUE(s.ntet == 6 * nz * (q * q + N * (nr + nw)));
  EXPECT_TRUE(s.nv == (nz + 1) * ((q + 1) * (q + 1) + N * (nr + nw)));
  EXPECT_TRUE(s.niface == 2 * N * nz);
  EXPECT_TRUE(s.nface_tag[MESH_FACE_INLET] == 2 * (q * q + N * nr));
  EXPECT_TRUE(s.nface_tag[MESH_FACE_OUTLET] == 2 * (q * q + N * nr));
  EXPECT_TRUE(s.nface_tag[MESH_FACE_WALL_INLET] == 2 * N * nw);
  EXPECT_TRUE(s.nface_tag[MESH_FACE_WALL_OUTLET] == 2 * N * nw);
  EXPECT_TRUE(s.nface_tag[MESH_FACE_OUTER] == 2 * N * nz);
  EXPECT_TRUE(s.nring == 2 * N);
  EXPECT_TRUE(s.ntet_fluid == 6 * nz * (q * q + N * nr));
  EXPECT_TRUE(m.nregion == 2 && !strcmp(mesh_region_name(&m, MESH_REGION_FLUID), "fluid") &&
              !strcmp(mesh_region_name(&m, MESH_REGION_WALL), "wall0"));
  check_interface(&m, R, L);
  check_face_orientation(&m);
  /* idempotent derivation */
  int64_t ni = m.niface;
  EXPECT_OK(mesh_derive_interface(&m));
  EXPECT_TRUE(m.niface == ni);
  int f = region_index(&m, MESH_REGION_FLUID), w = region_index(&m, MESH_REGION_WALL);
  e.ef = fabs(s.volume_region[f] - M_PI * R * R * L);
  e.ew = fabs(s.volume_region[w] - M_PI * ((R + H) * (R + H) - R * R) * L);
  e.ei = fabs(s.area_tag[MESH_FACE_INTERFACE] - 2 * M_PI * R * L);
  e.ein = fabs(s.area_tag[MESH_FACE_INLET] - M_PI * R * R);
  e.qmin = s.quality_min;
  /* independent quality of the lumen (O-grid) tets: 6 sqrt2 V / l_rms^3 */
  e.qfluid = 1;
  for (int64_t t = 0; t < m.ntet; t++) {
    if (m.tet_region[t] != MESH_REGION_FLUID) continue;
    const int64_t *v = m.tet + 4 * t;
    double l2 = 0;
    for (int a = 0; a < 4; a++)
      for (int b = a + 1; b < 4; b++)
        for (int k = 0; k < 3; k++) l2 += pow(m.xyz[3 * v[a] + k] - m.xyz[3 * v[b] + k], 2);
    double lrms = sqrt(l2 / 6);
    e.qfluid = fmin(e.qfluid, 6 * sqrt(2.0) * mesh_tet_volume(&m, t) / (lrms * lrms * lrms));
  }
  if (ref == 1) mesh_print_stats(&m, &s);
  printf("tube refinement %d: %lld tets, errors fluid %.3e wall %.3e interface %.3e inlet %.3e, quality %.4f..%.4f\n",
         ref, (long long)s.ntet, e.ef, e.ew, e.ei, e.ein, s.quality_min, s.quality_max);
  printf("  lumen tets quality min %.4f\n", e.qfluid);
  mesh_free(&m);
  return e;
}

static void expect_order(const char *what, const double *err) {
  double o12 = log(err[0] / err[1]) / log(2.0), o23 = log(err[1] / err[2]) / log(1.5);
  printf("  %-10s observed order %.3f (1->2) %.3f (2->3)\n", what, o12, o23);
  EXPECT_TRUE(o12 >= 1.8 && o23 >= 1.8);
}

static void test_tube_convergence(void) {
  double ef[3], ew[3], ei[3], ein[3];
  for (int r = 1; r <= 3; r++) {
    tube_err e = tube_level(r);
    ef[r - 1] = e.ef, ew[r - 1] = e.ew, ei[r - 1] = e.ei, ein[r - 1] = e.ein;
    /* The defaults have wall cells 0.05 (radial) x 0.2 (circumferential) x 0.25 (axial) cm, which
     * bounds the shape quality of their tets near 0.18; the lumen O-grid tets stay above 0.22. */
    EXPECT_TRUE(e.qmin > 0.15);
    EXPECT_TRUE(e.qfluid > 0.2);
  }
  expect_order("fluid vol", ef);
  expect_order("wall vol", ew);
  expect_order("interface", ei);
  expect_order("inlet", ein);
}

/* Two layers: region table, per-layer volumes, outer radius, interface only fluid-wall0. */
static void test_tube_layers(void) {
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.nlayers = 2;
  p.thickness[0] = 0.06;
  p.thickness[1] = 0.04;
  p.n_axial = 10;
  mesh m;
  EXPECT_OK(mesh_tube_create(&p, &m));
  EXPECT_OK(mesh_check(&m));
  mesh_stats s;
  EXPECT_OK(mesh_compute_stats(&m, &s));
  EXPECT_TRUE(m.nregion == 3 && !strcmp(mesh_region_name(&m, MESH_REGION_WALL + 1), "wall1"));
  EXPECT_TRUE(mesh_region_kind(&m, MESH_REGION_WALL + 1) == MESH_KIND_SOLID);
  EXPECT_TRUE(mesh_region_kind(&m, MESH_REGION_FLUID) == MESH_KIND_FLUID);
  EXPECT_TRUE(mesh_region_kind(&m, 77) == -1);
  EXPECT_TRUE(s.niface == 2 * 16 * 10);
  double R = p.radius, L = p.length, r1 = R + 0.06, r2 = r1 + 0.04;
  /* inscribed 16-gon: area (N/2) r^2 sin(2 pi / N), exact for the structured rings */
  double poly = 8 * sin(2 * M_PI / 16);
  double v0 = s.volume_region[region_index(&m, MESH_REGION_WALL)];
  double v1 = s.volume_region[region_index(&m, MESH_REGION_WALL + 1)];
  EXPECT_TRUE(fabs(v0 - poly * (r1 * r1 - R * R) * L) < 1e-12 * v0 * 100);
  EXPECT_TRUE(fabs(v1 - poly * (r2 * r2 - r1 * r1) * L) < 1e-12 * v1 * 100);
  double worst = 0;
  for (int64_t i = 0; i < m.nface; i++)
    if (m.face_tag[i] == MESH_FACE_OUTER)
      for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(radius_xy(m.xyz + 3 * m.face[3 * i + k]) - r2));
  EXPECT_TRUE(worst < 1e-12);
  check_interface(&m, R, L);
  mesh_free(&m);
}

/* mesh_check must reject corrupted meshes, naming the element. */
static void expect_check_fails_code(mesh *m, int code, const char *want1, const char *want2) {
  int st = mesh_check(m);
  EXPECT_TRUE(st == code);
  if (!strstr(util_error_message(), want1) || !strstr(util_error_message(), want2)) {
    fprintf(stderr, "FAIL: message lacks '%s'/'%s': %s\n", want1, want2, util_error_message());
    fails++;
  }
  util_error_clear();
}
static void expect_check_fails(mesh *m, const char *want1, const char *want2) {
  expect_check_fails_code(m, UTIL_ERR_MESH, want1, want2);
}

static void test_check_catches(void) {
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.n_axial = 4;
  mesh m;
  EXPECT_OK(mesh_tube_create(&p, &m));
  int64_t t = 7, tmp = m.tet[4 * t + 2];
  m.tet[4 * t + 2] = m.tet[4 * t + 3], m.tet[4 * t + 3] = tmp;
  expect_check_fails(&m, "tet 7 ", "negative volume");
  m.tet[4 * t + 3] = m.tet[4 * t + 2], m.tet[4 * t + 2] = tmp;
  EXPECT_OK(mesh_check(&m));
  tmp = m.face[3 * 3 + 1];
  m.face[3 * 3 + 1] = m.face[3 * 3 + 2], m.face[3 * 3 + 2] = tmp;
  expect_check_fails(&m, "face 3 ", "points into tet");
  EXPECT_OK(mesh_orient_faces(&m, NULL));
  EXPECT_OK(mesh_check(&m));
  m.nface--;
  /* an untagged boundary triangle is an input error (exit 2) naming where it is and the likely cause */
  expect_check_fails_code(&m, UTIL_ERR_INPUT, "belongs to no face group", "physical group");
  m.nface++;
  tmp = m.tet[4 * 5];
  m.tet[4 * 5] = m.nv;
  expect_check_fails(&m, "tet 5:", "out of range");
  m.tet[4 * 5] = tmp;
  int64_t ni = m.niface;
  m.niface = ni - 1;
  expect_check_fails(&m, "interface", "mesh_derive_interface");
  m.niface = ni;
  EXPECT_OK(mesh_check(&m));
  mesh_free(&m);
}

/* Invalid parameters and region table conflicts are input errors naming the key. */
static void test_tube_params(void) {
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.n_circ = 6;
  mesh m;
  EXPECT_TRUE(mesh_tube_create(&p, &m) == UTIL_ERR_INPUT && strstr(util_error_message(), "n_circ = 6"));
  EXPECT_TRUE(m.ntet == 0 && m.xyz == NULL);
  mesh_tube_params_default(&p);
  p.thickness[0] = -1;
  EXPECT_TRUE(mesh_tube_create(&p, &m) == UTIL_ERR_INPUT && strstr(util_error_message(), "thickness[0]"));
  util_error_clear();
  mesh r = {0};
  EXPECT_OK(mesh_add_region(&r, MESH_REGION_FLUID, MESH_KIND_FLUID, "fluid"));
  EXPECT_OK(mesh_add_region(&r, MESH_REGION_FLUID, MESH_KIND_FLUID, "fluid"));
  EXPECT_TRUE(r.nregion == 1);
  EXPECT_TRUE(mesh_add_region(&r, MESH_REGION_FLUID, MESH_KIND_SOLID, "wall0") == UTIL_ERR_INPUT);
  util_error_clear();
  mesh_free(&r); /* the region table is allocated */
}

static void test_tube_timing(void) {
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.refinement = 4;
  mesh m;
  double t0 = util_wtime();
  EXPECT_OK(mesh_tube_create(&p, &m));
  double t1 = util_wtime();
  EXPECT_OK(mesh_check(&m));
  double t2 = util_wtime();
  printf("refinement 4: %lld tets, create %.3f s, check %.3f s\n", (long long)m.ntet, t1 - t0, t2 - t1);
  EXPECT_TRUE(m.ntet == 6 * 80 * (16 * 16 + 64 * 20));
  /* no timed assertion (timings belong to bench/, docs/verification.md): under AddressSanitizer on a loaded
   * 2-core machine the generation took 7.7 s; the size assertion above still catches a wrong mesh */
  mesh_free(&m);
}

/* ---- gmsh -------------------------------------------------------------------------------------- */
static int run_gmsh(const char *extra, const char *out) {
  char cmd[2048];
  snprintf(cmd, sizeof cmd, "gmsh -3 -format msh41 %s '%s/tests/mesh/cylinder.geo' -o %s > %s.log 2>&1", extra,
           src_dir(), out, out);
  int rc = system(cmd);
  if (rc != 0) fprintf(stderr, "FAIL: '%s' returned %d (gmsh is a required dependency)\n", cmd, rc);
  return rc;
}

static void test_gmsh(void) {
  const double R = 0.5, H = 0.1, L = 1.0; /* as in cylinder.geo */
  EXPECT_TRUE(run_gmsh("", "cylinder_p1.msh") == 0);
  mesh m;
  int st = mesh_read_msh("cylinder_p1.msh", &m);
  EXPECT_OK(st);
  if (st) return;
  EXPECT_OK(mesh_check(&m));
  mesh_stats s;
  EXPECT_OK(mesh_compute_stats(&m, &s));
  mesh_print_stats(&m, &s);
  double vf = s.volume_region[region_index(&m, MESH_REGION_FLUID)];
  double vw = s.volume_region[region_index(&m, MESH_REGION_WALL)];
  double ef = fabs(vf / (M_PI * R * R * L) - 1), ew = fabs(vw / (M_PI * ((R + H) * (R + H) - R * R) * L) - 1);
  double ei = fabs(s.area_tag[MESH_FACE_INTERFACE] / (2 * M_PI * R * L) - 1);
  double ein = fabs(s.area_tag[MESH_FACE_INLET] / (M_PI * R * R) - 1);
  double eo = fabs(s.area_tag[MESH_FACE_OUTER] / (2 * M_PI * (R + H) * L) - 1);
  double ewi = fabs(s.area_tag[MESH_FACE_WALL_INLET] / (M_PI * ((R + H) * (R + H) - R * R)) - 1);
  printf("gmsh P1: %lld tets, relative errors fluid %.2e wall %.2e interface %.2e inlet %.2e outer %.2e "
         "wall_inlet %.2e\n", (long long)s.ntet, ef, ew, ei, ein, eo, ewi);
  /* chord error of edges h = 0.1 on radius 0.5: area deficit ~ (2 pi / n)^2 / 6 ~ 0.7% */
  EXPECT_TRUE(ef < 0.02 && ew < 0.03 && ei < 0.02 && ein < 0.02 && eo < 0.02 && ewi < 0.03);
  EXPECT_TRUE(s.niface > 0 && s.nring > 0);
  EXPECT_TRUE(m.nregion == 2 && !strcmp(mesh_region_name(&m, MESH_REGION_WALL), "wall0"));
  for (int t = MESH_FACE_INLET; t <= MESH_FACE_OUTER; t++) EXPECT_TRUE(s.nface_tag[t] > 0);
  double worst = 0;
  for (int64_t i = 0; i < 3 * m.niface; i++) worst = fmax(worst, fabs(radius_xy(m.xyz + 3 * m.iface[i]) - R));
  printf("gmsh P1: interface vertices within %.2e of radius R\n", worst);
  EXPECT_TRUE(worst < 1e-6);
  check_face_orientation(&m);
  /* P2 file (type 11, type 9): same vertices and tets, mid-edge nodes dropped */
  EXPECT_TRUE(run_gmsh("-order 2", "cylinder_p2.msh") == 0);
  mesh m2;
  EXPECT_OK(mesh_read_msh("cylinder_p2.msh", &m2));
  EXPECT_TRUE(m2.ntet == m.ntet && m2.nv == m.nv && m2.nface == m.nface && m2.niface == m.niface);
  mesh_free(&m2);
  mesh_free(&m);
}

/* ---- bad inputs ------------------------------------------------------------------------------- */
static void test_small_ok(void) {
  char path[1024];
  snprintf(path, sizeof path, "%s/tests/mesh/small_ok.msh", src_dir());
  mesh m;
  int st = mesh_read_msh(path, &m);
  EXPECT_OK(st);
  if (st) return;
  EXPECT_TRUE(m.nv == 5 && m.ntet == 2 && m.nface == 6 && m.niface == 1); /* unused node 99 dropped */
  EXPECT_OK(mesh_check(&m));
  mesh_stats s;
  EXPECT_OK(mesh_compute_stats(&m, &s));
  EXPECT_TRUE(fabs(s.volume_region[region_index(&m, MESH_REGION_FLUID)] - 1.0 / 6) < 1e-15);
  EXPECT_TRUE(fabs(s.volume_region[region_index(&m, MESH_REGION_WALL)] - 2.0 / 6) < 1e-15);
  EXPECT_TRUE(s.nface_tag[MESH_FACE_INLET] == 2 && s.nface_tag[MESH_FACE_OUTER] == 1);
  /* interface BCD, normal from the fluid tet (vertex A = origin) towards E = (1,1,1) */
  double n[3], c[3];
  tri_normal(&m, m.iface, n, c);
  EXPECT_TRUE(n[0] > 0 && n[1] > 0 && n[2] > 0);
  EXPECT_TRUE(s.nring == 3);
  /* inlet face ABC was written inward (10 20 30 = +z): must be re-oriented to -z */
  int found = 0;
  for (int64_t i = 0; i < m.nface; i++) {
    tri_normal(&m, m.face + 3 * i, n, c);
    if (m.face_tag[i] == MESH_FACE_INLET && c[2] == 0.0) found += n[2] < 0;
  }
  EXPECT_TRUE(found == 1);
  mesh_free(&m);
}

static void expect_read_fails(const char *file, int code, const char *want1, const char *want2) {
  char path[1024];
  snprintf(path, sizeof path, "%s/tests/mesh/%s", src_dir(), file);
  mesh m;
  int st = mesh_read_msh(path, &m);
  const char *msg = util_error_message();
  int ok = st == code && strstr(msg, want1) && strstr(msg, want2) && m.ntet == 0 && m.xyz == NULL;
  printf("%-26s -> %s: %.*s\n", file, util_error_name(st), (int)strcspn(msg, "\n"), msg);
  if (!ok) {
    fprintf(stderr, "FAIL %s: code %d (want %d), message must contain '%s' and '%s':\n%s\n", file, st, code, want1,
            want2, msg);
    fails++;
  }
  util_error_clear();
}

/* small_ok.msh with the first `old` replaced by `new`, written to `out` (in the working directory). */
static void write_variant(const char *out, const char *old, const char *new) {
  char path[1024], buf[8192];
  snprintf(path, sizeof path, "%s/tests/mesh/small_ok.msh", src_dir());
  FILE *f = fopen(path, "r");
  size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
  if (f) fclose(f);
  buf[n] = 0;
  char *at = strstr(buf, old);
  FILE *o = fopen(out, "w");
  if (!at || !o) {
    fprintf(stderr, "FAIL: cannot make %s ('%s' not in small_ok.msh?)\n", out, old);
    exit(1);
  }
  fprintf(o, "%.*s%s%s", (int)(at - buf), buf, new, at + strlen(old));
  fclose(o);
}

static void expect_variant_fails(const char *old, const char *new, int code, const char *want1, const char *want2) {
  write_variant("variant.msh", old, new);
  mesh m;
  int st = mesh_read_msh("variant.msh", &m);
  const char *msg = util_error_message();
  int ok = st == code && strstr(msg, want1) && strstr(msg, want2) && m.ntet == 0 && m.xyz == NULL;
  printf("variant '%s' -> '%s': %s: %.*s\n", old, new, util_error_name(st), (int)strcspn(msg, "\n"), msg);
  if (!ok) {
    fprintf(stderr, "FAIL variant: code %d (want %d), message must contain '%s' and '%s':\n%s\n", st, code, want1,
            want2, msg);
    fails++;
  }
  util_error_clear();
  remove("variant.msh");
}

static int fake_memory_refusal(void *user, int64_t nnode, int64_t nelem) {
  int64_t *seen = user;
  seen[0] = nnode, seen[1] = nelem;
  return UTIL_ERROR(UTIL_ERR_INPUT, "fake memory check refuses %lld nodes", (long long)nnode);
}

/* Header counts against the data present (docs/running.md "Input limits"), and the memory-check hook. */
static void test_header_counts(void) {
  expect_variant_fails("8 9 1 9\n", "8 10 1 9\n", UTIL_ERR_INPUT, "variant.msh:61:",
                       "$Elements announces 10 elements (line 43) but its 8 blocks hold 9");
  expect_variant_fails("8 9 1 9\n", "8 8 1 9\n", UTIL_ERR_INPUT, "variant.msh:", "more elements than the 8 announced");
  expect_variant_fails("2 6 10 99\n", "2 4000000000 10 99\n", UTIL_ERR_INPUT, "variant.msh:26:",
                       "number of nodes = 4000000000; allowed: at most 2^31");
  expect_variant_fails("2 6 10 99\n", "2 600 10 99\n", UTIL_ERR_INPUT, "variant.msh:26:",
                       "number of nodes = 600, but the rest of the file");
  expect_variant_fails("2 6 10 99\n", "2 7 10 99\n", UTIL_ERR_INPUT, "variant.msh:", "$Nodes announces 7 nodes");
  expect_variant_fails("8 9 1 9\n", "9 9 1 9\n", UTIL_ERR_INPUT, "variant.msh:61:", "found '$EndElements'");
  expect_variant_fails("1 0 5 2\n", "1 0 500 2\n", UTIL_ERR_INPUT, "variant.msh:15:", "number of entities = 500");
  mesh m;
  EXPECT_TRUE(mesh_read_msh(".", &m) == UTIL_ERR_INPUT && strstr(util_error_message(), "mesh file '.' is a directory"));
  write_variant("variant.msh", "$MeshFormat", "$MeshFormat");
  int64_t seen[2] = {0, 0};
  EXPECT_TRUE(mesh_read_msh_checked("variant.msh", fake_memory_refusal, seen, &m) == UTIL_ERR_INPUT);
  EXPECT_TRUE(seen[0] == 6 && seen[1] == 9 && m.ntet == 0);
  EXPECT_TRUE(strstr(util_error_message(), "variant.msh: line 43: $Nodes and $Elements header counts: fake memory check "
                                           "refuses 6 nodes") != NULL);
  remove("variant.msh");
  util_error_clear();
}

static void test_bad_inputs(void) {
  test_small_ok();
  expect_read_fails("does_not_exist.msh", UTIL_ERR_INPUT, "does_not_exist.msh", "cannot open");
  test_header_counts();
  expect_read_fails("bad_binary.msh", UTIL_ERR_INPUT, "bad_binary.msh:2:", "binary");
  expect_read_fails("bad_version.msh", UTIL_ERR_INPUT, "bad_version.msh:2:", "version 2.2");
  expect_read_fails("bad_truncated_nodes.msh", UTIL_ERR_INPUT, "bad_truncated_nodes.msh:30:",
                    "number of nodes in block = 5, but the rest of the file (34 bytes) holds at most 4");
  expect_read_fails("bad_unknown_name.msh", UTIL_ERR_INPUT, "element 5:", "'lumen_end'");
  expect_read_fails("bad_inverted.msh", UTIL_ERR_INPUT, "bad_inverted.msh:58:", "element 8: negative volume");
  expect_read_fails("bad_nonnumeric.msh", UTIL_ERR_INPUT, "bad_nonnumeric.msh:38:", "'x1'");
  expect_read_fails("bad_no_physical.msh", UTIL_ERR_INPUT, "element 9:", "no physical group");
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  const char *what = argc > 1 ? argv[1] : "all";
  int all = !strcmp(what, "all");
  if (all || !strcmp(what, "tube")) {
    test_tube_convergence();
    test_tube_layers();
    test_check_catches();
    test_tube_params();
    test_tube_timing();
  }
  if (all || !strcmp(what, "gmsh")) test_gmsh();
  if (all || !strcmp(what, "bad")) test_bad_inputs();
  printf("%s: %d failure(s)\n", fails ? "FAILED" : "passed", fails);
  util_finalize();
  return fails ? 1 : 0;
}
