/* registry tests (argv[1] selects the group; docs/registry.md):
 *   mesh:     tests/registry/tube3.msh (Gmsh: lumen, intima, media, adventitia; inlet, outlet_a,
 *             outlet_b, wall_inlet, wall_outlet, outer_wall): region and boundary tables (names,
 *             tags, kinds, counts), volumes and areas against the geometry, the split of the outlet,
 *             ring vertices;
 *   build:    the registry of that mesh from a data file with [region ...] / [boundary ...]
 *             sections: materials, conditions and pressures looked up per tag, -s overrides;
 *   errors:   every validation rule of fsi_registry_build gives UTIL_ERR_INPUT and its message;
 *   defaults: data/tube.ini without named sections reproduces the legacy materials and conditions
 *             (fsi_case_wall_material, fsi_case_inlet_pressure, [outlet], clamped ends, Robin);
 *   waveform: fsi_waveform constant, pulse, sine2, csv, periodic csv and its input errors. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/config.h"
#include "mesh/mesh.h"
#include "registry.h"
#include "util/util.h"
#include "waveform.h"
#include "lamina_test.h"
#include "test_must.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Geometry of tests/registry/tube3.geo. */
static const double R = 0.3, TH1 = 0.03, TH2 = 0.05, TH3 = 0.04, L = 0.6;

static const char *src_dir(void) { return lamina_test_src_dir("../.."); }

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) {
    perror(path);
    exit(1);
  }
  fputs(text, f);
  fclose(f);
}

static int has(const char *needle) {
  if (strstr(util_error_message(), needle)) return 1;
  fprintf(stderr, "  message lacks \"%s\":\n  %s\n", needle, util_error_message());
  return 0;
}

static int read_tube3(mesh *m) {
  char path[4096];
  snprintf(path, sizeof path, "%s/tests/registry/tube3.msh", src_dir());
  int st = mesh_read_msh(path, m);
  if (st) fprintf(stderr, "FAIL: cannot read %s: %s\n", path, util_error_message()), fails++;
  return st;
}

static const mesh_region *region_named(const mesh *m, const char *name) {
  int i = mesh_region_find(m->region, m->nregion, name);
  return i < 0 ? NULL : &m->region[i];
}

static const mesh_boundary *boundary_named(const mesh *m, const char *name) {
  int i = mesh_boundary_find(m->boundary, m->nboundary, name);
  return i < 0 ? NULL : &m->boundary[i];
}

static double rel(double a, double b) { return fabs(a / b - 1); }

/* ---- mesh ---------------------------------------------------------------------------------------- */

static void check_region(const mesh *m, const char *name, int kind, double volume, double *worst) {
  const mesh_region *r = region_named(m, name);
  EXPECT_TRUE(r != NULL);
  if (!r) return;
  EXPECT_TRUE(r->kind == kind);
  EXPECT_TRUE(!strcmp(name, "fluid") ? r->tag == MESH_REGION_FLUID : r->tag >= MESH_REGION_NAMED);
  double v = mesh_region_volume(m, r->tag);
  printf("  region   %-11s tag %2d kind %d volume %.6f exact %.6f (relative error %.2e)\n", name, r->tag, r->kind, v,
         volume, rel(v, volume));
  *worst = fmax(*worst, rel(v, volume));
}

static void check_boundary(const mesh *m, const char *name, int kind, double area, double *worst) {
  const mesh_boundary *b = boundary_named(m, name);
  EXPECT_TRUE(b != NULL);
  if (!b) return;
  int legacy = mesh_face_legacy_tag(name);
  EXPECT_TRUE(legacy > 0 ? b->tag == legacy : b->tag >= MESH_FACE_NAMED);
  EXPECT_TRUE(b->kind == kind && b->nface > 0);
  int64_t n = 0;
  for (int64_t i = 0; i < m->nface; i++) n += m->face_tag[i] == b->tag;
  EXPECT_TRUE(n == b->nface);
  double a = mesh_boundary_area(m, b->tag);
  printf("  boundary %-11s tag %2d kind %d %5lld triangles area %.6f exact %.6f (relative error %.2e)\n", name, b->tag,
         b->kind, (long long)b->nface, a, area, rel(a, area));
  *worst = fmax(*worst, rel(a, area));
}

/* outlet_a triangles have x >= 0, outlet_b x <= 0 (the outlet disc split at x = 0), all at z = L. */
static void check_outlet_split(const mesh *m) {
  int ta = boundary_named(m, "outlet_a")->tag, tb = boundary_named(m, "outlet_b")->tag, bad = 0;
  for (int64_t i = 0; i < m->nface; i++) {
    if (m->face_tag[i] != ta && m->face_tag[i] != tb) continue;
    for (int k = 0; k < 3; k++) {
      const double *x = m->xyz + 3 * m->face[3 * i + k];
      bad += fabs(x[2] - L) > 1e-12 || (m->face_tag[i] == ta ? x[0] < -1e-12 : x[0] > 1e-12);
    }
  }
  EXPECT_TRUE(bad == 0);
}

/* Ring vertices: on Gamma (radius R) at z = 0 or z = L, and both halves of the outlet have some. */
static void check_ring(const mesh *m) {
  int64_t n = 0, bad = 0, pos = 0, neg = 0;
  for (int64_t v = 0; v < m->nv; v++) {
    if (!m->ring[v]) continue;
    const double *x = m->xyz + 3 * v;
    n++;
    bad += fabs(hypot(x[0], x[1]) - R) > 1e-6 || (fabs(x[2]) > 1e-12 && fabs(x[2] - L) > 1e-12);
    if (fabs(x[2] - L) < 1e-12) pos += x[0] > 1e-9, neg += x[0] < -1e-9;
  }
  printf("  ring: %lld vertices (outlet x > 0: %lld, x < 0: %lld)\n", (long long)n, (long long)pos, (long long)neg);
  EXPECT_TRUE(n > 0 && bad == 0 && pos > 0 && neg > 0);
}

