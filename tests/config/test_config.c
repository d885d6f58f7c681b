/* config: a complete data file loads with the right values; config_print output reloads to the same
 * values (every key, exact doubles); every kind of bad input is rejected with the right code and a
 * message naming file, line, key and value; -s overrides; cross-key checks in config_validate. */
#define _POSIX_C_SOURCE 200809L
#include "io/config.h"
#include "util/util.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "test_must.h"

static int fails = 0, checks = 0;
#define EXPECT(c)                                                                   \
  do {                                                                              \
    checks++;                                                                       \
    if (!(c)) {                                                                     \
      fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #c);                  \
      fails++;                                                                      \
    }                                                                               \
  } while (0)

static const char *msg(void) { return util_error_message(); }

static int has(const char *needle) {
  if (strstr(msg(), needle)) return 1;
  fprintf(stderr, "  message lacks \"%s\":\n  %s\n", needle, msg());
  return 0;
}

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) {
    perror(path);
    exit(1);
  }
  fputs(text, f);
  fclose(f);
}

/* Every key: value text in a and b equal (want_equal) or all different. */
static int keys_compare(const config *a, const config *b, int want_equal) {
  int ok = 1;
  for (int i = 0; i < config_key_count(); i++) {
    const char *s, *k;
    char name[256], va[CONFIG_PATH_MAX + 64], vb[CONFIG_PATH_MAX + 64];
    TEST_MUST(config_key_at(i, &s, &k));
    snprintf(name, sizeof name, "%s.%s", s, k);
    if (config_get(a, name, va, sizeof va) || config_get(b, name, vb, sizeof vb)) return 0;
    if ((strcmp(va, vb) == 0) != want_equal) {
      fprintf(stderr, "  %s: '%s' vs '%s' (want %s)\n", name, va, vb, want_equal ? "equal" : "different");
      ok = 0;
    }
  }
  return ok;
}

static void test_defaults(void) {
  config c;
  config_defaults(&c);
  EXPECT(c.mesh.type == CONFIG_MESH_TUBE && c.mesh.file[0] == '\0');
  EXPECT(c.mesh.radius == 0.5 && c.mesh.length == 5.0);
  EXPECT(c.mesh.n_wall_layers == 1 && c.mesh.wall_thickness[0] == 0.1);
  EXPECT(c.mesh.n_circ == 16 && c.mesh.n_axial == 20 && c.mesh.n_radial_lumen == 3);
  EXPECT(c.mesh.n_radial_layer == 2 && c.mesh.refinement == 1 && !c.mesh.stats);
  EXPECT(c.partition.method == CONFIG_PARTITION_METIS && c.partition.imbalance == 1.01);
  EXPECT(c.fluid.density == 1.0 && c.fluid.viscosity == 0.03);
  EXPECT(c.wall.density == 1.2 && c.wall.young == 3e6 && c.wall.poisson == 0.3);
  EXPECT(c.wall.robin_stiffness == 0 && c.wall.robin_damping == 0);
  EXPECT(c.membrane.thickness == 0 && c.membrane.poisson == 0.3);
  EXPECT(c.time.end == 0.01 && c.time.dt > 0 && c.time.scheme == CONFIG_TIME_BDF2);
  EXPECT(!strcmp(c.output.directory, "out") && c.output.every == 1 && c.output.log_level == UTIL_LOG_INFO);
  EXPECT(config_source_dir(&c)[0] == '\0');
  EXPECT(config_validate(&c) == 0);
}

