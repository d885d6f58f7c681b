/* memcheck: memory estimate of a case before its mesh is built (memcheck.h; docs/running.md
 * "Memory check"). */
#include "memcheck.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "la/la_chol.h"
#include "util/util.h"

void fsi_mem_estimate_mesh(double nv, double ntet, double fluid_fraction, int ranks, int node_ranks,
                           double bytes_per_dof, fsi_mem_estimate *e) {
  double f = fluid_fraction < 0 ? 0 : fluid_fraction > 1 ? 1 : fluid_fraction;
  double n2 = 2.0 * nv + ntet; /* P2 nodes: vertices + edges, edges ~ nv + ntet */
  e->dofs = f * (6.0 * n2 + nv) + (1.0 - f) * 3.0 * n2;
  e->solid_dofs = (1.0 - f) * 3.0 * n2;
  e->dof_bytes = bytes_per_dof * e->dofs;
  e->mesh_bytes = FSI_MEM_BYTES_PER_MESH_ENTITY * (nv + ntet);
  double share = ranks > 0 && node_ranks > 0 && node_ranks < ranks ? (double)node_ranks / ranks : 1.0;
  int on_node = node_ranks > 0 && (ranks <= 0 || node_ranks < ranks) ? node_ranks : (ranks > 0 ? ranks : 1);
  e->base_bytes = FSI_MEM_BYTES_PER_RANK * on_node;
  e->rank0_bytes = 0;
  e->node_bytes = e->dof_bytes * share + e->mesh_bytes + e->base_bytes;
}

/* Named exact factors on more ranks than auto would use them (see memcheck.h). */
static int mem_gathers_on_rank0(const char *kind, int ranks) {
  return ranks > FSI_MEM_AUTO_EXACT_RANKS && (!strcmp(kind, "cholesky") || !strcmp(kind, "cholesky_schur"));
}

void fsi_mem_add_rank0(const config *c, int ranks, fsi_mem_estimate *e) {
  double ns = e->solid_dofs, ng = (e->dofs - e->solid_dofs) * 3.0 / 7.0; /* fluid: u 3 + d_f 3 + p ~1 per node */
  double x = 0;
  if (mem_gathers_on_rank0(c->facsi.structure.solver, ranks)) x += la_chol_estimate_bytes((int64_t)ns, 1);
  if (mem_gathers_on_rank0(c->facsi.geometry.solver, ranks)) x += la_chol_estimate_bytes((int64_t)ng, 3);
  e->rank0_bytes += x;
  e->node_bytes += x;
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

/* Block solver `kind` on `ranks` ranks is the substructured Cholesky: named, or auto on at most
 * FSI_MEM_AUTO_EXACT_RANKS ranks (the rule of precond/subsolver.h facsi_sub_resolve, docs/facsi.md "auto";
 * fsi does not link precond: test subsolver's _Static_assert keeps the two rank counts equal). */
static int mem_is_schur(const char *kind, int ranks) {
  return !strcmp(kind, "cholesky_schur") || (!strcmp(kind, "auto") && ranks <= FSI_MEM_AUTO_EXACT_RANKS);
}

double fsi_mem_bytes_per_dof(const config *c, int ranks) {
  int schur = mem_is_schur(c->facsi.structure.solver, ranks) || mem_is_schur(c->facsi.geometry.solver, ranks);
  return FSI_MEM_BYTES_PER_DOF * (schur && ranks > 1 ? FSI_MEM_SCHUR_FACTOR : 1.0);
}

/* The advice of a refusal, with the gathered factors named when cholesky_schur raised the estimate. */
static void mem_advice(const config *c, const char *coarser, char *out, size_t n) {
  if (fsi_mem_bytes_per_dof(c, util_size()) > FSI_MEM_BYTES_PER_DOF)
    snprintf(out, n, "%s, facsi.structure_solver = cholesky and facsi.geometry_solver = cholesky (gathered factors: "
             "about %.0f %% less memory in all)", coarser, 100.0 * (1.0 - 1.0 / FSI_MEM_SCHUR_FACTOR));
  else
    snprintf(out, n, "%s", coarser);
}

int fsi_mem_check(const fsi_mem_estimate *e, double phys_bytes, const char *source, const char *advice) {
  const double gib = 1024.0 * 1024.0 * 1024.0;
  util_log(UTIL_LOG_DEBUG, "memory estimate of %s: %.3g DoFs, %.3g GiB on the fullest node (machine: %.3g GiB)",
           source, e->dofs, e->node_bytes / gib, phys_bytes / gib);
  if (phys_bytes <= 0 || !(e->node_bytes > phys_bytes)) return UTIL_OK;
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "%s: the case needs about %.3g GiB (%.3g DoFs x %.1f KB per DoF on %d rank(s), %d per node, plus "
                    "%.3g GiB of mesh arrays, %.3g GiB of per-rank base and %.3g GiB of factors on rank 0) but this "
                    "machine has %.3g GiB of physical memory; allowed: %s, or mesh.memory_check = false to run anyway "
                    "(docs/running.md \"Memory check\")",
                    source, e->node_bytes / gib, e->dofs, e->dofs > 0 ? e->dof_bytes / e->dofs / 1024 : 0.0, util_size(),
                    util_node_ranks(), e->mesh_bytes / gib, e->base_bytes / gib, e->rank0_bytes / gib,
                    phys_bytes / gib, advice);
}

int fsi_mem_check_tube(const config *c) {
  if (!c->mesh.memory_check) return UTIL_OK;
  double nv, ntet, ff;
  fsi_mem_tube_counts(c, &nv, &ntet, &ff);
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh(nv, ntet, ff, util_size(), util_node_ranks(), fsi_mem_bytes_per_dof(c, util_size()), &e);
  fsi_mem_add_rank0(c, util_size(), &e);
  char source[160], advice[320];
  snprintf(source, sizeof source, "memory check: [mesh] tube with refinement = %d (%.3g vertices, %.3g tets)",
           c->mesh.refinement, nv, ntet);
  mem_advice(c, "a coarser tube (lower mesh.refinement, mesh.n_axial, mesh.n_circ, mesh.n_radial_lumen or "
             "mesh.n_radial_layer)", advice, sizeof advice);
  UTIL_CHECK(fsi_mem_check(&e, (double)util_phys_memory(), source, advice));
  return UTIL_OK;
}

int fsi_mem_check_msh(void *config_user, int64_t nnode, int64_t nelem) {
  const config *c = config_user;
  if (!c->mesh.memory_check) return UTIL_OK;
  fsi_mem_estimate e; /* elements counted as tets; fluid fraction unknown from the header: 1/2 */
  fsi_mem_estimate_mesh((double)nnode, (double)nelem, 0.5, util_size(), util_node_ranks(),
                        fsi_mem_bytes_per_dof(c, util_size()), &e);
  fsi_mem_add_rank0(c, util_size(), &e);
  char source[96], advice[320];
  snprintf(source, sizeof source, "memory check: %lld nodes, %lld elements", (long long)nnode, (long long)nelem);
  mem_advice(c, "a coarser mesh in [mesh] file", advice, sizeof advice);
  UTIL_CHECK(fsi_mem_check(&e, (double)util_phys_memory(), source, advice));
  return UTIL_OK;
}