static void test_mesh(void) {
  mesh m;
  if (read_tube3(&m)) return;
  EXPECT_OK(mesh_check(&m));
  EXPECT_TRUE(m.nregion == 4 && m.nboundary == 6);
  double R1 = R + TH1, R2 = R1 + TH2, R3 = R2 + TH3, wv = 0, wa = 0;
  check_region(&m, "fluid", MESH_KIND_FLUID, M_PI * R * R * L, &wv);
  check_region(&m, "intima", MESH_KIND_SOLID, M_PI * (R1 * R1 - R * R) * L, &wv);
  check_region(&m, "media", MESH_KIND_SOLID, M_PI * (R2 * R2 - R1 * R1) * L, &wv);
  check_region(&m, "adventitia", MESH_KIND_SOLID, M_PI * (R3 * R3 - R2 * R2) * L, &wv);
  check_boundary(&m, "inlet", MESH_KIND_FLUID, M_PI * R * R, &wa);
  check_boundary(&m, "outlet_a", MESH_KIND_FLUID, M_PI * R * R / 2, &wa);
  check_boundary(&m, "outlet_b", MESH_KIND_FLUID, M_PI * R * R / 2, &wa);
  check_boundary(&m, "wall_inlet", MESH_KIND_SOLID, M_PI * (R3 * R3 - R * R), &wa);
  check_boundary(&m, "wall_outlet", MESH_KIND_SOLID, M_PI * (R3 * R3 - R * R), &wa);
  check_boundary(&m, "outer_wall", MESH_KIND_SOLID, 2 * M_PI * R3 * L, &wa);
  /* chord error of edges h <= 0.1 on circles of radius >= 0.3: deficit (2 pi / n)^2 / 6 <= 2% */
  EXPECT_TRUE(wv < 0.03 && wa < 0.03);
  EXPECT_TRUE(boundary_named(&m, "outlet_a")->tag != boundary_named(&m, "outlet_b")->tag);
  int64_t total = 0;
  for (int i = 0; i < m.nboundary; i++) total += m.boundary[i].nface;
  EXPECT_TRUE(total == m.nface);
  check_outlet_split(&m);
  check_ring(&m);
  EXPECT_TRUE(!strcmp(mesh_boundary_name(&m, boundary_named(&m, "outlet_b")->tag), "outlet_b"));
  EXPECT_TRUE(mesh_boundary_kind(&m, MESH_FACE_WALL_INLET) == MESH_KIND_SOLID && mesh_boundary_kind(&m, 999) == -2);
  mesh_stats s;
  EXPECT_OK(mesh_compute_stats(&m, &s));
  mesh_print_stats(&m, &s);
  mesh_free(&m);
}

/* ---- build ---------------------------------------------------------------------------------------- */

/* Data file for tube3.msh; `extra` is appended (more sections). */
static void write_case(const char *path, const char *body) {
  char text[8192];
  snprintf(text, sizeof text,
           "[mesh]\ntype = gmsh\nfile = %s/tests/registry/tube3.msh\n"
           "[wall]\nrobin_stiffness = 2e4\n"
           "[inlet]\ntype = pulse\namplitude = 1.33e4\nduration = 0.003\n"
           "%s",
           src_dir(), body);
  write_file(path, text);
}

static const char CASE_SECTIONS[] =
    "[region intima]\nyoung = 2e6\npoisson = 0.45\ndensity = 1.1\n"
    "[region media]\nyoung = 4e6\n"
    "[region adventitia]\nyoung = 1e6\ndensity = 1.0\n"
    "[boundary outlet_b]\npressure = 100\n"
    "[boundary outlet_a]\ncondition = total_pressure\nwaveform = sine2\namplitude = 200\nduration = 0.01\n"
    "[boundary inlet]\namplitude = 2e4\n";

static int load_and_build(const char *path, const mesh *m, config *c, fsi_registry *r) {
  int st = config_load(path, c);
  if (!st) st = config_validate(c);
  if (!st) st = fsi_registry_build(c, m->region, m->nregion, m->boundary, m->nboundary, r);
  return st;
}

static const fsi_registry_boundary_info *bnd_of(const fsi_registry *r, const mesh *m, const char *name) {
  return fsi_registry_boundary(r, boundary_named(m, name)->tag);
}

static void check_materials(const fsi_registry *r, const mesh *m) {
  const fsi_registry_region_info *e = fsi_registry_region(r, region_named(m, "intima")->tag);
  EXPECT_TRUE(e && e->has_material && e->material.E == 2e6 && e->material.nu == 0.45 && e->material.rho == 1.1);
  e = fsi_registry_region(r, region_named(m, "media")->tag);
  EXPECT_TRUE(e && e->material.E == 4e6 && e->material.nu == 0.3 && e->material.rho == 1.2); /* table defaults */
  EXPECT_TRUE(e && e->material.mu == 4e6 / 2.6 && e->from == FSI_REGISTRY_FROM_SECTION);
  e = fsi_registry_region(r, region_named(m, "adventitia")->tag);
  EXPECT_TRUE(e && e->material.E == 1e6 && e->material.rho == 1.0 && !strcmp(e->name, "adventitia"));
  e = fsi_registry_region(r, MESH_REGION_FLUID);
  EXPECT_TRUE(e && !e->has_material && e->kind == MESH_KIND_FLUID);
  wall_material w;
  EXPECT_TRUE(fsi_registry_wall_material(r, MESH_REGION_FLUID, &w) == UTIL_ERR_INPUT && has("fluid region"));
  EXPECT_TRUE(fsi_registry_wall_material(r, 999, &w) == UTIL_ERR_INPUT && has("region tag 999"));
  EXPECT_OK(fsi_registry_wall_material(r, region_named(m, "media")->tag, &w));
  EXPECT_TRUE(w.E == 4e6);
  EXPECT_TRUE(fsi_registry_region(r, 999) == NULL && fsi_registry_region(r, -1) == NULL);
}

