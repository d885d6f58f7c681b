/* fsi case set-up from the data file: the global mesh (rank 0) from [mesh]; materials and boundary
 * conditions come from the registry (fsi/registry.h, docs/registry.md). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "memcheck.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* mesh.type = stenosis / stented: the tube keys plus the plaque keys (docs/mesh.md "Stenosis and stented
 * generators"); plaque_center < 0 means length / 2. */
static int case_build_stenosis(const config *c, mesh *m) {
  mesh_stenosis_params p;
  mesh_stenosis_params_default(&p);
  mesh_tube_params *t = &p.tube;
  t->radius = c->mesh.radius, t->length = c->mesh.length, t->nlayers = c->mesh.n_wall_layers;
  for (int k = 0; k < t->nlayers; k++) t->thickness[k] = c->mesh.wall_thickness[k];
  t->n_circ = c->mesh.n_circ, t->n_axial = c->mesh.n_axial, t->refinement = c->mesh.refinement;
  t->n_radial_lumen = c->mesh.n_radial_lumen, t->n_radial_layer = c->mesh.n_radial_layer;
  p.shape = c->mesh.type == CONFIG_MESH_STENTED ? MESH_STENOSIS_OUTWARD : MESH_STENOSIS_INWARD;
  p.plaque_center = c->mesh.plaque_center < 0 ? 0.5 * c->mesh.length : c->mesh.plaque_center;
  p.plaque_length = c->mesh.plaque_length, p.plaque_theta = c->mesh.plaque_theta;
  p.plaque_angle = c->mesh.plaque_angle, p.plaque_thickness = c->mesh.plaque_thickness;
  p.n_radial_plaque = c->mesh.n_radial_plaque;
  UTIL_CHECK(mesh_stenosis_create(&p, m, NULL));
  return UTIL_OK;
}

int fsi_case_build_mesh(const config *c, mesh *m) {
  memset(m, 0, sizeof *m);
  if (c->mesh.type == CONFIG_MESH_GMSH) {
    UTIL_CHECK(mesh_read_msh_checked(c->mesh.file, fsi_mem_check_msh, (void *)c, m)); /* memcheck.h */
    return UTIL_OK;
  }
  UTIL_CHECK(fsi_mem_check_tube(c)); /* before generating: docs/running.md "Memory check" */
  if (c->mesh.type == CONFIG_MESH_STENOSIS || c->mesh.type == CONFIG_MESH_STENTED) {
    UTIL_CHECK(case_build_stenosis(c, m));
    return UTIL_OK;
  }
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.radius = c->mesh.radius;
  p.length = c->mesh.length;
  p.nlayers = c->mesh.n_wall_layers;
  for (int k = 0; k < p.nlayers; k++) p.thickness[k] = c->mesh.wall_thickness[k];
  p.n_circ = c->mesh.n_circ;
  p.n_axial = c->mesh.n_axial;
  p.n_radial_lumen = c->mesh.n_radial_lumen;
  p.n_radial_layer = c->mesh.n_radial_layer;
  p.refinement = c->mesh.refinement;
  UTIL_CHECK(mesh_tube_create(&p, m));
  return UTIL_OK;
}