static void test_valid_file(const char *dir) {
  char path[4096];
  snprintf(path, sizeof path, "%s/valid.ini", dir);
  config c, d;
  config_defaults(&d);
  int st = config_load(path, &c);
  EXPECT(st == 0);
  if (st) {
    fprintf(stderr, "%s\n", msg());
    return;
  }
  EXPECT(config_validate(&c) == 0);
  EXPECT(c.mesh.type == CONFIG_MESH_GMSH);
  /* relative path resolved against the (absolute) directory of the data file */
  EXPECT(c.mesh.file[0] == '/');
  size_t n = strlen(c.mesh.file), m = strlen("/tests/config/meshes/artery.msh");
  EXPECT(n > m && !strcmp(c.mesh.file + n - m, "/tests/config/meshes/artery.msh"));
  EXPECT(config_source_dir(&c)[0] == '/' && strstr(c.mesh.file, config_source_dir(&c)) == c.mesh.file);
  EXPECT(c.mesh.radius == 0.25 && c.mesh.length == 4.5);
  EXPECT(c.mesh.n_wall_layers == 3 && c.mesh.wall_thickness[0] == 0.05 && c.mesh.wall_thickness[1] == 0.03 &&
         c.mesh.wall_thickness[2] == 0.02);
  EXPECT(c.mesh.n_circ == 24 && c.mesh.n_axial == 30 && c.mesh.n_radial_lumen == 4);
  EXPECT(c.mesh.n_radial_layer == 3 && c.mesh.refinement == 2 && c.mesh.stats);
  EXPECT(c.partition.method == CONFIG_PARTITION_BLOCK && c.partition.imbalance == 1.2);
  EXPECT(c.fluid.density == 1.06 && c.fluid.viscosity == 0.035);
  EXPECT(c.wall.density == 1.1 && c.wall.young == 4.5e6 && c.wall.poisson == 0.45);
  EXPECT(c.wall.robin_stiffness == 1e5 && c.wall.robin_damping == 20);
  EXPECT(c.membrane.thickness == 0.002 && c.membrane.density == 1.3 && c.membrane.young == 1e7 &&
         c.membrane.poisson == 0.25);
  EXPECT(c.time.dt == 2.5e-4 && c.time.end == 0.02 && c.time.scheme == CONFIG_TIME_BDF1);
  EXPECT(!strcmp(c.output.directory, "results/run 1") && c.output.every == 5);
  EXPECT(c.output.log_level == UTIL_LOG_DEBUG);
  EXPECT(keys_compare(&c, &d, 0)); /* valid.ini sets every key, each to a non-default value */

  /* round trip: config_print -> config_load gives every key back, bit for bit */
  c.fluid.viscosity = 0.1 + 0.2; /* 0.30000000000000004: needs 17 digits */
  c.wall.young = 1.0 / 3.0 * 1e7;
  FILE *f = fopen("config_roundtrip.ini", "w");
  EXPECT(f && config_print(&c, f) == 0);
  if (f) fclose(f);
  config r;
  st = config_load("config_roundtrip.ini", &r);
  EXPECT(st == 0);
  if (st) fprintf(stderr, "%s\n", msg());
  EXPECT(keys_compare(&c, &r, 1));
  EXPECT(r.fluid.viscosity == 0.1 + 0.2 && r.wall.young == 1.0 / 3.0 * 1e7);
  EXPECT(!strcmp(r.mesh.file, c.mesh.file));
  EXPECT(config_validate(&r) == 0);
  /* and the defaults round-trip too */
  f = fopen("config_roundtrip_defaults.ini", "w");
  EXPECT(f && config_print(&d, f) == 0);
  if (f) fclose(f);
  EXPECT(config_load("config_roundtrip_defaults.ini", &r) == 0);
  EXPECT(keys_compare(&d, &r, 1));
}

typedef struct bad_case {
  const char *what, *text;
  int line;                 /* expected line in the message */
  const char *needles[4];   /* substrings the message must contain (key, value, cause, allowed) */
} bad_case;

