/* registry: names -> tags -> materials and boundary conditions (registry.h, docs/registry.md).
 *
 * Build order: (1) every [region NAME] / [boundary NAME] section must name an entry of the mesh
 * tables, at most one section per entry; (2) per mesh region: its default material (by name) with the
 * section's keys on top; (3) per mesh face group: its default condition (by name) with the section's
 * keys on top, then kind, key-applicability and waveform checks; (4) dense tag -> entry maps. */
#define _POSIX_C_SOURCE 200809L
#include "registry.h"

#include "backflow.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

#define REG_MSG 1024
#define REG_TAG_LIMIT (1 << 20) /* largest tag of the dense maps */

/* ---- messages ----------------------------------------------------------------------------------- */

/* "(case.ini:12)" for a section read from a file, "(-s)" for one created by an override. */
static void reg_where(const config *c, int line, char *buf, size_t n) {
  if (line > 0) snprintf(buf, n, "(%s:%d)", c->source_file[0] ? c->source_file : "data file", line);
  else snprintf(buf, n, "(-s)");
}

static void reg_list_regions(const mesh_region *r, int n, char *buf, size_t cap) {
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < n && len < cap; i++) len += (size_t)snprintf(buf + len, cap - len, "%s%s", i ? ", " : "", r[i].name);
  if (n == 0) snprintf(buf, cap, "(none)");
}

static void reg_list_boundaries(const mesh_boundary *b, int n, char *buf, size_t cap) {
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < n && len < cap; i++) len += (size_t)snprintf(buf + len, cap - len, "%s%s", i ? ", " : "", b[i].name);
  if (n == 0) snprintf(buf, cap, "(none)");
}

static const char *reg_kind_faces(int kind) { return kind == MESH_KIND_FLUID ? "fluid faces" : "solid faces"; }

static const char *const REG_CONDITIONS[] = {"normal_stress", "total_pressure", "clamped", "free", "robin",
                                             "resistance", "rcr", "coronary", "flow_rate"};
#define REG_NCONDITIONS ((int)(sizeof REG_CONDITIONS / sizeof REG_CONDITIONS[0]))
static const char *const REG_PROFILES[] = {"auto", "parabolic", "poisson", "plug"}; /* CONFIG_PROFILE_* */
static const char *const REG_WAVEFORMS[] = {"constant", "pulse", "csv", "sine2"};
static const char *reg_wave_name(int w) { return w >= 0 && w <= CONFIG_WAVE_SINE2 ? REG_WAVEFORMS[w] : "?"; }

const char *fsi_registry_condition_name(int condition) {
  return condition >= 0 && condition < REG_NCONDITIONS ? REG_CONDITIONS[condition] : "?";
}

int fsi_registry_condition_is_fluid(int condition) {
  return fsi_registry_condition_is_pressure(condition) || fsi_registry_condition_is_zerod(condition) ||
         condition == CONFIG_COND_FLOW_RATE;
}

int fsi_registry_condition_is_pressure(int condition) {
  return condition == CONFIG_COND_NORMAL_STRESS || condition == CONFIG_COND_TOTAL_PRESSURE;
}

int fsi_registry_condition_is_zerod(int condition) { return fsi_zerod_kind_of_condition(condition) != NULL; }

unsigned fsi_registry_fluid_conditions(void) {
  unsigned m = 0;
  for (int c = 0; c < REG_NCONDITIONS; c++)
    if (fsi_registry_condition_is_fluid(c)) m |= FSI_REGISTRY_COND(c);
  return m;
}

/* ---- (1) sections name mesh entries -------------------------------------------------------------- */

/* Does section name s address the mesh region named m? ("wall" is an alias of "wall0".) */
static int reg_region_matches(const char *s, const char *m) {
  return !strcmp(s, m) || (!strcmp(s, "wall") && !strcmp(m, "wall0"));
}

static int reg_check_region_sections(const config *c, const mesh_region *r, int n) {
  char where[CONFIG_PATH_MAX + 32], list[REG_MSG];
  for (int i = 0; i < c->nregion; i++) {
    const config_region *s = &c->region[i];
    reg_where(c, s->line, where, sizeof where);
    int k = mesh_region_find(r, n, s->name);
    if (k < 0) {
      reg_list_regions(r, n, list, sizeof list);
      return UTIL_ERROR(UTIL_ERR_INPUT, "[region %s] %s: the mesh has no region '%s'; its regions are: %s", s->name,
                        where, s->name, list);
    }
    for (int j = 0; j < i; j++)
      if (reg_region_matches(c->region[j].name, r[k].name))
        return UTIL_ERROR(UTIL_ERR_INPUT, "[region %s] %s: region '%s' already has the section [region %s]; "
                          "allowed: one section per region ('wall' is another name of 'wall0')", s->name, where,
                          r[k].name, c->region[j].name);
    if (r[k].kind == MESH_KIND_FLUID && s->set)
      return UTIL_ERROR(UTIL_ERR_INPUT, "[region %s] %s: '%s' is a fluid region; density, young and poisson describe "
                        "a solid wall material (the fluid is set in [fluid])", s->name, where, r[k].name);
  }
  return UTIL_OK;
}