static void check_conditions(const fsi_registry *r, const mesh *m) {
  const fsi_registry_boundary_info *b = bnd_of(r, m, "outlet_b");
  EXPECT_TRUE(b && b->condition == CONFIG_COND_NORMAL_STRESS && b->kind == MESH_KIND_FLUID);
  EXPECT_TRUE(b && fsi_registry_pressure(b, 0.0) == 100 && fsi_registry_pressure(b, 7.5) == 100);
  b = bnd_of(r, m, "outlet_a");
  EXPECT_TRUE(b && b->condition == CONFIG_COND_TOTAL_PRESSURE && fabs(fsi_registry_pressure(b, 0.005) - 200) < 1e-12);
  EXPECT_TRUE(b && fabs(fsi_registry_pressure(b, 0.0025) - 100) < 1e-9 && fsi_registry_pressure(b, 0.02) == 0);
  b = bnd_of(r, m, "inlet"); /* [boundary inlet] amplitude over the [inlet] pulse */
  EXPECT_TRUE(b && b->condition == CONFIG_COND_NORMAL_STRESS && b->pressure.type == CONFIG_WAVE_PULSE);
  EXPECT_TRUE(b && fsi_registry_pressure(b, 0.001) == 2e4 && fsi_registry_pressure(b, 0.003) == 0);
  EXPECT_TRUE(b && b->from == (FSI_REGISTRY_FROM_SECTION | FSI_REGISTRY_FROM_DEFAULT));
  b = bnd_of(r, m, "wall_inlet");
  EXPECT_TRUE(b && b->condition == CONFIG_COND_CLAMPED && b->kind == MESH_KIND_SOLID &&
              fsi_registry_pressure(b, 0) == 0);
  EXPECT_TRUE(bnd_of(r, m, "wall_outlet")->condition == CONFIG_COND_CLAMPED);
  b = bnd_of(r, m, "outer_wall"); /* default: robin from [wall] robin_stiffness */
  EXPECT_TRUE(b && b->condition == CONFIG_COND_ROBIN && b->robin_stiffness == 2e4 && b->robin_damping == 0);
  EXPECT_TRUE(fsi_registry_boundary(r, MESH_FACE_INTERFACE) == NULL && fsi_registry_boundary(r, 0) == NULL);
}

/* Every tet and face of the mesh resolves to an entry of its own name and kind. */
static void check_every_tag(const fsi_registry *r, const mesh *m) {
  int bad = 0;
  for (int64_t t = 0; t < m->ntet; t++) {
    const fsi_registry_region_info *e = fsi_registry_region(r, m->tet_region[t]);
    bad += !e || e->kind != mesh_region_kind(m, m->tet_region[t]);
  }
  for (int64_t i = 0; i < m->nface; i++) {
    const fsi_registry_boundary_info *b = fsi_registry_boundary(r, m->face_tag[i]);
    bad += !b || strcmp(b->name, mesh_boundary_name(m, m->face_tag[i]));
  }
  EXPECT_TRUE(bad == 0);
  EXPECT_TRUE(fsi_registry_nregion(r) == 4 && fsi_registry_nboundary(r) == 6);
}

static void test_build(void) {
  mesh m;
  if (read_tube3(&m)) return;
  write_case("registry_case.ini", CASE_SECTIONS);
  config c;
  fsi_registry r;
  int st = load_and_build("registry_case.ini", &m, &c, &r);
  EXPECT_OK(st);
  if (!st) {
    fsi_registry_log(&r);
    check_materials(&r, &m);
    check_conditions(&r, &m);
    check_every_tag(&r, &m);
    fsi_registry_free(&r);
  }
  /* -s overrides of a named section take part like the file's keys */
  EXPECT_OK(config_set(&c, "boundary.outlet_b.pressure=250"));
  EXPECT_OK(config_set(&c, "region.media.poisson=0.4"));
  EXPECT_OK(fsi_registry_build(&c, m.region, m.nregion, m.boundary, m.nboundary, &r));
  EXPECT_TRUE(fsi_registry_pressure(bnd_of(&r, &m, "outlet_b"), 1.0) == 250);
  EXPECT_TRUE(fsi_registry_region(&r, region_named(&m, "media")->tag)->material.nu == 0.4);
  fsi_registry_free(&r);
  fsi_registry_free(&r); /* idempotent */
  mesh_free(&m);
}

/* ---- errors --------------------------------------------------------------------------------------- */

/* The sections a bad case starts from (lines 10..18 of the file), minus what the case needs absent. */
enum { BASE_ALL, BASE_NO_MEDIA, BASE_NO_OUTLETS };
typedef struct {
  const char *what;
  int base;
  const char *sections; /* appended from line 19 (BASE_ALL) */
  const char *needles[5];
} bad_registry;