static const bad_case BAD[] = {
    {"unknown section", "[mesh]\nradius = 1\n[fluids]\ndensity = 1\n", 3, {"[fluids]", "unknown section", "[fluid]"}},
    {"unknown empty section", "[mesh]\n[stnet]\n", 2, {"[stnet]", "unknown section"}},
    {"unknown key", "[fluid]\ndensity = 1\nviscosty = 0.04\n", 3,
     {"[fluid] viscosty = 0.04", "unknown key", "allowed: density, viscosity"}},
    {"key outside section", "; no section yet\nradius = 1\n", 2, {"radius = 1", "outside of any section"}},
    {"int given a real", "[mesh]\nn_axial = 1.5\n", 2, {"[mesh] n_axial = 1.5", "not an integer", "integer >= 1"}},
    {"int given text", "[mesh]\n\nn_axial = ten\n", 3, {"n_axial = ten", "not an integer"}},
    {"int overflow", "[mesh]\nn_axial = 99999999999\n", 2, {"n_axial = 99999999999", "too large"}},
    {"double given text", "[fluid]\ndensity = abc\n", 2, {"[fluid] density = abc", "not a number", "allowed: > 0"}},
    {"double with unit", "[fluid]\ndensity = 1.0cm\n", 2, {"density = 1.0cm", "not a number"}},
    {"double nan", "[fluid]\nviscosity = nan\n", 2, {"viscosity = nan", "not a finite number"}},
    {"double inf", "[fluid]\nviscosity = -inf\n", 2, {"viscosity = -inf", "not a finite number"}},
    {"bool", "[mesh]\nstats = maybe\n", 2, {"[mesh] stats = maybe", "not a boolean", "yes, no"}},
    {"enum", "[mesh]\ntype = cylinder\n", 2, {"[mesh] type = cylinder", "not one of the choices", "allowed: tube, gmsh"}},
    {"enum log level", "[output]\nlog_level = loud\n", 2, {"log_level = loud", "error, warn, info, debug"}},
    {"empty number", "[time]\ndt =\n", 2, {"[time] dt = ", "empty value"}},
    {"empty directory", "[output]\ndirectory =\n", 2, {"[output] directory = ", "must not be empty"}},
    {"exclusive min", "[mesh]\nradius = 0\n", 2, {"[mesh] radius = 0", "must be > 0", "allowed: > 0"}},
    {"inclusive min", "[mesh]\nn_circ = 4\n", 2, {"n_circ = 4", "must be >= 8", "multiple of 4"}},
    {"multiple of", "[mesh]\nn_circ = 10\n", 2, {"n_circ = 10", "must be a multiple of 4"}},
    {"inclusive max", "[mesh]\nrefinement = 65\n", 2, {"refinement = 65", "must be <= 64", "allowed: integer [1, 64]"}},
    {"closed interval low", "[partition]\nimbalance = 0.99\n", 2, {"imbalance = 0.99", "must be >= 1", "[1, 2]"}},
    {"poisson 0.5", "[wall]\npoisson = 0.5\n", 2,
     {"[wall] poisson = 0.5", "must be < 0.5 for a compressible solid", "allowed: [0, 0.5)"}},
    {"membrane poisson", "[membrane]\npoisson = 0.7\n", 2, {"[membrane] poisson = 0.7", "must be < 0.5"}},
    {"negative poisson", "[wall]\npoisson = -0.1\n", 2, {"poisson = -0.1", "must be >= 0"}},
    {"negative thickness", "[membrane]\nthickness = -0.01\n", 2,
     {"[membrane] thickness = -0.01", "must be >= 0", "allowed: >= 0"}},
    {"dt = 0", "[time]\ndt = 0\n", 2, {"[time] dt = 0", "must be > 0"}},
    {"dt < 0", "[time]\nend = 1\ndt = -1e-3\n", 3, {"[time] dt = -1e-3", "must be > 0"}},
    {"list item", "[mesh]\nwall_thickness = 0.1, -0.05\n", 2,
     {"wall_thickness = 0.1, -0.05", "item 2 (-0.05): must be > 0", "1 to 8 values"}},
    {"list item text", "[mesh]\nwall_thickness = 0.1, thin\n", 2, {"item 2 (thin): not a number"}},
    {"list empty item", "[mesh]\nwall_thickness = 0.1,,0.2\n", 2, {"wall_thickness = 0.1,,0.2", "item 2 is empty"}},
    {"list too long", "[mesh]\nwall_thickness = 1,1,1,1,1,1,1,1,1\n", 2, {"wall_thickness = 1,1,1", "more than 8"}},
    {"duplicate key", "[time]\ndt = 0.1\nend = 1\ndt = 0.2\n", 4, {"[time] dt = 0.2", "duplicate key", "line 2"}},
    {"duplicate in reopened section", "[time]\ndt = 0.1\n[fluid]\ndensity = 1\n[time]\ndt = 0.2\n", 6,
     {"dt = 0.2", "duplicate key", "line 2"}},
    {"malformed line", "[fluid]\ndensity = 1\nviscosity 0.03\n", 3, {"'viscosity 0.03'", "malformed line"}},
    {"malformed section", "[fluid\ndensity = 1\n", 1, {"'[fluid'", "malformed line"}},
    {"first error wins", "[fluid]\nbogus line\ndensity = -1\n", 2, {"'bogus line'", "malformed"}},
    {"continuation line", "[mesh]\ntype = tube\n  radius = 1\n", 3, {"[mesh] type", "radius = 1", "continuation"}},
    {"too long line",
     "[output]\ndirectory = "
     "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
     "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
     "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\n",
     2, {"line longer than"}},
};

static void test_bad_inputs(void) {
  const char *path = "config_bad.ini";
  for (size_t i = 0; i < sizeof BAD / sizeof BAD[0]; i++) {
    const bad_case *b = &BAD[i];
    write_file(path, b->text);
    config c;
    util_error_clear();
    int st = config_load(path, &c);
    int before = fails;
    EXPECT(st == UTIL_ERR_INPUT);
    char where[64];
    snprintf(where, sizeof where, "%s:%d: ", path, b->line);
    EXPECT(has(where));
    for (int k = 0; k < 4 && b->needles[k]; k++) EXPECT(has(b->needles[k]));
    if (fails > before) fprintf(stderr, "  ^ case '%s' (status %d)\n", b->what, st);
  }
}

static void test_io_errors(void) {
  config c;
  int st = config_load("no/such/dir/case.ini", &c);
  EXPECT(st == UTIL_ERR_INPUT); /* a missing input file is an input error (exit 2; docs/running.md) */
  EXPECT(has("no/such/dir/case.ini") && has(strerror(ENOENT)));
  st = config_load(".", &c); /* a directory is refused before reading (util_open_text) */
  EXPECT(st == UTIL_ERR_INPUT);
  EXPECT(has("the data file '.' is a directory; allowed: a regular file"));
  st = config_load("/dev/zero", &c); /* was read forever */
  EXPECT(st == UTIL_ERR_INPUT);
  EXPECT(has("the data file '/dev/zero' is a character device"));
}

