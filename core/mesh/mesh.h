/* mesh: the global tetrahedral mesh with element region tags and boundary-face tags, and the two
 * name tables that give those tags a meaning (docs/mesh.md, docs/registry.md).
 *
 * One mesh carries fluid and solid (docs/mesh.md). The mesh stores straight (affine) 4-node
 * tetrahedra; P2 nodes are edge midpoints created by the dof module. Every tet is positively
 * oriented: det[x1-x0, x2-x0, x3-x0] > 0.
 *
 * Region table (region[], any number of entries): tag used in tet_region, kind (fluid or solid), name.
 * The tube generator uses MESH_REGION_FLUID "fluid" for the lumen and MESH_REGION_WALL + k "wallk"
 * for wall layer k (k = 0 innermost). The Gmsh reader turns EVERY physical volume name into a region:
 * the legacy names keep their legacy tags ("fluid" = MESH_REGION_FLUID, "wall" = "wall0" and
 * "wall1".."wall9" = MESH_REGION_WALL + k, "atheroma" = MESH_REGION_ATHEROMA); any other name gets
 * the next tag from MESH_REGION_NAMED on (in the order the names first appear in $Elements). Kind of a
 * Gmsh region: fluid if the name is "fluid" or starts with "fluid" or "lumen", else solid.
 *
 * Boundary table (boundary[], any number of entries): face tag used in face_tag, kind (MESH_KIND_FLUID
 * for a group of fluid-tet faces, MESH_KIND_SOLID for solid-tet faces), triangle count, name. Legacy
 * tags MESH_FACE_INLET..MESH_FACE_OUTER are named "inlet", "outlet", "wall_inlet", "wall_outlet",
 * "outer_wall" (the tube generator's faces; the same Gmsh physical surface names keep these tags).
 * Any other Gmsh physical surface name becomes a group with the next tag from MESH_FACE_NAMED on.
 * A group whose triangles lie on both fluid and solid tets is an error naming the group.
 *
 * The interface Gamma (fluid-solid shared faces, oriented with the normal pointing out of the fluid)
 * is derived by mesh_derive_interface and stored separately (iface); it is never a face group.
 */
#ifndef LAMINA_MESH_H
#define LAMINA_MESH_H

#include <stdint.h>

#define MESH_NAME_MAX 64 /* capacity of region and boundary names, with the NUL */
#define MESH_STATS_NREGION 16 /* mesh_stats.volume_region covers the first 16 table entries */

enum {
  MESH_REGION_FLUID = 1,
  MESH_REGION_ATHEROMA = 9,
  MESH_REGION_WALL = 10,  /* + layer index */
  MESH_REGION_NAMED = 32  /* first tag of a Gmsh region with a non-legacy name */
};
/* MESH_KIND_NONE: a boundary group not classified yet (mesh_classify_boundaries sets the kind). */
enum { MESH_KIND_NONE = -1, MESH_KIND_FLUID = 0, MESH_KIND_SOLID = 1 };
enum {
  MESH_FACE_NONE = 0,
  MESH_FACE_INLET = 1,       /* fluid inlet section (z = 0 for the tube) */
  MESH_FACE_OUTLET = 2,      /* fluid outlet section (z = L) */
  MESH_FACE_WALL_INLET = 3,  /* wall end annulus at the inlet (clamped) */
  MESH_FACE_WALL_OUTLET = 4, /* wall end annulus at the outlet (clamped) */
  MESH_FACE_OUTER = 5,       /* outer wall surface (traction-free or Robin) */
  MESH_FACE_INTERFACE = 6,   /* Gamma: derived, never read from a file */
  MESH_FACE_NTAGS = 7,        /* number of legacy tags (sizes of the mesh_stats per-tag arrays) */
  MESH_FACE_NAMED = 7         /* first tag of a Gmsh surface group with a non-legacy name */
};

typedef struct {
  int tag;                  /* value used in tet_region */
  int kind;                 /* MESH_KIND_FLUID or MESH_KIND_SOLID */
  char name[MESH_NAME_MAX]; /* "fluid", "wall0", "atheroma", "media", ... */
} mesh_region;

typedef struct {
  int tag;                  /* value used in face_tag (never MESH_FACE_NONE or MESH_FACE_INTERFACE) */
  int kind;                 /* MESH_KIND_FLUID (fluid face), MESH_KIND_SOLID (solid face), MESH_KIND_NONE */
  int64_t nface;            /* triangles with this tag (set by mesh_classify_boundaries) */
  char name[MESH_NAME_MAX]; /* "inlet", "outer_wall", "outlet_b", ... */
} mesh_boundary;

