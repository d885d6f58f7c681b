/* strut area on the graded stented mesh (tests/stent.cmake; docs/mesh.md "Resolved stent").
 *   test_stent_mesh sweep KEY=VALUE...   strut area seen at the membrane quadrature points of the mesh of
 *                                        data/stented.ini with the given -s overrides, against the exact union
 *                                        area of the pattern (fsi_stent_union_area); prints both and the error */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "stent.h"
#include "util/util.h"
#include "lamina_test.h"

/* Strut area over the Γ triangles of m: a[0] = Σ w |J| over the membrane quadrature points on the stent
 * (the membrane rule and P2 table of the assembly, fsi_stent_contains at the reference points: what
 * fsi_stent_setup sees); a[1] = Σ_e |f_e − g_e| A_e, the local (triangle-scale) error, f_e the strut fraction
 * of triangle e seen by its quadrature points, g_e its fraction on SUB² congruent sub-triangles (centroids). */
#define SUB 16
static void mesh_strut_area(const mesh *m, const fsi_stent *st, double a[2]) {
  fe_quad q;
  fe_tri_p2_table t;
  CHECK(membrane_quadrature(&q));
  a[0] = a[1] = 0;
  for (int64_t e = 0; e < m->niface; e++) {
    double xv[3][3], on = 0, all = 0;
    for (int v = 0; v < 3; v++)
      for (int k = 0; k < 3; k++) xv[v][k] = m->xyz[3 * m->iface[3 * e + v] + k];
    CHECK(fe_tri_p2_eval(xv, &q, &t));
    for (int k = 0; k < t.npts; k++) {
      all += t.wda[k];
      if (fsi_stent_contains(st, t.x[k])) on += t.wda[k];
    }
    int hit = 0;
    for (int i = 0; i < SUB; i++) /* sub-triangles of the barycentric grid: up (i, j) and down ones */
      for (int j = 0; i + j < SUB; j++)
        for (int d = 0; d < (i + j + 1 < SUB ? 2 : 1); d++) {
          const double l1 = (i + (d ? 2.0 : 1.0) / 3) / SUB, l2 = (j + (d ? 2.0 : 1.0) / 3) / SUB;
          double x[3];
          for (int k = 0; k < 3; k++) x[k] = (1 - l1 - l2) * xv[0][k] + l1 * xv[1][k] + l2 * xv[2][k];
          hit += fsi_stent_contains(st, x);
        }
    a[0] += on;
    a[1] += fabs(on / all - (double)hit / (SUB * SUB)) * all;
  }
}

static void sweep(int n, char **sets) {
  char path[4096];
  snprintf(path, sizeof path, "%s/data/stented.ini", lamina_test_src_dir("../.."));
  const char *all[64] = {"mesh.memory_check=false", "output.log_level=warn"};
  int na = 2;
  for (int k = 0; k < n && na < 64; k++) all[na++] = sets[k];
  config c;
  CHECK(config_init(path, na, all, &c));
  mesh m;
  fsi_stent st;
  CHECK(fsi_case_build_mesh(&c, &m));
  CHECK(fsi_stent_init(&c.stent, c.mesh.radius, &st));
  double exact;
  CHECK(fsi_stent_union_area(&st, 200000, &exact));
  double a[2];
  mesh_strut_area(&m, &st, a);
  printf("nv %lld ntet %lld niface %lld: strut area %.6f exact %.6f error %+.3f %%, local error %.2f %%\n",
         (long long)m.nv, (long long)m.ntet, (long long)m.niface, a[0], exact, 100 * (a[0] - exact) / exact,
         100 * a[1] / exact);
  fsi_stent_free(&st);
  mesh_free(&m);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "";
  if (!strcmp(mode, "sweep")) sweep(argc - 2, argv + 2);
  else {
    fprintf(stderr, "usage: test_stent_mesh sweep KEY=VALUE...|converge\n");
    fails++;
  }
  printf("%s: %s\n", mode, fails ? "FAILED" : "passed");
  util_finalize();
  return fails ? 1 : 0;
}