/* Accepted syntax variants: BOM, CRLF, inline comments, ':' separator, case of booleans/choices,
 * a reopened section, blanks around names; each must give the stated value. */
static void test_syntax_variants(void) {
  static const struct {
    const char *text, *name, *want;
  } GOOD[] = {
      {"\xEF\xBB\xBF[fluid]\ndensity = 2\n", "fluid.density", "2"},
      {"[fluid]\r\ndensity = 2.5\r\n", "fluid.density", "2.5"},
      {"[ fluid ]\n  \ndensity=3 ; g/cm^3\n", "fluid.density", "3"},
      {"# comment\n[time]\nscheme: BDF1\n", "time.scheme", "bdf1"},
      {"[mesh]\nstats = OFF\n[fluid]\ndensity = 1\n[mesh]\nn_circ = 12\n", "mesh.n_circ", "12"},
      {"[mesh]\nstats = 1\n", "mesh.stats", "true"},
      {"[mesh]\nfile = /abs/x.msh\n", "mesh.file", "/abs/x.msh"},
      {"[output]\ndirectory = a#b\n", "output.directory", "a#b"},
  };
  for (size_t i = 0; i < sizeof GOOD / sizeof GOOD[0]; i++) {
    write_file("config_good.ini", GOOD[i].text);
    config c;
    char got[256] = "";
    int st = config_load("config_good.ini", &c);
    EXPECT(st == 0 && config_get(&c, GOOD[i].name, got, sizeof got) == 0 && !strcmp(got, GOOD[i].want));
    if (st || strcmp(got, GOOD[i].want))
      fprintf(stderr, "  ^ variant %zu: %s = '%s', want '%s'\n%s\n", i, GOOD[i].name, got, GOOD[i].want, msg());
  }
}

static void test_overrides(void) {
  config c;
  config_defaults(&c);
  EXPECT(config_set(&c, "time.dt=0.002") == 0 && c.time.dt == 0.002);
  EXPECT(config_set(&c, " mesh . wall_thickness = 0.1, 0.05 ") == 0);
  EXPECT(c.mesh.n_wall_layers == 2 && c.mesh.wall_thickness[1] == 0.05);
  EXPECT(config_set(&c, "output.log_level=warn") == 0 && c.output.log_level == UTIL_LOG_WARN);
  EXPECT(config_set(&c, "mesh.stats=On") == 0 && c.mesh.stats);
  EXPECT(config_set(&c, "mesh.file=x.y=z.msh") == 0); /* value may hold '.' and '=' */
  size_t n = strlen(c.mesh.file);
  EXPECT(c.mesh.file[0] == '/' && n >= 10 && !strcmp(c.mesh.file + n - 10, "/x.y=z.msh"));
  EXPECT(config_set(&c, "mesh.file=/abs/m.msh") == 0 && !strcmp(c.mesh.file, "/abs/m.msh"));

  EXPECT(config_set(&c, "wall.poisson=0.5") == UTIL_ERR_INPUT);
  EXPECT(has("-s wall.poisson=0.5: [wall] poisson = 0.5: must be < 0.5"));
  EXPECT(c.wall.poisson == 0.3); /* unchanged after a rejected override */
  EXPECT(config_set(&c, "time.dt=-1") == UTIL_ERR_INPUT && has("-s time.dt=-1") && has("must be > 0"));
  EXPECT(c.time.dt == 0.002);
  EXPECT(config_set(&c, "mesh.n_circ=abc") == UTIL_ERR_INPUT && has("n_circ = abc") && has("not an integer"));
  EXPECT(config_set(&c, "time.dtt=1") == UTIL_ERR_INPUT && has("-s time.dtt=1") && has("unknown key 'dtt'"));
  EXPECT(config_set(&c, "solvr.tol=1") == UTIL_ERR_INPUT && has("unknown section [solvr]"));
  EXPECT(config_set(&c, "timedt=1") == UTIL_ERR_INPUT && has("-s timedt=1: malformed override"));
  EXPECT(config_set(&c, "time.dt") == UTIL_ERR_INPUT && has("malformed override"));
  EXPECT(config_set(&c, "output.directory=a ;b") == UTIL_ERR_INPUT && has("starts a comment"));

  /* config_init: defaults + overrides + validation */
  const char *ok[] = {"time.end=0.5", "time.dt=0.1"};
  EXPECT(config_init(NULL, 2, ok, &c) == 0 && c.time.end == 0.5 && c.time.dt == 0.1);
  const char *bad[] = {"time.dt=0.1", "time.end=0.05"};
  EXPECT(config_init(NULL, 2, bad, &c) == UTIL_ERR_INPUT && has("[time] end = 0.05") && has("[time] dt = 0.1"));
  /* time.cycles (docs/running.md "Periodic state"): needs output.cycle, at most CONFIG_MAX_STEPS steps */
  const char *cyc_no_period[] = {"time.cycles=3"};
  EXPECT(config_init(NULL, 1, cyc_no_period, &c) == UTIL_ERR_INPUT && has("[time] cycles = 3") &&
         has("[output] cycle"));
  const char *cyc_ok[] = {"time.cycles=3", "output.cycle=0.8", "time.dt=0.01"};
  EXPECT(config_init(NULL, 3, cyc_ok, &c) == 0 && c.time.cycles == 3 && c.time.periodicity == 0.01);
  config_defaults(&c);
  EXPECT(c.time.end == CONFIG_TIME_END_DEFAULT); /* the run loop's "time.end not given" test */
  const char *cyc_big[] = {"time.cycles=2000000", "output.cycle=1", "time.dt=0.00001"};
  EXPECT(config_init(NULL, 3, cyc_big, &c) == UTIL_ERR_INPUT && has("[time] cycles = 2000000") &&
         has("at most 100000000 steps"));
}

