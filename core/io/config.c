/* config: table-driven INI data file (see config.h and docs/data-file.md).
 *
 * Everything below follows KEYS[]: parsing (handler called by inih), range checks, -s overrides,
 * config_print, config_get and the Markdown reference. A value is parsed into a scratch `value`,
 * checked against the entry's bounds, then stored at the entry's offset in the struct. */
#define _XOPEN_SOURCE 700
#include "io/config.h"

#include "util/util.h"

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <ini.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- the key table ---------------------------------------------------------------------------- */

typedef enum { K_INT, K_DOUBLE, K_BOOL, K_STRING, K_ENUM, K_DLIST } key_type;

enum {
  F_MIN = 1u << 0,      /* has a lower bound */
  F_MIN_EXCL = 1u << 1, /* lower bound exclusive (value > min) */
  F_MAX = 1u << 2,      /* has an upper bound */
  F_MAX_EXCL = 1u << 3, /* upper bound exclusive (value < max) */
  F_NONEMPTY = 1u << 4, /* text must not be empty */
  F_PATH = 1u << 5      /* text is a path, resolved against the data file's directory */
};
#define GT (F_MIN | F_MIN_EXCL)
#define GE F_MIN
#define LT (F_MAX | F_MAX_EXCL)
#define LE F_MAX

typedef struct key_entry {
  const char *section, *key;
  key_type type;
  const char *unit;                /* "" if dimensionless */
  const char *def;                 /* default, as written in a data file */
  unsigned flags;
  double min, max;                 /* bounds (ints and doubles, and each item of a list) */
  int multiple;                    /* ints: must be a multiple of this (0 = no constraint) */
  const char *const *choices;      /* enums: NULL-terminated names, stored as the index */
  size_t offset;                   /* of the value in struct config */
  size_t size;                     /* strings: capacity; lists: capacity in items */
  size_t count_offset;             /* lists: offset of the int item count */
  uint64_t setbit;                 /* keys of a named section: its bit in the entry's `set` mask */
  const char *note;                /* appended to the cause of a range violation */
  const char *doc;
} key_entry;

typedef struct section_entry {
  const char *name, *doc;
} section_entry;

#define OFF(field) offsetof(config, field)
#define CAP(field) sizeof(((config *)0)->field)
#define NITEMS(field) (sizeof(((config *)0)->field) / sizeof(((config *)0)->field[0]))

static const char *const MESH_TYPES[] = {"tube", "gmsh", "stenosis", "stented", "partitioned", NULL};
static const char *const PARTITION_METHODS[] = {"metis", "block", NULL};
static const char *const TIME_SCHEMES[] = {"bdf2", "bdf1", NULL};
static const char *const INLET_TYPES[] = {"pulse", "csv", "sine2", NULL};
static const char *const BC_KINDS[] = {"normal_stress", "total_pressure", NULL};
static const char *const SOLVER_TYPES[] = {"direct", "facsi", NULL};
static const char *const DIRECT_KINDS[] = {"auto", "umfpack", "mumps", "klu", NULL};
static const char *const EXTENSIONS[] = {"harmonic", "elastic", NULL};
static const char *const ON_FAILURE[] = {"error", "continue", NULL};
static const char *const FACSI_VARIANTS[] = {"facsi", "block_jacobi", "block_gauss_seidel", NULL};
static const char *const FACSI_FLUIDS[] = {"simple", "simplec", "exact", NULL};
static const char *const ML_TYPES[] = {"sa", "nssa", NULL};
static const char *const ML_SMOOTHERS[] = {"symmetric_gauss_seidel", "gauss_seidel", "jacobi", "chebyshev", "ilu", NULL};
static const char *const ML_AGGREGATIONS[] = {"uncoupled", "mis", "uncoupled_mis", NULL};
static const char *const LOG_LEVELS[] = {"error", "warn", "info", "debug", NULL}; /* = UTIL_LOG_* */
_Static_assert(UTIL_LOG_ERROR == 0 && UTIL_LOG_WARN == 1 && UTIL_LOG_INFO == 2 && UTIL_LOG_DEBUG == 3,
               "LOG_LEVELS must list the names in the order of the UTIL_LOG_* values");

static const section_entry SECTIONS[] = {
    {"mesh", "Geometry and discretisation: the built-in straight tube (lumen plus wall layers) or a Gmsh "
             "MSH 4.1 file."},
    {"partition", "Distribution of the mesh over MPI ranks."},
    {"fluid", "Blood: incompressible Newtonian fluid."},
    {"wall", "Thick arterial wall: compressible elastic solid, optionally supported on its outer "
             "surface by a Robin (spring and dashpot) condition."},
    {"membrane", "Thin membrane on the fluid-wall interface (e.g. the intima); thickness 0 disables it."},
    {"stent", "Stent struts in the membrane (paper section 4.3, Table 7): zig-zag rings joined by axial "
              "links on the lumen surface, evaluated at the membrane quadrature points "
              "(docs/formulation-structure.md \"Stent\"); the struts keep [membrane] thickness."},
    {"atheroma", "Material of the atheroma solid region (Gmsh physical group `atheroma`; paper Table 4)."},
    {"time", "Time integration."},
    {"output", "Results and logging."},
    {"inlet", "Inlet boundary data: normal stress sigma n = -p_in(t) n on the fluid inlet section."},
    {"outlet", "Outlet boundary data: normal stress sigma n = -p_out n on the fluid outlet section."},
    {"newton", "Newton iterations on the monolithic residual (one Newton solve per time step)."},
    {"solver", "Linear solver of each Newton step."},
    {"facsi", "FaCSI block preconditioner of GMRES (solver.type = facsi; docs/facsi.md): variant, fluid "
              "approximation and one sub-solver per block (structure S, geometry G, fluid momentum F, "
              "pressure Schur complement S_p), each an ML V-cycle or an exact factorisation."},
    {"probe", "Probe lines on the interface Gamma (lines of constant angle theta along the axis)."},
    {"geometry", "Extension of the interface displacement into the fluid domain (the ALE map)."},
    {"checkpoint", "Restart checkpoints in output.directory (docs/checkpoint-format.md; `lamina run --restart`)."},
};

static const char NU_NOTE[] = "for a compressible solid (0.5 is the incompressible limit)";

