/* fsi: the monolithic FSI problem (paper eqs. 24-28; docs/formulation-fluid.md, docs/formulation-structure.md, docs/architecture.md, docs/running.md).
 *
 * Unknowns, in the monolithic order u | p | d_s | lambda | d_f (dof_mono over the five fields):
 *   u   P2 3-comp on fluid tets        p  P1 on fluid tets         d_s P2 3-comp on solid tets
 *   lambda 3-comp on DOF_NODE_COUPLED nodes (Gamma without the rings)   d_f P2 3-comp on fluid tets
 * The Jacobian is kept as named blocks (each an la_mat on its own graph, built once):
 *        u      p      d_s      lambda  d_f
 *   u   [ F      Bt     .       C1t     SDu ]
 *   p   [ B      .      .       .       SDp ]
 *   d_s [ .      .      S       C1s_t   .   ]   C1s_t = -1 (the wall <- lambda block)
 *   lam [ C1     .      C2      .       .   ]   C1 = +1, C2 = -a0/dt
 *   d_f [ .      .      C3      .       G   ]   C3 = -1 on coupled Gamma rows
 * Residual rows (docs/architecture.md "Block system"):
 *   R_u = fluid(u, p, d_f) + C1t lambda + inlet/outlet Neumann loads      (ring rows: R = u;
 *                                                  flow_rate section rows: R = u - Q(t) g, fsi/profile.h)
 *   R_p = -(q, div u) on the current configuration
 *   R_s = rho M (c_a d + a_hist) + K d + membrane + Robin - lambda          (clamped rows: R = d_s)
 *         [+ f0 + K_geo d with [wall] prestress_pressure, fsi/prestress.h]
 *   R_lambda = u - (c_v d_s + v_hist) on coupled nodes
 *   R_df = G d_f (interior), d_f - d_s (coupled Gamma), d_f (inlet/outlet sections and rings)
 * S, G, C1.., C3 are constant (S and C2 are rebuilt when the BDF order changes); F, Bt, B, SDu, SDp are
 * re-summed at every Newton iteration. */
#ifndef LAMINA_FSI_H
#define LAMINA_FSI_H

#include <stdint.h>

#include "dof/dof.h"
#include "membrane.h"
#include "outlets.h"
#include "profile.h"
#include "stent.h"
#include "registry.h"
#include "timeint.h"
#include "wall.h"
#include "io/config.h"
#include "la/la.h"
#include "mesh/mesh.h"

enum { FSI_U = 0, FSI_P = 1, FSI_DS = 2, FSI_LAM = 3, FSI_DF = 4, FSI_NFIELDS = 5 };
enum {
  FSI_BLK_F = 0, FSI_BLK_BT, FSI_BLK_B, FSI_BLK_SDU, FSI_BLK_SDP, FSI_BLK_S, FSI_BLK_G,
  FSI_BLK_C1, FSI_BLK_C1T, FSI_BLK_C2, FSI_BLK_C1ST, FSI_BLK_C3, FSI_NBLOCKS
};

typedef struct fsi_block {
  const char *name;
  int row, col;     /* FSI_U .. FSI_DF */
  la_graph graph;
  la_mat mat;
} fsi_block;

/* The prestress of the wall (fsi/prestress.h); NULL in fsi_problem when [wall] prestress_pressure = 0. */
typedef struct fsi_prestress fsi_prestress;

/* Element scratch tables of one problem (assemble.c). */
typedef struct fsi_scratch fsi_scratch;
__attribute__((warn_unused_result)) int fsi_scratch_create(fsi_scratch **out);
void fsi_scratch_free(fsi_scratch **s);

/* The discretisation (docs/architecture.md): mesh, fields, maps, block graphs, materials and boundary
 * conditions, fixed after fsi_problem_create; plus the assembly workspace (block values, field views,
 * history overlaps) that fsi_assemble overwrites. It holds no state: the unknowns and their history
 * live in an fsi_state, the solvers (monolithic J, direct solver, FaCSI) in solver/solver.h. */