static const bad_registry BAD[] = {
    {"region the mesh lacks", BASE_ALL, "[region plaque]\nyoung = 1e6\n",
     {"[region plaque] (registry_bad.ini:19): the mesh has no region 'plaque'",
      "its regions are: fluid, intima, media, adventitia"}},
    {"boundary the mesh lacks", BASE_ALL, "[boundary outlet2]\npressure = 1\n",
     {"[boundary outlet2] (registry_bad.ini:", "the mesh has no boundary group 'outlet2'",
      "its groups are: ", "outlet_a", "outer_wall"}},
    {"solid region without material", BASE_NO_MEDIA, "[region media]\n",
     {"[region media] (registry_bad.ini:", "no default material, so young is required"}},
    {"face group without condition", BASE_NO_OUTLETS, "",
     {"face group 'outlet_", "fluid faces) has no boundary condition", "give [boundary outlet_"}},
    {"fluid condition on a solid group", BASE_ALL, "[boundary wall_inlet]\ncondition = normal_stress\n",
     {"[boundary wall_inlet] (registry_bad.ini:", "condition = normal_stress is a fluid-face condition",
      "'wall_inlet' is a group of solid faces", "allowed on solid faces: clamped, free, robin"}},
    {"solid condition on a fluid group", BASE_ALL, "[boundary outlet_b]\ncondition = clamped\n",
     {"[boundary outlet_b] (registry_bad.ini:", "condition = clamped is a solid-face condition",
      "'outlet_b' is a group of fluid faces", "allowed on fluid faces: normal_stress, total_pressure"}},
    {"csv file missing", BASE_ALL, "[boundary outlet_b]\nwaveform = csv\nfile = no_such_wave.csv\n",
     {"face group 'outlet_b'", "[boundary outlet_b] file = /", "no_such_wave.csv (registry_bad.ini:",
      "cannot open the waveform file"}},
    {"csv without file", BASE_ALL, "[boundary outlet_b]\nwaveform = csv\n", {"'outlet_b': waveform = csv but no file"}},
    {"robin key on a fluid group", BASE_ALL, "[boundary outlet_b]\nrobin_stiffness = 5\n",
     {"[boundary outlet_b] (registry_bad.ini:", "robin_stiffness does not apply to condition = normal_stress",
      "allowed: robin_stiffness only with condition = robin"}},
    {"waveform key mismatch", BASE_ALL, "[boundary outlet_b]\namplitude = 5\n",
     {"amplitude does not apply to condition = normal_stress, waveform = constant", "waveform = pulse or sine2"}},
    {"pressure key on a solid group", BASE_ALL, "[boundary outer_wall]\npressure = 5\n",
     {"[boundary outer_wall]", "pressure does not apply to condition = robin"}},
    {"backflow on a solid group", BASE_ALL, "[boundary wall_inlet]\nbackflow = 1\n",
     {"[boundary wall_inlet] (registry_bad.ini:", "backflow does not apply to condition = clamped",
      "allowed: backflow only with condition normal_stress, total_pressure, resistance, rcr or coronary"}},
    /* 0D outlets (fsi/zerod.h) */
    {"rcr without its capacitance", BASE_ALL, "[boundary outlet_b]\ncondition = rcr\nrd = 1000\n",
     {"[boundary outlet_b] (registry_bad.ini:", "condition = rcr needs c", "allowed: c > 0", "required: c, rd"}},
    {"resistance of zero", BASE_ALL, "[boundary outlet_b]\ncondition = resistance\nr = 0\n",
     {"[boundary outlet_b] (registry_bad.ini:", "r = 0; allowed: a finite value > 0 for condition = resistance"}},
    {"coronary key on an rcr", BASE_ALL, "[boundary outlet_b]\ncondition = rcr\nc = 1e-4\nrd = 1e3\ncim = 1e-4\n",
     {"cim does not apply to condition = rcr", "allowed: cim only with condition = coronary"}},
    {"pressure on a resistance", BASE_ALL, "[boundary outlet_b]\ncondition = resistance\nr = 100\npressure = 5\n",
     {"pressure does not apply to condition = resistance"}},
    {"0D condition on a solid group", BASE_ALL, "[boundary outer_wall]\ncondition = rcr\n",
     {"condition = rcr is a fluid-face condition", "allowed on solid faces: clamped, free, robin"}},
    {"coronary without Cim", BASE_ALL,
     "[boundary outlet_b]\ncondition = coronary\nram = 1\nrv = 1\nca = 1e-5\n",
     {"condition = coronary needs cim", "required: ram, rv, ca, cim"}},
    {"flow_rate with backflow", BASE_ALL, "[boundary outlet_b]\ncondition = flow_rate\nbackflow = 1\n",
     {"[boundary outlet_b] (registry_bad.ini:", "backflow does not apply to condition = flow_rate",
      "allowed: backflow only with condition normal_stress, total_pressure, resistance, rcr or coronary"}},
    {"profile without flow_rate", BASE_ALL, "[boundary outlet_b]\nprofile = poisson\n",
     {"profile does not apply to condition = normal_stress", "allowed: profile only with condition = flow_rate"}},
    {"flow_rate on a solid group", BASE_ALL, "[boundary outer_wall]\ncondition = flow_rate\n",
     {"condition = flow_rate is a fluid-face condition", "allowed on solid faces: clamped, free, robin"}},
    {"material of a fluid region", BASE_ALL, "[region fluid]\nyoung = 1e6\n",
     {"[region fluid] (registry_bad.ini:", "'fluid' is a fluid region"}},
};

static void expect_bad(const mesh *m, const bad_registry *b) {
  static const char walls[] = "[region intima]\nyoung = 2e6\n[region adventitia]\nyoung = 1e6\n";
  static const char outlets[] = "[boundary outlet_a]\npressure = 0\n[boundary outlet_b]\n"; /* outlet_b: no keys */
  static const char media[] = "[region media]\nyoung = 4e6\n";
  char body[4096];
  snprintf(body, sizeof body, "%s%s%s%s", walls, b->base == BASE_NO_OUTLETS ? "" : outlets,
           b->base == BASE_NO_MEDIA ? "" : media, b->sections);
  write_case("registry_bad.ini", body);
  config c;
  fsi_registry r;
  util_error_clear();
  int st = load_and_build("registry_bad.ini", m, &c, &r), before = fails;
  EXPECT_TRUE(st == UTIL_ERR_INPUT);
  for (int k = 0; k < 5 && b->needles[k]; k++) EXPECT_TRUE(has(b->needles[k]));
  EXPECT_TRUE(r.nregion == 0 && r.region == NULL);
  printf("  %-34s -> %.*s\n", b->what, (int)strcspn(util_error_message(), "\n"), util_error_message());
  if (fails > before) fprintf(stderr, "  ^ case '%s' (status %d)\n", b->what, st);
  fsi_registry_free(&r);
}

/* Tables given directly (the registry takes any tables): solid groups without default condition,
 * a legacy name on the wrong kind, two sections for one region, the atheroma default. */