static const key_entry KEYS[] = {
    /* [mesh] */
    {.section = "mesh", .key = "type", .type = K_ENUM, .unit = "", .def = "tube", .choices = MESH_TYPES,
     .offset = OFF(mesh.type),
     .doc = "Mesh source: `tube` builds the straight tube from the keys below, `gmsh` reads `file`, "
            "`stenosis` / `stented` build the tube with the plaque of the `plaque_*` keys protruding into the "
            "lumen / bulging the wall outward (docs/mesh.md), `partitioned` reads the offline-partitioned mesh "
            "directory `file` written by `lamina partition --write` (each rank reads only its part; docs/parallel.md)."},
    {.section = "mesh", .key = "file", .type = K_STRING, .unit = "", .def = "", .flags = F_PATH,
     .offset = OFF(mesh.file), .size = CAP(mesh.file),
     .doc = "Gmsh MSH 4.1 file (physical groups give the region tags); required when type = gmsh. With type = "
            "partitioned: the directory written by `lamina partition --write`."},
    {.section = "mesh", .key = "radius", .type = K_DOUBLE, .unit = "cm", .def = "0.5", .flags = GT,
     .offset = OFF(mesh.radius), .doc = "Lumen radius of the tube."},
    {.section = "mesh", .key = "length", .type = K_DOUBLE, .unit = "cm", .def = "5", .flags = GT,
     .offset = OFF(mesh.length), .doc = "Length of the tube."},
    {.section = "mesh", .key = "wall_thickness", .type = K_DLIST, .unit = "cm", .def = "0.1", .flags = GT,
     .offset = OFF(mesh.wall_thickness), .size = NITEMS(mesh.wall_thickness),
     .count_offset = OFF(mesh.n_wall_layers),
     .doc = "Thickness of each wall layer, inner to outer, comma-separated (one entry per layer)."},
    {.section = "mesh", .key = "n_circ", .type = K_INT, .unit = "", .def = "16", .flags = GE, .min = 8,
     .multiple = 4, .offset = OFF(mesh.n_circ), .doc = "Cells around the circumference."},
    {.section = "mesh", .key = "n_axial", .type = K_INT, .unit = "", .def = "20", .flags = GE, .min = 1,
     .offset = OFF(mesh.n_axial), .doc = "Cells along the axis."},
    {.section = "mesh", .key = "n_radial_lumen", .type = K_INT, .unit = "", .def = "3", .flags = GE,
     .min = 1, .offset = OFF(mesh.n_radial_lumen), .doc = "Cells across the lumen radius."},
    {.section = "mesh", .key = "n_radial_layer", .type = K_INT, .unit = "", .def = "2", .flags = GE,
     .min = 1, .offset = OFF(mesh.n_radial_layer), .doc = "Cells across each wall layer."},
    {.section = "mesh", .key = "refinement", .type = K_INT, .unit = "", .def = "1", .flags = GE | LE,
     .min = 1, .max = 64, .offset = OFF(mesh.refinement),
     .doc = "Refinement level: every cell count above is multiplied by this factor."},
    {.section = "mesh", .key = "stats", .type = K_BOOL, .unit = "", .def = "false",
     .offset = OFF(mesh.stats), .doc = "Print mesh statistics (cells, nodes, quality) after building."},
    {.section = "mesh", .key = "plaque_center", .type = K_DOUBLE, .unit = "cm", .def = "-1",
     .offset = OFF(mesh.plaque_center),
     .doc = "Axial centre of the plaque (type = stenosis / stented); negative: length / 2."},
    {.section = "mesh", .key = "plaque_length", .type = K_DOUBLE, .unit = "cm", .def = "2", .flags = GT,
     .offset = OFF(mesh.plaque_length), .doc = "Axial length of the plaque's support (inside the tube)."},
    {.section = "mesh", .key = "plaque_theta", .type = K_DOUBLE, .unit = "deg", .def = "90",
     .offset = OFF(mesh.plaque_theta), .doc = "Angle of the plaque's centre (from the x axis)."},
    {.section = "mesh", .key = "plaque_angle", .type = K_DOUBLE, .unit = "deg", .def = "314", .flags = GT | LE,
     .max = 360, .offset = OFF(mesh.plaque_angle),
     .doc = "Angular extent of the plaque's support (the default gives about 60 % area stenosis)."},
    {.section = "mesh", .key = "plaque_thickness", .type = K_DOUBLE, .unit = "cm", .def = "0.118", .flags = GT,
     .offset = OFF(mesh.plaque_thickness),
     .doc = "Maximum thickness added by the plaque (< radius for type = stenosis)."},
    {.section = "mesh", .key = "n_radial_plaque", .type = K_INT, .unit = "", .def = "2", .flags = GE, .min = 1,
     .offset = OFF(mesh.n_radial_plaque), .doc = "Cells across the plaque (multiplied by refinement)."},
    {.section = "mesh", .key = "stent_h_axial", .type = K_DOUBLE, .unit = "cm", .def = "0", .flags = GE, .min = 0,
     .offset = OFF(mesh.stent_h_axial),
     .doc = "type = stenosis / stented: axial cell size (divided by refinement) over the stent's range "
            "[stent.start - strut_width, stent.start + stent.length + strut_width], graded to length / n_axial "
            "outside; 0: uniform axial cells (docs/mesh.md \"Resolved stent\")."},
    {.section = "mesh", .key = "stent_grading", .type = K_DOUBLE, .unit = "", .def = "1.2", .flags = GT | LE,
     .min = 1, .max = 2, .offset = OFF(mesh.stent_grading),
     .doc = "Growth ratio of neighbouring axial cells between the stent's cells (stent_h_axial) and the "
            "coarse ones."},
    {.section = "mesh", .key = "lumen_coarsening", .type = K_INT, .unit = "", .def = "0", .flags = GE | LE,
     .min = 0, .max = 6, .offset = OFF(mesh.lumen_coarsening),
     .doc = "type = stenosis / stented: halve the cells around the lumen this many times from the wall inward "
            "(2:1 transitions in the outermost lumen rings), so a fine n_circ on the wall does not refine "
            "the whole lumen; needs n_radial_lumen >= lumen_coarsening and n_circ / 2^lumen_coarsening a "
            "multiple of 4."},
    {.section = "mesh", .key = "memory_check", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(mesh.memory_check),
     .doc = "Before building the mesh, estimate the memory of the case (about 8 KB per DoF plus the mesh "
            "arrays; docs/running.md \"Memory check\") and refuse it if the estimate exceeds the physical "
            "memory of the machine. false skips the check."},
    /* [partition] */
    {.section = "partition", .key = "method", .type = K_ENUM, .unit = "", .def = "metis",
     .choices = PARTITION_METHODS, .offset = OFF(partition.method),
     .doc = "`metis` (graph partitioning of the cells) or `block` (contiguous blocks of cell numbers)."},
    {.section = "partition", .key = "imbalance", .type = K_DOUBLE, .unit = "", .def = "1.01",
     .flags = GE | LE, .min = 1.0, .max = 2.0, .offset = OFF(partition.imbalance),
     .doc = "Allowed load imbalance per constraint (fluid tets, wall tets): largest part / average part (METIS ubvec; 1.01: u rows within 1 % on the tube at refinement 2, docs/hpc.md)."},
    /* [fluid] */
    {.section = "fluid", .key = "density", .type = K_DOUBLE, .unit = "g/cm^3", .def = "1", .flags = GT,
     .offset = OFF(fluid.density), .doc = "Fluid density."},
    {.section = "fluid", .key = "viscosity", .type = K_DOUBLE, .unit = "g/(cm s)", .def = "0.03",
     .flags = GT, .offset = OFF(fluid.viscosity), .doc = "Dynamic viscosity (poise)."},
    {.section = "fluid", .key = "reference_pressure", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "0",
     .offset = OFF(fluid.reference_pressure),
     .doc = "The reference pressure p_ref at which the wall is stress free: the section loads (normal_stress, "
            "total_pressure, 0D outlets) act as p - p_ref, the fluid's pressure unknown is the gauge pressure "
            "p - p_ref, and the outputs (XDMF pressure, steps.csv p_<name>) report the absolute p = gauge + "
            "p_ref. 0: absolute pressures on a stress-free wall. [boundary NAME] reference_pressure overrides "
            "it for one section's load (docs/registry.md \"Reference pressure\")."},
    /* [wall] */
    {.section = "wall", .key = "density", .type = K_DLIST, .unit = "g/cm^3", .def = "1.2", .flags = GT,
     .offset = OFF(wall.density_layer), .size = NITEMS(wall.density_layer), .count_offset = OFF(wall.n_density),
     .doc = "Wall density: one value for all layers, or one per wall layer (inner to outer; regions wall0, "
            "wall1, ...)."},
    {.section = "wall", .key = "young", .type = K_DLIST, .unit = "dyne/cm^2", .def = "3e6", .flags = GT,
     .offset = OFF(wall.young_layer), .size = NITEMS(wall.young_layer), .count_offset = OFF(wall.n_young),
     .doc = "Young's modulus of the wall: one value for all layers, or one per wall layer."},
    {.section = "wall", .key = "poisson", .type = K_DLIST, .unit = "", .def = "0.3", .flags = GE | LT,
     .min = 0, .max = 0.5, .offset = OFF(wall.poisson_layer), .size = NITEMS(wall.poisson_layer),
     .count_offset = OFF(wall.n_poisson), .note = NU_NOTE,
     .doc = "Poisson ratio of the wall (compressible: strictly below 0.5): one value, or one per wall layer."},
    {.section = "wall", .key = "robin_stiffness", .type = K_DOUBLE, .unit = "dyne/cm^3", .def = "0",
     .flags = GE, .offset = OFF(wall.robin_stiffness),
     .doc = "Elastic support of the outer wall surface (traction = -stiffness * displacement)."},
    {.section = "wall", .key = "robin_damping", .type = K_DOUBLE, .unit = "dyne s/cm^3", .def = "0",
     .flags = GE, .offset = OFF(wall.robin_damping),
     .doc = "Viscous support of the outer wall surface (traction = -damping * velocity)."},
    {.section = "wall", .key = "prestress_pressure", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "0",
     .flags = GE, .offset = OFF(wall.prestress_pressure),
     .doc = "Prestress: the lumen pressure p0 the reference (imaged) geometry is in equilibrium with. Before the "
            "time loop one static solve K d0 = f(p0) gives the initial stress, whose internal force is added to "
            "the wall residual, so a fluid load p0 leaves the wall at d_s = 0 (docs/formulation-structure.md "
            "\"Prestress\"). 0 = no prestress."},
    {.section = "wall", .key = "prestress_geometric", .type = K_BOOL, .unit = "", .def = "false",
     .offset = OFF(wall.prestress_geometric),
     .doc = "With prestress_pressure > 0: add the geometric stiffness of the prestress (int grad v : grad d "
            "sigma0, wall and membrane) to the structure block S. false keeps the linear wall's stiffness "
            "(the response to p - p0 is the unprestressed one); see docs/formulation-structure.md \"Prestress\"."},
    /* [membrane] */
    {.section = "membrane", .key = "thickness", .type = K_DOUBLE, .unit = "cm", .def = "0", .flags = GE,
     .offset = OFF(membrane.thickness), .doc = "Membrane thickness; 0 disables the membrane."},
    {.section = "membrane", .key = "density", .type = K_DOUBLE, .unit = "g/cm^3", .def = "1.2", .flags = GT,
     .offset = OFF(membrane.density), .doc = "Membrane density."},
    {.section = "membrane", .key = "young", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "3e6",
     .flags = GT, .offset = OFF(membrane.young), .doc = "Young's modulus of the membrane."},
    {.section = "membrane", .key = "poisson", .type = K_DOUBLE, .unit = "", .def = "0.3", .flags = GE | LT,
     .min = 0, .max = 0.5, .offset = OFF(membrane.poisson), .note = NU_NOTE,
     .doc = "Poisson ratio of the membrane."},
    /* [stent] */
    {.section = "stent", .key = "enabled", .type = K_BOOL, .unit = "", .def = "false",
     .offset = OFF(stent.enabled), .doc = "Put the stent strut pattern into the membrane (needs membrane.thickness > 0)."},
    {.section = "stent", .key = "start", .type = K_DOUBLE, .unit = "cm", .def = "2",
     .offset = OFF(stent.start), .doc = "Axial coordinate z of the proximal end of the stent."},
    {.section = "stent", .key = "length", .type = K_DOUBLE, .unit = "cm", .def = "2", .flags = GT,
     .offset = OFF(stent.length), .doc = "Axial length of the stent (rings and gaps)."},
    {.section = "stent", .key = "rings", .type = K_INT, .unit = "", .def = "6", .flags = GE, .min = 1,
     .offset = OFF(stent.rings), .doc = "Number of zig-zag rings."},
    {.section = "stent", .key = "crowns", .type = K_INT, .unit = "", .def = "8", .flags = GE, .min = 1,
     .offset = OFF(stent.crowns), .doc = "Peaks per ring (2 crowns straight struts per ring)."},
    {.section = "stent", .key = "gap", .type = K_DOUBLE, .unit = "cm", .def = "0.1", .flags = GE,
     .offset = OFF(stent.gap), .doc = "Axial gap between adjacent rings (bridged by the links)."},
    {.section = "stent", .key = "links", .type = K_INT, .unit = "", .def = "2", .flags = GE, .min = 0,
     .offset = OFF(stent.links), .doc = "Straight axial links per gap, evenly spaced crown to crown (0 = none, at most crowns)."},
    {.section = "stent", .key = "strut_width", .type = K_DOUBLE, .unit = "cm", .def = "0.01", .flags = GT,
     .offset = OFF(stent.strut_width), .doc = "Width of the struts and links in the unrolled lumen surface."},
    {.section = "stent", .key = "young", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "2.43e12", .flags = GT,
     .offset = OFF(stent.young), .doc = "Young's modulus of the struts (paper Table 7)."},
    {.section = "stent", .key = "density", .type = K_DOUBLE, .unit = "g/cm^3", .def = "8.5", .flags = GT,
     .offset = OFF(stent.density), .doc = "Density of the struts (paper Table 7)."},
    {.section = "stent", .key = "poisson", .type = K_DOUBLE, .unit = "", .def = "0.31", .flags = GE | LT,
     .min = 0, .max = 0.5, .offset = OFF(stent.poisson), .doc = "Poisson ratio of the struts (paper Table 7)."},
    /* [atheroma] */
    {.section = "atheroma", .key = "density", .type = K_DOUBLE, .unit = "g/cm^3", .def = "1.2", .flags = GT,
     .offset = OFF(atheroma.density), .doc = "Atheroma density."},
    {.section = "atheroma", .key = "young", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "5.02e6",
     .flags = GT, .offset = OFF(atheroma.young), .doc = "Young's modulus of the atheroma (paper Table 4)."},
    {.section = "atheroma", .key = "poisson", .type = K_DOUBLE, .unit = "", .def = "0.3", .flags = GE | LT,
     .min = 0, .max = 0.5, .offset = OFF(atheroma.poisson), .note = NU_NOTE,
     .doc = "Poisson ratio of the atheroma."},
    /* [time] */
    {.section = "time", .key = "dt", .type = K_DOUBLE, .unit = "s", .def = "0.001", .flags = GT,
     .offset = OFF(time.dt), .doc = "Time step."},
    {.section = "time", .key = "end", .type = K_DOUBLE, .unit = "s", .def = "0.01", .flags = GT,
     .offset = OFF(time.end), .doc = "Final time (at least one step: end >= dt)."},
    {.section = "time", .key = "scheme", .type = K_ENUM, .unit = "", .def = "bdf2", .choices = TIME_SCHEMES,
     .offset = OFF(time.scheme),
     .doc = "Backward differentiation formula: `bdf2` (second order; BDF1 on the first step) or `bdf1`."},
    {.section = "time", .key = "max_cuts", .type = K_INT, .unit = "", .def = "4", .flags = GE | LE, .min = 0,
     .max = 20, .offset = OFF(time.max_cuts),
     .doc = "A failed step is retried with the time step halved, down to dt / 2^max_cuts; 0 = no cut (a failed "
            "step stops the run after the preconditioner rebuild). docs/running.md \"Robust solves\"."},
    {.section = "time", .key = "regrow_after", .type = K_INT, .unit = "", .def = "4", .flags = GE, .min = 1,
     .offset = OFF(time.regrow_after),
     .doc = "Good sub-steps of a cut time step before it is doubled again (where the doubled sub-step stays "
            "aligned with the time.dt grid)."},
    {.section = "time", .key = "cycles", .type = K_INT, .unit = "", .def = "0", .flags = GE, .min = 0,
     .offset = OFF(time.cycles),
     .doc = "Run cardiac cycles of period output.cycle until the periodic state: at most this many (the end time is "
            "cycles x output.cycle, or time.end if that is given and earlier), ending early at the first cycle whose "
            "change from the previous one is at most time.periodicity (docs/running.md \"Periodic state\"); 0 = off."},
    {.section = "time", .key = "periodicity", .type = K_DOUBLE, .unit = "", .def = "0.01", .flags = GE | LE,
     .min = 0, .max = 1, .offset = OFF(time.periodicity),
     .doc = "Relative cycle-to-cycle change of the flow rates, section pressures and probe displacements that ends a "
            "time.cycles run (0 = run every cycle)."},
    /* [output] */
    {.section = "output", .key = "directory", .type = K_STRING, .unit = "", .def = "out",
     .flags = F_NONEMPTY, .offset = OFF(output.directory), .size = CAP(output.directory),
     .doc = "Directory for results (created if missing; relative to the working directory)."},
    {.section = "output", .key = "every", .type = K_INT, .unit = "", .def = "1", .flags = GE, .min = 1,
     .offset = OFF(output.every), .doc = "Write results every n-th time step."},
    {.section = "output", .key = "log_level", .type = K_ENUM, .unit = "", .def = "info",
     .choices = LOG_LEVELS, .offset = OFF(output.log_level), .doc = "Verbosity of the log on rank 0."},
    {.section = "output", .key = "strain", .type = K_BOOL, .unit = "", .def = "true", .offset = OFF(output.strain),
     .doc = "Wall strain cell fields `strain`, `principal_strain`, `max_shear_strain` (docs/output.md)."},
    {.section = "output", .key = "wss", .type = K_BOOL, .unit = "", .def = "true", .offset = OFF(output.wss),
     .doc = "Wall shear stress cell fields `wss`, `wss_magnitude` on the interface (docs/output.md)."},
    {.section = "output", .key = "cycle", .type = K_DOUBLE, .unit = "s", .def = "0", .flags = GE, .min = 0,
     .offset = OFF(output.cycle),
     .doc = "Cardiac cycle T for TAWSS and OSI (a whole multiple of time.dt; written at the end of every cycle; "
            "0 = off; docs/output.md)."},
    /* [inlet] */
    {.section = "inlet", .key = "type", .type = K_ENUM, .unit = "", .def = "pulse", .choices = INLET_TYPES,
     .offset = OFF(inlet.type),
     .doc = "`pulse`: p_in = amplitude for t < duration, then 0; `csv`: p_in(t) interpolated linearly from `file`; "
            "`sine2`: the smooth pulse p_in = amplitude sin^2(pi t / duration) for t < duration, then 0."},
    {.section = "inlet", .key = "amplitude", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "1.33e4",
     .offset = OFF(inlet.amplitude), .doc = "Pulse inlet pressure (paper 4.1: 1.33e4 = 10 mmHg)."},
    {.section = "inlet", .key = "duration", .type = K_DOUBLE, .unit = "s", .def = "0.003", .flags = GE,
     .offset = OFF(inlet.duration), .doc = "Pulse length: p_in = amplitude on [0, duration); a step loads its average over [t^n, t^{n+1}], so "
            "the impulse is amplitude x duration for any dt (docs/registry.md \"Waveforms\")."},
    {.section = "inlet", .key = "file", .type = K_STRING, .unit = "", .def = "", .flags = F_PATH,
     .offset = OFF(inlet.file), .size = CAP(inlet.file),
     .doc = "CSV waveform (header line, then rows time,pressure with increasing time); required when type = csv."},
    {.section = "inlet", .key = "periodic", .type = K_BOOL, .unit = "", .def = "false",
     .offset = OFF(inlet.periodic),
     .doc = "Repeat the CSV waveform with period (last time - first time); else hold the end values."},
    {.section = "inlet", .key = "kind", .type = K_ENUM, .unit = "", .def = "normal_stress", .choices = BC_KINDS,
     .offset = OFF(inlet.kind),
     .doc = "`normal_stress`: sigma n = -p_in n; `total_pressure`: the paper's eq. 24 load "
            "-int (p_in - rho/2 |u|^2) v.n (dynamic pressure, exact Jacobian)."},
    {.section = "inlet", .key = "ramp", .type = K_DOUBLE, .unit = "s", .def = "0", .flags = GE,
     .offset = OFF(inlet.ramp),
     .doc = "Start-up ramp T: p_in(t) multiplied by (1 - cos(pi t / T)) / 2 for t < T (C1); 0 = none."},
    {.section = "inlet", .key = "backflow", .type = K_DOUBLE, .unit = "", .def = "0", .flags = GE,
     .offset = OFF(inlet.backflow),
     .doc = "Backflow stabilisation beta: R_u += -(beta rho/2) int min(u.n, 0) u.v on the inlet (dissipates the "
            "kinetic energy that flows in; docs/formulation-fluid.md \"Backflow stabilisation\"); 0 = off."},
    /* [outlet] */
    {.section = "outlet", .key = "pressure", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "0",
     .offset = OFF(outlet.pressure), .doc = "Constant outlet pressure p_out."},
    {.section = "outlet", .key = "kind", .type = K_ENUM, .unit = "", .def = "normal_stress", .choices = BC_KINDS,
     .offset = OFF(outlet.kind), .doc = "As [inlet] kind, with p_out."},
    {.section = "outlet", .key = "backflow", .type = K_DOUBLE, .unit = "", .def = "0", .flags = GE,
     .offset = OFF(outlet.backflow), .doc = "As [inlet] backflow, on the outlet."},
    /* [newton] */
    {.section = "newton", .key = "abstol", .type = K_DOUBLE, .unit = "", .def = "0", .flags = GE,
     .offset = OFF(newton.abstol),
     .doc = "Absolute tolerance: stop when max|R_k| <= abstol + reltol max|R_0| (residual units mixed: "
            "force rows in dyne, kinematic rows in cm/s)."},
    {.section = "newton", .key = "reltol", .type = K_DOUBLE, .unit = "", .def = "1e-6", .flags = GE | LT,
     .min = 0, .max = 1, .offset = OFF(newton.reltol), .doc = "Relative tolerance (see abstol)."},
    {.section = "newton", .key = "max_iterations", .type = K_INT, .unit = "", .def = "10", .flags = GE,
     .min = 1, .offset = OFF(newton.max_iterations),
     .doc = "Iterations per time step; not converging within them stops the run with an error."},
    {.section = "newton", .key = "shape_derivatives", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(newton.shape_derivatives),
     .doc = "Include the derivatives of the fluid residual with respect to the mesh displacement (exact "
            "Newton); false gives a quasi-Newton method."},
    {.section = "newton", .key = "extrapolate", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(newton.extrapolate), .doc = "Initial guess 2 X^n - X^(n-1) instead of X^n."},
    {.section = "newton", .key = "chord_last", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(newton.chord_last),
     .doc = "solver.type = facsi: a correction predicted to be the last one (last contraction rho_k/rho_k-1 <= "
            "0.5 rho_target/rho_k) reuses the Jacobian and preconditioner of the previous iteration instead of "
            "assembling them again (docs/running.md \"Newton\")."},
    {.section = "newton", .key = "floor_factor", .type = K_DOUBLE, .unit = "", .def = "1000", .flags = GT,
     .offset = OFF(newton.floor_factor),
     .doc = "Round-off floor of the scaled residual: Newton has converged at rho_k <= floor_factor * DBL_EPSILON "
            "even above the tolerance (docs/running.md \"Robust solves\")."},
    {.section = "newton", .key = "stagnation", .type = K_INT, .unit = "", .def = "3", .flags = GE, .min = 0,
     .offset = OFF(newton.stagnation),
     .doc = "Newton stops early (and the step is retried) when rho_k >= rho_(k-stagnation) for k > stagnation: "
            "no progress in that many iterations; 0 = only newton.max_iterations stops it."},
    {.section = "newton", .key = "breakdown_floor", .type = K_DOUBLE, .unit = "", .def = "100", .flags = GE,
     .min = 1, .offset = OFF(newton.breakdown_floor),
     .doc = "A GMRES breakdown at rho_k <= breakdown_floor x the round-off floor accepts the iterate as "
            "converged (no GMRES restart, no retry)."},
    /* [solver] */
    {.section = "solver", .key = "type", .type = K_ENUM, .unit = "", .def = "facsi", .choices = SOLVER_TYPES,
     .offset = OFF(solver.type), .doc = "`direct`: factorise the whole monolithic Jacobian (reference solver); `facsi`: the FaCSI "
            "preconditioned GMRES (keys below and [facsi])."},
    {.section = "solver", .key = "direct", .type = K_ENUM, .unit = "", .def = "auto", .choices = DIRECT_KINDS,
     .offset = OFF(solver.direct),
     .doc = "Direct solver: `umfpack` (1 rank only), `mumps` or `klu` (Amesos, any number of ranks); "
            "`auto` = umfpack on 1 rank, mumps on more."},
    {.section = "solver", .key = "rtol", .type = K_DOUBLE, .unit = "", .def = "1e-6", .flags = GT | LT,
     .min = 0, .max = 1, .offset = OFF(solver.rtol),
     .doc = "facsi: GMRES relative residual tolerance |r|/|r0| of each Newton correction (with "
            "eisenstat_walker: the lower bound of the forcing term)."},
    {.section = "solver", .key = "krylov", .type = K_INT, .unit = "", .def = "200", .flags = GE, .min = 1,
     .offset = OFF(solver.krylov), .doc = "facsi: GMRES restart length (Krylov subspace size)."},
    {.section = "solver", .key = "max_iterations", .type = K_INT, .unit = "", .def = "500", .flags = GE,
     .min = 1, .offset = OFF(solver.max_iterations), .doc = "facsi: GMRES iterations per Newton correction."},
    {.section = "solver", .key = "eisenstat_walker", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(solver.eisenstat_walker),
     .doc = "facsi: adaptive GMRES tolerance eta_k = 0.9 (|R_k|/|R_k-1|)^2, safeguarded and limited to "
            "[rtol, 0.1] (Eisenstat and Walker 1996, choice 2)."},
    {.section = "solver", .key = "on_failure", .type = K_ENUM, .unit = "", .def = "error", .choices = ON_FAILURE,
     .offset = OFF(solver.on_failure),
     .doc = "facsi: GMRES not reaching its tolerance: `error` stops the run (all ranks), `continue` logs a "
            "warning and Newton goes on with the inexact correction."},
    {.section = "solver", .key = "retry_rebuild", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(solver.retry_rebuild),
     .doc = "facsi: the first retry of a step that failed for a linear cause (GMRES failure or breakdown, "
            "unconverged or Eisenstat-Walker GMRES solves) rebuilds the preconditioner and solves GMRES to rtol "
            "before the time step is cut; false = cut at once."},
    /* [facsi] */
    {.section = "facsi", .key = "variant", .type = K_ENUM, .unit = "", .def = "facsi", .choices = FACSI_VARIANTS,
     .offset = OFF(facsi.variant),
     .doc = "`facsi` (structure -> geometry -> fluid, C1s_t dropped), `block_jacobi` (all coupling blocks "
            "dropped) or `block_gauss_seidel` (fluid -> structure -> geometry)."},
    {.section = "facsi", .key = "fluid", .type = K_ENUM, .unit = "", .def = "simple", .choices = FACSI_FLUIDS,
     .offset = OFF(facsi.fluid),
     .doc = "Fluid saddle-point approximation: `simple` (D = diag F), `simplec` (D = abs row sums of F), "
            "`exact` (factorised [F Bt; B 0], research option)."},
    {.section = "facsi", .key = "shape_derivatives", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(facsi.shape_derivatives),
     .doc = "Keep the shape-derivative blocks in the preconditioner (FaCSI step 4; only with "
            "newton.shape_derivatives = true)."},
    {.section = "facsi", .key = "outlet_correction", .type = K_BOOL, .unit = "", .def = "true",
     .offset = OFF(facsi.outlet_correction),
     .doc = "The 0D outlets' rank-one Jacobian terms alpha v v^T in the fluid solve of the preconditioner, exactly "
            "(Woodbury: one fluid solve per outlet at each fluid build); false: in the GMRES operator only "
            "(docs/facsi.md \"0D outlets\")."},
    {.section = "facsi", .key = "reuse", .type = K_BOOL, .unit = "", .def = "true", .offset = OFF(facsi.reuse),
     .doc = "Reuse the fluid preconditioners (F^, S_p) across Newton iterations and time steps while GMRES needs "
            "at most reuse_factor x the iterations per decade of residual reduction of their first solve "
            "(docs/facsi.md \"Reuse\")."},
    {.section = "facsi", .key = "reuse_factor", .type = K_DOUBLE, .unit = "", .def = "1.5", .flags = GE, .min = 1,
     .offset = OFF(facsi.reuse_factor), .doc = "Rebuild trigger of facsi.reuse (growth factor of the GMRES iterations per decade)."},
#define FACSI_BLOCK_KEYS(B, NAME, SOLVER, TYPE, CYCLES, SWEEPS, THRESHOLD)                                                \
  {.section = "facsi", .key = #B "_solver", .type = K_STRING, .unit = "", .def = SOLVER, .flags = F_NONEMPTY,      \
   .offset = OFF(facsi.B.solver), .size = CAP(facsi.B.solver),                                                   \
   .doc = NAME " sub-solver, a name of the sub-solver registry (`lamina precond --list`, docs/facsi.md \"Sub-solvers\"): " \
          "`auto`, `hypre`, `ml`, `exact`, `cholesky`, `cholesky_schur`, `cholesky_local`; per-block options as `" #B ".KIND.OPTION = value`."}, \
  {.section = "facsi", .key = #B "_type", .type = K_ENUM, .unit = "", .def = TYPE, .choices = ML_TYPES,        \
   .offset = OFF(facsi.B.type), .doc = NAME " ML: `sa` (smoothed aggregation) or `nssa` (non-symmetric SA)."}, \
  {.section = "facsi", .key = #B "_cycles", .type = K_INT, .unit = "", .def = CYCLES, .flags = GE | LE,        \
   .min = 1, .max = 20, .offset = OFF(facsi.B.cycles), .doc = NAME " ML: V-cycles per application."},         \
  {.section = "facsi", .key = #B "_sweeps", .type = K_INT, .unit = "", .def = SWEEPS, .flags = GE | LE,        \
   .min = 1, .max = 20, .offset = OFF(facsi.B.sweeps), .doc = NAME " ML: smoother sweeps per level."},        \
  {.section = "facsi", .key = #B "_smoother", .type = K_ENUM, .unit = "", .def = "symmetric_gauss_seidel",     \
   .choices = ML_SMOOTHERS, .offset = OFF(facsi.B.smoother), .doc = NAME " ML: smoother."},                  \
  {.section = "facsi", .key = #B "_max_levels", .type = K_INT, .unit = "", .def = "10", .flags = GE | LE,      \
   .min = 1, .max = 20, .offset = OFF(facsi.B.max_levels), .doc = NAME " ML: maximum number of levels."},     \
  {.section = "facsi", .key = #B "_aggregation", .type = K_ENUM, .unit = "", .def = "uncoupled",               \
   .choices = ML_AGGREGATIONS, .offset = OFF(facsi.B.aggregation), .doc = NAME " ML: aggregation scheme."},                                                                                                   \
  {.section = "facsi", .key = #B "_threshold", .type = K_DOUBLE, .unit = "", .def = THRESHOLD, .flags = GE | LE,     \
   .min = 0, .max = 1, .offset = OFF(facsi.B.threshold),                                                       \
   .doc = NAME " ML: aggregation drop threshold (`aggregation: threshold`): connections weaker than this "    \
          "fraction are dropped when aggregating (helps thin, anisotropic cells); 0 keeps all."}
    FACSI_BLOCK_KEYS(structure, "Structure block S", "auto", "sa", "3", "3", "0.1"),
    FACSI_BLOCK_KEYS(geometry, "Geometry block G", "auto", "sa", "1", "2", "0"),
    FACSI_BLOCK_KEYS(momentum, "Fluid momentum block F", "auto", "nssa", "1", "2", "0"),
    FACSI_BLOCK_KEYS(schur, "Pressure Schur complement S_p", "auto", "sa", "1", "2", "0"),
#undef FACSI_BLOCK_KEYS
    /* [probe] */
    {.section = "probe", .key = "angles", .type = K_DLIST, .unit = "degree", .def = "0", .flags = GE | LE,
     .min = -360, .max = 360, .offset = OFF(probe.angles), .size = NITEMS(probe.angles),
     .count_offset = OFF(probe.n_angles),
     .doc = "Angles theta = atan2(y, x) of the probe lines, comma-separated; each writes "
            "probe_theta<deg>.csv."},
    /* [geometry] */
    {.section = "geometry", .key = "extension", .type = K_ENUM, .unit = "", .def = "harmonic",
     .choices = EXTENSIONS, .offset = OFF(geometry.extension),
     .doc = "`harmonic` (vector Laplacian) or `elastic` (linear elasticity stiffened by (V0/Ve)^chi)."},
    {.section = "geometry", .key = "chi", .type = K_DOUBLE, .unit = "", .def = "1", .flags = GE,
     .offset = OFF(geometry.chi), .doc = "Stiffening power of the elastic extension (0 = plain elasticity)."},
    {.section = "geometry", .key = "poisson", .type = K_DOUBLE, .unit = "", .def = "0.3", .flags = GE | LT,
     .min = 0, .max = 0.5, .offset = OFF(geometry.poisson), .note = NU_NOTE,
     .doc = "Pseudo Poisson ratio of the elastic extension."},
    /* [checkpoint] */
    {.section = "checkpoint", .key = "every", .type = K_INT, .unit = "", .def = "0", .flags = GE, .min = 0,
     .offset = OFF(checkpoint.every),
     .doc = "Write a checkpoint every n-th time step (0 = not by step count)."},
    {.section = "checkpoint", .key = "seconds", .type = K_DOUBLE, .unit = "s", .def = "0", .flags = GE, .min = 0,
     .offset = OFF(checkpoint.seconds),
     .doc = "Write a checkpoint when this much wall time passed since the last one (0 = not by time)."},
    {.section = "checkpoint", .key = "keep", .type = K_INT, .unit = "", .def = "2", .flags = GE, .min = 0,
     .offset = OFF(checkpoint.keep), .doc = "Number of newest checkpoints kept (0 = keep all)."},
};

#define NKEYS ((int)(sizeof KEYS / sizeof KEYS[0]))
#define NSECTIONS ((int)(sizeof SECTIONS / sizeof SECTIONS[0]))

/* ---- the key tables of the named sections [region NAME] and [boundary NAME] ---------------------
 * Offsets are relative to one config_region / config_boundary; `setbit` is the CONFIG_REGION_* /
 * CONFIG_BOUNDARY_* bit recorded when the key is given. A key not given keeps the table default in
 * the struct; the registry falls back to the defaults of the name instead (docs/registry.md). */
static const char *const BOUNDARY_CONDITIONS[] = {"normal_stress", "total_pressure", "clamped", "free", "robin",
                                                  "resistance", "rcr", "coronary", "flow_rate", NULL};
static const char *const FLOW_PROFILES[] = {"auto", "parabolic", "poisson", "plug", NULL}; /* CONFIG_PROFILE_* */
static const char *const WAVEFORMS[] = {"constant", "pulse", "csv", "sine2", NULL};
static const char *const ROBIN_COMPONENTS[] = {"all", "normal", NULL}; /* = CONFIG_ROBIN_* */
static const char *const BACKFLOW_FORMS[] = {"inertial", "tangential", "reversed", NULL}; /* CONFIG_BACKFLOW_* */
_Static_assert((int)CONFIG_COND_NORMAL_STRESS == (int)CONFIG_BC_NORMAL_STRESS &&
                   (int)CONFIG_COND_TOTAL_PRESSURE == (int)CONFIG_BC_TOTAL_PRESSURE,
               "boundary conditions extend the [inlet]/[outlet] kinds");
#define ROFF(field) offsetof(config_region, field)
#define BOFF(field) offsetof(config_boundary, field)

static const key_entry REGION_KEYS[] = {
    {.section = "region", .key = "density", .type = K_DOUBLE, .unit = "g/cm^3", .def = "1.2", .flags = GT,
     .offset = ROFF(density), .setbit = CONFIG_REGION_DENSITY,
     .doc = "Density of the solid region's wall material. Not given: the region's default material "
            "([wall] item k for wallk, [atheroma] for atheroma), else this default."},
    {.section = "region", .key = "young", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "3e6", .flags = GT,
     .offset = ROFF(young), .setbit = CONFIG_REGION_YOUNG,
     .doc = "Young's modulus of the region. Not given: the region's default material; required for a region "
            "without one (any name other than wall0..wall7, wall, atheroma)."},
    {.section = "region", .key = "poisson", .type = K_DOUBLE, .unit = "", .def = "0.3", .flags = GE | LT,
     .min = 0, .max = 0.5, .offset = ROFF(poisson), .note = NU_NOTE, .setbit = CONFIG_REGION_POISSON,
     .doc = "Poisson ratio of the region. Not given: the region's default material, else this default."},
};


#define ZD_KEY(name_, field_, bit_, unit_, text_)                                                                \
  {.section = "boundary", .key = name_, .type = K_DOUBLE, .unit = unit_, .def = "0", .flags = GE,                  \
   .offset = BOFF(field_), .setbit = bit_, .doc = text_}
#define ZD_RES "dyne s/cm^5"
#define ZD_CAP "cm^5/dyne"
#define ZD_P "dyne/cm^2"

static const key_entry BOUNDARY_KEYS[] = {
    {.section = "boundary", .key = "condition", .type = K_ENUM, .unit = "", .def = "normal_stress",
     .choices = BOUNDARY_CONDITIONS, .offset = BOFF(condition), .setbit = CONFIG_BOUNDARY_CONDITION,
     .doc = "Fluid faces: `normal_stress` (sigma n = -p(t) n), `total_pressure` (eq. 24 with p(t)), a 0D "
            "outlet, `resistance`, `rcr` or `coronary` (sigma n = -P n with P from the outlet's flow, docs/registry.md "
            "\"0D outlets\"), or `flow_rate` (u = Q(t) g, keys flow, profile, circle_tolerance); solid faces: "
            "`clamped` (d_s = 0), `free` (no traction) or `robin` (spring and dashpot). Not given: the "
            "group's default (inlet, outlet, wall_inlet, wall_outlet, outer_wall), else normal_stress on a "
            "fluid face; a solid face without default must give it."},
    {.section = "boundary", .key = "pressure", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "0",
     .offset = BOFF(pressure), .setbit = CONFIG_BOUNDARY_PRESSURE,
     .doc = "Constant pressure p (waveform = constant)."},
    {.section = "boundary", .key = "waveform", .type = K_ENUM, .unit = "", .def = "constant", .choices = WAVEFORMS,
     .offset = BOFF(waveform), .setbit = CONFIG_BOUNDARY_WAVEFORM,
     .doc = "p(t): `constant` = pressure; `pulse`, `csv`, `sine2` as [inlet] type, with amplitude, duration, "
            "file, periodic."},
    {.section = "boundary", .key = "amplitude", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "0",
     .offset = BOFF(amplitude), .setbit = CONFIG_BOUNDARY_AMPLITUDE, .doc = "Pulse or sine2 amplitude."},
    {.section = "boundary", .key = "duration", .type = K_DOUBLE, .unit = "s", .def = "0", .flags = GE,
     .offset = BOFF(duration), .setbit = CONFIG_BOUNDARY_DURATION, .doc = "Pulse or sine2 length."},
    {.section = "boundary", .key = "file", .type = K_STRING, .unit = "", .def = "", .flags = F_PATH,
     .offset = BOFF(file), .size = sizeof(((config_boundary *)0)->file), .setbit = CONFIG_BOUNDARY_FILE,
     .doc = "CSV waveform (header line, then rows time,pressure with increasing time); waveform = csv."},
    {.section = "boundary", .key = "periodic", .type = K_BOOL, .unit = "", .def = "false",
     .offset = BOFF(periodic), .setbit = CONFIG_BOUNDARY_PERIODIC,
     .doc = "Repeat the CSV waveform with period (last time - first time); else hold the end values."},
    {.section = "boundary", .key = "robin_stiffness", .type = K_DOUBLE, .unit = "dyne/cm^3", .def = "0",
     .flags = GE, .offset = BOFF(robin_stiffness), .setbit = CONFIG_BOUNDARY_ROBIN_STIFFNESS,
     .doc = "condition = robin: traction = -stiffness * displacement."},
    {.section = "boundary", .key = "robin_damping", .type = K_DOUBLE, .unit = "dyne s/cm^3", .def = "0",
     .flags = GE, .offset = BOFF(robin_damping), .setbit = CONFIG_BOUNDARY_ROBIN_DAMPING,
     .doc = "condition = robin: traction = -damping * velocity."},
    {.section = "boundary", .key = "ramp", .type = K_DOUBLE, .unit = "s", .def = "0", .flags = GE,
     .offset = BOFF(ramp), .setbit = CONFIG_BOUNDARY_RAMP,
     .doc = "Start-up ramp T of p(t), any waveform: p multiplied by (1 - cos(pi t / T)) / 2 for t < T (C1); "
            "0 = none. Not given on the inlet: [inlet] ramp."},
    {.section = "boundary", .key = "backflow", .type = K_DOUBLE, .unit = "", .def = "0", .flags = GE,
     .offset = BOFF(backflow), .setbit = CONFIG_BOUNDARY_BACKFLOW,
     .doc = "Fluid faces: backflow stabilisation beta (as [inlet] backflow). Not given: the group's default "
            "([inlet]/[outlet] backflow), else 0."},
    /* 0D outlets (fsi/zerod.h, docs/registry.md "0D outlets") */
    ZD_KEY("r", r, CONFIG_BOUNDARY_R, ZD_RES, "condition = resistance: P = r Q + pd (r > 0)."),
    {.section = "boundary", .key = "pd", .type = K_DOUBLE, .unit = ZD_P, .def = "0", .offset = BOFF(pd),
     .setbit = CONFIG_BOUNDARY_PD, .doc = "condition = resistance or rcr: the distal pressure Pd."},
    ZD_KEY("rp", rp, CONFIG_BOUNDARY_RP, ZD_RES, "condition = rcr: the proximal resistance Rp (>= 0)."),
    ZD_KEY("c", c, CONFIG_BOUNDARY_C, ZD_CAP, "condition = rcr: the capacitance C (> 0)."),
    ZD_KEY("rd", rd, CONFIG_BOUNDARY_RD, ZD_RES, "condition = rcr: the distal resistance Rd (> 0)."),
    {.section = "boundary", .key = "p0", .type = K_DOUBLE, .unit = ZD_P, .def = "0", .offset = BOFF(p0),
     .setbit = CONFIG_BOUNDARY_P0,
     .doc = "condition = rcr or coronary: the initial pressure of the capacitor(s). Not given: the steady state of "
            "the outlet for the flow of the initial state (initialise from flow)."},
    ZD_KEY("ra", ra, CONFIG_BOUNDARY_RA, ZD_RES, "condition = coronary: the arterial resistance Ra (>= 0)."),
    ZD_KEY("ram", ram, CONFIG_BOUNDARY_RAM, ZD_RES, "condition = coronary: the microvascular resistance Ram (> 0)."),
    ZD_KEY("rv", rv, CONFIG_BOUNDARY_RV, ZD_RES, "condition = coronary: the venous resistance Rv (> 0)."),
    ZD_KEY("ca", ca, CONFIG_BOUNDARY_CA, ZD_CAP, "condition = coronary: the arterial capacitance Ca (> 0)."),
    ZD_KEY("cim", cim, CONFIG_BOUNDARY_CIM, ZD_CAP, "condition = coronary: the intramyocardial capacitance Cim (> 0)."),
    {.section = "boundary", .key = "pv", .type = K_DOUBLE, .unit = ZD_P, .def = "0", .offset = BOFF(pv),
     .setbit = CONFIG_BOUNDARY_PV, .doc = "condition = coronary: the venous pressure Pv."},
    {.section = "boundary", .key = "robin_components", .type = K_ENUM, .unit = "", .def = "all",
     .choices = ROBIN_COMPONENTS, .offset = BOFF(robin_components), .setbit = CONFIG_BOUNDARY_ROBIN_COMPONENTS,
     .doc = "condition = robin: `all` (traction = -k_s d - c_s v, every component) or `normal` (traction = "
            "-(k_s d.n + c_s v.n) n: the wall slides freely along the surface; docs/formulation-structure.md "
            "\"Robin support\")."},
    {.section = "boundary", .key = "flow", .type = K_DOUBLE, .unit = "cm^3/s", .def = "0",
     .offset = BOFF(flow), .setbit = CONFIG_BOUNDARY_FLOW,
     .doc = "condition = flow_rate, waveform = constant: the flow rate Q (> 0 into the domain). With "
            "flow_rate, amplitude (pulse, sine2) is in cm^3/s and a csv file has columns time,flow."},
    {.section = "boundary", .key = "profile", .type = K_ENUM, .unit = "", .def = "auto", .choices = FLOW_PROFILES,
     .offset = BOFF(profile), .setbit = CONFIG_BOUNDARY_PROFILE,
     .doc = "condition = flow_rate: the velocity profile g (u = Q(t) g, int g.n dA = -1): `parabolic` "
            "(Poiseuille, circular sections only), `poisson` (-Laplace phi = 1 on the face, any shape), `plug` "
            "(uniform); `auto`: parabolic if the section is circular within circle_tolerance, else poisson."},
    {.section = "boundary", .key = "circle_tolerance", .type = K_DOUBLE, .unit = "", .def = "0.02", .flags = GT | LT,
     .min = 0, .max = 1, .offset = BOFF(circle_tolerance), .setbit = CONFIG_BOUNDARY_CIRCLE_TOLERANCE,
     .doc = "condition = flow_rate: a section is circular when every rim vertex lies within this fraction of "
            "the mean rim radius from the centroid (parabolic profile)."},
    {.section = "boundary", .key = "backflow_form", .type = K_ENUM, .unit = "", .def = "inertial",
     .choices = BACKFLOW_FORMS, .offset = BOFF(backflow_form), .setbit = CONFIG_BOUNDARY_BACKFLOW_FORM,
     .doc = "Fluid faces: the backflow term -(beta rho/2) int min(u.n, 0) (P u).v with P = I (`inertial`, the "
            "whole inflow velocity), P = I - n n^T (`tangential`, its tangential part only) or `reversed` "
            "(only flow reversed relative to the section's mean flow direction sign(Q)); "
            "docs/formulation-fluid.md \"Backflow stabilisation\"."},
    {.section = "boundary", .key = "backflow_gradient", .type = K_DOUBLE, .unit = "", .def = "0.01", .flags = GE,
     .offset = BOFF(backflow_gradient), .setbit = CONFIG_BOUNDARY_BACKFLOW_GRADIENT,
     .doc = "Fluid faces: surface-gradient regularisation c: R_u += int c rho h^2 (-u.n)_+ grad_G u : grad_G v "
            "(damps face-scale inflow profiles; docs/formulation-fluid.md \"Backflow stabilisation\"); 0 = off. "
            "Not given: 0.01 on every fluid group (the default that runs the Gmsh tube, bench/results/backflow.md)."},
    {.section = "boundary", .key = "reference_pressure", .type = K_DOUBLE, .unit = "dyne/cm^2", .def = "0",
     .offset = BOFF(reference_pressure), .setbit = CONFIG_BOUNDARY_REFERENCE_PRESSURE,
     .doc = "condition normal_stress, total_pressure, resistance, rcr or coronary: the datum of this section's "
            "pressure, its load is p(t) - reference_pressure (0D outlets: P - reference_pressure). Not given: "
            "[fluid] reference_pressure. A value other than [fluid]'s shifts this section's load by a constant "
            "against the others (docs/registry.md \"Reference pressure\")."},
};

/* A family of named sections: [word NAME] entries stored in an array of config. */
typedef struct family_entry {
  const char *word, *doc;
  const key_entry *keys;
  int nkeys, max;
  size_t count_offset, array_offset, elem_size, name_offset, line_offset, set_offset;
} family_entry;

#define NITEMS_OF(a) ((int)(sizeof a / sizeof a[0]))
static const family_entry FAMILIES[] = {
    {"region", "The wall material of the solid region NAME of the mesh (a tube's wall0, wall1, ...; any Gmsh "
               "physical volume). Overrides that region's default ([wall] lists, [atheroma]); see "
               "docs/registry.md.",
     REGION_KEYS, NITEMS_OF(REGION_KEYS), CONFIG_MAX_REGIONS, OFF(nregion), OFF(region), sizeof(config_region),
     ROFF(name), ROFF(line), ROFF(set)},
    {"boundary", "The condition on the face group NAME of the mesh (a tube's inlet, outlet, wall_inlet, "
                 "wall_outlet, outer_wall; any Gmsh physical surface). Overrides that group's default ([inlet], "
                 "[outlet], clamped ends, [wall] robin_*); see docs/registry.md.",
     BOUNDARY_KEYS, NITEMS_OF(BOUNDARY_KEYS), CONFIG_MAX_BOUNDARIES, OFF(nboundary), OFF(boundary),
     sizeof(config_boundary), BOFF(name), BOFF(line), BOFF(set)},
};
#define NFAMILIES NITEMS_OF(FAMILIES)

/* Other names of named-section keys (docs/data-file.md): [word NAME] alias = v sets key. Giving a key and
 * one of its aliases in one section is an error (handler_family_key), like a duplicate key. */
static const struct {
  const char *word, *alias, *key;
} FAMILY_ALIASES[] = {
    {"boundary", "type", "condition"},
    {"boundary", "stiffness", "robin_stiffness"},
    {"boundary", "damping", "robin_damping"},
};
#define NALIASES NITEMS_OF(FAMILY_ALIASES)
#define FAMILY_KEYS_MAX 64 /* keys per named-section table (bits of the 64-bit `set`) */
#define FAMILY_MAX 64      /* entries per family */
_Static_assert(CONFIG_MAX_REGIONS <= FAMILY_MAX && CONFIG_MAX_BOUNDARIES <= FAMILY_MAX, "FAMILY_MAX too small");
_Static_assert(sizeof BOUNDARY_KEYS / sizeof BOUNDARY_KEYS[0] <= FAMILY_KEYS_MAX, "FAMILY_KEYS_MAX too small");

/* ---- small text helpers --------------------------------------------------------------------- */

#define MSG_MAX 1536
#define CAUSE_MAX 512
#define ALLOWED_MAX 512

/* snprintf for messages: silently truncates (util's message buffer is bounded anyway). */
static void say(char *buf, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void say(char *buf, size_t n, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, n, fmt, ap);
  va_end(ap);
}

static int ieq(const char *a, const char *b) { /* ASCII case-insensitive equality */
  for (; *a && *b; a++, b++)
    if (tolower((unsigned char)*a) != tolower((unsigned char)*b)) return 0;
  return *a == *b;
}

/* Copy [s, s+n) into buf with surrounding blanks removed. */
static void trim_copy(char *buf, size_t cap, const char *s, size_t n) {
  while (n > 0 && isspace((unsigned char)*s)) s++, n--;
  while (n > 0 && isspace((unsigned char)s[n - 1])) n--;
  if (n >= cap) n = cap - 1;
  memcpy(buf, s, n);
  buf[n] = '\0';
}

/* Shortest %g representation that reads back to exactly v. */
static void format_double(double v, char *buf, size_t n) {
  for (int p = 1; p <= 17; p++) {
    snprintf(buf, n, "%.*g", p, v);
    if (strtod(buf, NULL) == v) return;
  }
}

static const key_entry *find_key(const char *section, const char *key) {
  for (int i = 0; i < NKEYS; i++)
    if (!strcmp(KEYS[i].section, section) && !strcmp(KEYS[i].key, key)) return &KEYS[i];
  return NULL;
}

static int known_section(const char *section) {
  for (int i = 0; i < NSECTIONS; i++)
    if (!strcmp(SECTIONS[i].name, section)) return 1;
  return 0;
}

static void list_sections(char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < NSECTIONS && len < n; i++)
    len += (size_t)snprintf(buf + len, n - len, "%s[%s]", i ? ", " : "", SECTIONS[i].name);
  for (int i = 0; i < NFAMILIES && len < n; i++)
    len += (size_t)snprintf(buf + len, n - len, ", [%s NAME]", FAMILIES[i].word);
}

