/* memcheck: memory estimate of a case before its mesh is built (memcheck.h; docs/running.md
 * "Memory check"). */
#include "memcheck.h"

#include <stdio.h>

#include "util/util.h"

void fsi_mem_estimate_mesh(double nv, double ntet, double fluid_fraction, int ranks, int node_ranks,
                           fsi_mem_estimate *e) {
  double f = fluid_fraction < 0 ? 0 : fluid_fraction > 1 ? 1 : fluid_fraction;
  double n2 = 2.0 * nv + ntet; /* P2 nodes: vertices + edges, edges ~ nv + ntet */
  e->dofs = f * (6.0 * n2 + nv) + (1.0 - f) * 3.0 * n2;
  e->dof_bytes = FSI_MEM_BYTES_PER_DOF * e->dofs;
  e->mesh_bytes = FSI_MEM_BYTES_PER_MESH_ENTITY * (nv + ntet);
  double share = ranks > 0 && node_ranks > 0 && node_ranks < ranks ? (double)node_ranks / ranks : 1.0;
  e->node_bytes = e->dof_bytes * share + e->mesh_bytes;
}

/* Counts of mesh_tube.c: N = n_circ r cells around, m = N/4 (core square), rings = (n_radial_lumen +
 * layers n_radial_layer) r, nz = n_axial r; section nodes (m+1)^2 + N rings, quads m^2 + N rings, each
 * quad 2 triangles, each triangle x layer 3 tets. */
void fsi_mem_tube_counts(const config *c, double *nv, double *ntet, double *fluid_fraction) {
  double r = c->mesh.refinement, N = c->mesh.n_circ * r, m = N / 4, nz = c->mesh.n_axial * r;
  double rl = c->mesh.n_radial_lumen * r, rw = (double)c->mesh.n_wall_layers * c->mesh.n_radial_layer * r;
  double n2d = (m + 1) * (m + 1) + N * (rl + rw), qf = m * m + N * rl, qs = N * rw;
  *nv = (nz + 1) * n2d;
  *ntet = 6.0 * (qf + qs) * nz;
  *fluid_fraction = qf / (qf + qs);
}

int fsi_mem_check(const fsi_mem_estimate *e, double phys_bytes, const char *source, const char *advice) {
  const double gib = 1024.0 * 1024.0 * 1024.0;
  util_log(UTIL_LOG_DEBUG, "memory estimate of %s: %.3g DoFs, %.3g GiB on the fullest node (machine: %.3g GiB)",
           source, e->dofs, e->node_bytes / gib, phys_bytes / gib);
  if (phys_bytes <= 0 || !(e->node_bytes > phys_bytes)) return UTIL_OK;
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "%s: the case needs about %.3g GiB (%.3g DoFs x %.0f KB per DoF on %d rank(s), %d per node, plus "
                    "%.3g GiB of mesh arrays) but this machine has %.3g GiB of physical memory; allowed: %s, or "
                    "mesh.memory_check = false to run anyway (docs/running.md \"Memory check\")",
                    source, e->node_bytes / gib, e->dofs, FSI_MEM_BYTES_PER_DOF / 1024, util_size(),
                    util_node_ranks(), e->mesh_bytes / gib, phys_bytes / gib, advice);
}

int fsi_mem_check_tube(const config *c) {
  if (!c->mesh.memory_check) return UTIL_OK;
  double nv, ntet, ff;
  fsi_mem_tube_counts(c, &nv, &ntet, &ff);
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh(nv, ntet, ff, util_size(), util_node_ranks(), &e);
  char source[160];
  snprintf(source, sizeof source, "memory check: [mesh] tube with refinement = %d (%.3g vertices, %.3g tets)",
           c->mesh.refinement, nv, ntet);
  UTIL_CHECK(fsi_mem_check(&e, (double)util_phys_memory(), source,
                           "a coarser tube (lower mesh.refinement, mesh.n_axial, mesh.n_circ, mesh.n_radial_lumen "
                           "or mesh.n_radial_layer)"));
  return UTIL_OK;
}

int fsi_mem_check_msh(void *config_user, int64_t nnode, int64_t nelem) {
  const config *c = config_user;
  if (!c->mesh.memory_check) return UTIL_OK;
  fsi_mem_estimate e; /* elements counted as tets; fluid fraction unknown from the header: 1/2 */
  fsi_mem_estimate_mesh((double)nnode, (double)nelem, 0.5, util_size(), util_node_ranks(), &e);
  char source[96];
  snprintf(source, sizeof source, "memory check: %lld nodes, %lld elements", (long long)nnode, (long long)nelem);
  UTIL_CHECK(fsi_mem_check(&e, (double)util_phys_memory(), source, "a coarser mesh in [mesh] file"));
  return UTIL_OK;
}
