/* config: the data file (INI, parsed with inih) read once into a typed struct, validated with
 * messages naming file, line, section, key, value, cause and the allowed range.
 *
 * One static table of keys in config.c is the single source of truth: parser, validator, the
 * `-s section.key=value` overrides, config_print and the key reference in docs/data-file.md
 * (config_write_reference_markdown) are all driven by it. To add a parameter: add a field to the
 * section struct below and one row to the table in config.c, then regenerate the docs
 * (`config_gen_docs --update`, see docs/data-file.md).
 *
 * Typical life cycle of a program:
 *   config c;
 *   UTIL_CHECK(config_load("case.ini", &c));        // defaults, then the file (per-key checks)
 *   for each -s argument: UTIL_CHECK(config_set(&c, arg));
 *   UTIL_CHECK(config_validate(&c));                // per-key ranges again + cross-key checks
 * or all three in one call: config_init(path, n_set, sets, &c).
 *
 * Named sections [region NAME] and [boundary NAME] (at most CONFIG_MAX_REGIONS / CONFIG_MAX_BOUNDARIES)
 * are stored as plain arrays (config.region, config.boundary) driven by their own key tables in
 * config.c; the registry (fsi/registry.h, docs/registry.md) matches them to the mesh.
 *
 * The struct is plain data (no pointers): it may be copied with memcpy or broadcast as bytes.
 * Units are CGS throughout: cm, g, s, dyne/cm^2. */
#ifndef LAMINA_CONFIG_H
#define LAMINA_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdint.h>

#define CONFIG_PATH_MAX 4096      /* capacity of path and text values (bytes, with the NUL) */
#define CONFIG_MAX_WALL_LAYERS 8  /* maximum entries of mesh.wall_thickness */
#define CONFIG_NAME_MAX 64        /* capacity of the NAME of [region NAME] / [boundary NAME] (with the NUL) */
#define CONFIG_MAX_REGIONS 64     /* [region NAME] sections per configuration */
#define CONFIG_MAX_BOUNDARIES 64  /* [boundary NAME] sections per configuration */
#define CONFIG_MAX_STEPS 100000000 /* time.end / time.dt at most 1e8 steps (docs/running.md "Input limits") */

/* Enumerated values: the integer stored is the index of the name in the table's choice list. */
enum { CONFIG_MESH_TUBE = 0, CONFIG_MESH_GMSH = 1, CONFIG_MESH_STENOSIS = 2, CONFIG_MESH_STENTED = 3,
       CONFIG_MESH_PARTITIONED = 4 /* offline parts (lamina partition --write), docs/parallel.md */ };
enum { CONFIG_PARTITION_METIS = 0, CONFIG_PARTITION_BLOCK = 1 };
enum { CONFIG_TIME_BDF2 = 0, CONFIG_TIME_BDF1 = 1 };
enum { CONFIG_INLET_PULSE = 0, CONFIG_INLET_CSV = 1, CONFIG_INLET_SINE2 = 2 };
/* [inlet]/[outlet] kind: sigma n = -p n, or the total-pressure condition -(p - rho/2 |u|^2) n (eq. 24). */
enum { CONFIG_BC_NORMAL_STRESS = 0, CONFIG_BC_TOTAL_PRESSURE = 1 };
enum { CONFIG_SOLVER_DIRECT = 0, CONFIG_SOLVER_FACSI = 1 };
enum { CONFIG_DIRECT_AUTO = 0, CONFIG_DIRECT_UMFPACK = 1, CONFIG_DIRECT_MUMPS = 2, CONFIG_DIRECT_KLU = 3 };
enum { CONFIG_EXTENSION_HARMONIC = 0, CONFIG_EXTENSION_ELASTIC = 1 };
enum { CONFIG_ON_FAILURE_ERROR = 0, CONFIG_ON_FAILURE_CONTINUE = 1 };
enum { CONFIG_FACSI_FACSI = 0, CONFIG_FACSI_BLOCK_JACOBI = 1, CONFIG_FACSI_BLOCK_GAUSS_SEIDEL = 2 }; /* = FACSI_VARIANT_* */
enum { CONFIG_FACSI_SIMPLE = 0, CONFIG_FACSI_SIMPLEC = 1, CONFIG_FACSI_EXACT_FLUID = 2 };           /* = FACSI_FLUID_* */
enum { CONFIG_ML_SA = 0, CONFIG_ML_NSSA = 1 };
enum { CONFIG_SMOOTHER_SGS = 0, CONFIG_SMOOTHER_GS = 1, CONFIG_SMOOTHER_JACOBI = 2, CONFIG_SMOOTHER_CHEBYSHEV = 3,
       CONFIG_SMOOTHER_ILU = 4 };
