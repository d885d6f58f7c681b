/* The [mesh] keys as generator parameters (io/mesh_config.h). */
#include "io/mesh_config.h"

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