static void list_keys(const char *section, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < NKEYS && len < n; i++)
    if (!strcmp(KEYS[i].section, section))
      len += (size_t)snprintf(buf + len, n - len, "%s%s", len ? ", " : "", KEYS[i].key);
}

/* "> 0", ">= 8", "[0, 0.5)" for an entry's bounds. */
static void describe_bounds(const key_entry *e, char *buf, size_t n) {
  char lo[32], hi[32];
  format_double(e->min, lo, sizeof lo);
  format_double(e->max, hi, sizeof hi);
  if ((e->flags & F_MIN) && (e->flags & F_MAX))
    snprintf(buf, n, "%c%s, %s%c", (e->flags & F_MIN_EXCL) ? '(' : '[', lo, hi, (e->flags & F_MAX_EXCL) ? ')' : ']');
  else if (e->flags & F_MIN)
    snprintf(buf, n, "%s %s", (e->flags & F_MIN_EXCL) ? ">" : ">=", lo);
  else if (e->flags & F_MAX)
    snprintf(buf, n, "%s %s", (e->flags & F_MAX_EXCL) ? "<" : "<=", hi);
  else
    snprintf(buf, n, "any");
}

/* The "allowed" text of an entry (messages, config_print comments and the docs). */
static void describe_allowed(const key_entry *e, char *buf, size_t n) {
  char b[128];
  describe_bounds(e, b, sizeof b);
  switch (e->type) {
  case K_INT:
    if (e->multiple)
      snprintf(buf, n, "integer %s, multiple of %d", b, e->multiple);
    else
      snprintf(buf, n, "integer %s", b);
    break;
  case K_DOUBLE: snprintf(buf, n, "%s", b); break;
  case K_BOOL: snprintf(buf, n, "true, false, yes, no, on, off, 1, 0"); break;
  case K_STRING:
    if (e->flags & F_PATH)
      snprintf(buf, n, "file path, absolute or relative to the data file's directory%s",
               (e->flags & F_NONEMPTY) ? "" : "; empty = none");
    else
      snprintf(buf, n, "%s", (e->flags & F_NONEMPTY) ? "non-empty text" : "any text");
    break;
  case K_ENUM: {
    size_t len = 0;
    buf[0] = '\0';
    for (int i = 0; e->choices[i] && len < n; i++)
      len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", e->choices[i]);
    break;
  }
  case K_DLIST:
    snprintf(buf, n, "%s, or a comma-separated list of 1 to %zu values, each %s", b, e->size, b);
    break;
  }
}

