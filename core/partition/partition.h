/* partition: element partitioning of the global mesh for the distributed solver (docs/parallel.md).
 *
 * Every function works on the global mesh (rank 0 in practice; nothing here is collective) and
 * writes one part id in [0, nparts) per tet. The METIS partition balances TWO constraints at
 * once, fluid work and solid work (docs/parallel.md "Partitioning"): tet vertex weights are (1,0) for fluid
 * tets and (0,1) for solid tets, so every block of the block preconditioner is balanced.
 */
#ifndef LAMINA_PARTITION_H
#define LAMINA_PARTITION_H

#include "mesh/mesh.h"

/* METIS k-way partition of the element dual graph (tets adjacent through a shared face) with two
 * balance constraints (fluid, solid) and load imbalance tolerance `imbalance` per constraint
 * (max part weight / average weight, e.g. 1.05; must be >= 1; METIS ubvec). A constraint with zero
 * total weight (mesh without solid, or without fluid) is dropped. nparts == 1: all zeros without
 * calling METIS. A METIS failure returns UTIL_ERR_LIBRARY naming the METIS status code. */
__attribute__((warn_unused_result)) int partition_metis(const mesh *m, int nparts, double imbalance, int *tet_part);

/* Contiguous split balanced per kind: the fluid tets, in tet index order, are cut into nparts
 * consecutive chunks of sizes differing by at most one; the solid tets likewise. Cheap, no
 * communication-volume optimisation; a fallback and a reference for tests. */
__attribute__((warn_unused_result)) int partition_block(const mesh *m, int nparts, int *tet_part);

/* Balance of a partition per constraint: imb[k] = max_p W_k(p) / (W_k / nparts), k = 0 fluid,
 * 1 solid (1.0 = perfect; 1.0 too when the kind is absent). Errors on a part id out of range. */
__attribute__((warn_unused_result)) int partition_balance(const mesh *m, const int *tet_part, int nparts, double imb[2]);

/* Kind (MESH_KIND_FLUID / MESH_KIND_SOLID) of every tet from the mesh's region table; an unknown
 * region tag is an error naming the tet. kind has m->ntet entries. */
__attribute__((warn_unused_result)) int partition_tet_kinds(const mesh *m, int *kind);

/* Edge cut of a partition: the number of dual-graph edges (pairs of tets sharing a face) whose two
 * tets lie in different parts. For a partition returned by partition_metis this is the METIS
 * objective value objval (edge cut with unit edge weights). Errors on a part id out of range. */
int partition_edge_cut(const mesh *m, const int *tet_part, int nparts, int64_t *cut)
    __attribute__((warn_unused_result));

/* Owner of P2 node `node` (its global id: vertices, then nv + edge id) from the smallest and largest part
 * among the tets that contain it (docs/parallel.md "Ownership rule"): pmin when they are equal, else pmin
 * or pmax by the top bit of a multiplicative hash of the node id, so the nodes on a part boundary split
 * about evenly between its two sides (owner = pmin gave the lower part all of them: 53-54 % of the DoFs
 * on 2 ranks). Depends on the node and the partition only, not on the rank that asks. */
int partition_node_owner(int64_t node, int pmin, int pmax);

#endif