/* Input limits (docs/running.md "Input limits"): at most CONFIG_MAX_STEPS steps, dt a normal double,
 * NUL bytes and oversized data files refused naming the file (and line). */
static void test_limits(void) {
  config c;
  config_defaults(&c);
  c.time.dt = 0.5, c.time.end = 5e7; /* exactly 1e8 steps: the limit itself is allowed */
  EXPECT(config_validate(&c) == 0);
  c.time.end = 5e7 + 1; /* 1e8 + 2 steps */
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[time] end = ") && has("gives 1e+08 time steps") &&
         has("at most 100000000 steps"));
  c.time.end = 0.01, c.time.dt = 1e-12; /* 1e10 steps: more than an int holds */
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[time] dt = 1e-12") && has("1e+10 time steps"));
  c.time.end = 1e300, c.time.dt = 0.001;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[time] end = 1e+300") && has("1e+303 time steps"));
  c.time.end = 0.01, c.time.dt = 1e-310; /* subnormal */
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[time] dt = 1e-310") && has("not a normal positive"));
  const char nul_text[] = "[time]\ndt = 0.001\nend = 0.0\0001\n";
  FILE *f = fopen("config_nul.ini", "wb");
  if (!f) exit(1);
  fwrite(nul_text, 1, sizeof nul_text - 1, f);
  fclose(f);
  EXPECT(config_load("config_nul.ini", &c) == UTIL_ERR_INPUT && has("config_nul.ini:3: the data file contains a NUL"));
  f = fopen("config_big.ini", "wb"); /* sparse: 16 MiB + 1 byte, nothing written */
  if (!f || fseek(f, (long)UTIL_LIMIT_DATA_FILE, SEEK_SET) != 0 || fputc('\n', f) != '\n') exit(1);
  fclose(f);
  EXPECT(config_load("config_big.ini", &c) == UTIL_ERR_INPUT && has("config_big.ini' has 16777217 bytes") &&
         has("at most 16777216 bytes"));
  remove("config_nul.ini");
  remove("config_big.ini");
}

static void test_validate(void) {
  config c;
  config_defaults(&c);
  c.time.dt = 0.1;
  c.time.end = 0.01;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("end = 0.01") && has("dt = 0.1") && has("end >= dt"));
  c.time.end = 0.1; /* end == dt: one step is fine */
  EXPECT(config_validate(&c) == 0);
  c.mesh.type = CONFIG_MESH_GMSH;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("type = gmsh") && has("[mesh] file"));
  strcpy(c.mesh.file, "/some/mesh.msh");
  EXPECT(config_validate(&c) == 0);
  /* the per-key ranges are re-checked on values set directly in the struct */
  c.wall.poisson = 0.5;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[wall] poisson = 0.5") && has("must be < 0.5"));
  c.wall.poisson = 0.3;
  c.mesh.n_wall_layers = 0;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("wall_thickness"));
  c.mesh.n_wall_layers = 1;
  c.partition.method = 7;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[partition] method"));
  c.partition.method = 0;
  EXPECT(config_validate(&c) == 0);
  char buf[64];
  EXPECT(config_get(&c, "mesh.radius", buf, sizeof buf) == 0 && !strcmp(buf, "0.5"));
  EXPECT(config_get(&c, "mesh.wall_thickness", buf, sizeof buf) == 0 && !strcmp(buf, "0.1"));
  EXPECT(config_get(&c, "mesh.nope", buf, sizeof buf) == UTIL_ERR_INPUT && has("nope"));
}


