/* backflow: the backflow stabilisation of open fluid sections (docs/formulation-fluid.md "Backflow
 * stabilisation"; Bazilevs et al. 2009, Moghadam et al. 2011, Bertoglio et al. 2017). On a fluid boundary
 * with beta > 0:
 *     R_u(v) += −(β ρ/2) ∫_Γ min(u·n, 0) (P u)·v dΓ,
 * with n the outward normal and P the projection of the form:
 *     FSI_BACKFLOW_INERTIAL    P = I          (the whole velocity of the inflow),
 *     FSI_BACKFLOW_TANGENTIAL  P = I − n nᵀ   (only its tangential part u_t = u − (u·n) n).
 * Tested with v = u it adds −(β ρ/2) ∫ min(u·n, 0) |P u|² ≥ 0 to the energy balance (P is symmetric and
 * idempotent, so (P u)·u = |P u|²): it dissipates the kinetic energy (of the tangential motion, for the
 * tangential form) that the normal-stress condition lets flow IN through the section (the flux
 * −ρ/2 ∫ (u·n)|u|² of the convective term, which is positive where u·n < 0), and it vanishes where the
 * flow leaves the domain. Exact Jacobian (Gâteaux derivative in δu):
 *     −(β ρ/2) ∫ [H(−u·n) (n·δu) P u + min(u·n, 0) P δu]·v dΓ   (H the Heaviside step).
 * The open sections have d_f = 0 (the ALE map is the identity there), so the current configuration is
 * the reference one and the term has no shape derivative. Pure C, no allocation, no MPI. */
#ifndef LAMINA_FSI_BACKFLOW_H
#define LAMINA_FSI_BACKFLOW_H

#include "fe/fe.h"

/* The forms (= CONFIG_BACKFLOW_* of [boundary NAME] backflow_form). */
enum { FSI_BACKFLOW_INERTIAL = 0, FSI_BACKFLOW_TANGENTIAL = 1 };

/* ADD the term of form `form` (FSI_BACKFLOW_*) to Rf[3a+c] (triangle P2 node a, component c) and, when
 * A != NULL, its Jacobian to A[3a+c][3b+j] (unknown: u component j at node b), for the face table tri
 * (n = tri->geom.n outward) and the nodal velocities ue. beta >= 0, rho = fluid density. */
void fsi_backflow_face(const fe_tri_p2_table *tri, int form, double beta, double rho, const double ue[6][3],
                       double Rf[18], double (*A)[18]);

/* The term's contribution to the energy balance, −(β ρ/2) ∫ min(u·n, 0) |P u|² dΓ (= Σ Rf·ue of the
 * face, >= 0), at the same quadrature points. */
double fsi_backflow_dissipation(const fe_tri_p2_table *tri, int form, double beta, double rho,
                                const double ue[6][3]);

#endif
