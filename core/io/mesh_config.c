/* The [mesh] keys as generator parameters (io/mesh_config.h). */
#include "io/mesh_config.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

/* The [mesh] fields shared by the tube and stenosis generators; the others keep their defaults. */
static void mesh_config_tube_fill(const config *c, mesh_tube_params *t) {
  t->radius = c->mesh.radius, t->length = c->mesh.length, t->nlayers = c->mesh.n_wall_layers;
  for (int k = 0; k < t->nlayers; k++) t->thickness[k] = c->mesh.wall_thickness[k];
  t->n_circ = c->mesh.n_circ, t->n_axial = c->mesh.n_axial, t->refinement = c->mesh.refinement;
  t->n_radial_lumen = c->mesh.n_radial_lumen, t->n_radial_layer = c->mesh.n_radial_layer;
}

void io_mesh_tube_params(const config *c, mesh_tube_params *p) {
  mesh_tube_params_default(p);
  mesh_config_tube_fill(c, p);
}

void io_mesh_stenosis_params(const config *c, mesh_stenosis_params *p) {
  mesh_stenosis_params_default(p);
  mesh_config_tube_fill(c, &p->tube);
  p->shape = c->mesh.type == CONFIG_MESH_STENTED ? MESH_STENOSIS_OUTWARD : MESH_STENOSIS_INWARD;
  p->plaque_center = c->mesh.plaque_center < 0 ? 0.5 * c->mesh.length : c->mesh.plaque_center;
  p->plaque_length = c->mesh.plaque_length, p->plaque_theta = c->mesh.plaque_theta;
  p->plaque_angle = c->mesh.plaque_angle, p->plaque_thickness = c->mesh.plaque_thickness;
  p->n_radial_plaque = c->mesh.n_radial_plaque;
  /* resolved stent (docs/mesh.md "Resolved stent"): fine axial cells over the struts' extent */
  p->refine_h = c->mesh.stent_h_axial, p->refine_ratio = c->mesh.stent_grading;
  p->refine_z0 = c->stent.start - c->stent.strut_width;
  p->refine_z1 = c->stent.start + c->stent.length + c->stent.strut_width;
  p->lumen_coarsening = c->mesh.lumen_coarsening;
}

/* ---- generator keys that do not apply to the mesh type (docs/mesh.md "Keys of each mesh type") ---- */
static const char *const TUBE_KEYS[] = {"radius", "length", "wall_thickness", "n_circ", "n_axial", "n_radial_lumen",
                                        "n_radial_layer", "refinement"};
static const char *const PLAQUE_KEYS[] = {"plaque_center", "plaque_length", "plaque_theta", "plaque_angle",
                                          "plaque_thickness", "n_radial_plaque"};

/* The value of [mesh] key in c and in the defaults d; 1 if they differ (the key was set). */
static int mesh_config_differs(const config *c, const config *d, const char *key, char *val, char *def, size_t n) {
  char name[64];
  snprintf(name, sizeof name, "mesh.%s", key);
  if (config_get(c, name, val, n) || config_get(d, name, def, n)) {
    util_error_clear();
    return 0;
  }
  int differs = strcmp(val, def) != 0;
  char *end;
  double v = strtod(val, &end);
  if (end != val && !*end) snprintf(val, n, "%.10g", v); /* 180, not 1.8e+02 */
  v = strtod(def, &end);
  if (end != def && !*end) snprintf(def, n, "%.10g", v);
  return differs;
}

/* The refusal of key = val with a mesh type that does not read it. */
static int mesh_config_refuse(const config *c, const char *key, const char *val, const char *def, int plaque) {
  if (c->mesh.type == CONFIG_MESH_GMSH)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] %s = %s: %s applies to the generated %s, not to the Gmsh mesh '%s' "
                      "(mesh.type = gmsh), and would be ignored; allowed: leave it out (default %s): the geometry and "
                      "resolution of a Gmsh mesh come from its .geo (re-mesh it, e.g. gmsh -3 -format msh41 CASE.geo)",
                      key, val, key, plaque ? "stenosis / stented tube" : "tube", c->mesh.file, def);
  return UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] %s = %s: %s applies to mesh.type = stenosis or stented, not to mesh.type "
                    "= tube, and would be ignored; allowed: leave it out (default %s), or set mesh.type = stenosis / "
                    "stented for a plaque", key, val, key, def);
}

int io_mesh_check_keys(const config *c) {
  int gmsh = c->mesh.type == CONFIG_MESH_GMSH, tube = c->mesh.type == CONFIG_MESH_TUBE;
  if (!gmsh && !tube) return UTIL_OK; /* stenosis / stented read every key; partitioned: fsi/case.c */
  config *d = util_calloc(1, sizeof *d);
  if (!d) return UTIL_ERROR(UTIL_ERR_MEMORY, "[mesh] key check: no memory");
  config_defaults(d);
  char val[256], def[256];
  int st = UTIL_OK;
  for (size_t k = 0; gmsh && !st && k < sizeof TUBE_KEYS / sizeof *TUBE_KEYS; k++) {
    if (!strcmp(TUBE_KEYS[k], "radius") && c->stent.enabled) continue; /* the stent's R (fsi/stent.h) */
    if (mesh_config_differs(c, d, TUBE_KEYS[k], val, def, sizeof val)) st = mesh_config_refuse(c, TUBE_KEYS[k], val, def, 0);
  }
  for (size_t k = 0; !st && k < sizeof PLAQUE_KEYS / sizeof *PLAQUE_KEYS; k++)
    if (mesh_config_differs(c, d, PLAQUE_KEYS[k], val, def, sizeof val)) st = mesh_config_refuse(c, PLAQUE_KEYS[k], val, def, 1);
  free(d);
  return st;
}
