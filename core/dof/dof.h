/* dof: the distributed mesh, P1/P2 node numbering, node ownership, field maps and the monolithic
 * map (docs/parallel.md).
 *
 * P2 nodes. Global P2 node ids are the mesh vertices 0..nv-1, then the edges nv..nv+ne-1, edges
 * numbered in increasing (min vertex, max vertex) order (deterministic, partition independent).
 * Tet-local P2 order: vertices 0..3, then the midpoints of the edges (0,1),(1,2),(0,2),(0,3),(1,3),
 * (2,3) (the same table as fe_tet_edge in core/fe; replicated here so dof does not depend on fe).
 * Edge nodes sit at edge midpoints (affine geometry).
 *
 * Ownership. owner(node) = the smallest part id among the tets containing the node, the same for
 * every field. Hence the fluid velocity, wall displacement, mesh displacement and multiplier DoFs
 * of an interface node all live on one rank: the coupling blocks never cross ranks.
 *
 * Field numbering. A field's nodes are numbered contiguously per rank: rank r's owned field nodes
 * get consecutive ids after those of ranks < r, in increasing node gid order. DoF gid =
 * ncomp * field_node + comp (components interleaved per node). Owned maps are contiguous.
 *
 * Monolithic numbering: per-rank concatenation of the fields' owned blocks (rank 0: field 0, field
 * 1, ...; then rank 1 ...), so each field block is a contiguous slice of a monolithic local vector.
 *
 * Collective functions (all ranks of util_comm()) are marked [collective]; they agree on failure.
 */
#ifndef LAMINA_DOF_H
#define LAMINA_DOF_H

#include <stddef.h>
#include <stdint.h>

#include "la/la.h"
#include "mesh/mesh.h"

/* Region kind masks for fields and graphs. */
enum {
  DOF_KIND_FLUID = 1 << MESH_KIND_FLUID,
  DOF_KIND_SOLID = 1 << MESH_KIND_SOLID,
  DOF_KIND_BOTH = DOF_KIND_FLUID | DOF_KIND_SOLID
};

/* Node flags (dof_mesh.node_flags). Bit DOF_NODE_FACE(tag) is set when the node is one of the 6 P2
 * nodes of a boundary face with that LEGACY tag (MESH_FACE_INLET..MESH_FACE_OUTER, tag < MESH_FACE_NTAGS);
 * DOF_NODE_FACE(MESH_FACE_INTERFACE) marks Gamma. Named face tags (>= MESH_FACE_NAMED, e.g. Gmsh groups
 * "outlet_a") have no bit: ask dof_mesh_node_on_face / dof_mesh_node_faces, which cover every tag.
 * Kind bits are GLOBAL: set if any tet of that kind (on any rank) contains the node. DOF_NODE_RING is
 * set on Gamma nodes of a face with a legacy end tag (inlet, outlet, wall_inlet, wall_outlet) or with
 * any named tag (see mesh.h: ring). */
#define DOF_NODE_FACE(tag) (1 << (tag))
enum {
  DOF_NODE_FLUID = 1 << 8,    /* touched by a fluid tet */
  DOF_NODE_SOLID = 1 << 9,    /* touched by a solid tet */
  DOF_NODE_RING = 1 << 10,    /* on Gamma and on an inlet/outlet/wall-end face (Dirichlet both sides) */
  DOF_NODE_COUPLED = 1 << 11, /* on Gamma and not a ring node: carries a multiplier */
  DOF_NODE_VERTEX = 1 << 12   /* a mesh vertex (P1 node); edge-midpoint nodes lack it */
};

/* This rank's part of the mesh. Local tets are in increasing gid order; local nodes (all P2 nodes
 * of local tets) in increasing gid order, so node_gid is sorted. */
