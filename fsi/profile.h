/* profile: the velocity profile of a flow-rate section (docs/formulation-fluid.md "Flow-rate sections",
 * docs/registry.md "Flow-rate sections").
 *
 * On the nodes of a fluid face group with condition = flow_rate the velocity is the Dirichlet value
 *   u = Q(t) g(x),      int_section g . n dA = -1,
 * n the outward unit normal of the fluid domain, so Q > 0 flows INTO the domain and the steps.csv column
 * Q_NAME (= int u.n, fsi/flux.h) reads -Q(t). The profile is g = -c f(x) nbar, nbar the area-weighted mean
 * unit normal of the section, with
 *   parabolic  f = 1 - r^2 / R^2 (clipped at 0), r the in-plane distance to the area centroid, R the mean
 *              distance of the rim vertices; only for a circular section: every rim vertex within
 *              circle_tolerance R of R (else UTIL_ERR_INPUT);
 *   poisson    f = phi, -Lap_Gamma phi = 1 on the section, phi = 0 on its rim: P2 finite elements on the
 *              section's triangles (the same P2 nodes as u), solved by Jacobi-preconditioned CG;
 *   plug       f = 1;
 *   auto       parabolic if the section is circular, else poisson;
 * and f = 0 on the rim for every kind (the rim nodes are ring nodes, Dirichlet u = 0 already). The constant c
 * normalises the DISCRETE flux: the P2 interpolant of g integrated with fsi/flux.c's rule (degree-4
 * triangle rule on the reference geometry of the faces) gives exactly -1, so Q_NAME = -Q(t) to the solver
 * tolerance, on any mesh.
 *
 * Parallel: a section is small, so every rank gathers all of its triangles (face gid order, so the result
 * does not depend on the rank count) and computes the same profile redundantly. */
#ifndef LAMINA_FSI_PROFILE_H
#define LAMINA_FSI_PROFILE_H

#include <stdint.h>

#include "registry.h"

/* The triangles of one section: P2 nodes (sorted global ids, coordinates) and 6 node indices per
 * triangle, vertices in the fluid tet's outward order, then the edges (0,1), (1,2), (0,2) (dof.h). */
typedef struct fsi_profile_face {
  int nnode, ntri;
  int64_t *gid;   /* nnode, sorted */
  double *xyz;    /* 3 nnode */
  int *tri;       /* 6 ntri */
} fsi_profile_face;

/* What fsi_profile_compute found. */
typedef struct fsi_profile_info {
  int kind;              /* the profile used: CONFIG_PROFILE_PARABOLIC | POISSON | PLUG */
  double area;           /* section area [cm^2] */
  double centre[3];      /* area centroid */
  double normal[3];      /* nbar: area-weighted mean unit normal (outward) */
  double radius;         /* mean in-plane distance of the rim vertices to the centroid */
  double spread;         /* max | distance - radius | / radius over the rim vertices */
  int nrim;              /* rim nodes (f = 0) */
  int cg_iterations;     /* poisson: CG iterations */
} fsi_profile_info;

/* The section from a triangle soup: ntri triangles of 6 global node ids (tri_gid[6k..]) and their 18
 * coordinates (tri_xyz[18k..], node-major). UTIL_ERR_MEMORY; *F is empty on error. */
int fsi_profile_face_build(int ntri, const int64_t *tri_gid, const double *tri_xyz, fsi_profile_face *F)
    __attribute__((warn_unused_result));
void fsi_profile_face_free(fsi_profile_face *F);
/* The profile g (3 nnode, node-major) of kind CONFIG_PROFILE_* on section F (see the top of this file); `name`
 * (the face group) and `tol` (circle_tolerance) for the circularity test and the messages. UTIL_ERR_INPUT for
 * profile = parabolic on a non-circular section (naming the spread, the tolerance and the alternatives), a
 * section without triangles or whose every node lies on its rim; UTIL_ERR_MESH for a degenerate triangle;
 * UTIL_ERR_SOLVER if CG does not converge. */
int fsi_profile_compute(const fsi_profile_face *F, int kind, double tol, const char *name, double *g,
                        fsi_profile_info *info) __attribute__((warn_unused_result));

/* The flow_rate rows of a problem: owned u lids, the profile component g and the registry boundary index
 * whose Q(t) multiplies it. */
typedef struct fsi_profile_rows {
  int n;
  int *lid;       /* owned lids of field u */
  double *g;      /* profile component */
  int *bnd;       /* index into reg.boundary */
} fsi_profile_rows;

struct fsi_problem;
/* [collective] For every flow_rate face group of P's registry: gather the section, compute its profile,
 * log it (rank 0), and append the owned u DoFs of its nodes that are neither ring nor coupled nodes to
 * P->dir_u_gid / dir_u_lid (identity rows of F, zero rows of Bt and SDu) and to P->inflow. Every rank
 * returns the same status. */
int fsi_profile_setup(struct fsi_problem *P) __attribute__((warn_unused_result));
/* The residual of the flow_rate rows after R = u was set: ru[lid] -= Q(t) g (t = t^{n+1}). */
void fsi_profile_apply(const fsi_profile_rows *r, const fsi_registry *reg, double t, double *ru);
void fsi_profile_free(fsi_profile_rows *r);

#endif
