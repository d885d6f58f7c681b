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

/* The forms (= CONFIG_BACKFLOW_* of [boundary NAME] backflow_form). FSI_BACKFLOW_REVERSED acts only on
 * flow reversed relative to the section's mean flow direction s = sign(Q), Q = ∫ u·n the flow rate
 * (s = +1 for Q >= 0): it is the inertial form with n replaced by s n,
 *     R_u(v) += −(β ρ/2) ∫_Γ min(s u·n, 0) u·v dΓ,   energy −(β ρ/2) ∫ min(s u·n, 0)|u|² ≥ 0,
 * i.e. the inertial term on a section whose mean flow leaves (FSI_BACKFLOW_INERTIAL) and, on a section
 * whose mean flow enters, a term on the points where the flow LEAVES through it (the kernel form
 * FSI_BACKFLOW_INERTIAL_FLIPPED). fsi_backflow_section_form resolves it; Q is taken at the same iterate,
 * its switch has no derivative (the Jacobian is exact for Q ≠ 0). */
enum { FSI_BACKFLOW_INERTIAL = 0, FSI_BACKFLOW_TANGENTIAL = 1, FSI_BACKFLOW_REVERSED = 2,
       FSI_BACKFLOW_INERTIAL_FLIPPED = 3 };

/* The kernel form of a section with form `form` and flow rate Q (FSI_BACKFLOW_REVERSED -> inertial for
 * Q >= 0, inertial with the flipped normal for Q < 0; the others unchanged). */
int fsi_backflow_section_form(int form, double Q);

/* ∫ u·n dΓ of the face (the flow rate contribution; same quadrature as fsi_backflow_face). */
double fsi_backflow_face_flow(const fe_tri_p2_table *tri, const double ue[6][3]);

/* ADD the term of form `form` (FSI_BACKFLOW_*) to Rf[3a+c] (triangle P2 node a, component c) and, when
 * A != NULL, its Jacobian to A[3a+c][3b+j] (unknown: u component j at node b), for the face table tri
 * (n = tri->geom.n outward) and the nodal velocities ue. beta >= 0, rho = fluid density. */
void fsi_backflow_face(const fe_tri_p2_table *tri, int form, double beta, double rho, const double ue[6][3],
                       double Rf[18], double (*A)[18]);

/* The term's contribution to the energy balance, −(β ρ/2) ∫ min(u·n, 0) |P u|² dΓ (= Σ Rf·ue of the
 * face, >= 0), at the same quadrature points. */
double fsi_backflow_dissipation(const fe_tri_p2_table *tri, int form, double beta, double rho,
                                const double ue[6][3]);

/* Surface-gradient (tangential) regularisation of an open section (docs/formulation-fluid.md "Backflow
 * stabilisation", "Surface-gradient regularisation"; in the spirit of Bertoglio & Caiazzo 2014): with
 * c = [boundary NAME] backflow_gradient >= 0 (dimensionless),
 *     R_u(v) += ∫_Γ γ(u) ∇_Γu : ∇_Γv dΓ,   γ(u) = c ρ h² (−u·n)₊,   ∇_Γ = (I − n⊗n)∇,
 * with h² = 4|F|/√3 (the squared side of the equilateral triangle of the face's area |F|); γ has the units
 * of a viscosity times a length (ρ U h²), like the volume term μ∫∇u:∇v dx per unit area. It acts only where
 * the flow enters (u·n < 0) and, tested with v = u, adds ∫ γ |∇_Γu|² ≥ 0 to the dissipation: it never adds
 * energy. On a mode of the face scale it is of the size of the inertial backflow term c ρ|u·n||δu|² h²,
 * on a profile varying over a length R only (h/R)² of it. Exact Jacobian (Gâteaux derivative in δu):
 *     ∫ [γ ∇_Γδu : ∇_Γv − c ρ h² H(−u·n)(n·δu) ∇_Γu : ∇_Γv] dΓ.
 * The table's P2 gradients are the surface gradients of the flat face (fe_tri_p2_table.dphi2); d_f = 0 on
 * the sections, so no shape derivative. ADDS to Rf and, when A != NULL, to A (fsi_backflow_face's layout). */
/* The default c of every fluid group ([boundary NAME] backflow_gradient not given; bench/results/backflow.md:
 * the smallest measured value that runs the three Gmsh meshings of tests/mesh/cylinder.geo, data/tube.ini
 * moves by <= 0.2 % of the peak). */
#define FSI_BACKFLOW_GRADIENT_DEFAULT 0.01
void fsi_backflow_gradient_face(const fe_tri_p2_table *tri, double c, double rho, const double ue[6][3],
                                double Rf[18], double (*A)[18]);

/* Its dissipation ∫ γ(u) |∇_Γu|² dΓ (= Σ Rf·ue of the face, >= 0). */
double fsi_backflow_gradient_dissipation(const fe_tri_p2_table *tri, double c, double rho, const double ue[6][3]);

#endif
