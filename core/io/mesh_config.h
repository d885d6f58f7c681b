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

#endif