typedef struct fsi_problem {
  config cfg;
  dof_mesh dm;
  dof_field field[FSI_NFIELDS];
  dof_mono mono;
  fsi_block blk[FSI_NBLOCKS];
  fsi_registry reg;                    /* regions and boundaries: names -> tags -> materials and conditions */
  membrane_material membrane;          /* the uniform [membrane] material */
  membrane_material *membrane_tri;     /* per local interface triangle (dm.niface): filled at set-up
                                          (uniform from [membrane] today), used by assembly and energy */
  fsi_stent stent;                     /* [stent] strut pattern (fsi/stent.h; empty when disabled) */
  membrane_material stent_material;    /* the strut material ([stent] E, nu, rho; [membrane] thickness) */
  int membrane_npts;                   /* quadrature points per Gamma triangle (membrane_quadrature) */
  const membrane_material **membrane_qp; /* [e * membrane_npts + q]: the material of point q of triangle e
                                            (fsi_stent_setup), used by every membrane kernel call */
  double *stent_frac;                  /* per local Gamma triangle: strut fraction of its quadrature weight
                                          (NULL when the stent is disabled; interface XDMF field "stent") */
  int shape_derivatives;
  uint64_t mesh_fingerprint;           /* FNV-1a hash of the global mesh (fsi_problem_create; restart check) */
  /* the step being assembled: BDF coefficients and t^{n+1} (fsi_problem_set_bdf / the caller) */
  timeint_bdf bdf;
  double time;
  /* assembly workspace: per-field owned/overlap views of the iterate, residual and scratch */
  la_vec own[FSI_NFIELDS], ovl[FSI_NFIELDS], res[FSI_NFIELDS], tmp[FSI_NFIELDS];
  fsi_scratch *ws;                     /* element scratch */
  fsi_prestress *prestress;            /* initial stress of [wall] prestress_pressure (fsi/prestress.h), or NULL */
  la_vec uhist_o, dhist_o, ahist_o, vhist_o; /* overlap: fluid a1 u^n + a2 u^{n-1}, d_f likewise,
                                                wall a_hist and v_hist (timeint.h), from fsi_problem_update_history */
  /* Dirichlet rows (owned gids in field numbering, and owned lids) */
  int n_dir_u, n_dir_s;
  int64_t *dir_u_gid, *dir_s_gid;
  int *dir_u_lid, *dir_s_lid;
  fsi_outlets zd;                      /* the 0D outlets (outlets.h; n = 0 without) */
  fsi_profile_rows inflow;             /* the flow_rate rows among dir_u: u = Q(t) g (fsi/profile.h) */
} fsi_problem;

/* Per-quadrature-point membrane materials of local Gamma triangle e (membrane.h *_pts kernels). */
#define FSI_MEMBRANE_QP(P, e) ((const membrane_material *const *)&(P)->membrane_qp[(size_t)(e) * (P)->membrane_npts])

/* The state of a run (docs/architecture.md): the monolithic X and the BDF history as distributed owned
 * vectors. h[k][0] is level n (the last converged step), h[k][1] level n-1, of history field k:
 * FSI_H_U (u), FSI_H_DF (d_f), FSI_H_DS (d_s), FSI_H_VS (v_s = d/dt d_s, on the d_s map). */
enum { FSI_H_U = 0, FSI_H_DF = 1, FSI_H_DS = 2, FSI_H_VS = 3, FSI_NHIST = 4 };
typedef struct fsi_state {
  la_vec X;                  /* monolithic: the Newton iterate of step n+1, X^n after fsi_state_advance */
  la_vec X_prev;             /* X^{n-1} (Newton's extrapolated guess 2 X^n - X^{n-1}) */
  la_vec h[FSI_NHIST][2];
  int64_t step;              /* n: steps completed */
  double time;               /* t^n */
  double *zd[2];             /* 0D outlet states of levels n and n-1 (nzd = P->zd.nstate each, the same on every rank) */
  int nzd;
} fsi_state;

/* ---- case set-up (case.c) ----------------------------------------------------------------------- */
/* Rank 0: the case's global mesh from [mesh] (tube, stenosis or stented generator, or Gmsh file); with
 * mesh.type = partitioned there is no global mesh (UTIL_ERR_INPUT: use fsi_case_dof_mesh). */
__attribute__((warn_unused_result)) int fsi_case_build_mesh(const config *c, mesh *m);
/* What a run knows of the global mesh without holding it (the same on every rank). */
typedef struct fsi_mesh_info {
  uint64_t fingerprint;                 /* mesh_fingerprint (core/mesh): the restart check */
  int64_t nv, ntet, nface, niface;      /* the global mesh: vertices, tets, tagged boundary faces, Gamma triangles */
  int partitioned;                      /* 1: read from an offline-partitioned directory (mesh.type = partitioned) */
  double part_bytes;                    /* this rank's dof_mesh arrays in bytes */
} fsi_mesh_info;
/* [collective] This rank's part of the case's mesh (docs/parallel.md): with mesh.type = partitioned each
 * rank reads only its part of the directory mesh.file (fsi_case_read_parts); otherwise rank 0 builds the
 * global mesh (fsi_case_build_mesh), checks it, hashes it and distributes it (dof_mesh_build). Logs the
 * start-up memory ("mesh start-up: ..." with rank 0's and the mean rank's resident peak). */
