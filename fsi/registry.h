/* registry: the run-time table from the mesh's names and tags to the objects the solver needs
 * (docs/registry.md): per region tag its name, kind and wall material; per face tag its name, kind,
 * boundary condition, pressure waveform and Robin parameters.
 *
 *   names (config [region NAME] / [boundary NAME], legacy sections) -> mesh tables (tag, kind, name)
 *   -> fsi_registry entries, looked up by tag in O(1).
 *
 * Every region and face group of the mesh gets an entry. A [region NAME] / [boundary NAME] section
 * overrides, key by key, the default of that name; the defaults reproduce the legacy sections:
 *   regions:  wallk    -> item k of the [wall] lists (or their single value); "wall" = wall0
 *             atheroma -> [atheroma]
 *             fluid regions carry no wall material; any other solid region needs [region NAME] young
 *   boundaries: inlet       -> [inlet] (condition from kind, waveform from type, amplitude, duration,
 *                              file, periodic, ramp, backflow)
 *               outlet      -> [outlet] (condition from kind, constant pressure, backflow)
 *               wall_inlet, wall_outlet -> clamped
 *               outer_wall  -> robin with [wall] robin_stiffness/robin_damping, free when both are 0
 *               (a section that sets condition = flow_rate on a group whose default is a pressure condition
 *               inherits none of the default's p(t) keys: Q(t) comes from the section alone)
 *               every pressure section and 0D outlet: reference_pressure from [fluid] (docs/registry.md
 *               "Reference pressure"), overridden by the section's
 *               any other group needs [boundary NAME] (condition defaults to normal_stress on a fluid
 *               face group; a solid face group must give it).
 * fsi_registry_build rejects, with UTIL_ERR_INPUT and a message naming the section and its file:line:
 * a section naming something the mesh lacks (listing what it has), two sections for one entry
 * ([region wall] and [region wall0]), a fluid region with material keys, a solid region without a
 * material, a face group without condition and default, a fluid-face condition (normal_stress,
 * total_pressure, flow_rate) on a solid face group or a solid-face one (clamped, free, robin) on a fluid group,
 * a key that does not apply to the effective condition or waveform (e.g. robin_stiffness with
 * normal_stress, amplitude with waveform constant, reference_pressure with flow_rate), a csv waveform
 * without file, and a csv file that
 * cannot be read (naming the key, the path and the errno text).
 *
 * The registry is built on every rank from the same config and tables (mesh or dof_mesh tables), so
 * every rank fails or succeeds alike (the csv file is read on every rank). */
#ifndef LAMINA_FSI_REGISTRY_H
#define LAMINA_FSI_REGISTRY_H

#include "io/config.h"
#include "mesh/mesh.h"
#include "wall.h"
#include "waveform.h"
#include "zerod.h"

/* Where the values of an entry come from (bits). */
enum { FSI_REGISTRY_FROM_SECTION = 1, FSI_REGISTRY_FROM_DEFAULT = 2 };

typedef struct fsi_registry_region_info {
  int tag, kind;                  /* region tag, MESH_KIND_FLUID | MESH_KIND_SOLID */
  char name[MESH_NAME_MAX];
  int has_material;               /* 1 for solid regions */
  wall_material material;         /* solid regions: E, nu, rho and the Lame constants */
  int from;                       /* FSI_REGISTRY_FROM_* bits (0 for fluid regions without section) */
} fsi_registry_region_info;

typedef struct fsi_registry_boundary_info {
  int tag, kind;                  /* face tag; MESH_KIND_FLUID (fluid faces) | MESH_KIND_SOLID (solid faces) */
  char name[MESH_NAME_MAX];
  int condition;                  /* CONFIG_COND_NORMAL_STRESS | TOTAL_PRESSURE | RESISTANCE | RCR | CORONARY | FLOW_RATE
                                     (fluid), CLAMPED | FREE | ROBIN (solid) */
  fsi_waveform pressure;          /* normal_stress, total_pressure: p(t) (fsi_registry_pressure); else zero */
  fsi_waveform flow;              /* flow_rate: Q(t) [cm^3/s], > 0 into the domain (fsi_registry_flow); else zero */
  int profile;                    /* flow_rate: CONFIG_PROFILE_* (fsi/profile.h) */
  double circle_tolerance;        /* flow_rate: circularity tolerance of the section */
  double robin_stiffness;         /* robin: traction = -k_s d - c_s v  [dyne/cm^3] */
  double robin_damping;           /*                                   [dyne s/cm^3] */
  int robin_components;           /* robin: CONFIG_ROBIN_ALL (every component) | CONFIG_ROBIN_NORMAL (d.n, v.n only) */
  double backflow;                /* fluid faces: backflow stabilisation beta >= 0 (fsi/backflow.h); else 0 */
  fsi_zerod_params zerod;         /* resistance, rcr, coronary: the 0D outlet's parameters (fsi/zerod.h) */
  int backflow_form;              /* fluid faces: its form, CONFIG_BACKFLOW_* = FSI_BACKFLOW_* */
  double backflow_gradient;       /* fluid faces: surface-gradient regularisation c >= 0 (fsi/backflow.h); else 0 */
  double reference_pressure;      /* normal_stress, total_pressure, 0D outlets: p_ref of the load p - p_ref
                                     ([boundary NAME] or [fluid] reference_pressure, docs/registry.md
                                     "Reference pressure"); 0 for the other conditions */
  int from;                       /* FSI_REGISTRY_FROM_* bits */
} fsi_registry_boundary_info;