static const char *type_name(const key_entry *e) {
  switch (e->type) {
  case K_INT: return "integer";
  case K_DOUBLE: return "real";
  case K_BOOL: return "boolean";
  case K_STRING: return (e->flags & F_PATH) ? "path" : "text";
  case K_ENUM: return "choice";
  case K_DLIST: return "real list";
  }
  return "?";
}

/* ---- parsing and checking one value ------------------------------------------------------------ */

#define LIST_MAX 64 /* largest list capacity of any entry */
_Static_assert(CONFIG_MAX_WALL_LAYERS <= LIST_MAX, "value.list too small for mesh.wall_thickness");

typedef struct value {
  long i;
  double d;
  bool b;
  int count;
  double list[LIST_MAX];
  char text[CONFIG_PATH_MAX];
} value;

/* Bounds check of a number; 0 if inside, else a cause "must be > 0 <note>" in cause. */
static int check_bounds(const key_entry *e, double v, char *cause, size_t n) {
  char lo[32], hi[32];
  format_double(e->min, lo, sizeof lo);
  format_double(e->max, hi, sizeof hi);
  const char *note = e->note ? e->note : "";
  const char *sp = e->note ? " " : "";
  if (e->flags & F_MIN) {
    int bad = (e->flags & F_MIN_EXCL) ? !(v > e->min) : !(v >= e->min);
    if (bad) {
      snprintf(cause, n, "must be %s %s%s%s", (e->flags & F_MIN_EXCL) ? ">" : ">=", lo, sp, note);
      return 1;
    }
  }
  if (e->flags & F_MAX) {
    int bad = (e->flags & F_MAX_EXCL) ? !(v < e->max) : !(v <= e->max);
    if (bad) {
      snprintf(cause, n, "must be %s %s%s%s", (e->flags & F_MAX_EXCL) ? "<" : "<=", hi, sp, note);
      return 1;
    }
  }
  return 0;
}