static int reg_check_boundary_sections(const config *c, const mesh_boundary *b, int n) {
  char where[CONFIG_PATH_MAX + 32], list[REG_MSG];
  for (int i = 0; i < c->nboundary; i++) {
    const config_boundary *s = &c->boundary[i];
    if (mesh_boundary_find(b, n, s->name) >= 0) continue;
    reg_where(c, s->line, where, sizeof where);
    reg_list_boundaries(b, n, list, sizeof list);
    return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] %s: the mesh has no boundary group '%s'; its groups are: %s",
                      s->name, where, s->name, list);
  }
  return UTIL_OK;
}

static const config_region *reg_region_section(const config *c, const char *name) {
  for (int i = 0; i < c->nregion; i++)
    if (reg_region_matches(c->region[i].name, name)) return &c->region[i];
  return NULL;
}

static const config_boundary *reg_boundary_section(const config *c, const char *name) {
  for (int i = 0; i < c->nboundary; i++)
    if (!strcmp(c->boundary[i].name, name)) return &c->boundary[i];
  return NULL;
}

/* ---- (2) regions --------------------------------------------------------------------------------- */

/* Layer k of a region named "wall<digits>", -1 for other names. */
static int reg_wall_layer(const char *name) {
  if (strncmp(name, "wall", 4) || !name[4]) return -1;
  int k = 0;
  for (const char *p = name + 4; *p; p++) {
    if (*p < '0' || *p > '9' || k > 100000) return -1;
    k = 10 * k + (*p - '0');
  }
  return k;
}

/* Key q (0 density, 1 young, 2 poisson) of the default material of region `name`: 1 and *v if it has
 * one, 0 if the name has no default, -1 (error recorded) if a [wall] list is too short. */
static int reg_region_default(const config *c, const char *name, int q, double *v) {
  static const char *const key[3] = {"density", "young", "poisson"};
  if (!strcmp(name, "atheroma")) {
    const double a[3] = {c->atheroma.density, c->atheroma.young, c->atheroma.poisson};
    *v = a[q];
    return 1;
  }
  int k = reg_wall_layer(name);
  if (k < 0) return 0;
  const config_wall *w = &c->wall;
  const double *list[3] = {w->density_layer, w->young_layer, w->poisson_layer};
  const int n[3] = {w->n_density, w->n_young, w->n_poisson};
  if (n[q] != 1 && k >= n[q]) {
    UTIL_ERROR(UTIL_ERR_INPUT, "wall layer %d (region %s) has no [wall] %s value (%d given); allowed: one value for "
               "all layers, one per layer, or %s in [region %s]", k, name, key[q], n[q], key[q], name);
    return -1;
  }
  *v = list[q][n[q] == 1 ? 0 : k];
  return 1;
}

/* E, nu, rho of solid region r: per key the section's value if given, else the default material,
 * else (density, poisson) the section's table default; young has no plain default. */
static int reg_region_material(const config *c, const mesh_region *r, const config_region *s,
                               fsi_registry_region_info *out) {
  static const unsigned bit[3] = {CONFIG_REGION_DENSITY, CONFIG_REGION_YOUNG, CONFIG_REGION_POISSON};
  double v[3];
  char where[CONFIG_PATH_MAX + 32];
  for (int q = 0; q < 3; q++) {
    const double sv[3] = {s ? s->density : 0, s ? s->young : 0, s ? s->poisson : 0};
    if (s && (s->set & bit[q])) {
      v[q] = sv[q], out->from |= FSI_REGISTRY_FROM_SECTION;
      continue;
    }
    int d = reg_region_default(c, r->name, q, &v[q]);
    if (d < 0) return util_error_trace(UTIL_ERR_INPUT, __func__, __FILE__, __LINE__);
    if (d > 0) {
      out->from |= FSI_REGISTRY_FROM_DEFAULT;
      continue;
    }
    if (!s)
      return UTIL_ERROR(UTIL_ERR_INPUT, "solid region '%s' (tag %d) has no material: give [region %s] with young "
                        "(density and poisson default to 1.2 and 0.3); defaults exist only for wall0, wall1, ... "
                        "([wall] lists) and atheroma ([atheroma])", r->name, r->tag, r->name);
    if (q == 1) {
      reg_where(c, s->line, where, sizeof where);
      return UTIL_ERROR(UTIL_ERR_INPUT, "[region %s] %s: solid region '%s' has no default material, so young is "
                        "required; allowed: young = <Young's modulus, dyne/cm^2> in [region %s]", s->name, where,
                        r->name, s->name);
    }
    v[q] = sv[q], out->from |= FSI_REGISTRY_FROM_SECTION;
  }
  out->has_material = 1;
  int st = wall_material_init(v[1], v[2], v[0], &out->material);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  return UTIL_OK;
}

