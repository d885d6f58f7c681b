/* fsi case set-up from the data file: the global mesh (rank 0) from [mesh]; materials and boundary
 * conditions come from the registry (fsi/registry.h, docs/registry.md). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "io/mesh_config.h"
#include "memcheck.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

int fsi_case_build_mesh(const config *c, mesh *m) {
  memset(m, 0, sizeof *m);
  if (c->mesh.type == CONFIG_MESH_GMSH) {
    UTIL_CHECK(mesh_read_msh_checked(c->mesh.file, fsi_mem_check_msh, (void *)c, m)); /* memcheck.h */
    return UTIL_OK;
  }
  UTIL_CHECK(fsi_mem_check_tube(c)); /* before generating: docs/running.md "Memory check" */
  /* mesh.type = stenosis / stented: the tube keys plus the plaque keys (docs/mesh.md "Stenosis and stented
   * generators"); plaque_center < 0 means length / 2 (io/mesh_config.h). */
  if (c->mesh.type == CONFIG_MESH_STENOSIS || c->mesh.type == CONFIG_MESH_STENTED) {
    mesh_stenosis_params sp;
    io_mesh_stenosis_params(c, &sp);
    UTIL_CHECK(mesh_stenosis_create(&sp, m, NULL));
    return UTIL_OK;
  }
  mesh_tube_params p;
  io_mesh_tube_params(c, &p);
  UTIL_CHECK(mesh_tube_create(&p, m));
  return UTIL_OK;
}