static int parse_int(const key_entry *e, const char *s, value *v, char *cause, size_t n) {
  char *end;
  errno = 0;
  long x = strtol(s, &end, 10);
  if (end == s || *end != '\0' || isspace((unsigned char)*s)) {
    snprintf(cause, n, "not an integer");
    return 1;
  }
  if (errno == ERANGE || x < INT_MIN || x > INT_MAX) {
    snprintf(cause, n, "integer too large");
    return 1;
  }
  if (check_bounds(e, (double)x, cause, n)) return 1;
  if (e->multiple && x % e->multiple != 0) {
    snprintf(cause, n, "must be a multiple of %d", e->multiple);
    return 1;
  }
  v->i = x;
  return 0;
}

/* strtod with a full-string check; nan and inf are rejected. */
static int parse_real(const char *s, double *x, char *cause, size_t n) {
  char *end;
  errno = 0;
  *x = strtod(s, &end);
  if (end == s || *end != '\0' || isspace((unsigned char)*s)) {
    snprintf(cause, n, "not a number");
    return 1;
  }
  if (!isfinite(*x)) {
    snprintf(cause, n, "not a finite number");
    return 1;
  }
  return 0;
}

static int parse_double(const key_entry *e, const char *s, value *v, char *cause, size_t n) {
  if (parse_real(s, &v->d, cause, n)) return 1;
  return check_bounds(e, v->d, cause, n);
}

static int parse_bool(const char *s, value *v, char *cause, size_t n) {
  static const char *const yes[] = {"true", "yes", "on", "1"}, *const no[] = {"false", "no", "off", "0"};
  for (int i = 0; i < 4; i++) {
    if (ieq(s, yes[i])) return v->b = true, 0;
    if (ieq(s, no[i])) return v->b = false, 0;
  }
  snprintf(cause, n, "not a boolean");
  return 1;
}

static int parse_enum(const key_entry *e, const char *s, value *v, char *cause, size_t n) {
  for (int i = 0; e->choices[i]; i++)
    if (ieq(s, e->choices[i])) return v->i = i, 0;
  snprintf(cause, n, "not one of the choices");
  return 1;
}


/* Comma-separated reals; each item within the entry's bounds; 1..e->size items. */
static int parse_dlist(const key_entry *e, const char *s, value *v, char *cause, size_t n) {
  size_t cap = e->size < LIST_MAX ? e->size : LIST_MAX;
  v->count = 0;
  for (const char *item = s;; item++) {
    const char *comma = strchr(item, ',');
    size_t len = comma ? (size_t)(comma - item) : strlen(item);
    char buf[64], sub[CAUSE_MAX / 2];
    trim_copy(buf, sizeof buf, item, len);
    if ((size_t)v->count == cap) {
      snprintf(cause, n, "more than %zu values", cap);
      return 1;
    }
    if (!*buf) {
      snprintf(cause, n, "item %d is empty", v->count + 1);
      return 1;
    }
    double x;
    if (parse_real(buf, &x, sub, sizeof sub) || check_bounds(e, x, sub, sizeof sub)) {
      if (!comma && v->count == 0) snprintf(cause, n, "%s", sub); /* a single value: as for a scalar key */
      else snprintf(cause, n, "item %d (%s): %s", v->count + 1, buf, sub);
      return 1;
    }
    v->list[v->count++] = x;
    if (!comma) return 0;
    item = comma;
  }
}

/* Text: emptiness, characters that would not survive config_print -> reload, path resolution
 * against base (if given and the path is relative), capacity. */
static int parse_text(const key_entry *e, const char *s, const char *base, value *v, char *cause,
                      size_t n) {
  if ((e->flags & F_NONEMPTY) && !*s) {
    snprintf(cause, n, "must not be empty");
    return 1;
  }
  for (const char *p = s; *p; p++) {
    if (iscntrl((unsigned char)*p)) {
      snprintf(cause, n, "contains a control character");
      return 1;
    }
    if (*p == ';' && p > s && isspace((unsigned char)p[-1])) {
      snprintf(cause, n, "contains ' ;', which starts a comment in a data file");
      return 1;
    }
  }
  int len;
  if ((e->flags & F_PATH) && base && *base && *s && s[0] != '/')
    len = snprintf(v->text, sizeof v->text, "%s/%s", base, s);
  else
    len = snprintf(v->text, sizeof v->text, "%s", s);
  size_t cap = e->size < sizeof v->text ? e->size : sizeof v->text;
  if (len < 0 || (size_t)len >= cap) {
    snprintf(cause, n, "longer than %zu characters", cap - 1);
    return 1;
  }
  return 0;
}

/* Parse text s (already trimmed) for entry e into v, with all per-key checks. */
static int parse_value(const key_entry *e, const char *s, const char *base, value *v, char *cause,
                       size_t n) {
  if (!*s && e->type != K_STRING) {
    snprintf(cause, n, "empty value");
    return 1;
  }
  switch (e->type) {
  case K_INT: return parse_int(e, s, v, cause, n);
  case K_DOUBLE: return parse_double(e, s, v, cause, n);
  case K_BOOL: return parse_bool(s, v, cause, n);
  case K_ENUM: return parse_enum(e, s, v, cause, n);
  case K_DLIST: return parse_dlist(e, s, v, cause, n);
  case K_STRING: return parse_text(e, s, base, v, cause, n);
  }
  snprintf(cause, n, "internal error: unknown key type");
  return 1;
}

/* Store v at e->offset of base (a config, or one named-section entry). */
static void store_value(const key_entry *e, const value *v, void *base) {
  char *c = base, *p = c + e->offset;
  switch (e->type) {
  case K_INT:
  case K_ENUM: *(int *)p = (int)v->i; break;
  case K_DOUBLE: *(double *)p = v->d; break;
  case K_BOOL: *(bool *)p = v->b; break;
  case K_STRING: snprintf(p, e->size, "%s", v->text); break;
  case K_DLIST:
    memcpy(p, v->list, (size_t)v->count * sizeof(double));
    *(int *)((char *)c + e->count_offset) = v->count;
    break;
  }
}

/* The stored value as a data file would write it. Invalid enum indices or list counts produce text
 * that does not parse (so config_validate reports them). */
static void format_value(const key_entry *e, const void *base, char *buf, size_t n) {
  const char *c = base, *p = c + e->offset;
  buf[0] = '\0';
  switch (e->type) {
  case K_INT: snprintf(buf, n, "%d", *(const int *)p); break;
  case K_DOUBLE: format_double(*(const double *)p, buf, n); break;
  case K_BOOL: snprintf(buf, n, "%s", *(const bool *)p ? "true" : "false"); break;
  case K_STRING: snprintf(buf, n, "%.*s", (int)strnlen(p, e->size), p); break;
  case K_ENUM: {
    int k = *(const int *)p, m = 0;
    while (e->choices[m]) m++;
    if (k >= 0 && k < m)
      snprintf(buf, n, "%s", e->choices[k]);
    else
      snprintf(buf, n, "<invalid choice index %d>", k);
    break;
  }
  case K_DLIST: {
    int count = *(const int *)((const char *)c + e->count_offset);
    if (count < 1 || (size_t)count > e->size) {
      snprintf(buf, n, "<invalid item count %d>", count);
      break;
    }
    size_t len = 0;
    for (int i = 0; i < count && len < n; i++) {
      char x[32];
      format_double(((const double *)p)[i], x, sizeof x);
      len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", x);
    }
    break;
  }
  }
}

/* "<loc>: [section] key = value: <cause>; allowed: <allowed>" (section: e->section, or "region NAME") */
static void value_message_in(char *msg, size_t n, const char *loc, const char *section, const key_entry *e,
                             const char *text, const char *cause) {
  char allowed[ALLOWED_MAX];
  describe_allowed(e, allowed, sizeof allowed);
  say(msg, n, "%s: [%s] %s = %s: %s; allowed: %s", loc, section, e->key, text, cause, allowed);
}

static void value_message(char *msg, size_t n, const char *loc, const key_entry *e, const char *text,
                          const char *cause) {
  value_message_in(msg, n, loc, e->section, e, text, cause);
}