typedef struct mesh {
  int64_t nv;            /* number of vertices */
  double *xyz;           /* 3*nv coordinates (cm) */
  int64_t ntet;          /* number of tetrahedra */
  int64_t *tet;          /* 4*ntet vertex indices, positively oriented */
  int *tet_region;       /* ntet region tags */
  int64_t nface;         /* tagged boundary faces */
  int64_t *face;         /* 3*nface vertex indices, normal (right-hand rule) points out of the domain */
  int *face_tag;         /* nface face tags (legacy MESH_FACE_* or named >= MESH_FACE_NAMED) */
  int nregion;           /* region table (allocated; mesh_add_region) */
  mesh_region *region;
  int nboundary;         /* boundary table (allocated; mesh_add_boundary, mesh_classify_boundaries) */
  mesh_boundary *boundary;
  /* derived by mesh_derive_interface (called by the generators and readers): */
  int64_t niface;        /* interface triangles (fluid-solid shared faces) */
  int64_t *iface;        /* 3*niface vertices, normal points from fluid into solid */
  int64_t *iface_tet;    /* 2*niface: (fluid tet, solid tet) owning each interface face */
  char *ring;            /* nv flags: 1 if the vertex lies on Gamma and on an end section: a face with
                            tag MESH_FACE_INLET/OUTLET/WALL_INLET/WALL_OUTLET or any named tag
                            (>= MESH_FACE_NAMED); only MESH_FACE_OUTER never makes ring vertices */
} mesh;

/* Parameters of the straight tube generator (paper section 4.1). Counts are at refinement 1 and
 * are multiplied by `refinement` (so refinement scales all directions). */
typedef struct {
  double radius;          /* lumen radius R (cm) */
  double length;          /* tube length L (cm), axis = z from 0 to L */
  int nlayers;            /* wall layers (>= 1) */
  double thickness[8];    /* thickness of each layer (cm), innermost first */
  int n_circ;             /* cells around the circumference (multiple of 4; O-grid) */
  int n_axial;            /* cells along the axis */
  int n_radial_lumen;     /* cells from the O-grid core square to the lumen wall */
  int n_radial_layer;     /* cells across each wall layer */
  int refinement;         /* >= 1 */
} mesh_tube_params;

void mesh_tube_params_default(mesh_tube_params *p);
/* Build the tube: O-grid lumen (a core square blended to the circle, no degenerate axis), hexahedral
 * cells split into positively oriented tets conformingly, fluid region + one solid region per layer
 * (region table "fluid", "wall0".."wall<nlayers-1>"), the five legacy face tags with their boundary
 * table entries, interface and ring flags. Vertices on circles lie exactly on them. */
int mesh_tube_create(const mesh_tube_params *p, mesh *m) __attribute__((warn_unused_result));

/* Stenosed and stented artery generators (paper sections 4.2 and 4.3; docs/mesh.md "Stenosis and
 * stented generators"). The tube parameters give the lumen radius R, the length L, the healthy wall
 * layers and the cell counts; the plaque is the bump (docs/mesh.md, C^1, compact support)
 *   b(z, theta) = T f((z - zc) / lz) g((theta - thc) / (Theta / 2)),
 *   f(s) = cos^2(pi s) for |s| <= 1/2 (else 0),
 *   g(s) = 1 for |s| <= 1/2, cos^2(pi (|s| - 1/2)) for 1/2 < |s| <= 1 (else 0; theta wrapped to (-pi, pi]).
 * Stenosis: lumen boundary r = R - b, atheroma R - b < r < R, healthy wall R < r < R + H.
 * Stented: lumen boundary r = R, atheroma R < r < R + b, healthy wall R + b < r < R + b + H. */