enum { CONFIG_AGGREGATION_UNCOUPLED = 0, CONFIG_AGGREGATION_MIS = 1, CONFIG_AGGREGATION_UNCOUPLED_MIS = 2 };
/* [boundary NAME] condition (normal_stress/total_pressure/flow_rate: fluid faces; clamped/free/robin: solid faces;
 * the first two equal CONFIG_BC_*) and waveform of its pressure p(t) (docs/registry.md). */
enum { CONFIG_COND_NORMAL_STRESS = 0, CONFIG_COND_TOTAL_PRESSURE = 1, CONFIG_COND_CLAMPED = 2, CONFIG_COND_FREE = 3,
       CONFIG_COND_ROBIN = 4 };
/* The 0D outlets (fluid faces, fsi/zerod.h, docs/registry.md "0D outlets"): resistance, RCR, coronary. */
enum { CONFIG_COND_RESISTANCE = 5, CONFIG_COND_RCR = 6, CONFIG_COND_CORONARY = 7 };
/* A prescribed flow rate Q(t) on fluid faces (fsi/profile.h, docs/registry.md "Flow-rate sections"). */
enum { CONFIG_COND_FLOW_RATE = 8 };
/* [boundary NAME] profile of condition = flow_rate (fsi/profile.h, docs/formulation-fluid.md). */
enum { CONFIG_PROFILE_AUTO = 0, CONFIG_PROFILE_PARABOLIC = 1, CONFIG_PROFILE_POISSON = 2, CONFIG_PROFILE_PLUG = 3 };
enum { CONFIG_WAVE_CONSTANT = 0, CONFIG_WAVE_PULSE = 1, CONFIG_WAVE_CSV = 2, CONFIG_WAVE_SINE2 = 3 };
/* Bits of config_region.set / config_boundary.set: the keys the section gave (the others fall back to
 * the defaults of that name, docs/registry.md). */
enum { CONFIG_REGION_DENSITY = 1u << 0, CONFIG_REGION_YOUNG = 1u << 1, CONFIG_REGION_POISSON = 1u << 2 };
enum {
  CONFIG_BOUNDARY_CONDITION = 1u << 0, CONFIG_BOUNDARY_PRESSURE = 1u << 1, CONFIG_BOUNDARY_WAVEFORM = 1u << 2,
  CONFIG_BOUNDARY_AMPLITUDE = 1u << 3, CONFIG_BOUNDARY_DURATION = 1u << 4, CONFIG_BOUNDARY_FILE = 1u << 5,
  CONFIG_BOUNDARY_PERIODIC = 1u << 6, CONFIG_BOUNDARY_ROBIN_STIFFNESS = 1u << 7, CONFIG_BOUNDARY_ROBIN_DAMPING = 1u << 8,
  CONFIG_BOUNDARY_BACKFLOW = 1u << 9
};
enum { CONFIG_BOUNDARY_RAMP = 1u << 10 }; /* [boundary NAME] ramp (docs/registry.md "Waveforms") */
/* The 0D outlet parameters (docs/registry.md "0D outlets"): bits 32 and up of the 64-bit `set`. */
#define CONFIG_BOUNDARY_BIT(k) ((uint64_t)1 << (k))
#define CONFIG_BOUNDARY_R CONFIG_BOUNDARY_BIT(32)
#define CONFIG_BOUNDARY_PD CONFIG_BOUNDARY_BIT(33)
#define CONFIG_BOUNDARY_RP CONFIG_BOUNDARY_BIT(34)
#define CONFIG_BOUNDARY_C CONFIG_BOUNDARY_BIT(35)
#define CONFIG_BOUNDARY_RD CONFIG_BOUNDARY_BIT(36)
#define CONFIG_BOUNDARY_P0 CONFIG_BOUNDARY_BIT(37)
#define CONFIG_BOUNDARY_RA CONFIG_BOUNDARY_BIT(38)
#define CONFIG_BOUNDARY_RAM CONFIG_BOUNDARY_BIT(39)
#define CONFIG_BOUNDARY_RV CONFIG_BOUNDARY_BIT(40)
#define CONFIG_BOUNDARY_CA CONFIG_BOUNDARY_BIT(41)
#define CONFIG_BOUNDARY_CIM CONFIG_BOUNDARY_BIT(42)
#define CONFIG_BOUNDARY_PV CONFIG_BOUNDARY_BIT(43)
/* [boundary NAME] robin_components (docs/formulation-structure.md "Robin support") */
enum { CONFIG_BOUNDARY_ROBIN_COMPONENTS = 1u << 24 };
enum { CONFIG_ROBIN_ALL = 0, CONFIG_ROBIN_NORMAL = 1 }; /* robin_components: every component / normal only */
/* [boundary NAME] keys of condition = flow_rate (docs/registry.md "Flow-rate sections") */
enum { CONFIG_BOUNDARY_FLOW = 1u << 20, CONFIG_BOUNDARY_PROFILE = 1u << 21, CONFIG_BOUNDARY_CIRCLE_TOLERANCE = 1u << 22 };
/* [boundary NAME] backflow_form (docs/formulation-fluid.md "Backflow stabilisation"); bits 28.. are this
 * branch's, below them other keys. The forms equal FSI_BACKFLOW_* of fsi/backflow.h. */