static void test_table_errors(void) {
  config c;
  fsi_registry r;
  const mesh_region reg[] = {{MESH_REGION_FLUID, MESH_KIND_FLUID, "fluid"}, {MESH_REGION_WALL, MESH_KIND_SOLID, "wall0"},
                             {MESH_REGION_ATHEROMA, MESH_KIND_SOLID, "atheroma"}};
  const mesh_boundary collar[] = {{8, MESH_KIND_SOLID, 4, "collar"}};
  config_defaults(&c);
  EXPECT_OK(config_set(&c, "boundary.collar.robin_stiffness=1"));
  EXPECT_TRUE(fsi_registry_build(&c, reg, 3, collar, 1, &r) == UTIL_ERR_INPUT &&
              has("[boundary collar] (-s): 'collar' is a group of solid faces without a default condition") &&
              has("condition = clamped, free or robin"));
  EXPECT_OK(config_set(&c, "boundary.collar.condition=robin"));
  EXPECT_OK(fsi_registry_build(&c, reg, 3, collar, 1, &r));
  EXPECT_TRUE(r.boundary[0].condition == CONFIG_COND_ROBIN && r.boundary[0].robin_stiffness == 1);
  const fsi_registry_region_info *a = fsi_registry_region(&r, MESH_REGION_ATHEROMA);
  EXPECT_TRUE(a && a->material.E == 5.02e6 && a->material.nu == 0.3 && a->material.rho == 1.2); /* [atheroma] */
  fsi_registry_free(&r);
  const mesh_boundary solid_inlet[] = {{MESH_FACE_INLET, MESH_KIND_SOLID, 4, "inlet"}};
  config_defaults(&c);
  EXPECT_TRUE(fsi_registry_build(&c, reg, 3, solid_inlet, 1, &r) == UTIL_ERR_INPUT &&
              has("face group 'inlet' (tag 1) is a group of solid faces but its default condition normal_stress is for "
                  "fluid faces"));
  config_defaults(&c);
  EXPECT_OK(config_set(&c, "region.wall.young=1e6"));
  EXPECT_OK(config_set(&c, "region.wall0.young=2e6"));
  EXPECT_TRUE(fsi_registry_build(&c, reg, 3, NULL, 0, &r) == UTIL_ERR_INPUT &&
              has("[region wall0] (-s): region 'wall0' already has the section [region wall]"));
  config_defaults(&c);
  EXPECT_OK(config_set(&c, "region.wall.young=1e6")); /* alias of wall0 */
  EXPECT_OK(fsi_registry_build(&c, reg, 3, NULL, 0, &r));
  EXPECT_TRUE(fsi_registry_region(&r, MESH_REGION_WALL)->material.E == 1e6);
  fsi_registry_free(&r);
  const mesh_region plaque[] = {{MESH_REGION_NAMED, MESH_KIND_SOLID, "plaque"}};
  config_defaults(&c);
  EXPECT_TRUE(fsi_registry_build(&c, plaque, 1, NULL, 0, &r) == UTIL_ERR_INPUT &&
              has("solid region 'plaque' (tag 32) has no material: give [region plaque] with young"));
  const mesh_boundary unknown_kind[] = {{9, MESH_KIND_NONE, 0, "loose"}};
  EXPECT_TRUE(fsi_registry_build(&c, plaque + 0, 0, unknown_kind, 1, &r) == UTIL_ERR_INPUT && has("not classified"));
  util_error_clear();
}

static void test_errors(void) {
  mesh m;
  if (read_tube3(&m)) return;
  for (size_t i = 0; i < sizeof BAD / sizeof BAD[0]; i++) expect_bad(&m, &BAD[i]);
  /* the missing csv file: the errno text is part of the message */
  write_case("registry_bad.ini", "[region intima]\nyoung = 2e6\n[region media]\nyoung = 2e6\n[region adventitia]\n"
             "young = 1e6\n[boundary outlet_a]\n[boundary outlet_b]\nwaveform = csv\nfile = no_such_wave.csv\n");
  config c;
  fsi_registry r;
  EXPECT_TRUE(load_and_build("registry_bad.ini", &m, &c, &r) == UTIL_ERR_INPUT && has(strerror(ENOENT)) &&
              has("no_such_wave.csv (registry_bad.ini:17): cannot open the waveform file"));
  mesh_free(&m);
  test_table_errors();
}

/* ---- defaults (data/tube.ini) -------------------------------------------------------------------- */

/* The tube of [mesh] (as fsi_case_build_mesh). */
static int tube_of(const config *c, mesh *m) {
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.radius = c->mesh.radius, p.length = c->mesh.length, p.nlayers = c->mesh.n_wall_layers;
  for (int k = 0; k < p.nlayers; k++) p.thickness[k] = c->mesh.wall_thickness[k];
  p.n_circ = c->mesh.n_circ, p.n_axial = c->mesh.n_axial, p.n_radial_lumen = c->mesh.n_radial_lumen;
  p.n_radial_layer = c->mesh.n_radial_layer, p.refinement = c->mesh.refinement;
  return mesh_tube_create(&p, m);
}

/* The legacy p_in(t) of fsi_case_inlet_pressure for pulse and sine2 (fsi/case.c). */
static double legacy_inlet(const config *c, double t) {
  if (c->inlet.type == CONFIG_INLET_PULSE) return t < c->inlet.duration * (1 - 1e-9) ? c->inlet.amplitude : 0.0;
  if (t <= 0 || t >= c->inlet.duration) return 0.0;
  double s = sin(M_PI * t / c->inlet.duration);
  return c->inlet.amplitude * s * s;
}

static int build_tube(const char *const *sets, int nsets, config *c, mesh *m, fsi_registry *r) {
  char path[4096];
  snprintf(path, sizeof path, "%s/data/tube.ini", src_dir());
  int st = config_init(path, nsets, sets, c);
  if (!st) st = tube_of(c, m);
  if (!st) st = fsi_registry_build(c, m->region, m->nregion, m->boundary, m->nboundary, r);
  return st;
}