typedef struct dof_mesh {
  int rank, nparts;
  /* global counts (same on every rank) */
  int64_t nv, ne;             /* vertices, edges: P2 node count nnode_global = nv + ne */
  int64_t nnode_global, ntet_global, ntet_kind_global[2], nface_global, niface_global;
  int nregion;                /* region table copied from the global mesh (allocated, every rank) */
  mesh_region *region;
  int nboundary;              /* boundary table copied from the global mesh (allocated, every rank) */
  mesh_boundary *boundary;
  /* tets */
  int ntet;
  int64_t *tet_gid;           /* ntet global tet indices (sorted) */
  int *tet_region;            /* ntet region tags */
  int *tet_kind;              /* ntet MESH_KIND_* */
  int64_t *tet_node;          /* 10*ntet global P2 node ids, tet-local P2 order */
  int *tet_lnode;             /* 10*ntet local node indices */
  /* nodes */
  int nnode, nowned_node;     /* local nodes; how many of them this rank owns */
  int64_t *node_gid;          /* nnode, sorted */
  double *node_xyz;           /* 3*nnode */
  int *node_owner;            /* nnode owning rank */
  int *node_flags;            /* nnode DOF_NODE_* bits */
  /* (Added for the registry.) Face tags per local node, GLOBAL like the kind bits: the sorted distinct
   * tags of every tagged boundary face (on any rank) having the node among its 6 P2 nodes are
   * node_face_tag[node_face_start[l] .. node_face_start[l+1]); every tag, legacy or named. */
  int nnode_face;             /* entries of node_face_tag */
  int *node_face_start;       /* nnode + 1 */
  int *node_face_tag;
  /* tagged boundary faces of local tets (order: global face index = index in mesh.face) */
  int nface;
  int64_t *face_gid;          /* index in the global mesh face list */
  int *face_tet;              /* local tet */
  int *face_local;            /* local face 0..3 of that tet (face i opposite vertex i) */
  int *face_tag;              /* MESH_FACE_* */
  int64_t *face_node;         /* 6*nface global P2 ids: vertices in the tet's outward order (fe_tet_face),
                                 then edges (0,1),(1,2),(0,2) */
  int *face_lnode;            /* 6*nface local node indices */
  /* interface triangles whose SOLID tet is local (membrane terms are wall rows). Global order:
   * increasing sorted vertex triple (dof's own derivation: faces shared by a fluid and a solid tet). */
  int niface;
  int64_t *iface_gid;         /* global interface triangle index */
  int *iface_solid_tet;       /* local solid tet */
  int *iface_solid_face;      /* its local face index */
  int64_t *iface_fluid_tet_gid;
  int *iface_fluid_tet;       /* local index of the fluid tet, -1 if it lives on another rank */
  int64_t *iface_node;        /* 6*niface global P2 ids, normal (right-hand rule) from fluid into solid */
  int *iface_lnode;           /* 6*niface local node indices */
} dof_mesh;

/* [collective] Distribute the global mesh m (meaningful on rank 0 only; NULL allowed elsewhere)
 * partitioned by tet_part (rank 0; part ids in [0, util_size())). Rank 0 numbers the edges, computes
 * ownership, flags, per-node face tags and face-to-tet matches and sends every rank its part; the
 * region and boundary tables are broadcast. Named face tags must be in m's boundary table. An error
 * on rank 0 is reported on every rank. */
int dof_mesh_distribute(const mesh *m, const int *tet_part, dof_mesh *dm) __attribute__((warn_unused_result));
/* [collective] Partition (method "metis" or "block"; NULL = "metis") into util_size() parts with the
 * given imbalance tolerance (METIS only, e.g. 1.05) and distribute. */
int dof_mesh_build(const mesh *m_rank0, const char *method, double imbalance, dof_mesh *dm)
    __attribute__((warn_unused_result));
void dof_mesh_free(dof_mesh *dm);
/* Local index of a global P2 node id, -1 if not local (binary search). */
int dof_mesh_lnode(const dof_mesh *dm, int64_t gid);
/* (Added for the registry.) Face tags of local node l: count, and *tags points into node_face_tag
 * (sorted); 1 if the node lies on a face with tag `tag` (any rank's face), else 0. */