__attribute__((warn_unused_result)) int fsi_case_dof_mesh(const config *c, dof_mesh *dm, fsi_mesh_info *info);
/* [collective] mesh.type = partitioned: the manifest of mesh.file (every rank), the rank count against
 * its part count (UTIL_ERR_INPUT naming both and the command that re-partitions), the memory check
 * (mesh.memory_check, from the manifest's global counts and the largest part), then each rank reads its
 * own part file (core/dof/dof_part.h). Warns about [mesh] and [partition] keys that differ from the
 * source case's (they do not apply to a partitioned mesh). */
__attribute__((warn_unused_result)) int fsi_case_read_parts(const config *c, dof_mesh *dm, fsi_mesh_info *info);
/* Inlet pressure p_in(t): the point value of the boundary named "inlet" (0 if the mesh has none). */
double fsi_problem_inlet_pressure(const fsi_problem *P, double t);
/* The inlet load of the step just assembled, [P->time - P->bdf.dt, P->time] (fsi_registry_pressure_step:
 * a pulse's step average); the inlet_pressure column of steps.csv. */
double fsi_problem_inlet_load(const fsi_problem *P);

/* ---- problem (problem.c) [collective] ------------------------------------------------------------ */
/* Build mesh (rank 0), distribute, fields, monolithic map, block graphs and matrices, Dirichlet sets,
 * constant blocks (G, C1, C1t, C1s_t, C3) and the workspace vectors. */
__attribute__((warn_unused_result)) int fsi_problem_create(const config *c, fsi_problem *P);
void fsi_problem_free(fsi_problem *P);
/* Set the BDF order (1 or 2) and step: rebuild S and C2 if the coefficients changed. */
__attribute__((warn_unused_result)) int fsi_problem_set_bdf(fsi_problem *P, int order);
/* Recompute the history terms (u_hist, d_hist, a_hist, v_hist overlaps) from the history of S. */
__attribute__((warn_unused_result)) int fsi_problem_update_history(fsi_problem *P, const fsi_state *S);
/* Number of global DoFs of field f. */
int64_t fsi_problem_ndof(const fsi_problem *P, int f);

/* ---- coupling (coupling.c) ----------------------------------------------------------------------- */
/* Graphs and values of C1, C1t, C1s_t, C3 (constant) and C2 = -c_v at coupled nodes. */
__attribute__((warn_unused_result)) int fsi_coupling_create(fsi_problem *P);
__attribute__((warn_unused_result)) int fsi_coupling_set_c2(fsi_problem *P, double c_v);

/* ---- assembly (assemble.c) ----------------------------------------------------------------------- */
/* Residual R(X) (R on the monolithic map, may be NULL) and, if jac != 0, the fluid blocks F, Bt, B,
 * SDu, SDp at X. X is the monolithic state; its field views are refreshed. */
__attribute__((warn_unused_result)) int fsi_assemble(fsi_problem *P, la_vec X, la_vec R, int jac);
/* S (wall + membrane + Robin, with clamped identity rows) and G (extension, identity rows). */
__attribute__((warn_unused_result)) int fsi_assemble_structure(fsi_problem *P);
/* The static structure stiffness K (c_a = c_v = 0: wall + membrane + Robin springs, no mass, no damping, no
 * prestress) on S's graph, zeroed, summed, assembled, with clamped identity rows (fsi/prestress.c). */
__attribute__((warn_unused_result)) int fsi_assemble_structure_static(fsi_problem *P, la_mat K);
__attribute__((warn_unused_result)) int fsi_assemble_geometry(fsi_problem *P);
/* Copy field f's slice of a monolithic vector into / from a field owned vector. */
__attribute__((warn_unused_result)) int fsi_mono_get(const fsi_problem *P, la_vec X, int f, la_vec xf);
__attribute__((warn_unused_result)) int fsi_mono_set(const fsi_problem *P, la_vec X, int f, la_vec xf);
/* Energy (eq. 25): fluid kinetic, wall kinetic + elastic, membrane kinetic + elastic, of the history
 * level n of S (u^n, d_f^n, d_s^n, v_s^n). e[0] fluid kinetic, e[1] wall kinetic, e[2] wall elastic,
 * e[3] membrane (kinetic + elastic), e[4] total. Collective. */