static int reg_region(const config *c, const mesh_region *r, fsi_registry_region_info *out) {
  memset(out, 0, sizeof *out);
  out->tag = r->tag, out->kind = r->kind;
  snprintf(out->name, sizeof out->name, "%s", r->name);
  const config_region *s = reg_region_section(c, r->name);
  if (r->kind == MESH_KIND_FLUID) {
    out->from = s ? FSI_REGISTRY_FROM_SECTION : 0;
    return UTIL_OK;
  }
  UTIL_CHECK(reg_region_material(c, r, s, out));
  return UTIL_OK;
}

/* ---- (3) boundaries ------------------------------------------------------------------------------ */

/* The effective settings of one face group while they are assembled. */
typedef struct {
  int condition;      /* CONFIG_COND_*, -1 = none yet */
  int auto_robin;     /* outer_wall default: robin if a Robin coefficient is > 0, else free */
  int waveform;
  double pressure, amplitude, duration, ks, cs, ramp, backflow;
  double flow, circle_tolerance; /* flow_rate: constant Q, circularity tolerance */
  double reference_pressure;     /* p_ref of the section's load ([fluid] or the section's) */
  int profile;                   /* flow_rate: CONFIG_PROFILE_* */
  int periodic;
  fsi_zerod_params zd; /* 0D outlets: the section's values (zd.given: their CONFIG_BOUNDARY_* bits) */
  int robin_components; /* CONFIG_ROBIN_ALL (memset default) | CONFIG_ROBIN_NORMAL */
  int backflow_form;
  double backflow_gradient;
  char file[CONFIG_PATH_MAX];
  char file_origin[2 * CONFIG_PATH_MAX + 256]; /* the key that gave `file` (messages) */
  int has_default;
} reg_bnd;

/* The default of a face group by name (registry.h); has_default = 0 for other names. */
static void reg_boundary_default(const config *c, const char *name, reg_bnd *e) {
  memset(e, 0, sizeof *e);
  e->condition = -1, e->waveform = CONFIG_WAVE_CONSTANT, e->has_default = 1, e->circle_tolerance = 0.02;
  e->backflow_gradient = FSI_BACKFLOW_GRADIENT_DEFAULT; /* every fluid group (fsi/backflow.h) */
  e->reference_pressure = c->fluid.reference_pressure; /* docs/registry.md "Reference pressure" */
  if (!strcmp(name, "inlet")) {
    static const int wave_of_type[3] = {CONFIG_WAVE_PULSE, CONFIG_WAVE_CSV, CONFIG_WAVE_SINE2}; /* CONFIG_INLET_* */
    e->condition = c->inlet.kind;
    e->waveform = c->inlet.type >= 0 && c->inlet.type <= 2 ? wave_of_type[c->inlet.type] : -1;
    e->amplitude = c->inlet.amplitude, e->duration = c->inlet.duration, e->periodic = c->inlet.periodic;
    e->ramp = c->inlet.ramp;
    e->backflow = c->inlet.backflow;
    snprintf(e->file, sizeof e->file, "%s", c->inlet.file);
    snprintf(e->file_origin, sizeof e->file_origin, "[inlet] file = %s", c->inlet.file);
  } else if (!strcmp(name, "outlet")) {
    e->condition = c->outlet.kind, e->pressure = c->outlet.pressure, e->backflow = c->outlet.backflow;
  } else if (!strcmp(name, "wall_inlet") || !strcmp(name, "wall_outlet")) {
    e->condition = CONFIG_COND_CLAMPED;
  } else if (!strcmp(name, "outer_wall")) {
    e->auto_robin = 1, e->ks = c->wall.robin_stiffness, e->cs = c->wall.robin_damping;
  } else {
    e->has_default = 0;
  }
}

/* A section that turns a pressure default (the inlet's [inlet] p(t)) into flow_rate: the default's
 * waveform keys describe p(t), not Q(t), so Q(t) takes only the section's keys (docs/registry.md
 * "Flow-rate sections"). */
static void reg_boundary_flow_reset(reg_bnd *e) {
  e->waveform = CONFIG_WAVE_CONSTANT, e->pressure = e->amplitude = e->duration = e->ramp = e->backflow = 0;
  e->periodic = 0, e->file[0] = '\0', e->file_origin[0] = '\0';
}