typedef struct fsi_registry {
  int nregion, nboundary;
  fsi_registry_region_info *region;     /* in mesh table order */
  fsi_registry_boundary_info *boundary; /* in mesh table order */
  int region_tag_max, boundary_tag_max; /* dense tag -> entry maps (-1 = no entry) */
  int *region_of_tag, *boundary_of_tag;
} fsi_registry;

/* Build the registry for the mesh tables (mesh.region/boundary or dof_mesh.region/boundary): see the
 * top of this file. On error *out is empty (fsi_registry_free is still safe). */
int fsi_registry_build(const config *c, const mesh_region *regions, int nregions, const mesh_boundary *bnd, int nbnd,
                       fsi_registry *out) __attribute__((warn_unused_result));
void fsi_registry_free(fsi_registry *r);

/* Entry of a tag, NULL if the mesh has no such tag. */
const fsi_registry_region_info *fsi_registry_region(const fsi_registry *r, int tag);
const fsi_registry_boundary_info *fsi_registry_boundary(const fsi_registry *r, int tag);
int fsi_registry_nregion(const fsi_registry *r);
int fsi_registry_nboundary(const fsi_registry *r);
/* The wall material of solid region `tag` copied to *m (the drop-in for fsi_case_wall_material);
 * UTIL_ERR_INPUT for an unknown tag or a fluid region. */
int fsi_registry_wall_material(const fsi_registry *r, int tag, wall_material *m) __attribute__((warn_unused_result));
/* p(t) of a normal_stress or total_pressure face group (0 for the other conditions, flow_rate included). */
double fsi_registry_pressure(const fsi_registry_boundary_info *b, double t);
/* The load of the time step [t0, t1] of a fluid face group (fsi_waveform_step: the step average of a
 * pulse, else p(t1)); 0 for solid conditions. */
double fsi_registry_pressure_step(const fsi_registry_boundary_info *b, double t0, double t1);
/* The gauge load p - p_ref of the step [t0, t1] that the section puts on the momentum rows (normal_stress,
 * total_pressure; 0 for the other conditions; docs/registry.md "Reference pressure"). */
double fsi_registry_load_step(const fsi_registry_boundary_info *b, double t0, double t1);
/* Q(t) of a flow_rate face group, > 0 into the domain (0 for the other conditions). */
double fsi_registry_flow(const fsi_registry_boundary_info *b, double t);
/* Conditions: 1 if fluid-face (normal_stress, total_pressure, flow_rate), 0 if solid-face; and a name. */
int fsi_registry_condition_is_fluid(int condition);
/* 1 for the 0D outlets (resistance, rcr, coronary: fluid-face conditions whose pressure follows from the flow). */
int fsi_registry_condition_is_zerod(int condition);
/* 1 for the conditions that load a pressure p(t) on the momentum rows (normal_stress, total_pressure). */
int fsi_registry_condition_is_pressure(int condition);
const char *fsi_registry_condition_name(int condition);
/* Bit of condition c in a condition mask. */
#define FSI_REGISTRY_COND(c) (1u << (c))
/* The mask of every fluid-face condition (the open sections: pressure, 0D outlets, flow rate). */
unsigned fsi_registry_fluid_conditions(void);
/* 1 if one of the face tags `tags` (e.g. a node's, from dof_mesh_node_faces) belongs to a face group
 * whose condition is in cond_mask (FSI_REGISTRY_COND bits), else 0. E.g. the wall Dirichlet nodes are
 * those with FSI_REGISTRY_COND(CONFIG_COND_CLAMPED), the fluid sections those with
 * FSI_REGISTRY_COND(CONFIG_COND_NORMAL_STRESS) | FSI_REGISTRY_COND(CONFIG_COND_TOTAL_PRESSURE). */
int fsi_registry_tags_match(const fsi_registry *r, const int *tags, int ntags, unsigned cond_mask);
/* One log line per region and face group (util_log, rank 0). */
void fsi_registry_log(const fsi_registry *r);

#endif
