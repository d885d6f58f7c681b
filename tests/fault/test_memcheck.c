#define _POSIX_C_SOURCE 200809L
/* memcheck (fsi/memcheck.h, docs/running.md "Memory check"): the tube counts of the estimator equal
 * the generator's; the estimate grows with every count; the DoF estimate of the default tube is within
 * 25% of its DoFs; the refusal path with a fake machine memory (LAMINA_PHYS_MEMORY) names the estimate
 * and the keys to change, and mesh.memory_check = false skips it. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi/memcheck.h"
#include "mesh/mesh.h"
#include "test_must.h"
#include "util/util.h"

static int fails = 0;
#define EXPECT(c) do { if (!(c)) { fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #c); fails++; } } while (0)

static int has(const char *s) { return strstr(util_error_message(), s) != NULL; }

/* The estimator's vertex and tet counts of the tube equal mesh_tube_create's, for two sets of keys. */
static void test_tube_counts(void) {
  for (int k = 0; k < 2; k++) {
    config c;
    config_defaults(&c);
    if (k == 1) {
      c.mesh.n_circ = 12, c.mesh.n_axial = 7, c.mesh.n_radial_lumen = 2, c.mesh.refinement = 2;
      c.mesh.n_wall_layers = 2, c.mesh.wall_thickness[1] = 0.05;
    }
    double nv, ntet, ff;
    fsi_mem_tube_counts(&c, &nv, &ntet, &ff);
    mesh_tube_params p;
    mesh_tube_params_default(&p);
    p.nlayers = c.mesh.n_wall_layers;
    for (int l = 0; l < p.nlayers; l++) p.thickness[l] = c.mesh.wall_thickness[l];
    p.n_circ = c.mesh.n_circ, p.n_axial = c.mesh.n_axial, p.n_radial_lumen = c.mesh.n_radial_lumen;
    p.n_radial_layer = c.mesh.n_radial_layer, p.refinement = c.mesh.refinement;
    mesh m;
    TEST_MUST(mesh_tube_create(&p, &m));
    int64_t nfluid = 0;
    for (int64_t t = 0; t < m.ntet; t++) nfluid += m.tet_region[t] == MESH_REGION_FLUID;
    printf("tube %d: estimator %.0f vertices %.0f tets fluid %.4f; generator %lld %lld %.4f\n", k, nv, ntet, ff,
           (long long)m.nv, (long long)m.ntet, (double)nfluid / (double)m.ntet);
    EXPECT(nv == (double)m.nv && ntet == (double)m.ntet);
    EXPECT(ff == (double)nfluid / (double)m.ntet);
    mesh_free(&m);
  }
}

/* Monotone in every count; refinement r scales the estimate by about r^3. */
static void test_monotone(void) {
  fsi_mem_estimate a, b;
  fsi_mem_estimate_mesh(1000, 5000, 0.5, 1, 1, FSI_MEM_BYTES_PER_DOF, &a);
  fsi_mem_estimate_mesh(1001, 5000, 0.5, 1, 1, FSI_MEM_BYTES_PER_DOF, &b);
  EXPECT(b.node_bytes > a.node_bytes && b.dofs > a.dofs);
  fsi_mem_estimate_mesh(1000, 5001, 0.5, 1, 1, FSI_MEM_BYTES_PER_DOF, &b);
  EXPECT(b.node_bytes > a.node_bytes && b.dofs > a.dofs);
  fsi_mem_estimate_mesh(1000, 5000, 0.6, 1, 1, FSI_MEM_BYTES_PER_DOF, &b); /* fluid nodes carry 6 DoFs, solid 3 */
  EXPECT(b.dofs > a.dofs);
  fsi_mem_estimate_mesh(1000, 5000, 0.5, 4, 2, FSI_MEM_BYTES_PER_DOF, &b); /* two of four ranks on a node: half the DoF bytes */
  EXPECT(b.node_bytes < a.node_bytes &&
         b.node_bytes == a.dof_bytes / 2 + a.mesh_bytes + 2 * FSI_MEM_BYTES_PER_RANK); /* and 2 ranks' base */
  EXPECT(a.base_bytes == FSI_MEM_BYTES_PER_RANK && a.rank0_bytes == 0);
  config c;
  config_defaults(&c);
  double prev = 0;
  for (int r = 1; r <= 8; r++) {
    c.mesh.refinement = r;
    double nv, ntet, ff;
    fsi_mem_tube_counts(&c, &nv, &ntet, &ff);
    fsi_mem_estimate e;
    fsi_mem_estimate_mesh(nv, ntet, ff, 1, 1, FSI_MEM_BYTES_PER_DOF, &e);
    EXPECT(e.node_bytes > prev);
    if (r == 2) EXPECT(e.node_bytes / prev > 6 && e.node_bytes / prev < 9);
    prev = e.node_bytes;
  }
  c.mesh.refinement = 64; /* the hostile case: no overflow, far above any machine */
  double nv, ntet, ff;
  fsi_mem_tube_counts(&c, &nv, &ntet, &ff);
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh(nv, ntet, ff, 1, 1, FSI_MEM_BYTES_PER_DOF, &e);
  printf("refinement 64: %.3g DoFs, %.3g GiB\n", e.dofs, e.node_bytes / (1 << 30));
  EXPECT(e.node_bytes > 1e14);
}