int dof_mesh_node_faces(const dof_mesh *dm, int l, const int **tags);
int dof_mesh_node_on_face(const dof_mesh *dm, int l, int tag);

/* ---- offline partitioning (docs/parallel.md "Offline partitioning") ------------------------------------
 * The parts of a global mesh built in one process, exactly as dof_mesh_distribute delivers them to the
 * ranks of a run on nparts ranks, and the pieces a reader needs to rebuild a part from its stored arrays
 * (core/dof/dof_part.h writes and reads them as HDF5). */

/* [serial] Partition m for nparts ranks as dof_mesh_build does (method "metis" or "block"; NULL = "metis";
 * the same partition_metis / partition_block call with the same imbalance), into tet_part (m->ntet). */
int dof_mesh_partition(const mesh *m, const char *method, int nparts, double imbalance, int *tet_part)
    __attribute__((warn_unused_result));
/* [serial] For r = 0 .. nparts-1: the dof_mesh rank r of an nparts-rank run holds after
 * dof_mesh_distribute(m, tet_part) (every member, local derivations included; rank = r, nparts), passed
 * to emit(user, r, part) and freed afterwards. Rank 0's global preprocessing runs once; one part is
 * held at a time. A non-zero status of emit stops the loop and is returned. */
typedef int (*dof_mesh_part_fn)(void *user, int part, const dof_mesh *dm);
int dof_mesh_parts(const mesh *m, const int *tet_part, int nparts, dof_mesh_part_fn emit, void *user)
    __attribute__((warn_unused_result));

/* The arrays of a dof_mesh: name, address of the pointer, element count (from the counts ntet, nnode,
 * nface, niface, nnode_face), element type, and whether it is stored (transported) or derived locally by
 * dof_mesh_finish. The table order is fixed (a format: core/dof/dof_part.c stores arrays by name). */
enum { DOF_MESH_I64 = 0, DOF_MESH_INT = 1, DOF_MESH_DBL = 2 };
#define DOF_MESH_MAX_ARRAYS 32
typedef struct dof_mesh_array {
  const char *name;
  void **ptr;
  size_t n;
  int type;   /* DOF_MESH_I64, DOF_MESH_INT, DOF_MESH_DBL */
  int stored; /* 1: part of what rank 0 sends (and a part file stores); 0: derived by dof_mesh_finish */
} dof_mesh_array;
/* Fills a[] (DOF_MESH_MAX_ARRAYS entries at most) and returns the count. */
int dof_mesh_arrays(dof_mesh *dm, dof_mesh_array a[DOF_MESH_MAX_ARRAYS]);
/* Bytes of one element of a DOF_MESH_* type. */
size_t dof_mesh_type_size(int type);
/* Allocate every array from the counts ntet, nnode, nface, niface, nnode_face. */
int dof_mesh_alloc(dof_mesh *dm) __attribute__((warn_unused_result));
/* The local derivations every rank does after receiving its part (nowned_node, the local node indices
 * tet_lnode, face_lnode, iface_lnode, iface_fluid_tet); needs rank and the stored arrays. A node of a
 * local element that is not local is UTIL_ERR_INTERNAL (a part file is checked before: dof_part.h). */
int dof_mesh_finish(dof_mesh *dm) __attribute__((warn_unused_result));

/* A P1 or P2 field with ncomp components on the nodes of the tets of some kinds, or on an explicit
 * node set. Local DoF layouts:
 *   owned vector:   owned lid = ncomp * (node_fid[l] - first_node) + comp
 *   overlap vector: overlap lid = ncomp * node_olid[l] + comp (all field nodes of local nodes, in
 *                   increasing node gid order). */
