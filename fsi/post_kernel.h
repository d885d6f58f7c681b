/* fsi post kernels: the element-level parts of fsi/post.h (docs/output.md "Derived fields"), pure C
 * without MPI or the FSI problem, so the verification tests compile them directly (tests/verify_fsi.cmake). */
#ifndef LAMINA_FSI_POST_KERNEL_H
#define LAMINA_FSI_POST_KERNEL_H

#include <stdint.h>

/* ---- kernels (pure, no MPI) --------------------------------------------------------------------- */
/* Eigen-decomposition of the symmetric 3x3 matrix a (only its symmetric part a + a^T / 2 is used) by
 * cyclic Jacobi rotations: lam[0] >= lam[1] >= lam[2], q[:][k] the unit eigenvector of lam[k] (q may
 * be NULL), a = q diag(lam) q^T to rounding. Returns the number of sweeps (<= 50). */
int fsi_post_eig_sym3(const double a[3][3], double lam[3], double q[3][3]);
/* eps = sym grad d at the centroid of the P2 tet with vertex coordinates xv and nodal values d.
 * UTIL_ERR_MESH for an inverted or degenerate tet. */
__attribute__((warn_unused_result)) int fsi_post_strain_tet(const double xv[4][3], const double d[10][3],
                                                            double eps[3][3]);
/* principal strains pr[0..2] (descending) and gamma_max = pr[0] - pr[2] of eps. */
void fsi_post_principal(const double eps[3][3], double pr[3], double *gamma_max);
/* tau_w at the centroid of local face f of the fluid tet xv (reference coordinates) with velocity u,
 * pressure p, mesh displacement df and viscosity mu
 * (the definition and conventions: fsi/post.h). */
__attribute__((warn_unused_result)) int fsi_post_wss_face(const double xv[4][3], int f, const double u[10][3],
                                                          const double p[4], const double df[10][3], double mu,
                                                          double tau[3]);

/* ---- cycle accumulator over n triangles (trapezoidal rule in time) ----------------------------- */
enum { FSI_POST_NACC = 7 }; /* per triangle: int tau dt (3), int |tau| dt (1), tau at the last sample (3) */
typedef struct fsi_post_cycle {
  int n;
  double *acc;          /* FSI_POST_NACC * n */
  double *tawss, *osi;  /* n each: the last completed cycle */
} fsi_post_cycle;
__attribute__((warn_unused_result)) int fsi_post_cycle_create(int n, fsi_post_cycle *c);
void fsi_post_cycle_free(fsi_post_cycle *c);
/* Start a cycle at the sample tau (3 n values): integrals zero, last sample = tau. */
void fsi_post_cycle_begin(fsi_post_cycle *c, const double *tau);
/* Add the trapezoid of [last sample, tau] over dt; tau becomes the last sample. */
void fsi_post_cycle_add(fsi_post_cycle *c, const double *tau, double dt);
/* Close the cycle of length T: tawss, osi from the integrals; the integrals restart from zero at the
 * last sample. */
void fsi_post_cycle_finish(fsi_post_cycle *c, double T);

#endif