enum { MESH_STENOSIS_INWARD = 0, MESH_STENOSIS_OUTWARD = 1 };
typedef struct {
  mesh_tube_params tube;   /* R, L, healthy layers, cell counts, refinement */
  int shape;               /* MESH_STENOSIS_INWARD (stenosis) or MESH_STENOSIS_OUTWARD (stented) */
  double plaque_center;    /* zc (cm) */
  double plaque_length;    /* lz: axial length of the support (cm) */
  double plaque_theta;     /* thc: angle of the plaque centre (degrees) */
  double plaque_angle;     /* Theta: angular extent of the support (degrees, in (0, 360]) */
  double plaque_thickness; /* T: maximum added thickness (cm) */
  int n_radial_plaque;     /* cells across the plaque (at refinement 1) */
  /* Resolved stent (docs/mesh.md "Resolved stent"; all 0 = the uniform mesh of before): axial cells of
   * refine_h / refinement over [refine_z0, refine_z1], growing by refine_ratio per cell outside up to
   * length / (n_axial refinement); lumen_coarsening halvings of the circumferential count from Γ inward
   * (the outermost lumen ring intervals are 2:1 transitions, the core square has n_circ / 2^k cells around). */
  double refine_z0, refine_z1, refine_h, refine_ratio;
  int lumen_coarsening;
} mesh_stenosis_params;
/* What the generator achieved (measured on the mesh; "exact" = from b analytically). */
typedef struct {
  double area_stenosis;       /* 1 - min_z A_lumen(z) / A_0: lumen boundary polygons, A_0 = healthy N-gon */
  double diameter_stenosis;   /* 1 - sqrt(min_z A_lumen / A_0) (equivalent diameter) */
  double atheroma_volume;     /* sum of the atheroma tet volumes (cm^3) */
  double area_stenosis_exact; /* mesh_stenosis_area_exact */
  double atheroma_volume_exact; /* mesh_stenosis_volume_exact */
} mesh_stenosis_info;

/* Defaults: the paper's stenosis (R 0.18, L 6, H 0.07, T 0.118, plaque_center 3 = L/2, 2 cm long, at 90 deg,
 * 314 deg wide: about 60 % area stenosis), n_radial_plaque 2, the tube's cell counts. */
void mesh_stenosis_params_default(mesh_stenosis_params *p);
/* b(z, theta) in cm (theta in radians). */
double mesh_stenosis_bump(const mesh_stenosis_params *p, double z, double theta);
/* Exact atheroma volume: integral of (R^2 - (R - b)^2) / 2 (inward) or ((R + b)^2 - R^2) / 2 (outward)
 * over theta and z; exact area stenosis 1 - min_z A(z) / (pi R^2) (0 for the outward shape). */
double mesh_stenosis_volume_exact(const mesh_stenosis_params *p);
double mesh_stenosis_area_exact(const mesh_stenosis_params *p);
/* Build the mesh: O-grid lumen (z-extruded, boundary on r = R - b or R), wall columns radially
 * extruded from the lumen surface (plaque levels merged where b = 0), regions "fluid", "wall0".. and
 * "atheroma", the tube's five face groups, interface and rings; logs the achieved stenosis and the
 * atheroma volume (rank 0). info may be NULL. */
int mesh_stenosis_create(const mesh_stenosis_params *p, mesh *m, mesh_stenosis_info *info)
    __attribute__((warn_unused_result));

/* Read a Gmsh MSH 4.1 ASCII file: $PhysicalNames, $Entities, $Nodes, $Elements; tets (type 4, or
 * type 11 whose extra nodes are ignored) need a named physical volume, triangles (type 2/9) a named
 * physical surface; names map to the region and boundary tables as described at the top. Errors name
 * the file, the line and the cause. An inverted (negative-volume) or degenerate tet is an error naming
 * the element; a surface group on both fluid and solid tets is an error naming the group and the
 * Gmsh element tags (UTIL_ERR_INPUT). */
int mesh_read_msh(const char *path, mesh *m) __attribute__((warn_unused_result));
/* The same, calling check(user, nnode, nelem) with the $Nodes and $Elements header counts (header
 * counts are first checked against the file's size) before the element arrays are allocated; a
 * non-zero status of check stops the read (the memory check of a case, fsi/memcheck.h). */
typedef int (*mesh_msh_check_fn)(void *user, int64_t nnode, int64_t nelem);
int mesh_read_msh_checked(const char *path, mesh_msh_check_fn check, void *user, mesh *m)
    __attribute__((warn_unused_result));

/* Recompute iface, iface_tet and ring from tet, tet_region and face tags, and the boundary table's
 * kinds and counts (mesh_classify_boundaries with face indices in messages); idempotent. */
int mesh_derive_interface(mesh *m) __attribute__((warn_unused_result));
/* Check positive orientation, conformity (every interior face shared by exactly two tets, every
 * boundary face tagged or an interface), valid indices, face tags in the boundary table (legacy tags
 * 1..5 when the mesh has no boundary table); an error names the first bad element. */
int mesh_check(const mesh *m) __attribute__((warn_unused_result));