/* The section's given keys on top of the default. */
static void reg_boundary_apply(const config *c, const config_boundary *s, reg_bnd *e) {
  uint64_t set = s->set;
  if ((set & CONFIG_BOUNDARY_CONDITION) && s->condition == CONFIG_COND_FLOW_RATE && e->condition != CONFIG_COND_FLOW_RATE)
    reg_boundary_flow_reset(e);
  if (set & CONFIG_BOUNDARY_CONDITION) e->condition = s->condition, e->auto_robin = 0;
  if (set & CONFIG_BOUNDARY_PRESSURE) e->pressure = s->pressure;
  if (set & CONFIG_BOUNDARY_WAVEFORM) e->waveform = s->waveform;
  if (set & CONFIG_BOUNDARY_AMPLITUDE) e->amplitude = s->amplitude;
  if (set & CONFIG_BOUNDARY_DURATION) e->duration = s->duration;
  if (set & CONFIG_BOUNDARY_PERIODIC) e->periodic = s->periodic;
  if (set & CONFIG_BOUNDARY_RAMP) e->ramp = s->ramp;
  if (set & CONFIG_BOUNDARY_ROBIN_STIFFNESS) e->ks = s->robin_stiffness;
  if (set & CONFIG_BOUNDARY_ROBIN_DAMPING) e->cs = s->robin_damping;
  if (set & CONFIG_BOUNDARY_BACKFLOW) e->backflow = s->backflow;
  fsi_zerod_params_from_section(s, &e->zd);
  if (set & CONFIG_BOUNDARY_ROBIN_COMPONENTS) e->robin_components = s->robin_components;
  if (set & CONFIG_BOUNDARY_FLOW) e->flow = s->flow;
  if (set & CONFIG_BOUNDARY_PROFILE) e->profile = s->profile;
  if (set & CONFIG_BOUNDARY_CIRCLE_TOLERANCE) e->circle_tolerance = s->circle_tolerance;
  if (set & CONFIG_BOUNDARY_BACKFLOW_FORM) e->backflow_form = s->backflow_form;
  if (set & CONFIG_BOUNDARY_BACKFLOW_GRADIENT) e->backflow_gradient = s->backflow_gradient;
  if (set & CONFIG_BOUNDARY_REFERENCE_PRESSURE) e->reference_pressure = s->reference_pressure;
  if (set & CONFIG_BOUNDARY_FILE) {
    char where[CONFIG_PATH_MAX + 32];
    reg_where(c, s->line, where, sizeof where);
    snprintf(e->file, sizeof e->file, "%s", s->file);
    snprintf(e->file_origin, sizeof e->file_origin, "[boundary %.*s] file = %.*s %.*s", CONFIG_NAME_MAX, s->name,
             CONFIG_PATH_MAX, s->file, CONFIG_PATH_MAX + 32, where);
  }
}

/* Keys (CONFIG_BOUNDARY_* bits) that apply to a condition and waveform. */
static uint64_t reg_keys_applying(int condition, int waveform) {
  uint64_t a = CONFIG_BOUNDARY_CONDITION;
  if (condition == CONFIG_COND_ROBIN)
    a |= CONFIG_BOUNDARY_ROBIN_STIFFNESS | CONFIG_BOUNDARY_ROBIN_DAMPING | CONFIG_BOUNDARY_ROBIN_COMPONENTS;
  if (!fsi_registry_condition_is_fluid(condition)) return a;
  int flow = condition == CONFIG_COND_FLOW_RATE; /* Q(t) and its profile; backflow acts on no Dirichlet row */
  if (!flow) a |= CONFIG_BOUNDARY_BACKFLOW | CONFIG_BOUNDARY_BACKFLOW_FORM | CONFIG_BOUNDARY_BACKFLOW_GRADIENT;
  const fsi_zerod_kind *zk = fsi_zerod_kind_of_condition(condition);
  if (zk) a |= zk->keys;
  if (!flow) a |= CONFIG_BOUNDARY_REFERENCE_PRESSURE; /* the sections that load a pressure */
  if (zk && !zk->uses_waveform) return a; /* resistance, rcr: no p(t) */
  a |= CONFIG_BOUNDARY_WAVEFORM | CONFIG_BOUNDARY_RAMP;
  if (flow) a |= CONFIG_BOUNDARY_PROFILE | CONFIG_BOUNDARY_CIRCLE_TOLERANCE;
  if (waveform == CONFIG_WAVE_CONSTANT) a |= flow ? CONFIG_BOUNDARY_FLOW : CONFIG_BOUNDARY_PRESSURE;
  if (waveform == CONFIG_WAVE_PULSE || waveform == CONFIG_WAVE_SINE2) a |= CONFIG_BOUNDARY_AMPLITUDE | CONFIG_BOUNDARY_DURATION;
  if (waveform == CONFIG_WAVE_CSV) a |= CONFIG_BOUNDARY_FILE | CONFIG_BOUNDARY_PERIODIC;
  return a;
}

