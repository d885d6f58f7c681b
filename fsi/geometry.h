/* geometry: element kernels of the fluid-mesh displacement extension d_f (docs/formulation-structure.md
 * "Geometry extension of the fluid mesh").
 *
 * Both operators act on the REFERENCE fluid tet (table from fe_tet_p2_eval on the reference vertices);
 * they are linear, so the Jacobian is the element matrix and the residual is K d_f. DoF 3a+c as in wall.h.
 *   harmonic (default):  G[3a+i][3b+j] = δij ∫ ∇̂φa·∇̂φb                (vector Laplacian)
 *   elastic (option):    G = (V_0/V_e)^χ K_lin(μ_g, λ_g)              (Jacobian-based stiffening,
 *       Stein, Tezduyar, Benney, J. Appl. Mech. 70 (2003) 58-63): the linear-elasticity stiffness of
 *       wall.h with Lamé constants from (E_g, ν_g), scaled per element by (V_0/V_e)^χ, V_e = reference
 *       element volume, χ >= 0 the stiffening power (χ = 0: plain elasticity; STB use χ = 1), V_0 > 0 a
 *       reference volume (any constant: it scales the whole operator; e.g. the mean element volume).
 * Small elements (near the interface, where the mesh is refined) become stiffer and deform less. */
#ifndef LAMINA_GEOMETRY_H
#define LAMINA_GEOMETRY_H

#include "fe/fe.h"

#define GEOMETRY_QUAD_DEGREE 2 /* ∇P2·∇P2 is degree 2 on affine tets */
#define GEOMETRY_NDOF 30

enum { GEOMETRY_HARMONIC = 0, GEOMETRY_ELASTIC = 1 };

typedef struct {
  int kind;        /* GEOMETRY_HARMONIC or GEOMETRY_ELASTIC */
  double E, nu;    /* elastic extension: pseudo Young's modulus > 0 and Poisson ratio in (−1, 1/2) */
  double chi;      /* stiffening power χ >= 0 */
  double v0;       /* reference volume V_0 > 0 */
  double mu, lambda; /* Lamé constants from (E, ν) */
} geometry_params;

/* Validate and fill (E, nu, chi, v0 are ignored for GEOMETRY_HARMONIC). UTIL_ERR_INPUT names the value. */
__attribute__((warn_unused_result)) int geometry_params_init(int kind, double E, double nu, double chi, double v0, geometry_params *p);
__attribute__((warn_unused_result)) int geometry_quadrature(fe_quad *q); /* tet rule of degree GEOMETRY_QUAD_DEGREE */

/* Element matrix of the chosen extension (overwritten). */
void geometry_harmonic_matrix(const fe_tet_p2_table *t, double G[GEOMETRY_NDOF][GEOMETRY_NDOF]);
void geometry_elastic_matrix(const fe_tet_p2_table *t, const geometry_params *p,
                             double G[GEOMETRY_NDOF][GEOMETRY_NDOF]);
/* Dispatch on p->kind. */
void geometry_matrix(const fe_tet_p2_table *t, const geometry_params *p, double G[GEOMETRY_NDOF][GEOMETRY_NDOF]);
/* The stiffening factor (V_0/V_e)^χ of a tet of reference volume ve. */
double geometry_stiffening(const geometry_params *p, double ve);
/* Residual R = G d_f (overwritten). */
void geometry_residual(const fe_tet_p2_table *t, const geometry_params *p, const double df[GEOMETRY_NDOF],
                       double R[GEOMETRY_NDOF]);

#endif