static void check_tube_defaults(const config *c, const mesh *m, const fsi_registry *r) {
  EXPECT_TRUE(r->nregion == 2 && r->nboundary == 5 && c->nregion == 0 && c->nboundary == 0);
  const fsi_registry_region_info *w = fsi_registry_region(r, MESH_REGION_WALL);
  wall_material legacy;
  EXPECT_OK(wall_material_init(c->wall.young, c->wall.poisson, c->wall.density, &legacy));
  EXPECT_TRUE(w && !strcmp(w->name, "wall0") && !memcmp(&w->material, &legacy, sizeof legacy));
  EXPECT_TRUE(w && w->material.E == 3e6 && w->material.nu == 0.3 && w->material.rho == 1.2);
  EXPECT_TRUE(w && w->from == FSI_REGISTRY_FROM_DEFAULT);
  const fsi_registry_boundary_info *in = fsi_registry_boundary(r, MESH_FACE_INLET);
  EXPECT_TRUE(in && in->condition == CONFIG_COND_NORMAL_STRESS && in->pressure.type == CONFIG_WAVE_PULSE);
  int bad = 0; /* the point value p(t) at every step time n dt equals the legacy function */
  for (int n = 0; n <= 40; n++) bad += fsi_registry_pressure(in, n * c->time.dt) != legacy_inlet(c, n * c->time.dt);
  EXPECT_TRUE(bad == 0 && fsi_registry_pressure(in, 6 * 5e-4) == 0 && fsi_registry_pressure(in, 5 * 5e-4) == 1.33e4);
  /* the solver loads the step average (docs/registry.md "Waveforms"): step 6 = [2.5, 3] ms is loaded, 7 not */
  EXPECT_TRUE(fsi_registry_pressure_step(in, 5 * 5e-4, 6 * 5e-4) == 1.33e4 && fsi_registry_pressure_step(in, 6 * 5e-4, 7 * 5e-4) == 0);
  const fsi_registry_boundary_info *out = fsi_registry_boundary(r, MESH_FACE_OUTLET);
  EXPECT_TRUE(out && out->condition == CONFIG_COND_NORMAL_STRESS &&
              fsi_registry_pressure(out, 0.004) == c->outlet.pressure);
  EXPECT_TRUE(fsi_registry_boundary(r, MESH_FACE_WALL_INLET)->condition == CONFIG_COND_CLAMPED);
  EXPECT_TRUE(fsi_registry_boundary(r, MESH_FACE_WALL_OUTLET)->condition == CONFIG_COND_CLAMPED);
  EXPECT_TRUE(fsi_registry_boundary(r, MESH_FACE_OUTER)->condition == CONFIG_COND_FREE); /* robin_* are 0 */
  EXPECT_TRUE(!strcmp(m->boundary[4].name, "outer_wall") && m->boundary[4].tag == MESH_FACE_OUTER);
}

