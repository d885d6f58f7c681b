/* memcheck: the memory estimate of a case, checked before the mesh is built (docs/running.md
 * "Memory check"; key mesh.memory_check). */
#ifndef LAMINA_FSI_MEMCHECK_H
#define LAMINA_FSI_MEMCHECK_H

#include <stdint.h>

#include "io/config.h"

/* Bytes per DoF of a run: measured 5.4-6.7 KB per DoF with the Cholesky factors of FaCSI's blocks
 * (bench/results/README.md); 8 KB leaves a margin. */
#define FSI_MEM_BYTES_PER_DOF 8192.0
/* Factor on FSI_MEM_BYTES_PER_DOF when S or G use cholesky_schur on more than one rank: the factors split
 * over the ranks plus the interface Schur complement and its factor need 8.28 instead of 6.92 GB on 2 ranks
 * at refinement 5 (docs/facsi.md "Why these defaults"). */
#define FSI_MEM_SCHUR_FACTOR 1.2
#define FSI_MEM_AUTO_EXACT_RANKS 2 /* auto = cholesky_schur up to this many ranks (precond/subsolver.h FACSI_AUTO_MAX_RANKS) */
/* Bytes per vertex and per tetrahedron of the global mesh on rank 0 (coordinates, connectivity, tags,
 * the partitioner's graph). */
#define FSI_MEM_BYTES_PER_MESH_ENTITY 64.0
/* Bytes every rank needs whatever its share (MPI, Trilinos, hypre, HDF5 and the program): measured 55-63 MB
 * peak per rank at refinement 1 on 64 ranks (175 DoFs per rank), 48 MB taken (docs/running.md "Memory
 * check"). */
#define FSI_MEM_BYTES_PER_RANK (48.0 * 1048576.0)

typedef struct {
  double dofs;        /* estimated DoFs of the five fields */
  double solid_dofs;  /* of which d_s (the rows of S); the fluid's d_f rows of G are dofs - solid - u - p */
  double dof_bytes;   /* bytes per DoF (fsi_mem_bytes_per_dof) x dofs, over all ranks */
  double mesh_bytes;  /* global mesh on rank 0 */
  double base_bytes;  /* FSI_MEM_BYTES_PER_RANK x the ranks of the fullest node */
  double rank0_bytes; /* exact S/G factors that end on rank 0 beyond its share (fsi_mem_add_rank0), else 0 */
  double node_bytes;  /* the most any node holds: dof_bytes x node_ranks / ranks + mesh + base + rank0 */
} fsi_mem_estimate;

/* Estimate for a mesh of nv vertices and ntet tetrahedra, a fraction fluid_fraction of them fluid, run
 * on `ranks` ranks with at most node_ranks on one node, at bytes_per_dof per DoF. P2 nodes ~ nv + edges ~
 * 2 nv + ntet (Euler's formula with ~2 faces per tet); fluid P2 nodes carry u and d_f (3 + 3), fluid
 * vertices p, solid P2 nodes d_s (3). Counts are doubles: the estimate must not overflow for absurd keys. */
void fsi_mem_estimate_mesh(double nv, double ntet, double fluid_fraction, int ranks, int node_ranks,
                           double bytes_per_dof, fsi_mem_estimate *e);
/* Rank 0's excess when S or G is solved by a factor that ends on rank 0 on more than
 * FSI_MEM_AUTO_EXACT_RANKS ranks (`cholesky`, or `cholesky_schur` named explicitly): the serial factor, by
 * core/la's la_chol_estimate_bytes, the estimate FaCSI's `auto` uses (docs/facsi.md "auto"). Added to e->rank0_bytes and e->node_bytes. */
void fsi_mem_add_rank0(const config *c, int ranks, fsi_mem_estimate *e);
/* Bytes per DoF of c's S and G solvers on `ranks` ranks: FSI_MEM_BYTES_PER_DOF, times FSI_MEM_SCHUR_FACTOR
 * when [facsi] structure_solver or geometry_solver is cholesky_schur and ranks > 1 (on 1 rank it is the
 * plain factor). */
double fsi_mem_bytes_per_dof(const config *c, int ranks);
/* Vertices, tets and fluid fraction of the built-in tube from the [mesh] keys (mesh_tube.c's counts). */
void fsi_mem_tube_counts(const config *c, double *nv, double *ntet, double *fluid_fraction);
/* UTIL_ERR_INPUT if e->node_bytes exceeds phys_bytes (> 0; 0 = unknown: no check); the message gives
 * the estimate, the memory and `advice` (which keys to change). */
__attribute__((warn_unused_result)) int fsi_mem_check(const fsi_mem_estimate *e, double phys_bytes,
                                                      const char *source, const char *advice);
/* The check of a case before its mesh is built, if mesh.memory_check: the tube from its keys; the
 * Gmsh file from its $Nodes/$Elements header counts (fsi_mem_check_msh as mesh_read_msh_checked's
 * callback, user = the config). Machine memory: util_phys_memory(). */
__attribute__((warn_unused_result)) int fsi_mem_check_tube(const config *c);
__attribute__((warn_unused_result)) int fsi_mem_check_msh(void *config_user, int64_t nnode, int64_t nelem);

#endif
