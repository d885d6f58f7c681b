/* prestress: the initial stress that holds the reference (imaged) wall geometry in equilibrium with a lumen
 * pressure p0 ([wall] prestress_pressure; docs/formulation-structure.md "Prestress"; the idea of Hsu &
 * Bazilevs 2011, for lamina's linear wall one static solve).
 *
 *   K0 d0 = f(p0),  f(p0)_a = ∫_Γ p0 n·φ_a dΓ  (n from the fluid into the wall: the traction of a fluid at
 *                                               rest at pressure p0 on the wall),
 *   K0 = the structure block S at c_a = c_v = 0: wall a^s + membrane a^m + Robin springs (clamped identity rows);
 *   σ0 = Σ(d0) in the wall, Π0 = Π_γ(d0) in the membrane;
 *   f0 = K0 d0 (= f(p0) to the solver tolerance): the internal force of the prestress, added to R_s,
 *   so with a fluid load p0 the wall stays at d_s = 0 (the springs' share k_s d0 is their preload);
 *   optionally ([wall] prestress_geometric) the geometric stiffness of the initial stress
 *   K_geo[3a+i][3b+j] = δ_ij (∫_wall ∇φa·σ0 ∇φb + ∫_Γ h ∇_γφa·Π0 ∇_γφb),
 *   added to S (constant) and K_geo d_s to R_s (consistent: the FD Jacobian test covers it).
 * fsi_prestress_setup runs in fsi_problem_create before S is built; it is deterministic (ML's seed is reset
 * per set-up), so a restart recomputes the same f0 from the data file (docs/checkpoint-format.md). */
#ifndef LAMINA_FSI_PRESTRESS_H
#define LAMINA_FSI_PRESTRESS_H

#include "fsi.h"

struct fsi_prestress {
  double p0;          /* [wall] prestress_pressure */
  int geometric;      /* [wall] prestress_geometric */
  la_vec d0;          /* owned d_s: the displacement of K0 d0 = f(p0) (the inflation the prestress removes) */
  la_vec d0_o;        /* its overlap */
  la_vec f0;          /* owned d_s: K0 d0 (0 on clamped rows) */
  la_mat kgeo;        /* K_geo on S's graph (geometric only, else NULL) */
  int iterations;     /* GMRES iterations of the static solve */
  double residual;    /* its relative residual */
  double d0_max;      /* max |d0| over the wall [cm] */
};

/* [collective] With [wall] prestress_pressure > 0: solve K0 d0 = f(p0), keep f0 (and K_geo with
 * prestress_geometric) in P->prestress; else P->prestress = NULL. UTIL_ERR_SOLVER naming the key if the
 * static solve fails (e.g. a wall without clamped ends or springs). */
__attribute__((warn_unused_result)) int fsi_prestress_setup(fsi_problem *P);
/* R_s += f0 + K_geo d_s on the owned residual P->res[FSI_DS] (after la_vec_assemble; P->own[FSI_DS] is the
 * iterate). No-op without prestress. */
__attribute__((warn_unused_result)) int fsi_prestress_add_residual(fsi_problem *P);
/* Sum the element blocks of K_geo into S (not assembled; fsi_assemble_structure). No-op without prestress
 * or with prestress_geometric = false. */
__attribute__((warn_unused_result)) int fsi_prestress_add_jacobian(fsi_problem *P, la_mat S);
/* The static solve's results: iterations, relative residual, max |d0|; 0 if there is no prestress. */
int fsi_prestress_info(const fsi_problem *P, int *iterations, double *residual, double *d0_max);
void fsi_prestress_free(fsi_problem *P);

#endif