/* ---- named sections [region NAME] / [boundary NAME] ------------------------------------------- */
static const char NAMED_INI[] =
    "[region media]\n"
    "young = 5e6\n"
    "poisson = 0.45\n"
    "[boundary outlet_b]\n"
    "pressure = 100\n"
    "[region wall1]\n"
    "density = 1.1\n"
    "[boundary inlet]\n"
    "waveform = csv\n"
    "file = waves/in.csv\n"
    "periodic = yes\n"
    "[boundary outer_wall]\n"
    "condition = robin\n"
    "robin_stiffness = 1e5\n"
    "robin_damping = 0.1\n"
    "[region media]\n"
    "density = 1.05\n"
    "[boundary wall_inlet]\n"
    "[boundary a_name_of_sixty_three_characters_is_longer_than_inih_sections_x]\n"
    "condition = total_pressure\n"
    "waveform = sine2\n"
    "amplitude = 2.5e4\n"
    "duration = 0.004\n"
    "backflow = 0.75\n";

/* Named entries equal in everything but the line (provenance, not a value). */
static int regions_equal(const config_region *a, const config_region *b) {
  return !strcmp(a->name, b->name) && a->set == b->set && a->density == b->density && a->young == b->young &&
         a->poisson == b->poisson;
}
static int boundaries_equal(const config_boundary *a, const config_boundary *b) {
  return !strcmp(a->name, b->name) && a->set == b->set && a->condition == b->condition &&
         a->pressure == b->pressure && a->waveform == b->waveform && a->amplitude == b->amplitude &&
         a->duration == b->duration && !strcmp(a->file, b->file) && a->periodic == b->periodic &&
         a->robin_stiffness == b->robin_stiffness && a->robin_damping == b->robin_damping && a->ramp == b->ramp &&
         a->backflow == b->backflow && a->robin_components == b->robin_components;
}
static int named_equal(const config *a, const config *b) {
  if (a->nregion != b->nregion || a->nboundary != b->nboundary) return 0;
  for (int i = 0; i < a->nregion; i++)
    if (!regions_equal(&a->region[i], &b->region[i])) return 0;
  for (int i = 0; i < a->nboundary; i++)
    if (!boundaries_equal(&a->boundary[i], &b->boundary[i])) return 0;
  return 1;
}

static void test_named_load_and_roundtrip(void) {
  write_file("config_named.ini", NAMED_INI);
  config c, r;
  int st = config_load("config_named.ini", &c);
  EXPECT(st == 0);
  if (st) {
    fprintf(stderr, "%s\n", msg());
    return;
  }
  EXPECT(config_validate(&c) == 0);
  EXPECT(c.nregion == 2 && c.nboundary == 5);
  const config_region *m = &c.region[0];
  EXPECT(!strcmp(m->name, "media") && m->line == 1 && m->young == 5e6 && m->poisson == 0.45 && m->density == 1.05);
  EXPECT(m->set == (CONFIG_REGION_YOUNG | CONFIG_REGION_POISSON | CONFIG_REGION_DENSITY));
  EXPECT(!strcmp(c.region[1].name, "wall1") && c.region[1].set == CONFIG_REGION_DENSITY && c.region[1].line == 6);
  EXPECT(c.region[1].young == 3e6 && c.region[1].poisson == 0.3); /* unset: table defaults */
  const config_boundary *b = &c.boundary[0];
  EXPECT(!strcmp(b->name, "outlet_b") && b->pressure == 100 && b->set == CONFIG_BOUNDARY_PRESSURE);
  EXPECT(b->condition == CONFIG_COND_NORMAL_STRESS && b->waveform == CONFIG_WAVE_CONSTANT);
  b = &c.boundary[1];
  EXPECT(!strcmp(b->name, "inlet") && b->waveform == CONFIG_WAVE_CSV && b->periodic && b->file[0] == '/');
  size_t n = strlen(b->file);
  EXPECT(n > 13 && !strcmp(b->file + n - 13, "/waves/in.csv"));
  b = &c.boundary[2];
  EXPECT(b->condition == CONFIG_COND_ROBIN && b->robin_stiffness == 1e5 && b->robin_damping == 0.1);
  EXPECT(c.boundary[3].set == 0 && !strcmp(c.boundary[3].name, "wall_inlet") && c.boundary[3].line == 18);
  b = &c.boundary[4];
  EXPECT(strlen(b->name) == 63 && b->condition == CONFIG_COND_TOTAL_PRESSURE && b->waveform == CONFIG_WAVE_SINE2 &&
         b->amplitude == 2.5e4 && b->duration == 0.004 && b->backflow == 0.75 && (b->set & CONFIG_BOUNDARY_BACKFLOW));
  char buf[64];
  EXPECT(config_get(&c, "boundary.outlet_b.pressure", buf, sizeof buf) == 0 && !strcmp(buf, "1e+02"));
  EXPECT(config_get(&c, "region.media.poisson", buf, sizeof buf) == 0 && !strcmp(buf, "0.45"));
  EXPECT(config_get(&c, "region.plaque.young", buf, sizeof buf) == UTIL_ERR_INPUT && has("[region plaque]"));
  /* config_print -> config_load: the same entries, keys, set masks and values (exact doubles) */
  c.region[0].young = 1.0 / 3.0 * 1e7;
  FILE *f = fopen("config_named_roundtrip.ini", "w");
  EXPECT(f && config_print(&c, f) == 0);
  if (f) fclose(f);
  st = config_load("config_named_roundtrip.ini", &r);
  EXPECT(st == 0);
  if (st) fprintf(stderr, "%s\n", msg());
  EXPECT(named_equal(&c, &r));
  EXPECT(r.region[0].young == 1.0 / 3.0 * 1e7 && r.boundary[3].set == 0);
  EXPECT(keys_compare(&c, &r, 1));
}