/* Messages for a section or key that is not in the table. */
static void unknown_message(char *msg, size_t n, const char *loc, const char *section, const char *key,
                            const char *text) {
  char allowed[ALLOWED_MAX];
  if (!*section) {
    list_sections(allowed, sizeof allowed);
    say(msg, n, "%s: %s = %s: key outside of any section; allowed: put it under one of %s", loc, key,
             text, allowed);
  } else if (!known_section(section)) {
    list_sections(allowed, sizeof allowed);
    say(msg, n, "%s: [%s] %s = %s: unknown section [%s]; allowed: %s", loc, section, key, text,
             section, allowed);
  } else {
    list_keys(section, allowed, sizeof allowed);
    say(msg, n, "%s: [%s] %s = %s: unknown key '%s' in [%s]; allowed: %s", loc, section, key, text,
             key, section, allowed);
  }
}

/* ---- named sections: entries, names, lookups ----------------------------------------------------- */

static char *fam_elem(const family_entry *f, const config *c, int i) {
  return (char *)c + f->array_offset + (size_t)i * f->elem_size;
}
static int *fam_count(const family_entry *f, const config *c) { return (int *)((char *)c + f->count_offset); }
static char *fam_name(const family_entry *f, char *elem) { return elem + f->name_offset; }
static int *fam_line(const family_entry *f, char *elem) { return (int *)(elem + f->line_offset); }
static uint64_t *fam_set(const family_entry *f, char *elem) { return (uint64_t *)(elem + f->set_offset); }

/* The family whose word starts `section` ("region media" -> region; name "media", trimmed, may be
 * empty); NULL if the first word is not a family word. */
static const family_entry *family_of_section(const char *section, char *name, size_t n) {
  for (int i = 0; i < NFAMILIES; i++) {
    size_t len = strlen(FAMILIES[i].word);
    if (strncmp(section, FAMILIES[i].word, len) || (section[len] && !isspace((unsigned char)section[len])))
      continue;
    trim_copy(name, n, section + len, strlen(section + len));
    return &FAMILIES[i];
  }
  return NULL;
}

/* NAME of [region NAME] / [boundary NAME]: 1..CONFIG_NAME_MAX-1 of letters, digits, _ - . +; 0 if ok. */
static int check_name(const char *name, char *cause, size_t n) {
  if (!*name) return snprintf(cause, n, "the name is missing"), 1;
  if (strlen(name) >= CONFIG_NAME_MAX)
    return snprintf(cause, n, "name longer than %d characters", CONFIG_NAME_MAX - 1), 1;
  for (const char *p = name; *p; p++)
    if (!isalnum((unsigned char)*p) && !strchr("_-.+", *p))
      return snprintf(cause, n, "character '%c' in the name", *p), 1;
  return 0;
}
static const char NAME_ALLOWED[] = "a name of 1 to 63 letters, digits, '_', '-', '.', '+' (the mesh's name)";

static int fam_find(const family_entry *f, const config *c, const char *name) {
  for (int i = 0; i < *fam_count(f, c); i++)
    if (!strcmp(fam_name(f, fam_elem(f, c, i)), name)) return i;
  return -1;
}

static const key_entry *fam_find_key(const family_entry *f, const char *key) {
  for (int a = 0; a < NALIASES; a++) /* an alias names its key */
    if (!strcmp(FAMILY_ALIASES[a].word, f->word) && !strcmp(FAMILY_ALIASES[a].alias, key)) key = FAMILY_ALIASES[a].key;
  for (int k = 0; k < f->nkeys; k++)
    if (!strcmp(f->keys[k].key, key)) return &f->keys[k];
  return NULL;
}

/* The alias of key k of family f, NULL if it has none. */
static const char *fam_key_alias(const family_entry *f, const key_entry *k) {
  for (int a = 0; a < NALIASES; a++)
    if (!strcmp(FAMILY_ALIASES[a].word, f->word) && !strcmp(FAMILY_ALIASES[a].key, k->key)) return FAMILY_ALIASES[a].alias;
  return NULL;
}

/* "Aliases: `type` = `condition`, ..." of family f (empty if it has none). */
static void list_fam_aliases(const family_entry *f, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int a = 0; a < NALIASES && len < n; a++)
    if (!strcmp(FAMILY_ALIASES[a].word, f->word))
      len += (size_t)snprintf(buf + len, n - len, "%s`%s` = `%s`", len ? ", " : "Aliases: ", FAMILY_ALIASES[a].alias,
                              FAMILY_ALIASES[a].key);
}

/* Index of entry `name`, appended (keys at their table defaults, none set) if absent; -1 if full. */
static int fam_get(const family_entry *f, config *c, const char *name, int line) {
  int i = fam_find(f, c, name);
  if (i >= 0) return i;
  int *count = fam_count(f, c);
  if (*count >= f->max) return -1;
  char *e = fam_elem(f, c, *count);
  memset(e, 0, f->elem_size);
  snprintf(fam_name(f, e), CONFIG_NAME_MAX, "%s", name);
  *fam_line(f, e) = line;
  value v;
  char cause[CAUSE_MAX];
  for (int k = 0; k < f->nkeys; k++) {
    if (parse_value(&f->keys[k], f->keys[k].def, NULL, &v, cause, sizeof cause)) {
      fprintf(stderr, "lamina: internal error: default of [%s NAME] %s = %s: %s\n", f->word, f->keys[k].key,
              f->keys[k].def, cause);
      abort();
    }
    store_value(&f->keys[k], &v, e);
  }
  return (*count)++;
}

static void list_fam_keys(const family_entry *f, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int k = 0; k < f->nkeys && len < n; k++) {
    const char *alias = fam_key_alias(f, &f->keys[k]);
    len += (size_t)snprintf(buf + len, n - len, "%s%s%s%s%s", k ? ", " : "", f->keys[k].key, alias ? " (or " : "",
                            alias ? alias : "", alias ? ")" : "");
  }
}

/* "<loc>: [region NAME]: <cause>; allowed: ..." for a bad section header or a full table. 0 if the
 * header is fine; the entry index in *index. */
static int fam_header(const family_entry *f, config *c, const char *name, int line, const char *loc, int *index,
                      char *msg, size_t n) {
  char cause[CAUSE_MAX];
  if (check_name(name, cause, sizeof cause)) {
    say(msg, n, "%s: [%s%s%s]: %s; allowed: [%s NAME] with %s", loc, f->word, *name ? " " : "", name, cause, f->word,
        NAME_ALLOWED);
    return 1;
  }
  *index = fam_get(f, c, name, line);
  if (*index < 0) {
    say(msg, n, "%s: [%s %s]: more than %d [%s NAME] sections; allowed: at most %d", loc, f->word, name, f->max,
        f->word, f->max);
    return 1;
  }
  return 0;
}

/* Parse text for key `key` of entry i of family f and store it (setting its bit). 0 if fine, else
 * the message in msg. */
static int fam_assign(const family_entry *f, config *c, int i, const char *key, const char *text, const char *base,
                      const char *loc, char *msg, size_t n) {
  char *e = fam_elem(f, c, i), section[CONFIG_NAME_MAX + 16], cause[CAUSE_MAX];
  snprintf(section, sizeof section, "%s %s", f->word, fam_name(f, e));
  const key_entry *k = fam_find_key(f, key);
  if (!k) {
    char allowed[ALLOWED_MAX];
    list_fam_keys(f, allowed, sizeof allowed);
    say(msg, n, "%s: [%s] %s = %s: unknown key '%s' in [%s]; allowed: %s", loc, section, key, text, key, section,
        allowed);
    return 1;
  }
  value *v = util_malloc(1, sizeof *v);
  if (!v) return say(msg, n, "%s: out of memory", loc), 1;
  int bad = parse_value(k, text, base, v, cause, sizeof cause);
  if (bad)
    value_message_in(msg, n, loc, section, k, text, cause);
  else
    store_value(k, v, e), *fam_set(f, e) |= k->setbit;
  free(v);
  return bad;
}

/* Named sections in config_validate: counts, names (valid, unique), every key's value. */
static int fam_validate(const config *c) {
  char text[CONFIG_PATH_MAX + 64], cause[CAUSE_MAX], msg[MSG_MAX], section[CONFIG_NAME_MAX + 16];
  for (int fi = 0; fi < NFAMILIES; fi++) {
    const family_entry *f = &FAMILIES[fi];
    int count = *fam_count(f, c);
    if (count < 0 || count > f->max)
      return UTIL_ERROR(UTIL_ERR_INPUT, "invalid configuration: %d [%s NAME] sections; allowed: 0 to %d", count,
                        f->word, f->max);
    for (int i = 0; i < count; i++) {
      char *e = fam_elem(f, c, i), *name = fam_name(f, e);
      if (strnlen(name, CONFIG_NAME_MAX) == CONFIG_NAME_MAX || check_name(name, cause, sizeof cause))
        return UTIL_ERROR(UTIL_ERR_INPUT, "invalid configuration: [%s %.*s] (entry %d): %s; allowed: %s", f->word,
                          CONFIG_NAME_MAX - 1, name, i, cause, NAME_ALLOWED);
      if (fam_find(f, c, name) != i)
        return UTIL_ERROR(UTIL_ERR_INPUT, "invalid configuration: [%s %s] appears twice (entries %d and %d); "
                          "allowed: one entry per name", f->word, name, fam_find(f, c, name), i);
      snprintf(section, sizeof section, "%s %s", f->word, name);
      value *v;
      UTIL_ALLOC(v, 1);
      for (int k = 0; k < f->nkeys; k++) {
        format_value(&f->keys[k], e, text, sizeof text);
        if (parse_value(&f->keys[k], text, NULL, v, cause, sizeof cause)) {
          free(v);
          value_message_in(msg, sizeof msg, "invalid configuration", section, &f->keys[k], text, cause);
          return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
        }
      }
      free(v);
    }
  }
  return 0;
}

/* -s region.NAME.key=value: `rest` = "NAME.key" up to eq (NAME between the first and the last dot). */
static int fam_override(const family_entry *f, config *c, const char *rest, const char *eq, const char *loc) {
  char name[256], key[128], text[CONFIG_PATH_MAX], msg[MSG_MAX], cwd[CONFIG_PATH_MAX];
  const char *dot = NULL;
  for (const char *p = rest; p < eq; p++)
    if (*p == '.') dot = p;
  if (!dot)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s: malformed override; allowed: %s.NAME.key=value (e.g. -s "
                      "boundary.outlet.pressure=100)", loc, f->word);
  trim_copy(name, sizeof name, rest, (size_t)(dot - rest));
  trim_copy(key, sizeof key, dot + 1, (size_t)(eq - dot - 1));
  trim_copy(text, sizeof text, eq + 1, strlen(eq + 1));
  int i, before = *fam_count(f, c);
  if (fam_header(f, c, name, 0, loc, &i, msg, sizeof msg)) return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
  if (!getcwd(cwd, sizeof cwd)) cwd[0] = '\0';
  if (fam_assign(f, c, i, key, text, cwd, loc, msg, sizeof msg)) {
    *fam_count(f, c) = before; /* a rejected override leaves the configuration unchanged */
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
  }
  return 0;
}

/* config_get of "region.NAME.key". */
static int fam_get_value(const family_entry *f, const config *c, const char *rest, char *buf, size_t n) {
  const char *dot = strrchr(rest, '.');
  char name[256], key[128], text[CONFIG_PATH_MAX + 64];
  if (!dot) return UTIL_ERROR(UTIL_ERR_INPUT, "config_get: '%s.%s' is not of the form %s.NAME.key", f->word, rest,
                              f->word);
  trim_copy(name, sizeof name, rest, (size_t)(dot - rest));
  trim_copy(key, sizeof key, dot + 1, strlen(dot + 1));
  int i = fam_find(f, c, name);
  const key_entry *k = fam_find_key(f, key);
  if (i < 0 || !k)
    return UTIL_ERROR(UTIL_ERR_INPUT, "config_get: %s '%s' in [%s %s]", i < 0 ? "no section" : "unknown key", key,
                      f->word, name);
  format_value(k, fam_elem(f, c, i), text, sizeof text);
  if (strlen(text) >= n)
    return UTIL_ERROR(UTIL_ERR_INPUT, "config_get: buffer of %zu bytes too small for %s.%s", n, f->word, rest);
  memcpy(buf, text, strlen(text) + 1);
  return 0;
}

/* The family named by the text before the first dot of "word.rest" (rest in *rest); NULL if none. */
static const family_entry *family_of_dotted(const char *s, const char *end, const char **rest) {
  const char *dot = memchr(s, '.', (size_t)(end - s));
  if (!dot) return NULL;
  char word[32];
  trim_copy(word, sizeof word, s, (size_t)(dot - s));
  for (int i = 0; i < NFAMILIES; i++)
    if (!strcmp(word, FAMILIES[i].word)) return *rest = dot + 1, &FAMILIES[i];
  return NULL;
}

/* ---- defaults, introspection -------------------------------------------------------------------- */

void config_defaults(config *c) {
  memset(c, 0, sizeof *c);
  for (int i = 0; i < NKEYS; i++) {
    value v;
    char cause[CAUSE_MAX];
    if (parse_value(&KEYS[i], KEYS[i].def, NULL, &v, cause, sizeof cause)) {
      /* a bug in the table, not a user error: fail loudly */
      fprintf(stderr, "lamina: internal error: default of [%s] %s = %s: %s\n", KEYS[i].section, KEYS[i].key,
              KEYS[i].def, cause);
      abort();
    }
    store_value(&KEYS[i], &v, c);
  }
}

int config_key_count(void) { return NKEYS; }

int config_key_at(int i, const char **section, const char **key) {
  if (i < 0 || i >= NKEYS) return UTIL_ERROR(UTIL_ERR_INPUT, "key index %d outside [0, %d)", i, NKEYS);
  *section = KEYS[i].section;
  *key = KEYS[i].key;
  return 0;
}

const char *config_source_dir(const config *c) { return c->source_dir; }

/* Split "section.key" (dot before end) into trimmed parts. 0 on success. */
static int split_name(const char *s, const char *end, char *section, size_t ns, char *key, size_t nk) {
  const char *dot = memchr(s, '.', (size_t)(end - s));
  if (!dot) return 1;
  trim_copy(section, ns, s, (size_t)(dot - s));
  trim_copy(key, nk, dot + 1, (size_t)(end - dot - 1));
  return 0;
}