enum { CONFIG_BOUNDARY_BACKFLOW_FORM = 1u << 28, CONFIG_BOUNDARY_BACKFLOW_GRADIENT = 1u << 29 };
enum { CONFIG_BACKFLOW_INERTIAL = 0, CONFIG_BACKFLOW_TANGENTIAL = 1, CONFIG_BACKFLOW_REVERSED = 2 };
/* [boundary NAME] reference_pressure (docs/registry.md "Reference pressure") */
#define CONFIG_BOUNDARY_REFERENCE_PRESSURE CONFIG_BOUNDARY_BIT(50)
#define CONFIG_MAX_PROBES 16      /* maximum entries of probe.angles */
/* output.log_level stores UTIL_LOG_ERROR/WARN/INFO/DEBUG (0..3) from util/util.h. */

typedef struct config_mesh {
  int type;                        /* CONFIG_MESH_TUBE | _GMSH | _STENOSIS | _STENTED */
  char file[CONFIG_PATH_MAX];      /* .msh path, resolved against the data file's directory; "" = none */
  double radius;                   /* lumen radius [cm] */
  double length;                   /* tube length [cm] */
  int n_wall_layers;               /* number of entries in wall_thickness (1..CONFIG_MAX_WALL_LAYERS) */
  double wall_thickness[CONFIG_MAX_WALL_LAYERS]; /* thickness of each wall layer, inner to outer [cm] */
  int n_circ;                      /* cells around the circumference (multiple of 4, >= 8) */
  int n_axial;                     /* cells along the axis */
  int n_radial_lumen;              /* cells across the lumen radius */
  int n_radial_layer;              /* cells across each wall layer */
  int refinement;                  /* uniform refinement factor applied to all cell counts */
  bool stats;                      /* print mesh statistics */
  /* plaque of type = stenosis / stented (docs/mesh.md "Stenosis and stented generators") */
  double plaque_center;            /* axial centre [cm]; < 0: length / 2 */
  double plaque_length;            /* axial length of the support [cm] */
  double plaque_theta;             /* angle of the plaque centre [deg] */
  double plaque_angle;             /* angular extent of the support [deg], (0, 360] */
  double plaque_thickness;         /* maximum added thickness [cm] */
  int n_radial_plaque;             /* cells across the plaque (refinement 1) */
  bool memory_check;               /* refuse a case whose memory estimate exceeds the machine's memory */
  /* resolved stent of type = stenosis / stented (docs/mesh.md "Resolved stent") */
  double stent_h_axial;            /* axial cell size over the [stent] range [cm]; 0: uniform axial cells */
  double stent_grading;            /* growth ratio of the axial cells outside the stent, (1, 2] */
  int lumen_coarsening;            /* halvings of the circumferential count from the lumen wall inward */
} config_mesh;