static void test_named_bad(void) {
  static const bad_case NAMED_BAD[] = {
      {"unknown named key", "[boundary outlet_b]\npressure = 1\npresure = 2\n", 3,
       {"[boundary outlet_b] presure = 2", "unknown key 'presure' in [boundary outlet_b]",
        "allowed: condition (or type), pressure, waveform"}},
      {"key and alias", "[boundary outer_wall]\nrobin_stiffness = 1e4\nstiffness = 2e4\n", 3,
       {"[boundary outer_wall] stiffness = 2e4", "robin_stiffness and stiffness name the same key",
        "already set on line 2", "allowed: one of the two"}},
      {"alias and key", "[boundary outer_wall]\ntype = robin\ncondition = free\n", 3,
       {"[boundary outer_wall] condition = free", "condition and type name the same key", "line 2"}},
      {"robin_components enum", "[boundary outer_wall]\nrobin_components = radial\n", 2,
       {"[boundary outer_wall] robin_components = radial", "allowed: all, normal"}},
      {"named range", "[region media]\npoisson = 0.5\n", 2,
       {"[region media] poisson = 0.5", "must be < 0.5", "allowed: [0, 0.5)"}},
      {"named enum", "[boundary outlet]\ncondition = stuck\n", 2,
       {"[boundary outlet] condition = stuck", "not one of the choices",
        "allowed: normal_stress, total_pressure, clamped, free, robin"}},
      {"named duplicate", "[region media]\nyoung = 1e6\n[fluid]\ndensity = 1\n[region  media ]\nyoung = 2e6\n", 6,
       {"[region media] young = 2e6", "duplicate key", "line 2"}},
      {"missing name", "[fluid]\ndensity = 1\n[region]\nyoung = 1\n", 3, {"[region]", "the name is missing"}},
      {"bad name", "[boundary out/let]\n", 1, {"[boundary out/let]", "character '/'", "letters, digits"}},
      {"unknown family", "[regions media]\n", 1, {"unknown section [regions media]", "[region NAME]"}},
  };
  for (size_t i = 0; i < sizeof NAMED_BAD / sizeof NAMED_BAD[0]; i++) {
    const bad_case *b = &NAMED_BAD[i];
    write_file("config_named_bad.ini", b->text);
    config c;
    util_error_clear();
    int st = config_load("config_named_bad.ini", &c), before = fails;
    char where[64];
    snprintf(where, sizeof where, "config_named_bad.ini:%d: ", b->line);
    EXPECT(st == UTIL_ERR_INPUT && has(where));
    for (int k = 0; k < 4 && b->needles[k]; k++) EXPECT(has(b->needles[k]));
    if (fails > before) fprintf(stderr, "  ^ case '%s' (status %d)\n", b->what, st);
  }
  /* 65 sections: the 65th header is rejected */
  char text[65 * 24 + 1] = "";
  for (int i = 0; i <= CONFIG_MAX_BOUNDARIES; i++) snprintf(text + strlen(text), 24, "[boundary g%d]\n", i);
  write_file("config_named_bad.ini", text);
  config c;
  EXPECT(config_load("config_named_bad.ini", &c) == UTIL_ERR_INPUT && has("config_named_bad.ini:65:") &&
         has("more than 64 [boundary NAME] sections"));
}