int config_get(const config *c, const char *name, char *buf, size_t n) {
  char section[128], key[128];
  const char *rest;
  const family_entry *fam = family_of_dotted(name, name + strlen(name), &rest);
  if (fam) return fam_get_value(fam, c, rest, buf, n);
  if (split_name(name, name + strlen(name), section, sizeof section, key, sizeof key))
    return UTIL_ERROR(UTIL_ERR_INPUT, "config_get: '%s' is not of the form section.key", name);
  const key_entry *e = find_key(section, key);
  for (int i = 0; !e && !strcmp(section, "facsi") && i < c->facsi.nopt; i++)
    if (!strcmp(c->facsi.opt[i].name, key)) {
      if (strlen(c->facsi.opt[i].value) >= n) return UTIL_ERROR(UTIL_ERR_INPUT, "config_get: buffer too small for %s", name);
      snprintf(buf, n, "%s", c->facsi.opt[i].value);
      return 0;
    }
  if (!e) {
    char msg[MSG_MAX];
    unknown_message(msg, sizeof msg, "config_get", section, key, "?");
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
  }
  char text[CONFIG_PATH_MAX + 64];
  format_value(e, c, text, sizeof text);
  if (strlen(text) >= n) return UTIL_ERROR(UTIL_ERR_INPUT, "config_get: buffer of %zu bytes too small for %s", n, name);
  memcpy(buf, text, strlen(text) + 1);
  return 0;
}

/* ---- reading a data file ------------------------------------------------------------------------ */

typedef struct parse_ctx {
  FILE *f;
  const char *path;
  char dir[CONFIG_PATH_MAX];     /* absolute directory of the data file */
  config *c;
  int lineno;                    /* line most recently handed to inih (= inih's own count) */
  int indented;                  /* that line starts with a blank (inih: continuation line) */
  char raw[1024];                /* that line, trimmed */
  int status, err_line;          /* first error found by reader or handler */
  int read_errno;                /* errno of a failed read */
  int nkeys;                     /* key = value lines seen (0: the empty-file warning) */
  char msg[MSG_MAX];
  int seen[NKEYS];               /* line where each key was set (0 = not yet) */
  char prev_section[128], prev_key[128];
  const family_entry *cur_family; /* the current section is [word NAME] (set by the reader: inih
                                     truncates section names to 49 characters) */
  int cur_index;                  /* its entry */
  char cur_section[CONFIG_NAME_MAX + 16]; /* "region media" */
  int fam_seen[NFAMILIES][FAMILY_MAX][FAMILY_KEYS_MAX]; /* line where each named-section key was set */
  value v;                       /* scratch (large: keep it off the stack) */
} parse_ctx;

static void ctx_fail(parse_ctx *p) {
  p->status = UTIL_ERR_INPUT;
  p->err_line = p->lineno;
}

/* A section header that is not a fixed section: [region NAME] / [boundary NAME] selects (creating)
 * the entry; anything else is an unknown section. 0 (and the error recorded) on failure. */
static int reader_family_header(parse_ctx *p, const char *section) {
  char name[128], loc[CONFIG_PATH_MAX + 32];
  snprintf(loc, sizeof loc, "%s:%d", p->path, p->lineno);
  const family_entry *f = family_of_section(section, name, sizeof name);
  if (!f) {
    char allowed[ALLOWED_MAX];
    list_sections(allowed, sizeof allowed);
    say(p->msg, sizeof p->msg, "%s: [%s]: unknown section [%s]; allowed: %s", loc, section, section, allowed);
    ctx_fail(p);
    return 0;
  }
  if (fam_header(f, p->c, name, p->lineno, loc, &p->cur_index, p->msg, sizeof p->msg)) {
    ctx_fail(p);
    return 0;
  }
  p->cur_family = f;
  snprintf(p->cur_section, sizeof p->cur_section, "%s %.*s", f->word, CONFIG_NAME_MAX - 1, name);
  return 1;
}

/* fgets-style reader for ini_parse_stream: counts lines, rejects lines longer than inih's buffer
 * (inih would split them), and checks section headers (inih does not report an empty section). */
static char *config_reader(char *str, int num, void *stream) {
  parse_ctx *p = stream;
  if (p->status) return NULL;
  if (!fgets(str, num, p->f)) {
    if (ferror(p->f)) p->read_errno = errno;
    return NULL;
  }
  p->lineno++;
  size_t len = strlen(str);
  if (len > 0 && str[len - 1] != '\n' && (int)len == num - 1) {
    int ch = getc(p->f);
    if (ch != EOF) {
      say(p->msg, sizeof p->msg, "%s:%d: line longer than %d characters; allowed: shorter lines", p->path,
               p->lineno, num - 3);
      ctx_fail(p);
      return NULL;
    }
  }
  const char *s = str;
  if (p->lineno == 1 && !strncmp(s, "\xEF\xBB\xBF", 3)) s += 3, len -= 3; /* UTF-8 BOM */
  p->indented = len > 0 && (*s == ' ' || *s == '\t');
  trim_copy(p->raw, sizeof p->raw, s, len);
  if (p->raw[0] == '[') {
    p->prev_section[0] = p->prev_key[0] = '\0';
    const char *close = strchr(p->raw, ']');
    if (close) {
      char name[128];
      trim_copy(name, sizeof name, p->raw + 1, (size_t)(close - p->raw - 1));
      p->cur_family = NULL;
      if (!known_section(name) && !reader_family_header(p, name)) return NULL;
    }
  }
  return str;
}

/* One key of the current [region NAME] / [boundary NAME] section (duplicates rejected like fixed keys). */
static int handler_family_key(parse_ctx *p, const char *loc, const char *key, const char *text) {
  const family_entry *f = p->cur_family;
  const key_entry *k = fam_find_key(f, key);
  int *seen = k ? &p->fam_seen[f - FAMILIES][p->cur_index][k - f->keys] : NULL;
  const char *alias = k ? fam_key_alias(f, k) : NULL;
  if (seen && *seen && alias) {
    say(p->msg, sizeof p->msg, "%s: [%s] %s = %s: %s and %s name the same key, already set on line %d; allowed: "
        "one of the two, once per section", loc, p->cur_section, key, text, k->key, alias, *seen);
    ctx_fail(p);
    return 0;
  }
  if (seen && *seen) {
    say(p->msg, sizeof p->msg, "%s: [%s] %s = %s: duplicate key (already set on line %d); allowed: each key once "
        "per file", loc, p->cur_section, key, text, *seen);
    ctx_fail(p);
    return 0;
  }
  if (fam_assign(f, p->c, p->cur_index, key, text, p->dir, loc, p->msg, sizeof p->msg)) {
    ctx_fail(p);
    return 0;
  }
  *seen = p->lineno;
  return 1;
}

/* ---- [facsi] BLOCK.KIND.OPTION: per-block sub-solver options (docs/facsi.md "Sub-solvers") ---------- */
static const char *const FACSI_OPT_BLOCKS[] = {"structure", "geometry", "momentum", "schur", NULL};

/* 1 if key has the shape BLOCK.KIND.OPTION (two dots); *cause set when it has the dots but is malformed. */
static int facsi_opt_shape(const char *key, char *cause, size_t n) {
  const char *d1 = strchr(key, '.');
  if (!d1) return 0;
  const char *d2 = strchr(d1 + 1, '.');
  cause[0] = '\0';
  int blk_ok = 0;
  for (int i = 0; FACSI_OPT_BLOCKS[i]; i++)
    if (strlen(FACSI_OPT_BLOCKS[i]) == (size_t)(d1 - key) && !strncmp(key, FACSI_OPT_BLOCKS[i], (size_t)(d1 - key)))
      blk_ok = 1;
  if (!blk_ok)
    snprintf(cause, n, "unknown block '%.*s' of a sub-solver option; allowed: structure, geometry, momentum, schur",
             (int)(d1 - key), key);
  else if (!d2 || d2 == d1 + 1 || !d2[1] || strchr(d2 + 1, '.'))
    snprintf(cause, n, "a sub-solver option is named BLOCK.KIND.OPTION (e.g. structure.hypre.strong_threshold)");
  else if (strlen(key) >= CONFIG_FACSI_OPT_MAX)
    snprintf(cause, n, "option name longer than %d characters", CONFIG_FACSI_OPT_MAX - 1);
  for (const char *p = key; !cause[0] && *p; p++)
    if (!(isalnum((unsigned char)*p) || *p == '_' || *p == '.'))
      snprintf(cause, n, "character '%c' in a sub-solver option name; allowed: letters, digits, _ and the two dots", *p);
  return 1;
}

/* Store (or, with replace, overwrite) option key = text; 0 on success, else msg filled. */
static int facsi_opt_store(config *c, const char *loc, const char *key, const char *text, int line, int replace,
                           char *msg, size_t n) {
  char cause[CAUSE_MAX];
  facsi_opt_shape(key, cause, sizeof cause);
  if (!cause[0] && !*text) snprintf(cause, sizeof cause, "empty value");
  if (!cause[0] && strlen(text) >= CONFIG_FACSI_OPT_MAX)
    snprintf(cause, sizeof cause, "value longer than %d characters", CONFIG_FACSI_OPT_MAX - 1);
  int i = 0;
  while (!cause[0] && i < c->facsi.nopt && strcmp(c->facsi.opt[i].name, key)) i++;
  if (!cause[0] && i < c->facsi.nopt && !replace)
    snprintf(cause, sizeof cause, "duplicate key (already set on line %d)", c->facsi.opt[i].line);
  if (!cause[0] && i == c->facsi.nopt && i >= CONFIG_MAX_FACSI_OPTS)
    snprintf(cause, sizeof cause, "more than %d sub-solver options", CONFIG_MAX_FACSI_OPTS);
  if (cause[0]) {
    say(msg, n, "%s: [facsi] %s = %s: %s", loc, key, text, cause);
    return 1;
  }
  config_facsi_opt *o = &c->facsi.opt[i];
  if (i == c->facsi.nopt) c->facsi.nopt++;
  snprintf(o->name, sizeof o->name, "%s", key);
  snprintf(o->value, sizeof o->value, "%s", text);
  o->line = line;
  return 0;
}

static void print_facsi_opts(const config *c, FILE *f) {
  if (c->facsi.nopt) fprintf(f, "; per-block sub-solver options (docs/facsi.md \"Sub-solvers\")\n");
  for (int i = 0; i < c->facsi.nopt; i++) fprintf(f, "%s = %s\n", c->facsi.opt[i].name, c->facsi.opt[i].value);
}

static int config_handler(void *user, const char *section_raw, const char *key, const char *text) {
  parse_ctx *p = user;
  if (p->status) return 0;
  p->nkeys++;
  char loc[CONFIG_PATH_MAX + 32], section[128], cause[CAUSE_MAX];
  snprintf(loc, sizeof loc, "%s:%d", p->path, p->lineno);
  trim_copy(section, sizeof section, section_raw, strlen(section_raw));
  if (p->cur_family) snprintf(section, sizeof section, "%s", p->cur_section);
  if (p->indented && !strcmp(key, p->prev_key) && !strcmp(section, p->prev_section)) {
    say(p->msg, sizeof p->msg,
        "%s: [%s] %s: indented line '%s' is read as a continuation of the value of %s; allowed: one "
        "'key = value' per line, without leading blanks",
        loc, section, key, p->raw, key);
    ctx_fail(p);
    return 0;
  }
  snprintf(p->prev_section, sizeof p->prev_section, "%s", section);
  snprintf(p->prev_key, sizeof p->prev_key, "%s", key);
  if (p->cur_family) return handler_family_key(p, loc, key, text);
  const key_entry *e = find_key(section, key);
  if (!e && !strcmp(section, "facsi") && facsi_opt_shape(key, cause, sizeof cause)) {
    char val[CONFIG_PATH_MAX];
    trim_copy(val, sizeof val, text, strlen(text));
    if (facsi_opt_store(p->c, loc, key, val, p->lineno, 0, p->msg, sizeof p->msg)) {
      ctx_fail(p);
      return 0;
    }
    return 1;
  }
  if (!e) {
    unknown_message(p->msg, sizeof p->msg, loc, section, key, text);
    ctx_fail(p);
    return 0;
  }
  int idx = (int)(e - KEYS);
  if (p->seen[idx]) {
    snprintf(cause, sizeof cause, "duplicate key (already set on line %d)", p->seen[idx]);
    say(p->msg, sizeof p->msg, "%s: [%s] %s = %s: %s; allowed: each key once per file", loc, section, key,
             text, cause);
    ctx_fail(p);
    return 0;
  }
  if (parse_value(e, text, p->dir, &p->v, cause, sizeof cause)) {
    value_message(p->msg, sizeof p->msg, loc, e, text, cause);
    ctx_fail(p);
    return 0;
  }
  store_value(e, &p->v, p->c);
  p->seen[idx] = p->lineno;
  return 1;
}

/* Absolute directory of a file path (the path itself need not be absolute). */
static void directory_of(const char *path, char *dir, size_t n) {
  char tmp[CONFIG_PATH_MAX];
  const char *slash = strrchr(path, '/');
  if (!slash)
    snprintf(tmp, sizeof tmp, ".");
  else if (slash == path)
    snprintf(tmp, sizeof tmp, "/");
  else
    snprintf(tmp, sizeof tmp, "%.*s", (int)(slash - path), path);
  char *abs = realpath(tmp, NULL);
  snprintf(dir, n, "%s", abs ? abs : tmp);
  free(abs);
}

/* Text of line `line` of f (1-based), trimmed, for the malformed-line message. */
static void line_text(FILE *f, int line, char *buf, size_t n) {
  char tmp[1024];
  buf[0] = '\0';
  rewind(f);
  for (int i = 1; fgets(tmp, sizeof tmp, f); i++)
    if (i == line) {
      trim_copy(buf, n, tmp, strlen(tmp));
      return;
    }
}

/* After ini_parse_stream returned ret: the earliest error, as a util error. */
static int parse_result(parse_ctx *p, int ret) {
  if (ret == -2) return UTIL_ERROR(UTIL_ERR_MEMORY, "%s: inih could not allocate its line buffer", p->path);
  if (ferror(p->f))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot read data file '%s': %s", p->path, strerror(p->read_errno));
  if (ret > 0 && (!p->status || ret < p->err_line)) {
    char text[1024];
    line_text(p->f, ret, text, sizeof text);
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "%s:%d: '%s': malformed line; allowed: '[section]', 'key = value', or a comment "
                      "starting with ; or #",
                      p->path, ret, text);
  }
  if (p->status) return UTIL_ERROR(p->status, "%s", p->msg);
  return 0;
}