typedef struct config_partition {
  int method;                      /* CONFIG_PARTITION_METIS | CONFIG_PARTITION_BLOCK */
  double imbalance;                /* allowed load imbalance (METIS ufactor = 1000 (imbalance - 1)) */
} config_partition;

typedef struct config_fluid {
  double density;                  /* rho_f [g/cm^3] */
  double viscosity;                /* mu [g/(cm s)] (poise) */
  double reference_pressure;       /* p_ref [dyne/cm^2]: the fluid's pressure unknown is p - p_ref, the wall is
                                      stress free at p_ref (docs/registry.md "Reference pressure"); 0 = absolute */
} config_fluid;

/* density/young/poisson: one value for every wall layer or one per layer (regions wall0, wall1, ...);
 * the scalar name is item 0 of the list (anonymous unions), n_* the number of items given. */
typedef struct config_wall {
  union { double density; double density_layer[CONFIG_MAX_WALL_LAYERS]; };  /* rho_s [g/cm^3] */
  union { double young; double young_layer[CONFIG_MAX_WALL_LAYERS]; };      /* E [dyne/cm^2] */
  union { double poisson; double poisson_layer[CONFIG_MAX_WALL_LAYERS]; };  /* nu, [0, 0.5) */
  int n_density, n_young, n_poisson;
  double robin_stiffness;          /* elastic support of the outer surface [dyne/cm^3] */
  double robin_damping;            /* viscous support of the outer surface [dyne s/cm^3] */
  double prestress_pressure;       /* lumen pressure the reference geometry is in equilibrium with [dyne/cm^2];
                                      0 = no prestress (fsi/prestress.h) */
  bool prestress_geometric;        /* add the prestress's geometric stiffness to S (fsi/prestress.h) */
} config_wall;

typedef struct config_membrane {
  double thickness;                /* h_m [cm]; 0 = no membrane */
  double density;                  /* [g/cm^3] */
  double young;                    /* [dyne/cm^2] */
  double poisson;                  /* [0, 0.5) */
} config_membrane;

typedef struct config_stent {     /* stent struts in the membrane (fsi/stent.h, docs/formulation-structure.md) */
  bool enabled;
  double start, length;            /* z of the proximal end, axial length [cm] */
  int rings, crowns, links;        /* zig-zag rings, peaks per ring, axial links per gap (0 = none) */
  double gap, strut_width;         /* axial gap between rings, strut (and link) width [cm] */
  double young, density, poisson;  /* strut material [dyne/cm^2], [g/cm^3], [0, 0.5) */
} config_stent;

typedef struct config_atheroma {   /* material of the MESH_REGION_ATHEROMA solid region */
  double density;                  /* [g/cm^3] */
  double young;                    /* [dyne/cm^2] */
  double poisson;                  /* [0, 0.5) */
} config_atheroma;

/* The table default of time.end: a time.cycles run treats it as not given (solver/cycles.h). */
#define CONFIG_TIME_END_DEFAULT 0.01

typedef struct config_time {
  double dt;                       /* time step [s] */
  double end;                      /* final time [s] */
  int scheme;                      /* CONFIG_TIME_BDF2 | CONFIG_TIME_BDF1 */
  int max_cuts;                    /* failed-step retries halve dt down to dt / 2^max_cuts (0 = no cut) */
  int regrow_after;                /* good sub-steps before a cut dt is doubled again */
  int cycles;                      /* at most this many cycles of output.cycle, ending at the periodic state;
                                      0 = off (time.end decides; solver/cycles.h) */
  double periodicity;              /* cycle-to-cycle change that ends a time.cycles run (0 = run all cycles) */
} config_time;

typedef struct config_output {
  char directory[CONFIG_PATH_MAX]; /* output directory (relative to the working directory) */
  int every;                       /* write every n-th step */
  int log_level;                   /* UTIL_LOG_ERROR .. UTIL_LOG_DEBUG */
  bool strain;                     /* wall strain cell fields (fsi/post.h) */
  bool wss;                        /* wall shear stress cell fields on Gamma (fsi/post.h) */
  double cycle;                    /* TAWSS/OSI period [s], a multiple of time.dt; 0 = off (fsi/post.h) */
} config_output;

