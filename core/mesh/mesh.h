/* mesh: the global tetrahedral mesh with element region tags and boundary-face tags.
 *
 * One mesh carries fluid and solid (DESIGN.md section 4). The mesh stores straight (affine) 4-node
 * tetrahedra; P2 nodes are edge midpoints created by the dof module. Every tet is positively
 * oriented: det[x1-x0, x2-x0, x3-x0] > 0.
 *
 * Region tags (tet_region): a small integer per tet; its kind (fluid or solid) and name come from the
 * region table. The tube generator uses MESH_REGION_FLUID for the lumen and MESH_REGION_WALL + k for
 * wall layer k (k = 0 innermost). Gmsh physical volume names map to regions by name: "fluid",
 * "wall" (= layer 0), "wall1".."wall9", "atheroma" (solid, MESH_REGION_ATHEROMA).
 *
 * Face tags (face_tag): boundary triangles with MESH_FACE_* tags; the interface Gamma (fluid-solid
 * shared faces, oriented with the normal pointing out of the fluid) is derived by mesh_derive_interface
 * and stored separately (iface). Gmsh physical surface names: "inlet", "outlet", "wall_inlet",
 * "wall_outlet", "outer_wall"; other names are an error.
 */
#ifndef LAMINA_MESH_H
#define LAMINA_MESH_H

#include <stdint.h>

enum {
  MESH_REGION_FLUID = 1,
  MESH_REGION_ATHEROMA = 9,
  MESH_REGION_WALL = 10 /* + layer index */
};
enum { MESH_KIND_FLUID = 0, MESH_KIND_SOLID = 1 };
enum {
  MESH_FACE_NONE = 0,
  MESH_FACE_INLET = 1,       /* fluid inlet section (z = 0 for the tube) */
  MESH_FACE_OUTLET = 2,      /* fluid outlet section (z = L) */
  MESH_FACE_WALL_INLET = 3,  /* wall end annulus at the inlet (clamped) */
  MESH_FACE_WALL_OUTLET = 4, /* wall end annulus at the outlet (clamped) */
  MESH_FACE_OUTER = 5,       /* outer wall surface (traction-free or Robin) */
  MESH_FACE_INTERFACE = 6,   /* Gamma: derived, never read from a file */
  MESH_FACE_NTAGS = 7
};

typedef struct {
  int tag;          /* value used in tet_region */
  int kind;         /* MESH_KIND_FLUID or MESH_KIND_SOLID */
  char name[32];    /* "fluid", "wall0", "atheroma", ... */
} mesh_region;

typedef struct mesh {
  int64_t nv;            /* number of vertices */
  double *xyz;           /* 3*nv coordinates (cm) */
  int64_t ntet;          /* number of tetrahedra */
  int64_t *tet;          /* 4*ntet vertex indices, positively oriented */
  int *tet_region;       /* ntet region tags */
  int64_t nface;         /* tagged boundary faces */
  int64_t *face;         /* 3*nface vertex indices, normal (right-hand rule) points out of the domain */
  int *face_tag;         /* nface MESH_FACE_* tags */
  int nregion;           /* region table */
  mesh_region region[16];
  /* derived by mesh_derive_interface (called by the generators and readers): */
  int64_t niface;        /* interface triangles (fluid-solid shared faces) */
  int64_t *iface;        /* 3*niface vertices, normal points from fluid into solid */
  int64_t *iface_tet;    /* 2*niface: (fluid tet, solid tet) owning each interface face */
  char *ring;            /* nv flags: 1 if the vertex lies on Gamma and on an inlet/outlet section
                            (Gamma vertices that also touch a MESH_FACE_INLET/OUTLET/WALL_INLET/WALL_OUTLET face) */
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
 * cells split into positively oriented tets conformingly, fluid region + one solid region per layer,
 * all face tags, interface and ring flags. Vertices on circles lie exactly on them. */
int mesh_tube_create(const mesh_tube_params *p, mesh *m);

/* Read a Gmsh MSH 4.1 ASCII file: $PhysicalNames, $Entities, $Nodes, $Elements; tets (type 4, or
 * type 11 whose extra nodes are ignored) need a physical volume, triangles (type 2/9) a physical
 * surface, by the names above. Errors name the file, the line and the cause. An inverted
 * (negative-volume) or degenerate tet is an error naming the element. */
int mesh_read_msh(const char *path, mesh *m);

/* Recompute iface, iface_tet and ring from tet, tet_region and face tags (idempotent). */
int mesh_derive_interface(mesh *m);
/* Check positive orientation, conformity (every interior face shared by exactly two tets, every
 * boundary face tagged or an interface), valid indices; an error names the first bad element. */
int mesh_check(const mesh *m);

/* (Added by mesh.) Orient every tagged face so that its normal points out of its owning tet (out of
 * the domain). Error if a tagged face is not a face of exactly one tet. labels (may be NULL): one
 * number per face used in error messages instead of the face index (e.g. Gmsh element tags). */
int mesh_orient_faces(mesh *m, const int64_t *labels);

/* Region helpers. */
int mesh_region_kind(const mesh *m, int tag); /* MESH_KIND_*, or -1 if unknown */
const char *mesh_region_name(const mesh *m, int tag);
int mesh_add_region(mesh *m, int tag, int kind, const char *name);

typedef struct {
  int64_t nv, ntet, ntet_fluid, ntet_solid, nface_tag[MESH_FACE_NTAGS], niface, nring;
  double volume_region[16]; /* indexed like m->region[] */
  double area_tag[MESH_FACE_NTAGS];
  double quality_min, quality_max; /* normalised shape quality in (0,1]: 1 = regular tet */
  double hmin, hmax;                /* shortest and longest edge */
} mesh_stats;
int mesh_compute_stats(const mesh *m, mesh_stats *s);
/* Print statistics through util_log (rank 0). */
void mesh_print_stats(const mesh *m, const mesh_stats *s);

/* Signed volume of tet t. */
double mesh_tet_volume(const mesh *m, int64_t t);
void mesh_free(mesh *m);

#endif