static void test_defaults(void) {
  config c;
  mesh m = {0};
  fsi_registry r;
  int st = build_tube(NULL, 0, &c, &m, &r);
  EXPECT_OK(st);
  if (!st) check_tube_defaults(&c, &m, &r), fsi_registry_log(&r);
  fsi_registry_free(&r), mesh_free(&m);
  /* two layers with per-layer lists, Robin support, total pressure, sine2 inlet */
  const char *sets[] = {"mesh.wall_thickness=0.06,0.04", "wall.young=3e6,5e6", "wall.poisson=0.3,0.4",
                        "wall.robin_stiffness=1e4", "wall.robin_damping=3", "inlet.kind=total_pressure",
                        "inlet.type=sine2", "outlet.pressure=50", "outlet.kind=total_pressure",
                        "inlet.backflow=1.5", "outlet.backflow=0.5"};
  EXPECT_OK(build_tube(sets, 11, &c, &m, &r));
  const fsi_registry_region_info *w1 = fsi_registry_region(&r, MESH_REGION_WALL + 1);
  EXPECT_TRUE(w1 && !strcmp(w1->name, "wall1") && w1->material.E == 5e6 && w1->material.nu == 0.4 && w1->material.rho == 1.2);
  EXPECT_TRUE(fsi_registry_region(&r, MESH_REGION_WALL)->material.E == 3e6);
  const fsi_registry_boundary_info *o = fsi_registry_boundary(&r, MESH_FACE_OUTER);
  EXPECT_TRUE(o->condition == CONFIG_COND_ROBIN && o->robin_stiffness == 1e4 && o->robin_damping == 3);
  const fsi_registry_boundary_info *in = fsi_registry_boundary(&r, MESH_FACE_INLET);
  EXPECT_TRUE(in->condition == CONFIG_COND_TOTAL_PRESSURE && in->pressure.type == CONFIG_WAVE_SINE2);
  EXPECT_TRUE(fsi_registry_pressure(in, 0.001) == legacy_inlet(&c, 0.001) && fsi_registry_pressure(in, 0.0015) > 0);
  EXPECT_TRUE(fsi_registry_boundary(&r, MESH_FACE_OUTLET)->condition == CONFIG_COND_TOTAL_PRESSURE);
  EXPECT_TRUE(fsi_registry_pressure(fsi_registry_boundary(&r, MESH_FACE_OUTLET), 1) == 50);
  /* backflow: the [inlet]/[outlet] defaults; solid groups carry none */
  EXPECT_TRUE(in->backflow == 1.5 && fsi_registry_boundary(&r, MESH_FACE_OUTLET)->backflow == 0.5 && o->backflow == 0);
  fsi_registry_free(&r);
  EXPECT_OK(config_set(&c, "boundary.outlet.backflow=2")); /* the section overrides the [outlet] default */
  EXPECT_OK(fsi_registry_build(&c, m.region, m.nregion, m.boundary, m.nboundary, &r));
  EXPECT_TRUE(fsi_registry_boundary(&r, MESH_FACE_OUTLET)->backflow == 2 && fsi_registry_boundary(&r, MESH_FACE_INLET)->backflow == 1.5);
  fsi_registry_free(&r);
  mesh_free(&m);
  /* condition = flow_rate on the inlet: Q(t) takes none of the [inlet] p(t) keys (pulse 1.33e4, ramp) */
  const char *flow[] = {"inlet.ramp=0.01", "boundary.inlet.condition=flow_rate", "boundary.inlet.flow=2.5"};
  EXPECT_OK(build_tube(flow, 3, &c, &m, &r));
  in = fsi_registry_boundary(&r, MESH_FACE_INLET);
  EXPECT_TRUE(in && in->condition == CONFIG_COND_FLOW_RATE && in->flow.type == CONFIG_WAVE_CONSTANT &&
              in->flow.ramp == 0 && fsi_registry_flow(in, 1e-3) == 2.5 && fsi_registry_pressure(in, 1e-3) == 0 &&
              fsi_registry_pressure_step(in, 0, 1e-3) == 0 && in->profile == CONFIG_PROFILE_AUTO &&
              in->circle_tolerance == 0.02 && in->backflow == 0 && fsi_registry_condition_is_fluid(in->condition) &&
              !fsi_registry_condition_is_pressure(in->condition));
  EXPECT_TRUE(fsi_registry_flow(fsi_registry_boundary(&r, MESH_FACE_OUTLET), 1e-3) == 0);
  fsi_registry_free(&r);
  mesh_free(&m);
  const char *flow2[] = {"boundary.inlet.condition=flow_rate", "boundary.inlet.waveform=pulse",
                         "boundary.inlet.amplitude=4", "boundary.inlet.duration=0.01", "boundary.inlet.ramp=0.002",
                         "boundary.inlet.profile=plug", "boundary.inlet.circle_tolerance=0.1"};
  EXPECT_OK(build_tube(flow2, 7, &c, &m, &r));
  in = fsi_registry_boundary(&r, MESH_FACE_INLET);
  EXPECT_TRUE(in && fabs(fsi_registry_flow(in, 0.001) - 4 * fsi_waveform_ramp(0.002, 0.001)) < 1e-12 &&
              fsi_registry_flow(in, 0.005) == 4 && fsi_registry_flow(in, 0.02) == 0 && in->profile == CONFIG_PROFILE_PLUG &&
              in->circle_tolerance == 0.1);
  fsi_registry_free(&r);
  mesh_free(&m);
  /* reference_pressure (docs/registry.md "Reference pressure"): [fluid] for every pressure section and 0D outlet,
   * [boundary NAME] over it; the load is p - p_ref, the ramp starts from p_ref; none on flow_rate or solid faces */
  const char *gauge[] = {"fluid.reference_pressure=1000", "boundary.inlet.waveform=constant",
                         "boundary.inlet.pressure=1300", "boundary.inlet.ramp=0.002", "boundary.outlet.pressure=40",
                         "boundary.outlet.reference_pressure=25"};
  EXPECT_OK(build_tube(gauge, 6, &c, &m, &r));
  in = fsi_registry_boundary(&r, MESH_FACE_INLET);
  const fsi_registry_boundary_info *out = fsi_registry_boundary(&r, MESH_FACE_OUTLET);
  EXPECT_TRUE(in && in->reference_pressure == 1000 && fsi_registry_load_step(in, 0.002, 0.003) == 300 &&
              fsi_registry_pressure(in, 0) == 1000 && fabs(fsi_registry_load_step(in, 0, 0.001) - 150) < 1e-12 &&
              fsi_registry_pressure_step(in, 0.002, 0.003) == 1300);
  EXPECT_TRUE(out && out->reference_pressure == 25 && fsi_registry_load_step(out, 0, 1) == 15 &&
              fsi_registry_boundary(&r, MESH_FACE_OUTER)->reference_pressure == 0);
  fsi_registry_free(&r);
  mesh_free(&m);
  const char *gauge_flow[] = {"fluid.reference_pressure=1000", "boundary.inlet.condition=flow_rate",
                              "boundary.inlet.flow=1", "boundary.outlet.condition=resistance", "boundary.outlet.r=10"};
  EXPECT_OK(build_tube(gauge_flow, 5, &c, &m, &r));
  EXPECT_TRUE(fsi_registry_boundary(&r, MESH_FACE_INLET)->reference_pressure == 0 &&
              fsi_registry_load_step(fsi_registry_boundary(&r, MESH_FACE_INLET), 0, 1) == 0 &&
              fsi_registry_boundary(&r, MESH_FACE_OUTLET)->reference_pressure == 1000);
  fsi_registry_free(&r);
  mesh_free(&m);
  const char *gauge_bad[] = {"boundary.inlet.condition=flow_rate", "boundary.inlet.reference_pressure=5"};
  EXPECT_TRUE(build_tube(gauge_bad, 2, &c, &m, &r) == UTIL_ERR_INPUT &&
              has("reference_pressure does not apply to condition = flow_rate"));
  mesh_free(&m);
  /* [inlet] csv whose file is missing: the message names [inlet] file */
  const char *csv[] = {"inlet.type=csv", "inlet.file=/no/such/inlet.csv"};
  EXPECT_TRUE(build_tube(csv, 2, &c, &m, &r) == UTIL_ERR_INPUT && has("[inlet] file = /no/such/inlet.csv") &&
              has(strerror(ENOENT)));
  mesh_free(&m);
  /* a list one value short for wall2 (config_validate rejects it for a tube; a Gmsh mesh may have it) */
  const char *three[] = {"mesh.wall_thickness=0.03,0.03,0.04", "wall.young=3e6,5e6,4e6"};
  EXPECT_OK(build_tube(three, 2, &c, &m, &r));
  fsi_registry_free(&r);
  c.wall.n_young = 2;
  EXPECT_TRUE(fsi_registry_build(&c, m.region, m.nregion, m.boundary, m.nboundary, &r) == UTIL_ERR_INPUT &&
              has("wall layer 2 (region wall2) has no [wall] young value (2 given)") && has("young in [region wall2]"));
  EXPECT_OK(config_set(&c, "region.wall2.young=7e6")); /* ... unless the section gives it */
  EXPECT_OK(fsi_registry_build(&c, m.region, m.nregion, m.boundary, m.nboundary, &r));
  EXPECT_TRUE(fsi_registry_region(&r, MESH_REGION_WALL + 2)->material.E == 7e6);
  EXPECT_TRUE(fsi_registry_region(&r, MESH_REGION_WALL + 2)->from == (FSI_REGISTRY_FROM_SECTION | FSI_REGISTRY_FROM_DEFAULT));
  fsi_registry_free(&r);
  mesh_free(&m);
}