static void test_named_overrides(void) {
  config c;
  config_defaults(&c);
  EXPECT(c.nregion == 0 && c.nboundary == 0);
  EXPECT(config_set(&c, "boundary.outlet_b.pressure=250") == 0);
  EXPECT(c.nboundary == 1 && c.boundary[0].line == 0 && c.boundary[0].pressure == 250 &&
         c.boundary[0].set == CONFIG_BOUNDARY_PRESSURE);
  EXPECT(config_set(&c, " boundary . outlet_b . condition = total_pressure") == 0);
  EXPECT(c.nboundary == 1 && c.boundary[0].condition == CONFIG_COND_TOTAL_PRESSURE);
  EXPECT(config_set(&c, "region.v1.2.young=4e6") == 0); /* NAME between the first and the last dot */
  EXPECT(c.nregion == 1 && !strcmp(c.region[0].name, "v1.2") && c.region[0].young == 4e6);
  EXPECT(config_set(&c, "boundary.x.pressure=abc") == UTIL_ERR_INPUT &&
         has("-s boundary.x.pressure=abc: [boundary x] pressure = abc: not a number"));
  EXPECT(c.nboundary == 1); /* the rejected override created nothing */
  EXPECT(config_set(&c, "boundary.outlet_b.pressure=") == UTIL_ERR_INPUT && has("empty value"));
  EXPECT(c.boundary[0].pressure == 250);
  EXPECT(config_set(&c, "region.young=1") == UTIL_ERR_INPUT && has("malformed override") &&
         has("region.NAME.key=value"));
  EXPECT(config_set(&c, "boundary.outlet_b.colour=red") == UTIL_ERR_INPUT && has("unknown key 'colour'"));
  EXPECT(config_set(&c, "boundary.a b.pressure=1") == UTIL_ERR_INPUT && has("character ' '"));
  EXPECT(config_validate(&c) == 0);
  /* config_validate re-checks values and names set directly in the struct */
  c.region[0].poisson = 0.7;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[region v1.2] poisson = 0.7") && has("must be < 0.5"));
  c.region[0].poisson = 0.3;
  c.boundary[0].condition = 9;
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[boundary outlet_b] condition"));
  c.boundary[0].condition = 0;
  EXPECT(config_set(&c, "boundary.other.pressure=1") == 0);
  strcpy(c.boundary[1].name, "outlet_b");
  EXPECT(config_validate(&c) == UTIL_ERR_INPUT && has("[boundary outlet_b] appears twice"));
}

/* Aliases (type, stiffness, damping) set their keys; config_print writes the keys' own names. */
static void test_named_aliases(void) {
  write_file("config_alias.ini", "[boundary outer_wall]\ntype = robin\nstiffness = 1e4\ndamping = 20\n"
                                 "robin_components = normal\n");
  config c, r;
  int st = config_load("config_alias.ini", &c);
  EXPECT(st == 0);
  if (st) {
    fprintf(stderr, "%s\n", msg());
    return;
  }
  const config_boundary *b = &c.boundary[0];
  EXPECT(c.nboundary == 1 && b->condition == CONFIG_COND_ROBIN && b->robin_stiffness == 1e4 && b->robin_damping == 20 &&
         b->robin_components == CONFIG_ROBIN_NORMAL);
  EXPECT(b->set == (CONFIG_BOUNDARY_CONDITION | CONFIG_BOUNDARY_ROBIN_STIFFNESS | CONFIG_BOUNDARY_ROBIN_DAMPING |
                    CONFIG_BOUNDARY_ROBIN_COMPONENTS));
  char buf[64];
  EXPECT(config_get(&c, "boundary.outer_wall.stiffness", buf, sizeof buf) == 0 && !strcmp(buf, "1e+04"));
  EXPECT(config_set(&c, "boundary.outer_wall.damping=30") == 0 && c.boundary[0].robin_damping == 30);
  FILE *f = fopen("config_alias_roundtrip.ini", "w");
  EXPECT(f && config_print(&c, f) == 0);
  if (f) fclose(f);
  EXPECT(config_load("config_alias_roundtrip.ini", &r) == 0 && named_equal(&c, &r));
  EXPECT(r.boundary[0].robin_components == CONFIG_ROBIN_NORMAL && r.boundary[0].robin_damping == 30);
}

int main(void) {
  const char *src = getenv("LAMINA_SOURCE_DIR");
  char dir[4096];
  snprintf(dir, sizeof dir, "%s/tests/config", src ? src : "../..");
  test_defaults();
  test_valid_file(dir);
  test_bad_inputs();
  test_io_errors();
  test_limits();
  test_syntax_variants();
  test_overrides();
  test_validate();
  test_named_load_and_roundtrip();
  test_named_bad();
  test_named_overrides();
  test_named_aliases();
  printf("config_unit: %d checks, %d failures (%zu bad-input cases, %d keys)\n", checks, fails,
         sizeof BAD / sizeof BAD[0], config_key_count());
  return fails ? 1 : 0;
}