int config_load(const char *path, config *c) {
  config_defaults(c);
  parse_ctx *p;
  UTIL_CALLOC(p, 1);
  int st = util_open_text(path, UTIL_LIMIT_DATA_FILE, "data file", &p->f, NULL); /* docs/running.md */
  if (st) {
    free(p);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  p->path = path;
  p->c = c;
  directory_of(path, p->dir, sizeof p->dir);
  int ret = ini_parse_stream(config_reader, p, config_handler, p);
  st = parse_result(p, ret);
  fclose(p->f);
  if (!st && p->nkeys == 0)
    util_log(UTIL_LOG_WARN, "data file '%s' sets no key (empty, or comments only): every key takes its default "
             "(docs/data-file.md)", path);
  if (!st) {
    snprintf(c->source_file, sizeof c->source_file, "%s", path);
    snprintf(c->source_dir, sizeof c->source_dir, "%s", p->dir);
  }
  free(p);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : 0;
}

/* ---- -s overrides, validation ------------------------------------------------------------------- */

int config_set(config *c, const char *assignment) {
  char loc[CONFIG_PATH_MAX + 16], section[128], key[128], msg[MSG_MAX], cause[CAUSE_MAX];
  snprintf(loc, sizeof loc, "-s %s", assignment);
  const char *eq = strchr(assignment, '='), *rest;
  const family_entry *fam = eq ? family_of_dotted(assignment, eq, &rest) : NULL;
  if (fam) return fam_override(fam, c, rest, eq, loc);
  if (!eq || split_name(assignment, eq, section, sizeof section, key, sizeof key))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s: malformed override; allowed: section.key=value (e.g. -s time.dt=0.001)",
                      loc);
  char text[CONFIG_PATH_MAX];
  trim_copy(text, sizeof text, eq + 1, strlen(eq + 1));
  const key_entry *e = find_key(section, key);
  if (!e && !strcmp(section, "facsi") && facsi_opt_shape(key, cause, sizeof cause)) {
    if (facsi_opt_store(c, loc, key, text, 0, 1, msg, sizeof msg)) return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
    return 0;
  }
  if (!e) {
    unknown_message(msg, sizeof msg, loc, section, key, text);
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
  }
  char cwd[CONFIG_PATH_MAX];
  if (!getcwd(cwd, sizeof cwd)) cwd[0] = '\0';
  value *v;
  UTIL_ALLOC(v, 1);
  int bad = parse_value(e, text, cwd, v, cause, sizeof cause);
  if (!bad) store_value(e, v, c);
  free(v);
  if (bad) {
    value_message(msg, sizeof msg, loc, e, text, cause);
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
  }
  return 0;
}

/* Cross-key checks of the plaque (mesh.type = stenosis / stented): support inside the tube, thickness
 * below the radius for a stenosis (the lumen must stay open). */
static int plaque_validate(const config *c) {
  const config_mesh *m = &c->mesh;
  if (m->type != CONFIG_MESH_STENOSIS && m->type != CONFIG_MESH_STENTED) return 0;
  const char *type = m->type == CONFIG_MESH_STENOSIS ? "stenosis" : "stented";
  double zc = m->plaque_center < 0 ? 0.5 * m->length : m->plaque_center;
  char a[32], b[32], d[32];
  format_double(zc, a, sizeof a);
  format_double(m->plaque_length, b, sizeof b);
  format_double(m->length, d, sizeof d);
  if (!(zc - 0.5 * m->plaque_length > 0) || !(zc + 0.5 * m->plaque_length < m->length))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [mesh] type = %s: plaque_center = %s with plaque_length = %s puts the "
                      "plaque outside the tube (length = %s); allowed: plaque_length / 2 < plaque_center < length - "
                      "plaque_length / 2", type, a, b, d);
  format_double(m->plaque_thickness, a, sizeof a);
  format_double(m->radius, b, sizeof b);
  if (m->type == CONFIG_MESH_STENOSIS && !(m->plaque_thickness < m->radius))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [mesh] type = stenosis: plaque_thickness = %s closes the lumen "
                      "(radius = %s); allowed: plaque_thickness < radius", a, b);
  return 0;
}

/* time.dt a normal double (not subnormal: 1e-310) and at most CONFIG_MAX_STEPS steps of it up to
 * time.end (docs/running.md "Input limits"); the time loop counts steps in int64_t (solver/run.c). */
static int config_validate_steps(const config *c) {
  char a[32], b[32];
  format_double(c->time.dt, b, sizeof b);
  if (!isnormal(c->time.dt)) /* end and dt are finite (parse_value) */
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [time] dt = %s is not a normal positive number (subnormal); "
                      "allowed: %g <= time.dt, with at most %.0f steps up to time.end",
                      b, DBL_MIN, (double)CONFIG_MAX_STEPS);
  double steps = c->time.end / c->time.dt;
  if (!(steps <= (double)CONFIG_MAX_STEPS)) {
    format_double(c->time.end, a, sizeof a);
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [time] end = %s with [time] dt = %s gives %.3g time steps; allowed: "
                      "at most %.0f steps (time.dt >= time.end / %.0f): raise time.dt or lower time.end",
                      a, b, steps, (double)CONFIG_MAX_STEPS, (double)CONFIG_MAX_STEPS);
  }
  return UTIL_OK;
}

/* time.cycles needs the period output.cycle and at most CONFIG_MAX_STEPS steps of cycles x output.cycle (docs/running.md
 * "Periodic state"; solver/cycles.h). */
static int config_validate_cycles(const config *c) {
  if (c->time.cycles <= 0) return UTIL_OK;
  if (!(c->output.cycle > 0))
    return UTIL_ERROR(UTIL_ERR_INPUT, "invalid configuration: [time] cycles = %d needs the cardiac period [output] "
                      "cycle; allowed: output.cycle = T > 0 (a whole multiple of time.dt) with time.cycles > 0",
                      c->time.cycles);
  double end = c->time.cycles * c->output.cycle, steps = end / c->time.dt;
  if (!(steps <= (double)CONFIG_MAX_STEPS))
    return UTIL_ERROR(UTIL_ERR_INPUT, "invalid configuration: [time] cycles = %d of [output] cycle = %g s gives %.3g "
                      "time steps of %g s; allowed: at most %.0f steps", c->time.cycles, c->output.cycle, steps,
                      c->time.dt, (double)CONFIG_MAX_STEPS);
  return UTIL_OK;
}

int config_validate(const config *c) {
  value *v;
  UTIL_ALLOC(v, 1);
  char text[CONFIG_PATH_MAX + 64], cause[CAUSE_MAX], msg[MSG_MAX];
  for (int i = 0; i < NKEYS; i++) {
    format_value(&KEYS[i], c, text, sizeof text);
    if (parse_value(&KEYS[i], text, NULL, v, cause, sizeof cause)) {
      free(v);
      value_message(msg, sizeof msg, "invalid configuration", &KEYS[i], text, cause);
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s", msg);
    }
  }
  free(v);
  UTIL_CHECK(fam_validate(c));
  UTIL_CHECK(config_validate_steps(c));
  UTIL_CHECK(config_validate_cycles(c));
  char a[32], b[32];
  if (!(c->time.end >= c->time.dt)) {
    format_double(c->time.end, a, sizeof a);
    format_double(c->time.dt, b, sizeof b);
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [time] end = %s is smaller than [time] dt = %s; allowed: end >= dt "
                      "(at least one time step)",
                      a, b);
  }
  const int nw[3] = {c->wall.n_density, c->wall.n_young, c->wall.n_poisson};
  const char *const wk[3] = {"density", "young", "poisson"};
  for (int k = 0; k < 3; k++)
    if (c->mesh.type != CONFIG_MESH_GMSH && nw[k] != 1 && nw[k] != c->mesh.n_wall_layers)
      return UTIL_ERROR(UTIL_ERR_INPUT,
                        "invalid configuration: [wall] %s has %d values but [mesh] wall_thickness has %d layers; "
                        "allowed: one value (all layers) or one per layer",
                        wk[k], nw[k], c->mesh.n_wall_layers);
  if (c->inlet.type == CONFIG_INLET_CSV && !c->inlet.file[0])
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [inlet] type = csv but [inlet] file is empty; allowed: give the "
                      "waveform file (columns time,pressure) in [inlet] file");
  if (c->mesh.type == CONFIG_MESH_GMSH && !c->mesh.file[0])
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [mesh] type = gmsh but [mesh] file is empty; allowed: give the .msh "
                      "file in [mesh] file");
  if (c->mesh.type == CONFIG_MESH_PARTITIONED && !c->mesh.file[0])
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "invalid configuration: [mesh] type = partitioned but [mesh] file is empty; allowed: give the "
                      "directory written by `lamina partition CASE --parts N --write DIR` in [mesh] file");
  UTIL_CHECK(plaque_validate(c));
  return 0;
}

int config_init(const char *path, int n_set, const char *const *set, config *c) {
  if (path)
    UTIL_CHECK(config_load(path, c));
  else
    config_defaults(c);
  for (int i = 0; i < n_set; i++) UTIL_CHECK(config_set(c, set[i]));
  UTIL_CHECK(config_validate(c));
  return 0;
}

/* ---- printing ------------------------------------------------------------------------------------ */

/* "; text" wrapped at about 96 columns (data file lines must stay below inih's 200-byte limit). */
static void print_comment(FILE *f, const char *text) {
  const size_t width = 94;
  while (*text) {
    size_t len = strlen(text), cut = len;
    if (len > width) {
      cut = width;
      while (cut > 0 && text[cut] != ' ') cut--;
      if (cut == 0) cut = width;
    }
    fprintf(f, "; %.*s\n", (int)cut, text);
    text += cut;
    while (*text == ' ') text++;
  }
}

/* One key: its comment (meaning, unit, allowed values), then "key = value" read from base. */
static void print_key(FILE *f, const key_entry *e, const void *base) {
  char text[CONFIG_PATH_MAX + 64], allowed[ALLOWED_MAX], comment[2 * ALLOWED_MAX];
  describe_allowed(e, allowed, sizeof allowed);
  format_value(e, base, text, sizeof text);
  say(comment, sizeof comment, "%s%s%s%s Allowed: %s.", e->doc, *e->unit ? " Unit: " : "", e->unit,
      *e->unit ? "." : "", allowed);
  print_comment(f, comment);
  fprintf(f, "%s = %s\n", e->key, text);
}

/* Every [word NAME] entry with the keys it gave (unset keys stay unset on reload). */
static void print_families(const config *c, FILE *f) {
  for (int fi = 0; fi < NFAMILIES; fi++) {
    const family_entry *fam = &FAMILIES[fi];
    for (int i = 0; i < *fam_count(fam, c); i++) {
      char *e = fam_elem(fam, c, i);
      fprintf(f, "\n[%s %s]\n", fam->word, fam_name(fam, e));
      if (!*fam_set(fam, e)) print_comment(f, "No keys given: every key falls back to the defaults of this name.");
      for (int k = 0; k < fam->nkeys; k++)
        if (*fam_set(fam, e) & fam->keys[k].setbit) print_key(f, &fam->keys[k], e);
    }
  }
}

int config_print(const config *c, FILE *f) {
  fprintf(f, "; lamina effective configuration (config_print); a valid data file\n");
  fprintf(f, "; source: %s\n", c->source_file[0] ? c->source_file : "(defaults)");
  for (int s = 0; s < NSECTIONS; s++) {
    fprintf(f, "\n[%s]\n", SECTIONS[s].name);
    for (int i = 0; i < NKEYS; i++)
      if (!strcmp(KEYS[i].section, SECTIONS[s].name)) print_key(f, &KEYS[i], c);
    if (!strcmp(SECTIONS[s].name, "facsi")) print_facsi_opts(c, f);
  }
  print_families(c, f);
  if (fflush(f) || ferror(f)) return UTIL_ERROR(UTIL_ERR_IO, "config_print: write error: %s", strerror(errno));
  return 0;
}

/* Markdown table cell: '|' escaped. */
static void md_cell(FILE *f, const char *s) {
  fputs("| ", f);
  for (; *s; s++) {
    if (*s == '|') fputc('\\', f);
    fputc(*s, f);
  }
  fputc(' ', f);
}

/* One row of a key reference table. */
static void md_row(FILE *f, const key_entry *e) {
  char allowed[ALLOWED_MAX], buf[256];
  snprintf(buf, sizeof buf, "`%s`", e->key);
  md_cell(f, buf);
  md_cell(f, type_name(e));
  md_cell(f, *e->unit ? e->unit : "-");
  if (*e->def)
    snprintf(buf, sizeof buf, "`%s`", e->def);
  else
    snprintf(buf, sizeof buf, "(empty)");
  md_cell(f, buf);
  describe_allowed(e, allowed, sizeof allowed);
  md_cell(f, allowed);
  md_cell(f, e->doc);
  fputs("|\n", f);
}

static const char MD_HEADER[] = "| key | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|\n";

int config_write_reference_markdown(FILE *f) {
  fprintf(f, "%s\n", CONFIG_DOC_BEGIN);
  fprintf(f, "<!-- generated from the key table in core/io/config.c: do not edit by hand -->\n");
  for (int s = 0; s < NSECTIONS; s++) {
    fprintf(f, "\n### [%s]\n\n%s\n\n%s", SECTIONS[s].name, SECTIONS[s].doc, MD_HEADER);
    for (int i = 0; i < NKEYS; i++)
      if (!strcmp(KEYS[i].section, SECTIONS[s].name)) md_row(f, &KEYS[i]);
  }
  for (int fi = 0; fi < NFAMILIES; fi++) {
    fprintf(f, "\n### [%s NAME]\n\n%s At most %d such sections.\n\n%s", FAMILIES[fi].word, FAMILIES[fi].doc,
            FAMILIES[fi].max, MD_HEADER);
    for (int k = 0; k < FAMILIES[fi].nkeys; k++) md_row(f, &FAMILIES[fi].keys[k]);
    char aliases[ALLOWED_MAX];
    list_fam_aliases(&FAMILIES[fi], aliases, sizeof aliases);
    if (aliases[0]) fprintf(f, "\n%s (another name of the key; giving both in one section is an error).\n", aliases);
  }
  fprintf(f, "\n%s\n", CONFIG_DOC_END);
  if (ferror(f)) return UTIL_ERROR(UTIL_ERR_IO, "config_write_reference_markdown: write error");
  return 0;
}
