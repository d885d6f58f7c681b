/* diagnose: indicators of why a time step failed, computed on a state (docs/running.md "Robust solves",
 * "Failure diagnosis"), and the lateral shift of the wall (docs/output.md "steps.csv: lateral shift").
 *
 *   inflow    per open (Neumann) fluid section g of the registry (normal_stress, total_pressure and the 0D
 *             outlets; not flow_rate, whose velocity is prescribed): the kinetic energy entering per second
 *                 W_g = (rho/2) int_g (u.n)_- |u|^2 dA,   (u.n)_- = max(-u.n, 0), n outward,
 *             on the reference section (d_f = 0 there), and the fluid kinetic energy
 *                 E = (rho/2) int_fluid |u|^2 dx   on the reference configuration,
 *             so dt W_g / E is the share of the kinetic energy that enters through g in a step of dt; and
 *             how the inflow is distributed (fsi_diag_inflow_peak): its tangential part and its largest
 *             face density relative to the section's mean;
 *   ALE       the smallest J = det(I + grad d_f) over the fluid elements' quadrature points (the fluid
 *             rule of fsi/fluid.h), with the element's global id, region and reference centroid:
 *             J <= 0 inverted, J < FSI_DIAG_ALE_NEAR nearly inverted;
 *   lateral   the P2 nodes of the interface Gamma (the lumen surface of the wall; on a generated tube
 *             a rotationally symmetric set, unlike the wall's interior nodes) binned into
 *             FSI_DIAG_SECTIONS equal axial sections of the axis (fsi_diag_axis_setup); per section the mean of the displacement perpendicular to the
 *             axis, m_k = mean (d - (d.a) a); lateral_shift = max_k |m_k| (cm), and the wall's mean
 *             perpendicular displacement amplitude = max_k mean |d - (d.a) a| (the radial inflation of an
 *             axisymmetric state), so lateral_shift / amplitude is the asymmetry of the wall.
 *
 * Every function is collective (same status and values on every rank). Field views P->ovl are
 * overwritten (as fsi_flux_compute does). */
#ifndef LAMINA_FSI_DIAGNOSE_H
#define LAMINA_FSI_DIAGNOSE_H

#include "fsi.h"

#define FSI_DIAG_SECTIONS 10    /* axial sections of the lateral shift */
#define FSI_DIAG_ALE_NEAR 0.1   /* J below this: nearly inverted ALE element */
#define FSI_DIAG_INFLOW_SHARE 0.1 /* dt W_g / E above this (and twice that of the step's start): the finding */
#define FSI_DIAG_INFLOW_CONCENTRATION 10 /* or D A / W above this (healthy: 1-5) */
#define FSI_DIAG_INFLOW_TANGENTIAL 0.03  /* with Wt / W above this */

/* 1 for the open sections the inflow indicator examines (fluid-face conditions with a Neumann traction:
 * normal_stress, total_pressure, resistance, rcr, coronary), else 0. */
int fsi_diag_is_open(const fsi_registry_boundary_info *b);

/* W[i] for every registry boundary entry i (0 for the entries that are not open sections; W has
 * fsi_registry_nboundary entries) and *ekin = E, of the monolithic state X (u imported to P->ovl). */
int fsi_diag_inflow(fsi_problem *P, la_vec X, double *W, double *ekin) __attribute__((warn_unused_result));

/* How the inflow of each open section is distributed: Wt[i] = (rho/2) int (u.n)_- |u_t|^2 (the part of W carried
 * by the tangential velocity u_t = u - (u.n) n), A[i] its area, D[i] = the largest face mean of
 * (rho/2) (u.n)_- |u|^2 over its faces (so D A / W >= 1 measures how concentrated the inflow is); 0 for the
 * entries that are not open sections. */
int fsi_diag_inflow_peak(fsi_problem *P, la_vec X, double *Wt, double *A, double *D) __attribute__((warn_unused_result));

typedef struct fsi_diag_ale {
  double jmin;        /* smallest J over the fluid quadrature points (1 for a mesh without fluid tets) */
  int64_t tet_gid;    /* global id of its element (-1: none) */
  int region_tag;     /* its region tag */
  double centroid[3]; /* its reference centroid (cm) */
} fsi_diag_ale;
/* The smallest ALE Jacobian of the d_f of X (d_f imported to P->ovl). */
int fsi_diag_ale_min(fsi_problem *P, la_vec X, fsi_diag_ale *a) __attribute__((warn_unused_result));

typedef struct fsi_diag_axis {
  double x0[3], a[3];  /* a point of the axis and its unit direction */
  double smin, smax;   /* extent of the interface nodes along it (s = (x - x0).a) */
  int from;            /* FSI_DIAG_AXIS_* */
} fsi_diag_axis;
enum { FSI_DIAG_AXIS_TUBE = 0, FSI_DIAG_AXIS_SECTIONS = 1, FSI_DIAG_AXIS_PRINCIPAL = 2 };
/* The axis of P's tube (docs/output.md "steps.csv: lateral shift"): the z axis x = y = 0 for the
 * generated meshes (mesh.type tube, stenosis, stented); else the line through the area centroids of the
 * fluid face groups named inlet and outlet when both exist; else the principal axis (largest variance)
 * of the interface nodes through their mean (meaningful for a tube longer than its diameter). */
int fsi_diag_axis_setup(fsi_problem *P, fsi_diag_axis *ax) __attribute__((warn_unused_result));
/* lateral_shift (*shift) and the amplitude (*amp) of the owned d_s values ds_own (3 per owned d_s node,
 * the layout of the d_s history vectors and of fsi_state_field(P, X, FSI_DS)). */
int fsi_diag_lateral(const fsi_problem *P, const fsi_diag_axis *ax, const double *ds_own, double *shift,
                     double *amp) __attribute__((warn_unused_result));

#endif