typedef struct dof_field {
  char name[32];
  int order;                 /* 1 (vertices only) or 2 */
  int ncomp;
  int kind_mask;             /* DOF_KIND_*; 0 for a node-set field */
  int64_t nglobal_nodes, first_node;
  int nowned_nodes, noverlap_nodes;
  int64_t nglobal;           /* DoFs */
  int nowned, noverlap;      /* DoFs */
  int64_t *node_fid;         /* per local node: field node id, -1 if the node is not in the field */
  int *node_olid;            /* per local node: index among overlap nodes, -1 if absent */
  int *owned_lnode;          /* nowned_nodes local node indices (increasing gid) */
  int *overlap_lnode;        /* noverlap_nodes local node indices (increasing gid) */
  double *owned_xyz;         /* 3*nowned_nodes coordinates of owned field nodes */
  la_map owned;              /* contiguous: gids ncomp*first_node .. + nowned - 1 */
  la_map overlap;            /* all field DoFs of local nodes */
  la_import import;          /* overlap <- owned */
} dof_field;

/* [collective] Field on the nodes of the tets whose kind is in kind_mask (P1: their vertices). A node
 * belongs to the field if ANY tet of those kinds on any rank contains it. */
__attribute__((warn_unused_result)) int dof_field_create(const dof_mesh *dm, const char *name, int order, int ncomp, int kind_mask, dof_field *f);
/* [collective] Field on an explicit set of P2 nodes: in_set[l] != 0 for local node l (consistent
 * across ranks for shared nodes: the owner's value decides; a disagreement is an error). */
__attribute__((warn_unused_result)) int dof_field_create_nodeset(const dof_mesh *dm, const char *name, int ncomp, const char *in_set, dof_field *f);
void dof_field_free(dof_field *f);
/* Global DoF id of (local node, component), -1 if the node is not in the field. */
int64_t dof_field_gid(const dof_field *f, int lnode, int comp);
/* Overlap-vector local index of (local node, component), -1 if absent. */
int dof_field_lid(const dof_field *f, int lnode, int comp);
/* DoF gids of local tet `tet`, node-major interleaved (node i comp c at ncomp*i + c) over the tet's
 * 10 P2 nodes (order 2 and node-set fields) or 4 vertices (order 1); -1 for nodes not in the field.
 * Returns the count (10*ncomp or 4*ncomp). */
int dof_field_tet_gids(const dof_field *f, const dof_mesh *dm, int tet, int64_t *gids);
/* 3*nowned_nodes coordinates of the owned field nodes (x0 y0 z0 x1 ...), in owned order. */
const double *dof_field_owned_xyz(const dof_field *f);

/* Monolithic map over nfields fields (u | p | d_s | lambda | d_f in lamina). */
typedef struct dof_mono {
  int nfields, nranks;
  la_map map;                /* contiguous monolithic map */
  int nlocal;                /* owned monolithic DoFs on this rank */
  int64_t nglobal, first;    /* global size; first monolithic gid of this rank */
  int *offset;               /* nfields+1: local offset of field f's block in a monolithic local vector */
  int64_t *field_first;      /* nfields*(nranks+1): first field gid owned by rank r (row f) */
  int64_t *block_first;      /* nfields*nranks: monolithic gid of the first DoF of field f on rank r */
} dof_mono;

/* [collective] Build the monolithic map; fields must have contiguous owned maps (dof fields do). */
__attribute__((warn_unused_result)) int dof_mono_create(const dof_field *const *fields, int nfields, dof_mono *mm);
/* Monolithic gid of field `field`'s DoF field_gid, for ANY field gid (owner found by binary search
 * in the allgathered per-rank ranges); -1 if out of range. */
int64_t dof_mono_gid(const dof_mono *mm, int field, int64_t field_gid);
void dof_mono_free(dof_mono *mm);

/* [collective] Create and finalise the graph of a block over tets: rows = rows-field DoFs (row map
 * rows->owned), columns = cols-field DoFs (domain map cols->owned), entries (row, col) for every pair
 * of DoFs of a local tet whose kind is in kind_mask (DoFs of nodes absent from a field are skipped). */
__attribute__((warn_unused_result)) int dof_graph_tets(const dof_mesh *dm, const dof_field *rows, const dof_field *cols, int kind_mask, la_graph *g);

#endif