static const struct {
  uint64_t bit;
  const char *key, *use;
} REG_BKEYS[] = {
    {CONFIG_BOUNDARY_PRESSURE, "pressure", "condition normal_stress, total_pressure or coronary (its Pim) with waveform = constant"},
    {CONFIG_BOUNDARY_WAVEFORM, "waveform", "condition normal_stress, total_pressure, coronary or flow_rate"},
    {CONFIG_BOUNDARY_AMPLITUDE, "amplitude", "condition normal_stress, total_pressure coronary or flow_rate with waveform = pulse or sine2"},
    {CONFIG_BOUNDARY_DURATION, "duration", "condition normal_stress, total_pressure coronary or flow_rate with waveform = pulse or sine2"},
    {CONFIG_BOUNDARY_FILE, "file", "condition normal_stress, total_pressure coronary or flow_rate with waveform = csv"},
    {CONFIG_BOUNDARY_PERIODIC, "periodic", "condition normal_stress, total_pressure coronary or flow_rate with waveform = csv"},
    {CONFIG_BOUNDARY_RAMP, "ramp", "condition normal_stress, total_pressure, coronary or flow_rate"},
    {CONFIG_BOUNDARY_ROBIN_STIFFNESS, "robin_stiffness", "condition = robin"},
    {CONFIG_BOUNDARY_ROBIN_DAMPING, "robin_damping", "condition = robin"},
    {CONFIG_BOUNDARY_BACKFLOW, "backflow", "condition normal_stress, total_pressure, resistance, rcr or coronary"},
    {CONFIG_BOUNDARY_R, "r", "condition = resistance"},
    {CONFIG_BOUNDARY_PD, "pd", "condition = resistance or rcr"},
    {CONFIG_BOUNDARY_RP, "rp", "condition = rcr"},
    {CONFIG_BOUNDARY_C, "c", "condition = rcr"},
    {CONFIG_BOUNDARY_RD, "rd", "condition = rcr"},
    {CONFIG_BOUNDARY_P0, "p0", "condition = rcr or coronary"},
    {CONFIG_BOUNDARY_RA, "ra", "condition = coronary"},
    {CONFIG_BOUNDARY_RAM, "ram", "condition = coronary"},
    {CONFIG_BOUNDARY_RV, "rv", "condition = coronary"},
    {CONFIG_BOUNDARY_CA, "ca", "condition = coronary"},
    {CONFIG_BOUNDARY_CIM, "cim", "condition = coronary"},
    {CONFIG_BOUNDARY_PV, "pv", "condition = coronary"},
    {CONFIG_BOUNDARY_ROBIN_COMPONENTS, "robin_components", "condition = robin"},
    {CONFIG_BOUNDARY_FLOW, "flow", "condition = flow_rate with waveform = constant"},
    {CONFIG_BOUNDARY_PROFILE, "profile", "condition = flow_rate"},
    {CONFIG_BOUNDARY_CIRCLE_TOLERANCE, "circle_tolerance", "condition = flow_rate"},
    {CONFIG_BOUNDARY_BACKFLOW_FORM, "backflow_form", "condition normal_stress, total_pressure, resistance, rcr or coronary"},
    {CONFIG_BOUNDARY_BACKFLOW_GRADIENT, "backflow_gradient", "condition normal_stress, total_pressure, resistance, rcr or coronary"},
    {CONFIG_BOUNDARY_REFERENCE_PRESSURE, "reference_pressure", "condition normal_stress, total_pressure, resistance, rcr or coronary"},
};

/* A given key that the effective condition/waveform does not use is an error (a likely typo). */
static int reg_boundary_keys(const config *c, const config_boundary *s, const reg_bnd *e) {
  uint64_t extra = s->set & ~reg_keys_applying(e->condition, e->waveform);
  for (size_t i = 0; extra && i < sizeof REG_BKEYS / sizeof REG_BKEYS[0]; i++) {
    if (!(extra & REG_BKEYS[i].bit)) continue;
    char where[CONFIG_PATH_MAX + 32];
    reg_where(c, s->line, where, sizeof where);
    const fsi_zerod_kind *zk = fsi_zerod_kind_of_condition(e->condition);
    int fluid = fsi_registry_condition_is_fluid(e->condition) && (!zk || zk->uses_waveform);
    return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] %s: %s does not apply to condition = %s%s%s; allowed: %s only "
                      "with %s", s->name, where, REG_BKEYS[i].key, fsi_registry_condition_name(e->condition),
                      fluid ? ", waveform = " : "", fluid ? reg_wave_name(e->waveform) : "", REG_BKEYS[i].key,
                      REG_BKEYS[i].use);
  }
  return UTIL_OK;
}

/* The condition must exist and suit the group's kind. */
static int reg_boundary_condition(const config *c, const mesh_boundary *b, const config_boundary *s, reg_bnd *e) {
  char where[CONFIG_PATH_MAX + 32];
  if (e->auto_robin) e->condition = e->ks > 0 || e->cs > 0 ? CONFIG_COND_ROBIN : CONFIG_COND_FREE;
  if (e->condition < 0 && s && b->kind == MESH_KIND_FLUID) e->condition = CONFIG_COND_NORMAL_STRESS;
  if (e->condition < 0 && s) {
    reg_where(c, s->line, where, sizeof where);
    return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] %s: '%s' is a group of solid faces without a default condition; "
                      "allowed: condition = clamped, free or robin in [boundary %s]", s->name, where, b->name, s->name);
  }
  if (e->condition < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s' (tag %d, %s) has no boundary condition: give [boundary %s] "
                      "(condition, pressure, ...); defaults exist only for inlet, outlet, wall_inlet, wall_outlet, "
                      "outer_wall", b->name, b->tag, reg_kind_faces(b->kind), b->name);
  int want_fluid = b->kind == MESH_KIND_FLUID;
  if (fsi_registry_condition_is_fluid(e->condition) == want_fluid) return UTIL_OK;
  const char *allowed = want_fluid ? "normal_stress, total_pressure, resistance, rcr, coronary, flow_rate"
                                   : "clamped, free, robin";
  if (s && (s->set & CONFIG_BOUNDARY_CONDITION)) {
    reg_where(c, s->line, where, sizeof where);
    return UTIL_ERROR(UTIL_ERR_INPUT, "[boundary %s] %s: condition = %s is a %s-face condition but '%s' is a group "
                      "of %s; allowed on %s: %s", s->name, where, fsi_registry_condition_name(e->condition),
                      want_fluid ? "solid" : "fluid", b->name, reg_kind_faces(b->kind), reg_kind_faces(b->kind),
                      allowed);
  }
  return UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s' (tag %d) is a group of %s but its default condition %s is for %s; "
                    "allowed: give [boundary %s] condition = one of %s", b->name, b->tag, reg_kind_faces(b->kind),
                    fsi_registry_condition_name(e->condition), want_fluid ? "solid faces" : "fluid faces", b->name,
                    allowed);
}