/* DoFs of the default tube as `lamina run` logs them (u 33579, p 1533, d_s 19680, lambda 3744,
 * d_f 33579): the estimate must be within 25% (it ignores lambda and the interface's double nodes). */
static void test_default_dofs(void) {
  config c;
  config_defaults(&c);
  double nv, ntet, ff;
  fsi_mem_tube_counts(&c, &nv, &ntet, &ff);
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh(nv, ntet, ff, 1, 1, FSI_MEM_BYTES_PER_DOF, &e);
  const double dofs = 92115;
  printf("default tube: estimate %.0f DoFs, actual %.0f (ratio %.3f)\n", e.dofs, dofs, e.dofs / dofs);
  EXPECT(e.dofs > 0.8 * dofs && e.dofs < 1.25 * dofs);
}

/* The refusal: a fake machine memory below the estimate; unknown memory (0) and the override pass. */
static void test_refusal(void) {
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh(1000, 5000, 0.5, 1, 1, FSI_MEM_BYTES_PER_DOF, &e);
  EXPECT(fsi_mem_check(&e, e.node_bytes * 1.01, "x", "y") == 0);
  EXPECT(fsi_mem_check(&e, e.node_bytes * 0.99, "case X", "lower K") == UTIL_ERR_INPUT && has("case X") &&
         has("allowed: lower K, or mesh.memory_check = false"));
  EXPECT(fsi_mem_check(&e, 0, "x", "y") == 0);
  EXPECT(util_phys_memory() > 0);
  setenv("LAMINA_PHYS_MEMORY", "1000000", 1);
  EXPECT(util_phys_memory() == 1000000);
  config c;
  config_defaults(&c); /* the default tube needs ~0.7 GB: refused with 1 MB */
  EXPECT(fsi_mem_check_tube(&c) == UTIL_ERR_INPUT && has("refinement = 1") && has("lower mesh.refinement") &&
         has("0.000931 GiB of physical memory"));
  c.mesh.memory_check = false;
  EXPECT(fsi_mem_check_tube(&c) == 0);
  c.mesh.memory_check = true;
  EXPECT(fsi_mem_check_msh(&c, 5, 5) == UTIL_ERR_INPUT && has("per-rank base")); /* 48 MB base > 1 MB */
  setenv("LAMINA_PHYS_MEMORY", "60000000", 1);
  EXPECT(fsi_mem_check_msh(&c, 5, 5) == 0); /* 70 DoFs x 8 KB + the base fit in 60 MB */
  setenv("LAMINA_PHYS_MEMORY", "1000000", 1);
  EXPECT(fsi_mem_check_msh(&c, 100000, 500000) == UTIL_ERR_INPUT && has("100000 nodes, 500000 elements") &&
         has("a coarser mesh in [mesh] file"));
  unsetenv("LAMINA_PHYS_MEMORY");
  util_error_clear();
}

/* Bytes per DoF by solver: cholesky_schur on more than one rank costs FSI_MEM_SCHUR_FACTOR more (its
 * measured 8.28 against 6.92 GB at refinement 5 on 2 ranks); on 1 rank, and with the gathered factors or ML,
 * the base figure. */
static void test_solver_factor(void) {
  config c;
  config_defaults(&c);
  EXPECT(!strcmp(c.facsi.structure.solver, "auto") && !strcmp(c.facsi.geometry.solver, "auto"));
  EXPECT(fsi_mem_bytes_per_dof(&c, 1) == FSI_MEM_BYTES_PER_DOF);
  EXPECT(fsi_mem_bytes_per_dof(&c, 2) == FSI_MEM_BYTES_PER_DOF * FSI_MEM_SCHUR_FACTOR);
  EXPECT(FSI_MEM_SCHUR_FACTOR * 6.92 >= 8.28); /* covers the measurement */
  EXPECT(fsi_mem_bytes_per_dof(&c, 4) == FSI_MEM_BYTES_PER_DOF); /* auto on 4 ranks: hypre */
  snprintf(c.facsi.structure.solver, sizeof c.facsi.structure.solver, "cholesky");
  EXPECT(fsi_mem_bytes_per_dof(&c, 2) == FSI_MEM_BYTES_PER_DOF * FSI_MEM_SCHUR_FACTOR); /* G still schur (auto) */
  snprintf(c.facsi.geometry.solver, sizeof c.facsi.geometry.solver, "cholesky_schur");
  EXPECT(fsi_mem_bytes_per_dof(&c, 4) == FSI_MEM_BYTES_PER_DOF * FSI_MEM_SCHUR_FACTOR); /* named: any rank count */
  snprintf(c.facsi.geometry.solver, sizeof c.facsi.geometry.solver, "ml");
  EXPECT(fsi_mem_bytes_per_dof(&c, 4) == FSI_MEM_BYTES_PER_DOF);
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  test_tube_counts();
  test_monotone();
  test_default_dofs();
  test_refusal();
  test_solver_factor();
  printf("%s: %d failure(s)\n", fails ? "FAILED" : "passed", fails);
  util_finalize();
  return fails ? 1 : 0;
}
