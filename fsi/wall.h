/* wall: element kernels of the thick elastic wall, P2 linear elasticity on tetrahedra
 * (paper eqs. 7-8, 21-22; docs/formulation-structure.md "Thick wall").
 *
 * Everything lives on the reference configuration (Lagrangian): the table comes from fe_tet_p2_eval on
 * the reference vertex coordinates. Element DoF layout (node-major, interleaved): dof 3a+c is P2 node a
 * (fe.h numbering), component c; face kernels use the triangle P2 order (fe_tet_face_nodes maps them).
 * Row = test function, column = unknown.
 *
 *   Σ(d) = 2μ ε(d) + λ (div d) I,  ε(d) = sym ∇d,  μ = E/(2(1+ν)),  λ = Eν/((1+ν)(1−2ν))      (8)
 *   K[3a+i][3b+j] = ∫ μ δij ∇φa·∇φb + μ ∂jφa ∂iφb + λ ∂iφa ∂jφb        (= a^s(φb e_j, φa e_i), 22)
 *   M[3a+i][3b+j] = δij ρ ∫ φa φb                                           (m^s, 22)
 *   residual R = M (c_a d + a_hist) + K d, Jacobian c_a M + K  (first-order BDF form, timeint.h)
 *   Robin support on the outer wall:  ∫ (k_s d + c_s v)·ζ dΓ,  v = c_v d + v_hist (robin_components = all),
 *   or its normal part ∫ (k_s d·n + c_s v·n)(ζ·n) dΓ (robin_components = normal).
 *
 * Quadrature: WALL_QUAD_DEGREE = 4 integrates M exactly on affine tets (K needs 2). No allocation:
 * all arrays belong to the caller. */
#ifndef LAMINA_WALL_H
#define LAMINA_WALL_H

#include "fe/fe.h"

#define WALL_QUAD_DEGREE 4
#define WALL_NDOF 30 /* 10 P2 nodes x 3 components */
#define WALL_FACE_NDOF 18 /* 6 P2 nodes x 3 components */

typedef struct {
  double E, nu, rho; /* Young's modulus (dyne/cm²) > 0, Poisson ratio in (−1, 1/2), density >= 0 */
  double mu, lambda; /* Lamé constants from (E, ν), eq. 8 */
} wall_material;

/* Validate (E, ν, ρ) and fill the Lamé constants. UTIL_ERR_INPUT names the bad value. */
__attribute__((warn_unused_result)) int wall_material_init(double E, double nu, double rho, wall_material *m);
/* The tet rule of degree WALL_QUAD_DEGREE to pass to fe_tet_p2_eval. */
__attribute__((warn_unused_result)) int wall_quadrature(fe_quad *q);

/* Element stiffness K (a^s, overwritten). Uses m->mu, m->lambda only. */
void wall_stiffness(const fe_tet_p2_table *t, const wall_material *m, double K[WALL_NDOF][WALL_NDOF]);
/* Consistent mass M = ρ ∫ φa φb I (overwritten). */
void wall_mass(const fe_tet_p2_table *t, double rho, double M[WALL_NDOF][WALL_NDOF]);
/* A = c_a M + K (the element block of S, docs/architecture.md "Block system"), overwritten. */
void wall_jacobian(const fe_tet_p2_table *t, const wall_material *m, double c_a,
                   double A[WALL_NDOF][WALL_NDOF]);
/* R = ρ ∫ (c_a d + a_hist)·ζ + a^s(d, ζ) (overwritten); a_hist may be NULL (zero). Matrix-free:
 * evaluates ∇d and the acceleration at the quadrature points. */
void wall_residual(const fe_tet_p2_table *t, const wall_material *m, double c_a, const double d[WALL_NDOF],
                   const double a_hist[WALL_NDOF], double R[WALL_NDOF]);

/* Elastic energy ½ a^s(d,d) = ∫ μ ε:ε + (λ/2)(div d)² and kinetic energy ½ρ ∫ |v|², by quadrature. */
double wall_elastic_energy(const fe_tet_p2_table *t, const wall_material *m, const double d[WALL_NDOF]);
double wall_kinetic_energy(const fe_tet_p2_table *t, double rho, const double v[WALL_NDOF]);

/* Small strain ε(d) = sym ∇d at the reference point xi of the tet with geometry g (output fields). */
void wall_strain_at(const fe_tet_geom *g, const double xi[3], const double d[WALL_NDOF], double eps[3][3]);
/* Stress Σ(d) = 2μ ε + λ tr(ε) I (eq. 8) at the reference point xi (output fields). */
void wall_stress_at(const fe_tet_geom *g, const wall_material *m, const double xi[3], const double d[WALL_NDOF],
                    double sigma[3][3]);
/* Principal strains of the symmetric eps, descending (e[0] >= e[1] >= e[2]), and the maximum shear
 * strain (tensor component) γ = (e[0] − e[2])/2; the engineering shear strain is 2γ. max_shear may be NULL. */
void wall_principal_strains(const double eps[3][3], double e[3], double *max_shear);

/* Robin (spring k_s, damper c_s per unit area) face on the outer wall, with the face table from
 * fe_tri_p2_eval on the face vertices (triangle P2 order):
 *   A = (k_s + c_s c_v) ∫ φa φb I                        (18x18, overwritten)
 *   R = ∫ (k_s d + c_s (c_v d + v_hist))·ζ               (overwritten; v_hist may be NULL)  */
void wall_robin_jacobian(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                         double A[WALL_FACE_NDOF][WALL_FACE_NDOF]);
void wall_robin_residual(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                         const double d[WALL_FACE_NDOF], const double v_hist[WALL_FACE_NDOF],
                         double R[WALL_FACE_NDOF]);
/* The normal-only support (robin_components = normal), n = f->geom.n the face's unit normal:
 *   A = (k_s + c_s c_v) ∫ φa φb n⊗n                      (18x18, overwritten)
 *   R = ∫ (k_s d·n + c_s (c_v d + v_hist)·n) (ζ·n)       (overwritten; v_hist may be NULL)  */
void wall_robin_normal_jacobian(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                                double A[WALL_FACE_NDOF][WALL_FACE_NDOF]);
void wall_robin_normal_residual(const fe_tri_p2_table *f, double k_s, double c_s, double c_v,
                                const double d[WALL_FACE_NDOF], const double v_hist[WALL_FACE_NDOF],
                                double R[WALL_FACE_NDOF]);

#endif