/* p(t) of a fluid face group, Q(t) of a flow_rate one; a csv file that cannot be read is an input error
 * naming the key. */
static int reg_boundary_waveform(const mesh_boundary *b, const reg_bnd *e, fsi_registry_boundary_info *out) {
  if (!fsi_registry_condition_is_fluid(e->condition)) return UTIL_OK;
  int flow = e->condition == CONFIG_COND_FLOW_RATE;
  if (e->waveform == CONFIG_WAVE_CSV && !e->file[0])
    return UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s': waveform = csv but no file is given; allowed: file = <csv "
                      "with columns %s> in [boundary %s]%s", b->name, flow ? "time,flow (cm^3/s)" : "time,pressure",
                      b->name, !strcmp(b->name, "inlet") && !flow ? " or [inlet]" : "");
  fsi_waveform_params p = {.type = e->waveform, .value = flow ? e->flow : e->pressure, .amplitude = e->amplitude,
                           .duration = e->duration, .file = e->file, .periodic = e->periodic,
                           .ramp = e->ramp, .origin = e->file_origin, .quantity = flow ? "flow" : NULL,
                           /* the ramp of a pressure section starts from p_ref (waveform.h); Pim, Q: none */
                           .reference = fsi_registry_condition_is_pressure(e->condition) ? e->reference_pressure : 0.0};
  int st = fsi_waveform_init(&p, flow ? &out->flow : &out->pressure);
  if (st == UTIL_ERR_IO) { /* a data-file setting naming a missing file: an input error */
    char *msg = strdup(util_error_message());
    st = UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s': %s", b->name, msg ? msg : "cannot read the waveform file");
    free(msg);
    return st;
  }
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  return UTIL_OK;
}

static int reg_boundary(const config *c, const mesh_boundary *b, fsi_registry_boundary_info *out) {
  memset(out, 0, sizeof *out);
  out->tag = b->tag, out->kind = b->kind;
  snprintf(out->name, sizeof out->name, "%s", b->name);
  if (b->kind != MESH_KIND_FLUID && b->kind != MESH_KIND_SOLID)
    return UTIL_ERROR(UTIL_ERR_INPUT, "face group '%s' (tag %d) is not classified as fluid or solid faces "
                      "(mesh_classify_boundaries was not run)", b->name, b->tag);
  const config_boundary *s = reg_boundary_section(c, b->name);
  reg_bnd e;
  reg_boundary_default(c, b->name, &e);
  out->from = (e.has_default ? FSI_REGISTRY_FROM_DEFAULT : 0) | (s ? FSI_REGISTRY_FROM_SECTION : 0);
  if (s) reg_boundary_apply(c, s, &e);
  UTIL_CHECK(reg_boundary_condition(c, b, s, &e));
  if (s) UTIL_CHECK(reg_boundary_keys(c, s, &e));
  out->condition = e.condition;
  if (e.condition == CONFIG_COND_ROBIN)
    out->robin_stiffness = e.ks, out->robin_damping = e.cs, out->robin_components = e.robin_components;
  if (fsi_registry_condition_is_fluid(e.condition) && e.condition != CONFIG_COND_FLOW_RATE)
    out->backflow = e.backflow, out->backflow_form = e.backflow_form, out->backflow_gradient = e.backflow_gradient;
  if (fsi_registry_condition_is_fluid(e.condition) && e.condition != CONFIG_COND_FLOW_RATE)
    out->reference_pressure = e.reference_pressure;
  if (fsi_registry_condition_is_zerod(e.condition)) {
    char where[CONFIG_PATH_MAX + 32];
    reg_where(c, s ? s->line : 0, where, sizeof where);
    UTIL_CHECK(fsi_zerod_params_check(fsi_zerod_kind_of_condition(e.condition), b->name, where, &e.zd));
    out->zerod = e.zd;
  }
  if (e.condition == CONFIG_COND_FLOW_RATE) out->profile = e.profile, out->circle_tolerance = e.circle_tolerance;
  UTIL_CHECK(reg_boundary_waveform(b, &e, out));
  return UTIL_OK;
}

/* ---- (4) maps and the public functions ------------------------------------------------------------ */