typedef struct config_inlet {
  int type;                        /* CONFIG_INLET_PULSE | CONFIG_INLET_CSV */
  double amplitude;                /* pulse: inlet normal stress p_in for t < duration [dyne/cm^2] */
  double duration;                 /* pulse length [s] */
  char file[CONFIG_PATH_MAX];      /* csv: columns time,pressure (resolved against the data file) */
  bool periodic;                   /* csv: repeat the waveform with its period (last time - first time) */
  int kind;                        /* CONFIG_BC_NORMAL_STRESS | CONFIG_BC_TOTAL_PRESSURE */
  double ramp;                     /* start-up ramp T [s]: p multiplied by (1 - cos(pi t/T))/2 for t < T; 0 = none */
  double backflow;                 /* backflow stabilisation beta >= 0 (docs/formulation-fluid.md) */
} config_inlet;

typedef struct config_outlet {
  double pressure;                 /* constant outlet normal stress p_out [dyne/cm^2] */
  int kind;                        /* CONFIG_BC_NORMAL_STRESS | CONFIG_BC_TOTAL_PRESSURE */
  double backflow;                 /* backflow stabilisation beta >= 0 */
} config_outlet;

typedef struct config_newton {
  double abstol, reltol;           /* stop when |R_k|inf <= abstol + reltol |R_0|inf */
  int max_iterations;
  bool shape_derivatives;          /* exact Jacobian (true) or quasi-Newton without dR/dd_f */
  bool extrapolate;                /* initial guess 2 X^n - X^(n-1) */
  bool chord_last;                 /* reuse the previous Jacobian for a predicted last correction */
  double floor_factor;             /* round-off floor of the scaled residual: floor_factor * DBL_EPSILON */
  int stagnation;                  /* stop when rho_k >= rho_{k-stagnation} (k > stagnation); 0 = never */
  double breakdown_floor;          /* GMRES breakdown at rho <= breakdown_floor * floor: converged */
} config_newton;

typedef struct config_solver {
  int type;                        /* CONFIG_SOLVER_DIRECT | CONFIG_SOLVER_FACSI */
  int direct;                      /* CONFIG_DIRECT_AUTO | UMFPACK | MUMPS | KLU */
  double rtol;                     /* facsi: GMRES relative tolerance (and the Eisenstat-Walker floor) */
  int krylov;                      /* facsi: GMRES restart length */
  int max_iterations;              /* facsi: GMRES iterations per Newton step */
  bool eisenstat_walker;           /* facsi: adaptive forcing term (Eisenstat-Walker 1996, choice 2) */
  int on_failure;                  /* CONFIG_ON_FAILURE_ERROR | CONTINUE (GMRES not converged) */
  bool retry_rebuild;              /* a failed step's first retry rebuilds the preconditioner (linear causes) */
} config_solver;

#define CONFIG_FACSI_NAME_MAX 32  /* capacity of a sub-solver kind name (with the NUL) */
#define CONFIG_MAX_FACSI_OPTS 32  /* per-block sub-solver options "BLOCK.KIND.OPTION" per configuration */
#define CONFIG_FACSI_OPT_MAX 64   /* capacity of such an option's name and of its value (with the NUL) */
typedef struct config_facsi_opt {
  char name[CONFIG_FACSI_OPT_MAX];  /* "structure.hypre.strong_threshold" */
  char value[CONFIG_FACSI_OPT_MAX]; /* "0.5" */
  int line;                         /* line in source_file; 0 = from -s */
} config_facsi_opt;

/* One FaCSI block sub-solver (docs/facsi.md). */
typedef struct config_facsi_block {
  char solver[CONFIG_FACSI_NAME_MAX]; /* sub-solver kind, a name of precond/subsolver.h's registry (checked there) */
  int type;                        /* CONFIG_ML_SA | CONFIG_ML_NSSA */
  int cycles;                      /* V-cycles per application */
  int sweeps;                      /* smoother sweeps */
  int smoother;                    /* CONFIG_SMOOTHER_* */
  int max_levels;
  int aggregation;                 /* CONFIG_AGGREGATION_* */
  double threshold;                /* ML aggregation drop threshold (0 = keep every connection) */
} config_facsi_block;