/* The restart fingerprint of the global mesh (docs/checkpoint-format.md, attribute mesh_fingerprint): FNV-1a 64
 * (offset basis 14695981039346656037, prime 1099511628211, the same as io_ckpt_hash) over nv, the
 * coordinates, ntet, the tets, their region tags, nface, the tagged faces and their tags, in that order.
 * Partition independent: an in-memory run computes it on rank 0 before distribution, `lamina partition
 * --write` stores it in the partitioned mesh (docs/parallel.md "Offline partitioning"). */
uint64_t mesh_fingerprint(const mesh *m);

/* (Added by mesh.) Orient every tagged face so that its normal points out of its owning tet (out of
 * the domain). Error if a tagged face is not a face of exactly one tet. labels (may be NULL): one
 * number per face used in error messages instead of the face index (e.g. Gmsh element tags). */
__attribute__((warn_unused_result)) int mesh_orient_faces(mesh *m, const int64_t *labels);

/* Region table. mesh_add_region registers (tag, kind, name) (again with the same values: no-op; a tag
 * or name already used differently: UTIL_ERR_INPUT). */
int mesh_region_kind(const mesh *m, int tag); /* MESH_KIND_*, or -1 if unknown */
const char *mesh_region_name(const mesh *m, int tag); /* "unknown" if the tag is not in the table */
int mesh_add_region(mesh *m, int tag, int kind, const char *name) __attribute__((warn_unused_result));

/* Boundary table. mesh_add_boundary registers (tag, kind, name) with kind MESH_KIND_NONE allowed
 * (classified later); the same entry again is a no-op, a tag or name used differently is an error.
 * mesh_classify_boundaries sets every entry's kind and nface from the tets owning its triangles
 * (each tagged face must be a face of exactly one tet: call after mesh_orient_faces), adds the legacy
 * entries ("inlet" ... "outer_wall") for legacy tags used but not registered, and rejects a face tag
 * that is not in the table and not legacy, a kind fixed in the table that the triangles contradict,
 * and a group with triangles on both fluid and solid tets (UTIL_ERR_INPUT naming the group and two
 * triangles: labels[i] as "element <label>" if labels is given, else "face <i>"). */
int mesh_add_boundary(mesh *m, int tag, int kind, const char *name) __attribute__((warn_unused_result));
int mesh_classify_boundaries(mesh *m, const int64_t *labels) __attribute__((warn_unused_result));
int mesh_boundary_kind(const mesh *m, int tag);        /* MESH_KIND_*, or -2 if the tag is unknown */
const char *mesh_boundary_name(const mesh *m, int tag); /* "unknown" if the tag is not in the table */

/* Lookups in a table (of a mesh or of a dof_mesh): index of the entry, -1 if absent. By name, "wall"
 * is accepted as an alias of "wall0" (the Gmsh legacy name of layer 0). */
int mesh_region_index(const mesh_region *r, int n, int tag);
int mesh_region_find(const mesh_region *r, int n, const char *name);
int mesh_boundary_index(const mesh_boundary *b, int n, int tag);
int mesh_boundary_find(const mesh_boundary *b, int n, const char *name);
/* Legacy face tags: the name of tag 1..5 ("inlet", "outlet", "wall_inlet", "wall_outlet",
 * "outer_wall"; NULL otherwise) and the tag of such a name (-1 otherwise). */
const char *mesh_face_legacy_name(int tag);
int mesh_face_legacy_tag(const char *name);

typedef struct {
  int64_t nv, ntet, ntet_fluid, ntet_solid, nface_tag[MESH_FACE_NTAGS], niface, nring;
  double volume_region[MESH_STATS_NREGION]; /* indexed like m->region[] (its first 16 entries) */
  double area_tag[MESH_FACE_NTAGS];         /* legacy tags only; named groups: mesh_boundary_area */
  double quality_min, quality_max; /* normalised shape quality in (0,1]: 1 = regular tet */
  double hmin, hmax;                /* shortest and longest edge */
} mesh_stats;
int mesh_compute_stats(const mesh *m, mesh_stats *s) __attribute__((warn_unused_result));
/* Print statistics through util_log (rank 0): counts, every region's volume and every boundary
 * group's triangles and area (from the tables), the interface, quality and edge lengths. */
void mesh_print_stats(const mesh *m, const mesh_stats *s);
/* Volume of the tets with region tag `tag`; total area of the faces with face tag `tag` (0 if none). */
double mesh_region_volume(const mesh *m, int tag);
double mesh_boundary_area(const mesh *m, int tag);

/* Signed volume of tet t. */
double mesh_tet_volume(const mesh *m, int64_t t);
/* Free every array and both tables; the struct is zeroed. */
void mesh_free(mesh *m);

#endif