/* Dense map tag -> entry over [0, max tag]. */
static int reg_map(const int *tags, size_t stride, int n, int *max, int **map) {
  *max = -1;
  for (int i = 0; i < n; i++) {
    int t = *(const int *)((const char *)tags + (size_t)i * stride);
    if (t < 0 || t > REG_TAG_LIMIT) return UTIL_ERROR(UTIL_ERR_INPUT, "tag %d outside [0, %d]", t, REG_TAG_LIMIT);
    if (t > *max) *max = t;
  }
  UTIL_ALLOC(*map, *max + 2);
  for (int t = 0; t <= *max + 1; t++) (*map)[t] = -1;
  for (int i = 0; i < n; i++) (*map)[*(const int *)((const char *)tags + (size_t)i * stride)] = i;
  return UTIL_OK;
}

static int reg_build(const config *c, const mesh_region *regions, int nregions, const mesh_boundary *bnd, int nbnd,
                     fsi_registry *r) {
  UTIL_CHECK(reg_check_region_sections(c, regions, nregions));
  UTIL_CHECK(reg_check_boundary_sections(c, bnd, nbnd));
  UTIL_CALLOC(r->region, nregions + 1);
  UTIL_CALLOC(r->boundary, nbnd + 1);
  for (int i = 0; i < nregions; i++, r->nregion++) UTIL_CHECK(reg_region(c, &regions[i], &r->region[i]));
  for (int i = 0; i < nbnd; i++, r->nboundary++) UTIL_CHECK(reg_boundary(c, &bnd[i], &r->boundary[i]));
  UTIL_CHECK(reg_map(&r->region[0].tag, sizeof *r->region, r->nregion, &r->region_tag_max, &r->region_of_tag));
  UTIL_CHECK(reg_map(&r->boundary[0].tag, sizeof *r->boundary, r->nboundary, &r->boundary_tag_max,
                     &r->boundary_of_tag));
  return UTIL_OK;
}