typedef struct config_facsi {
  int variant;                     /* CONFIG_FACSI_* (= FACSI_VARIANT_*) */
  int fluid;                       /* CONFIG_FACSI_SIMPLE | SIMPLEC | EXACT_FLUID */
  bool shape_derivatives;          /* step 4 of FaCSI (only with newton.shape_derivatives) */
  bool reuse;                      /* keep the fluid preconditioners while GMRES stays within reuse_factor */
  double reuse_factor;             /* rebuild when GMRES iterations exceed this factor x the fresh count */
  bool outlet_correction;          /* the 0D outlets' rank-one terms in the fluid solve (Woodbury), docs/facsi.md */
  config_facsi_block structure, geometry, momentum, schur;
  /* per-block sub-solver options "BLOCK.KIND.OPTION = value" (docs/facsi.md "Sub-solvers"): stored as text in
   * the order given (a later -s of the same name replaces the value); names and values are checked against
   * the sub-solver registry by solver_facsi_params, which knows the kinds */
  int nopt;
  config_facsi_opt opt[CONFIG_MAX_FACSI_OPTS];
} config_facsi;

typedef struct config_probe {
  int n_angles;
  double angles[CONFIG_MAX_PROBES]; /* theta of each probe line on Gamma [degrees] */
} config_probe;

typedef struct config_geometry {
  int extension;                   /* CONFIG_EXTENSION_HARMONIC | CONFIG_EXTENSION_ELASTIC */
  double chi;                      /* elastic: stiffening power */
  double poisson;                  /* elastic: pseudo Poisson ratio */
} config_geometry;

typedef struct config_checkpoint {
  int every;                       /* checkpoint every n-th step (0 = off) */
  double seconds;                  /* checkpoint after this much wall time (0 = off) */
  int keep;                        /* newest checkpoints kept (0 = all) */
} config_checkpoint;

/* [region NAME]: the wall material of the solid region NAME of the mesh. Keys not given (bit clear in
 * `set`) hold their table defaults here; the registry (fsi/registry.h) falls back to the region's
 * default material instead. */
typedef struct config_region {
  char name[CONFIG_NAME_MAX];      /* NAME: letters, digits, _ - . + */
  int line;                        /* line of the section header in source_file; 0 = created by -s */
  uint64_t set;                    /* CONFIG_REGION_* bits of the keys given */
  double density;                  /* [g/cm^3] */
  double young;                    /* [dyne/cm^2] */
  double poisson;                  /* [0, 0.5) */
} config_region;

/* [boundary NAME]: the condition on the face group NAME of the mesh (same fallback rule as regions). */
typedef struct config_boundary {
  char name[CONFIG_NAME_MAX];
  int line;                        /* line of the section header; 0 = created by -s */
  uint64_t set;                    /* CONFIG_BOUNDARY_* bits of the keys given */
  int condition;                   /* CONFIG_COND_* */
  double pressure;                 /* waveform constant: p [dyne/cm^2] */
  int waveform;                    /* CONFIG_WAVE_* */
  double amplitude;                /* pulse, sine2 [dyne/cm^2] */
  double duration;                 /* pulse, sine2 [s] */
  char file[CONFIG_PATH_MAX];      /* csv: columns time,pressure (resolved against the data file) */
  bool periodic;                   /* csv: repeat with period (last time - first time) */
  double robin_stiffness;          /* robin [dyne/cm^3] */
  double robin_damping;            /* robin [dyne s/cm^3] */
  double ramp;                     /* start-up ramp T [s] of p(t) (as [inlet] ramp); 0 = none */
  double backflow;                 /* fluid faces: backflow stabilisation beta >= 0 */
  /* 0D outlets (docs/registry.md "0D outlets"; resistances dyne s/cm^5, capacitances cm^5/dyne, pressures
   * dyne/cm^2): resistance P = r Q + pd; rcr (rp, c, rd, pd, p0); coronary (ra, ca, ram, cim, rv, pv, p0;
   * Pim(t) is the boundary's waveform) */
  double r, pd, rp, c, rd, p0, ra, ram, rv, ca, cim, pv;
  int robin_components;            /* robin: CONFIG_ROBIN_ALL | CONFIG_ROBIN_NORMAL */
  double flow;                     /* flow_rate, waveform constant: Q [cm^3/s], > 0 into the domain */
  int profile;                     /* flow_rate: CONFIG_PROFILE_* */
  double circle_tolerance;         /* flow_rate: relative rim-radius spread of a circular section */
  int backflow_form;               /* fluid faces: CONFIG_BACKFLOW_* */
  double backflow_gradient;        /* fluid faces: surface-gradient regularisation c >= 0 (fsi/backflow.h) */
  double reference_pressure;       /* pressure sections, 0D outlets: p_ref of this section's load [dyne/cm^2] */
} config_boundary;