/* ---- waveform -------------------------------------------------------------------------------------- */

static void test_waveform(void) {
  fsi_waveform w;
  fsi_waveform_params p = {.type = CONFIG_WAVE_CONSTANT, .value = 42};
  EXPECT_OK(fsi_waveform_init(&p, &w));
  EXPECT_TRUE(fsi_waveform_eval(&w, -1) == 42 && fsi_waveform_eval(&w, 1e9) == 42);
  p = (fsi_waveform_params){.type = CONFIG_WAVE_PULSE, .amplitude = 7, .duration = 0.003};
  EXPECT_OK(fsi_waveform_init(&p, &w));
  EXPECT_TRUE(fsi_waveform_eval(&w, 0) == 7 && fsi_waveform_eval(&w, 0.0029) == 7);
  EXPECT_TRUE(fsi_waveform_eval(&w, 0.003) == 0 && fsi_waveform_eval(&w, 6 * 5e-4) == 0); /* t = n dt = duration: off */
  p = (fsi_waveform_params){.type = CONFIG_WAVE_SINE2, .amplitude = 4, .duration = 2};
  EXPECT_OK(fsi_waveform_init(&p, &w));
  EXPECT_TRUE(fsi_waveform_eval(&w, 0) == 0 && fabs(fsi_waveform_eval(&w, 1) - 4) < 1e-15 &&
              fabs(fsi_waveform_eval(&w, 0.5) - 2) < 1e-14 && fsi_waveform_eval(&w, 2) == 0 && fsi_waveform_eval(&w, 3) == 0);
  write_file("registry_wave.csv", "time,pressure\n0,0\n0.5,10\n# comment\n\n1.0,4\n");
  p = (fsi_waveform_params){.type = CONFIG_WAVE_CSV, .file = "registry_wave.csv"};
  EXPECT_OK(fsi_waveform_init(&p, &w));
  EXPECT_TRUE(w.n == 3 && fsi_waveform_eval(&w, 0.25) == 5 && fsi_waveform_eval(&w, 0.75) == 7);
  EXPECT_TRUE(fsi_waveform_eval(&w, -1) == 0 && fsi_waveform_eval(&w, 2) == 4); /* held */
  fsi_waveform_free(&w);
  EXPECT_TRUE(w.t == NULL && w.n == 0);
  p.periodic = 1;
  EXPECT_OK(fsi_waveform_init(&p, &w));
  EXPECT_TRUE(fabs(fsi_waveform_eval(&w, 1.25) - 5) < 1e-12 && fabs(fsi_waveform_eval(&w, -0.25) - 7) < 1e-12);
  fsi_waveform_free(&w);
  /* units in the header (docs/waveforms.md "Units"): mmHg rows read as dyne/cm^2; an unknown unit refused */
  write_file("registry_wave.csv", "time,pressure[mmHg]\n0,0\n0.5,10\n1.0,4\n");
  EXPECT_OK(fsi_waveform_init(&p, &w));
  EXPECT_TRUE(w.n == 3 && fabs(w.p[1] - 13332.2) < 1e-12 * 13332.2 && fabs(w.p[2] - 5332.88) < 1e-12 * 5332.88);
  fsi_waveform_free(&w);
  write_file("registry_wave.csv", "time,pressure [atm]\n0,0\n0.5,10\n");
  EXPECT_TRUE(fsi_waveform_init(&p, &w) == UTIL_ERR_INPUT &&
              has("registry_wave.csv:1:16: unknown unit 'atm' of the pressure column; allowed: [dyne/cm^2], [Pa], "
                  "[kPa], [mmHg]") && w.t == NULL);
  write_file("registry_wave.csv", "time,pressure\n0,0\n0.5,1\n0.5,2\n");
  EXPECT_TRUE(fsi_waveform_init(&p, &w) == UTIL_ERR_INPUT && has("registry_wave.csv:4: time 0.5 does not increase"));
  write_file("registry_wave.csv", "time,pressure\n0,0\n0.5;1\n");
  EXPECT_TRUE(fsi_waveform_init(&p, &w) == UTIL_ERR_INPUT && has("registry_wave.csv:3: expected 'time,pressure'"));
  write_file("registry_wave.csv", "time,pressure\n0,0\n");
  EXPECT_TRUE(fsi_waveform_init(&p, &w) == UTIL_ERR_INPUT && has("has 1 rows; need >= 2") && w.t == NULL);
  p.file = "no_such.csv", p.origin = "[boundary x] file = no_such.csv";
  EXPECT_TRUE(fsi_waveform_init(&p, &w) == UTIL_ERR_IO && has("[boundary x] file = no_such.csv: cannot open") &&
              has(strerror(ENOENT)));
  p.type = 9;
  EXPECT_TRUE(fsi_waveform_init(&p, &w) == UTIL_ERR_INPUT && has("unknown waveform type 9"));
  util_error_clear();
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  const char *what = argc > 1 ? argv[1] : "all";
  int all = !strcmp(what, "all");
  if (all || !strcmp(what, "mesh")) test_mesh();
  if (all || !strcmp(what, "build")) test_build();
  if (all || !strcmp(what, "errors")) test_errors();
  if (all || !strcmp(what, "defaults")) test_defaults();
  if (all || !strcmp(what, "waveform")) test_waveform();
  printf("%s: %d failure(s)\n", fails ? "FAILED" : "passed", fails);
  util_finalize();
  return fails ? 1 : 0;
}