int fsi_registry_build(const config *c, const mesh_region *regions, int nregions, const mesh_boundary *bnd, int nbnd,
                       fsi_registry *out) {
  memset(out, 0, sizeof *out);
  int st = reg_build(c, regions, nregions, bnd, nbnd, out);
  if (st) {
    fsi_registry_free(out);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}

void fsi_registry_free(fsi_registry *r) {
  if (!r) return;
  for (int i = 0; r->boundary && i < r->nboundary; i++)
    fsi_waveform_free(&r->boundary[i].pressure), fsi_waveform_free(&r->boundary[i].flow);
  free(r->region), free(r->boundary), free(r->region_of_tag), free(r->boundary_of_tag);
  memset(r, 0, sizeof *r);
}

const fsi_registry_region_info *fsi_registry_region(const fsi_registry *r, int tag) {
  if (tag < 0 || tag > r->region_tag_max || !r->region_of_tag) return NULL;
  int i = r->region_of_tag[tag];
  return i < 0 ? NULL : &r->region[i];
}

const fsi_registry_boundary_info *fsi_registry_boundary(const fsi_registry *r, int tag) {
  if (tag < 0 || tag > r->boundary_tag_max || !r->boundary_of_tag) return NULL;
  int i = r->boundary_of_tag[tag];
  return i < 0 ? NULL : &r->boundary[i];
}

int fsi_registry_nregion(const fsi_registry *r) { return r->nregion; }
int fsi_registry_nboundary(const fsi_registry *r) { return r->nboundary; }

int fsi_registry_wall_material(const fsi_registry *r, int tag, wall_material *m) {
  const fsi_registry_region_info *e = fsi_registry_region(r, tag);
  if (!e) return UTIL_ERROR(UTIL_ERR_INPUT, "region tag %d is not in the registry (%d regions)", tag, r->nregion);
  if (!e->has_material)
    return UTIL_ERROR(UTIL_ERR_INPUT, "region '%s' (tag %d) is a fluid region: it has no wall material", e->name, tag);
  *m = e->material;
  return UTIL_OK;
}

/* A prescribed section pressure: normal_stress and total_pressure only (a 0D outlet's pressure follows from
 * its flow, fsi/zerod.h, the coronary's waveform is its Pim(t); a flow_rate section's is Q(t)). */
double fsi_registry_pressure(const fsi_registry_boundary_info *b, double t) {
  return fsi_registry_condition_is_pressure(b->condition) ? fsi_waveform_eval(&b->pressure, t) : 0.0;
}

double fsi_registry_pressure_step(const fsi_registry_boundary_info *b, double t0, double t1) {
  return fsi_registry_condition_is_pressure(b->condition) ? fsi_waveform_step(&b->pressure, t0, t1) : 0.0;
}

/* The gauge load p - p_ref of the step (docs/registry.md "Reference pressure"). */
double fsi_registry_load_step(const fsi_registry_boundary_info *b, double t0, double t1) {
  if (!fsi_registry_condition_is_pressure(b->condition)) return 0.0;
  return fsi_waveform_step(&b->pressure, t0, t1) - b->reference_pressure;
}

double fsi_registry_flow(const fsi_registry_boundary_info *b, double t) {
  return b->condition == CONFIG_COND_FLOW_RATE ? fsi_waveform_eval(&b->flow, t) : 0.0;
}

int fsi_registry_tags_match(const fsi_registry *r, const int *tags, int ntags, unsigned cond_mask) {
  for (int i = 0; i < ntags; i++) {
    const fsi_registry_boundary_info *b = fsi_registry_boundary(r, tags[i]);
    if (b && (cond_mask & FSI_REGISTRY_COND(b->condition))) return 1;
  }
  return 0;
}

static const char *reg_from(int from) {
  return from == (FSI_REGISTRY_FROM_SECTION | FSI_REGISTRY_FROM_DEFAULT) ? "section over default"
         : from == FSI_REGISTRY_FROM_SECTION                             ? "section"
         : from == FSI_REGISTRY_FROM_DEFAULT                             ? "default"
                                                                         : "-";
}

static void reg_log_boundary(const fsi_registry_boundary_info *b) {
  const fsi_waveform *w = &b->pressure;
  char zd[256];
  if (b->condition == CONFIG_COND_ROBIN)
    util_log(UTIL_LOG_INFO, "  boundary %-12s (tag %2d, %s): robin k_s %g c_s %g%s (%s)", b->name, b->tag,
             reg_kind_faces(b->kind), b->robin_stiffness, b->robin_damping,
             b->robin_components == CONFIG_ROBIN_NORMAL ? ", normal only" : "", reg_from(b->from));
  else if (fsi_registry_condition_is_zerod(b->condition)) {
    fsi_zerod_params_describe(fsi_zerod_kind_of_condition(b->condition), &b->zerod, zd, sizeof zd);
    util_log(UTIL_LOG_INFO, "  boundary %-12s (tag %2d, %s): %s%s, backflow %g, gradient %g (%s)", b->name, b->tag,
             reg_kind_faces(b->kind), zd, b->condition == CONFIG_COND_CORONARY ? ", Pim(t) from its waveform" : "",
             b->backflow, b->backflow_gradient, reg_from(b->from));
  }
  else if (!fsi_registry_condition_is_fluid(b->condition))
    util_log(UTIL_LOG_INFO, "  boundary %-12s (tag %2d, %s): %s (%s)", b->name, b->tag, reg_kind_faces(b->kind),
             fsi_registry_condition_name(b->condition), reg_from(b->from));
  else if (b->condition == CONFIG_COND_FLOW_RATE)
    util_log(UTIL_LOG_INFO, "  boundary %-12s (tag %2d, %s): flow_rate, waveform %s (Q %g cm^3/s, amplitude %g, "
             "duration %g, %d csv rows%s, ramp %g s), profile %s, circle_tolerance %g (%s)", b->name, b->tag,
             reg_kind_faces(b->kind), reg_wave_name(b->flow.type), b->flow.value, b->flow.amplitude, b->flow.duration,
             b->flow.n, b->flow.periodic ? ", periodic" : "", b->flow.ramp,
             b->profile >= 0 && b->profile <= CONFIG_PROFILE_PLUG ? REG_PROFILES[b->profile] : "?",
             b->circle_tolerance, reg_from(b->from));
  else
    util_log(UTIL_LOG_INFO, "  boundary %-12s (tag %2d, %s): %s, waveform %s (p %g, amplitude %g, duration %g, "
             "%d csv rows%s, ramp %g s), backflow %g %s, gradient %g (%s)", b->name, b->tag, reg_kind_faces(b->kind),
             fsi_registry_condition_name(b->condition), reg_wave_name(w->type), w->value, w->amplitude, w->duration,
             w->n, w->periodic ? ", periodic" : "", w->ramp, b->backflow,
             b->backflow_form == CONFIG_BACKFLOW_TANGENTIAL  ? "tangential"
             : b->backflow_form == CONFIG_BACKFLOW_REVERSED  ? "reversed"
                                                             : "inertial",
             b->backflow_gradient, reg_from(b->from));
}

void fsi_registry_log(const fsi_registry *r) {
  for (int i = 0; i < r->nregion; i++) {
    const fsi_registry_region_info *e = &r->region[i];
    if (!e->has_material)
      util_log(UTIL_LOG_INFO, "  region   %-12s (tag %2d, fluid)", e->name, e->tag);
    else
      util_log(UTIL_LOG_INFO, "  region   %-12s (tag %2d, solid): E %g, nu %g, rho %g (%s)", e->name, e->tag,
               e->material.E, e->material.nu, e->material.rho, reg_from(e->from));
  }
  for (int i = 0; i < r->nboundary; i++) {
    reg_log_boundary(&r->boundary[i]);
    if (r->boundary[i].reference_pressure != 0.0) /* docs/registry.md "Reference pressure" */
      util_log(UTIL_LOG_INFO, "  boundary %-12s reference_pressure %g dyne/cm^2: loaded with p - %g",
               r->boundary[i].name, r->boundary[i].reference_pressure, r->boundary[i].reference_pressure);
  }
}