typedef struct config {
  config_mesh mesh;
  config_partition partition;
  config_fluid fluid;
  config_wall wall;
  config_membrane membrane;
  config_stent stent;
  config_atheroma atheroma;
  config_time time;
  config_output output;
  config_inlet inlet;
  config_outlet outlet;
  config_newton newton;
  config_solver solver;
  config_facsi facsi;
  config_probe probe;
  config_geometry geometry;
  config_checkpoint checkpoint;
  int nregion;                       /* [region NAME] sections, in order of first appearance */
  config_region region[CONFIG_MAX_REGIONS];
  int nboundary;                     /* [boundary NAME] sections, in order of first appearance */
  config_boundary boundary[CONFIG_MAX_BOUNDARIES];
  char source_file[CONFIG_PATH_MAX]; /* data file as given to config_load ("" if none) */
  char source_dir[CONFIG_PATH_MAX];  /* absolute directory of the data file ("" if none) */
} config;

/* Every key at its default value (no data file). */
void config_defaults(config *c);
/* Defaults, then the keys of the INI file at path. Each key is checked (type and range) as it is read.
 * UTIL_ERR_IO if the file cannot be opened; UTIL_ERR_INPUT for an unknown section or key, a value of
 * the wrong type or out of range, a duplicate key or a malformed line, with the message
 * "<file>:<line>: [section] key = value: <cause>; allowed: <range or choices>".
 * Cross-key checks are NOT done here (overrides may follow): call config_validate. */
int config_load(const char *path, config *c) __attribute__((warn_unused_result));
/* Apply one override "section.key=value" (the argument of -s) with the same checks; errors read
 * "-s section.key=value: [section] key = value: <cause>; allowed: ...". Relative paths given
 * here are resolved against the current working directory. Named sections are addressed as
 * "region.NAME.key=value" / "boundary.NAME.key=value" (NAME = everything between the first and the
 * last dot before '='); the section is created (line 0) if the configuration lacks it. */
int config_set(config *c, const char *assignment) __attribute__((warn_unused_result));
/* Re-check every key's range (also in the [region NAME] / [boundary NAME] sections, with their names,
 * counts and uniqueness) and the cross-key constraints (time.end >= time.dt, a gmsh mesh needs
 * mesh.file). UTIL_ERR_INPUT naming the keys and values on failure. Whether a named section matches
 * the mesh and is complete is checked by the registry (fsi/registry.h), which knows the mesh. */
int config_validate(const config *c) __attribute__((warn_unused_result));
/* config_load (or config_defaults if path is NULL), then each override, then config_validate. */
int config_init(const char *path, int n_set, const char *const *set, config *c) __attribute__((warn_unused_result));

/* The effective configuration as a valid INI file (reloads to the same values), one comment per key;
 * the [region NAME] / [boundary NAME] sections follow with the keys they gave (the others stay unset). */
int config_print(const config *c, FILE *f) __attribute__((warn_unused_result));
/* The value of "section.key" (or "region.NAME.key", "boundary.NAME.key") formatted as config_print
 * writes it (a named key not given reads as its stored table default). */
int config_get(const config *c, const char *name, char *buf, size_t n) __attribute__((warn_unused_result));
/* Introspection of the key table of the fixed sections: number of keys, and section/key of entry i
 * (0 <= i < count). The keys of the named sections are not counted. */
int config_key_count(void);
__attribute__((warn_unused_result)) int config_key_at(int i, const char **section, const char **key);
/* Directory of the data file (absolute; "" when the configuration did not come from a file). */
const char *config_source_dir(const config *c);

/* Markdown key reference (one table per section) generated from the key table; docs/data-file.md
 * embeds it between the markers CONFIG_DOC_BEGIN and CONFIG_DOC_END. */
#define CONFIG_DOC_BEGIN "<!-- BEGIN GENERATED KEY REFERENCE (config_write_reference_markdown) -->"
#define CONFIG_DOC_END "<!-- END GENERATED KEY REFERENCE -->"
int config_write_reference_markdown(FILE *f) __attribute__((warn_unused_result));

#endif