__attribute__((warn_unused_result)) int fsi_energy(fsi_problem *P, const fsi_state *S, double e[5]);
/* The same energy of arbitrary owned field arrays (u, d_f, d_s, v_s; length field[f].nowned): the
 * fluid kinetic energy on the configuration of df_own, the membrane on eta = ds_own|Gamma. fsi_energy
 * is fsi_energy_state of the level-n history vectors. Used for the BDF2 G-norm
 * E_G^{n+1} = 1/2 [E(X^{n+1}) + E(2 X^{n+1} - X^n)] (docs/verification-physics.md). Overwrites the
 * overlap views P->ovl. Collective. */
__attribute__((warn_unused_result)) int fsi_energy_state(fsi_problem *P, const double *u_own, const double *df_own, const double *ds_own,
                     const double *vs_own, double e[5]);

/* ---- 0D outlets (outlets.c) [collective] ----------------------------------------------------------- */
/* The outlets of the registry's resistance/rcr/coronary face groups and their flux vectors v_k (after the
 * Dirichlet sets are known). */
__attribute__((warn_unused_result)) int fsi_outlets_create(fsi_problem *P);
void fsi_outlets_free(fsi_outlets *o);
/* Outlet index of face tag `tag`, -1 if it is not a 0D outlet. */
int fsi_outlets_index(const fsi_outlets *o, int tag);
/* Q_k = v_k . u for the owned u entries u_own (one allreduce). */
__attribute__((warn_unused_result)) int fsi_outlets_flow(const fsi_problem *P, const double *u_own, double *Q);
/* alpha_k, beta_k of the step being assembled (P->bdf, P->time = t^{n+1}) from the history xn, xnm1. */
void fsi_outlets_prepare(fsi_problem *P);
/* Q_k and P_k = alpha_k Q_k + beta_k at the iterate whose u is in P->own[FSI_U] (fsi_assemble). */
__attribute__((warn_unused_result)) int fsi_outlets_pressures(fsi_problem *P);
/* Y += sum_k alpha_k v_k (v_k . X_u) on the u rows of monolithic vectors (the Jacobian's rank-k term). */
__attribute__((warn_unused_result)) int fsi_outlets_apply(fsi_problem *P, la_vec X, la_vec Y);
/* Initial states (zerod.h fsi_zerod_initial at t = 0 with the flow of S->X) into S->zd[0] and S->zd[1]. */
__attribute__((warn_unused_result)) int fsi_outlets_initial(const fsi_problem *P, fsi_state *S);
/* After the step converged (P->bdf, P->time of that step): x^{n+1} from the flow of S->X; the history shifts
 * (called by fsi_state_advance). */
__attribute__((warn_unused_result)) int fsi_outlets_advance(const fsi_problem *P, fsi_state *S);
/* steps.csv: the number of 0D columns, their names ",P0d_<name>,<STATE>_<name>..." appended to buf, and the
 * values of level n of S (P0d = the outlet pressure c.x + r Q + s of the converged state). */
int fsi_outlets_ncols(const fsi_problem *P);
__attribute__((warn_unused_result)) int fsi_outlets_header(const fsi_problem *P, char *buf, size_t size);
__attribute__((warn_unused_result)) int fsi_outlets_row(const fsi_problem *P, const fsi_state *S, double *vals);
/* The 0D energy of level n of S: e[0] stored 1/2 x.M x, e[1] the resistors' dissipation rate and e[2] the power
 * P Q the fluid delivers to the outlets, at the state and flow of level n (summed over the outlets). */
__attribute__((warn_unused_result)) int fsi_outlets_energy(const fsi_problem *P, const fsi_state *S, double e[3]);

/* ---- state (state.c) [collective] ---------------------------------------------------------------- */
/* Vectors on P's maps, all zero, step 0 at time 0. */
__attribute__((warn_unused_result)) int fsi_state_create(const fsi_problem *P, fsi_state *S);
void fsi_state_free(fsi_state *S);
/* dst = src (both created on the same P). */
__attribute__((warn_unused_result)) int fsi_state_copy(fsi_state *dst, const fsi_state *src);
/* After step n+1 converged with S->X and P->bdf of that step: v_s^{n+1} (timeint_velocity), shift every
 * history level; step and time advance to n+1 and P->time (X_prev is set by solver_step). */
__attribute__((warn_unused_result)) int fsi_state_advance(const fsi_problem *P, fsi_state *S);
/* Owned field vector of S->X (a view copy into P->tmp[f] is left to the caller): pointer to field f's
 * owned entries inside the local monolithic array. */
double *fsi_state_field(const fsi_problem *P, la_vec X, int f);

#endif
