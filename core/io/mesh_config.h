/* mesh_config: the [mesh] keys of the data file as generator parameters (core/mesh), for every program
 * that builds a case's mesh: fsi_case_build_mesh (fsi/case.c) and `lamina partition`
 * (apps/cmd_partition.c, also linked without lamina_fsi). core/mesh knows nothing of config; this file
 * is the one place that maps one to the other. */
#ifndef LAMINA_IO_MESH_CONFIG_H
#define LAMINA_IO_MESH_CONFIG_H

#include "io/config.h"
#include "mesh/mesh.h"

/* mesh.type = tube: mesh_tube_params_default, then radius, length, the wall layers and thicknesses, the
 * cell counts and the refinement from [mesh]. */
void io_mesh_tube_params(const config *c, mesh_tube_params *p);

/* mesh.type = stenosis / stented: mesh_stenosis_params_default, then the tube keys plus the plaque keys
 * (docs/mesh.md "Stenosis and stented generators"); shape inward for stenosis, outward for stented;
 * plaque_center < 0 means length / 2. */
void io_mesh_stenosis_params(const config *c, mesh_stenosis_params *p);

/* A generator key is never silently ignored (docs/mesh.md "Keys of each mesh type"): with mesh.type = gmsh
 * every tube and plaque key ([mesh] radius, length, wall_thickness, n_circ, n_axial, n_radial_lumen,
 * n_radial_layer, refinement, plaque_*, n_radial_plaque; radius is allowed with [stent] enabled, whose
 * lumen radius it is), with mesh.type = tube every plaque key, whose value differs from its default, is
 * UTIL_ERR_INPUT naming the key, its value, the mesh type and what to do. stenosis / stented read every
 * key; partitioned meshes are checked against their manifest (fsi/case.c). */
__attribute__((warn_unused_result)) int io_mesh_check_keys(const config *c);

#endif
