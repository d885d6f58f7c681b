/* membrane: element kernels of the thin elastic membrane on the interface Γ̂ (paper eqs. 11-13, 24;
 * docs/formulation-structure.md "Membrane").
 *
 * On a P2 interface triangle of the reference configuration (table from fe_tri_p2_eval; DoF 3a+c is
 * triangle P2 node a, component c; the membrane DoFs ARE the wall's interface DoFs, glued eq. 18):
 *   mass       m^m(η, ζ) = ρ_m h ∫ η·ζ
 *   stiffness  a^m(η, ζ) = h ∫ Π_γ(η) : ∇_γζ
 *   ∇_γη = ∇η (I − n⊗n),  ε_γ = sym ∇_γη,
 *   Π_γ = E_m/(1+ν_m) ε_γ + E_m ν_m/(1−ν_m²) (tr ε_γ) I          (plane stress: 2μ_m ε + λ_m tr ε I)
 * NOTE: the paper prints E_m/(1+ν_m²) in (13) and in the energy (25); we use the standard plane-stress
 * 2μ_m = E_m/(1+ν_m), for which Π_xx = E_m/(1−ν_m²)(ε_xx + ν_m ε_yy) (documented in the docs).
 * Element matrices: K[3a+i][3b+j] = h ∫ μ_m (P_ij ∇γφa·∇γφb + ∂jφa ∂iφb) + λ_m ∂iφa ∂jφb, with
 * μ_m = E_m/(2(1+ν_m)), λ_m = E_m ν_m/(1−ν_m²), ∂ the surface gradient and
 *   P_ij = δij                 for MEMBRANE_PAPER (the paper's ∇_γ, one-sided projection; a normal
 *                              displacement varying along the surface is resisted by the transverse
 *                              shear-like terms μ_m h ∫ ∇γη_n·∇γζ_n), default;
 *   P_ij = δij − n_i n_j      for MEMBRANE_INPLANE (∇_γη = P∇ηP: pure in-plane membrane, a normal
 *                              displacement of a flat membrane costs nothing).
 * Both give the same in-plane response and the same hoop stiffness h E/((1−ν²)R²) of a cylinder.
 * h = 0 (membrane off) gives exact zero matrices/residuals. No allocation. */
#ifndef LAMINA_MEMBRANE_H
#define LAMINA_MEMBRANE_H

#include "fe/fe.h"

#define MEMBRANE_QUAD_DEGREE 4 /* mass P2·P2 exact on straight triangles (stiffness needs 2) */
#define MEMBRANE_NDOF 18

enum { MEMBRANE_PAPER = 0, MEMBRANE_INPLANE = 1 };

typedef struct {
  double E, nu, rho, h; /* E_m > 0, ν_m in (−1, 1), ρ_m >= 0, thickness h >= 0 (cm) */
  int model;            /* MEMBRANE_PAPER or MEMBRANE_INPLANE */
  double mu, lambda;    /* μ_m = E/(2(1+ν)), λ_m = Eν/(1−ν²) (plane-stress Lamé constants) */
} membrane_material;

/* Validate and fill. UTIL_ERR_INPUT names the bad value. h = 0 is allowed (membrane switched off);
 * then E may be 0 too. */
__attribute__((warn_unused_result)) int membrane_material_init(double E, double nu, double rho, double h, int model, membrane_material *m);
__attribute__((warn_unused_result)) int membrane_quadrature(fe_quad *q); /* triangle rule of degree MEMBRANE_QUAD_DEGREE */

/* Stiffness a^m (overwritten). */
void membrane_stiffness(const fe_tri_p2_table *t, const membrane_material *m,
                        double K[MEMBRANE_NDOF][MEMBRANE_NDOF]);
/* Mass ρ_m h ∫ φa φb I (overwritten). */
void membrane_mass(const fe_tri_p2_table *t, const membrane_material *m, double M[MEMBRANE_NDOF][MEMBRANE_NDOF]);
/* A = c_a M + K (overwritten; c_a = timeint_accel_coeff). */
void membrane_jacobian(const fe_tri_p2_table *t, const membrane_material *m, double c_a,
                       double A[MEMBRANE_NDOF][MEMBRANE_NDOF]);
/* R = ρ_m h ∫ (c_a η + a_hist)·ζ + h ∫ Π_γ(η):∇_γζ (overwritten; a_hist may be NULL = zero). */
void membrane_residual(const fe_tri_p2_table *t, const membrane_material *m, double c_a,
                       const double eta[MEMBRANE_NDOF], const double a_hist[MEMBRANE_NDOF],
                       double R[MEMBRANE_NDOF]);
/* The same kernels with one material per quadrature point (mq[q], q < t->npts; docs/formulation-structure.md
 * "Membrane material per quadrature point"): the integrand at point q uses E, ν, ρ, h and the model of
 * mq[q], so a stent strut narrower than a triangle contributes where it lies (fsi/stent.h). Mass,
 * stiffness, Jacobian, residual and energies all use the same point-wise material. With every mq[q] equal
 * to one m the results are bit-identical to the per-triangle kernels above (which call these). */
void membrane_stiffness_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                            double K[MEMBRANE_NDOF][MEMBRANE_NDOF]);
void membrane_mass_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                       double M[MEMBRANE_NDOF][MEMBRANE_NDOF]);
void membrane_jacobian_pts(const fe_tri_p2_table *t, const membrane_material *const *mq, double c_a,
                           double A[MEMBRANE_NDOF][MEMBRANE_NDOF]);
void membrane_residual_pts(const fe_tri_p2_table *t, const membrane_material *const *mq, double c_a,
                           const double eta[MEMBRANE_NDOF], const double a_hist[MEMBRANE_NDOF],
                           double R[MEMBRANE_NDOF]);
double membrane_elastic_energy_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                                   const double eta[MEMBRANE_NDOF]);
double membrane_kinetic_energy_pts(const fe_tri_p2_table *t, const membrane_material *const *mq,
                                   const double v[MEMBRANE_NDOF]);
/* Membrane stress Π_γ(η) (3x3, in global coordinates) at reference point s of the triangle with
 * geometry g. For MEMBRANE_INPLANE it is the stress of P∇ηP. */
void membrane_stress_at(const fe_tri_geom *g, const membrane_material *m, const double s[2],
                        const double eta[MEMBRANE_NDOF], double Pi[3][3]);
/* Elastic energy (h/2) ∫ Π_γ(η):ε_γ(η) and kinetic energy (ρ_m h/2) ∫ |v|². */
double membrane_elastic_energy(const fe_tri_p2_table *t, const membrane_material *m,
                               const double eta[MEMBRANE_NDOF]);
double membrane_kinetic_energy(const fe_tri_p2_table *t, const membrane_material *m,
                               const double v[MEMBRANE_NDOF]);

#endif
