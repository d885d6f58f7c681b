/* flux: the flow rate and the mean pressure of every fluid face group, and the pressure drop between
 * the inlet and the outlet (docs/output.md "steps.csv"), for the steps.csv columns Q_<name>, p_<name>, dp.
 *
 *   Q_g    = int_g u . n dA                 n the outward unit normal of the fluid domain
 *   p_g    = (1 / |g|) int_g p dA           the area mean of the P1 pressure
 *   dp     = p_inlet - p_outlet             when groups named inlet and outlet both exist
 *
 * on the REFERENCE configuration of the faces: the fluid displacement d_f is 0 on the inlet/outlet
 * sections (fsi.h, R_df rows), so the reference and the current section coincide; on a named fluid
 * group whose faces move the reference is used too. P2 velocity, P1 pressure, a degree-4 triangle rule
 * (exact for the P2 flux of an affine face and the P1 mean). Parallel: every rank sums over its local
 * tagged faces (each face belongs to exactly one rank's tets), then one allreduce. */
#ifndef LAMINA_FSI_FLUX_H
#define LAMINA_FSI_FLUX_H

#include <stddef.h>

#include "fsi.h"

typedef struct fsi_flux {
  int n;                  /* fluid face groups (registry order) */
  int *tag;               /* n face tags */
  char (*name)[MESH_NAME_MAX];
  double *Q, *pmean, *area; /* n values of the last fsi_flux_compute */
  int inlet, outlet;      /* index of the groups named inlet / outlet, -1 if absent */
  double dp;              /* pmean[inlet] - pmean[outlet] (0 without both) */
} fsi_flux;

/* The fluid face groups of P's registry (every rank alike). UTIL_ERR_MEMORY on failure (*fx is then
 * empty; fsi_flux_free is safe). */
int fsi_flux_setup(const fsi_problem *P, fsi_flux *fx) __attribute__((warn_unused_result));
void fsi_flux_free(fsi_flux *fx);
/* [collective] Q, pmean, area and dp of the monolithic state X (u and p are imported to P->ovl, which
 * is overwritten). */
int fsi_flux_compute(fsi_problem *P, la_vec X, fsi_flux *fx) __attribute__((warn_unused_result));
/* Number of steps.csv columns: 2 per group, + 1 (dp) when inlet and outlet exist. */
int fsi_flux_ncols(const fsi_flux *fx);
/* The column names ",Q_<name>,p_<name>,...,dp" appended to buf (UTIL_ERR_INPUT if it does not fit). */
int fsi_flux_header(const fsi_flux *fx, char *buf, size_t size) __attribute__((warn_unused_result));
/* The column values in header order into vals[0 .. fsi_flux_ncols). */
void fsi_flux_row(const fsi_flux *fx, double *vals);

#endif
