/* strut area on the graded stented mesh (tests/stent.cmake; docs/mesh.md "Resolved stent").
 *   test_stent_mesh sweep KEY=VALUE...   strut area seen at the membrane quadrature points of the mesh of
 *                                        data/stented.ini with the given -s overrides, against the exact union
 *                                        area of the pattern (fsi_stent_union_area); prints both, the error
 *                                        and the triangle-scale (L1) error
 *   test_stent_mesh converge             grading levels l = 0..3 of a short stented tube with the data/stented.ini
 *                                        struts (0.01 cm): n_circ 16 2^l on Γ, lumen_coarsening l, stent_h_axial
 *                                        0.16 / 2^l; the mesh stays exact (Γ on r = R, fluid volume = the
 *                                        N-gon prism), the fine planes cover the stent at <= stent_h_axial; the RMS
 *                                        strut-area error over 8 shifted patterns and the L1 error (unshifted) fall at about
 *                                        first order in h and the finest RMS error is below 5 % */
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

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Strut area over the Γ triangles of m: a[0] = Σ w |J| over the membrane quadrature points on the stent
 * (the membrane rule and P2 table of the assembly, fsi_stent_contains at the reference points: what
 * fsi_stent_setup sees); a[1] = Σ_e |f_e − g_e| A_e, the local (triangle-scale) error, f_e the strut fraction
 * of triangle e seen by its quadrature points, g_e its fraction on SUB² congruent sub-triangles (centroids),
 * computed only if local. */
#define SUB 16
static void mesh_strut_area(const mesh *m, const fsi_stent *st, int local, double a[2]) {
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
    a[0] += on;
    if (!local) continue;
    int hit = 0;
    for (int i = 0; i < SUB; i++) /* sub-triangles of the barycentric grid: up (i, j) and down ones */
      for (int j = 0; i + j < SUB; j++)
        for (int d = 0; d < (i + j + 1 < SUB ? 2 : 1); d++) {
          const double l1 = (i + (d ? 2.0 : 1.0) / 3) / SUB, l2 = (j + (d ? 2.0 : 1.0) / 3) / SUB;
          double x[3];
          for (int k = 0; k < 3; k++) x[k] = (1 - l1 - l2) * xv[0][k] + l1 * xv[1][k] + l2 * xv[2][k];
          hit += fsi_stent_contains(st, x);
        }
    a[1] += fabs(on / all - (double)hit / (SUB * SUB)) * all;
  }
}


/* ---- convergence on the graded mesh -------------------------------------------------------------- */
#define CONV_LEVELS 4
#define CONV_SHIFTS 8
static void level_config(int l, config *c) {
  char circ[64], core[64], rad[64], hax[64];
  snprintf(circ, sizeof circ, "mesh.n_circ=%d", 16 << l);
  snprintf(core, sizeof core, "mesh.lumen_coarsening=%d", l);
  snprintf(rad, sizeof rad, "mesh.n_radial_lumen=%d", l > 1 ? l : 1);
  snprintf(hax, sizeof hax, "mesh.stent_h_axial=%.17g", 0.16 / (1 << l));
  const char *sets[] = {"mesh.memory_check=false", "output.log_level=warn", "output.directory=out_stent_mesh",
                        "mesh.length=1.4", "mesh.plaque_center=0.7", "mesh.plaque_length=1", "mesh.n_axial=7",
                        "stent.start=0.3", "stent.length=0.8", "stent.rings=2", "mesh.stent_grading=1.5",
                        circ, core, rad, hax};
  char path[4096];
  snprintf(path, sizeof path, "%s/data/stented.ini", lamina_test_src_dir("../.."));
  CHECK(config_init(path, (int)(sizeof sets / sizeof *sets), sets, c));
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Γ on r = R (max deviation), fluid volume against the inscribed N-gon prism (relative), and the largest
 * axial spacing of the Γ vertices inside [z0, z1]. */
static void mesh_facts(const mesh *m, double R, double L, int N, double z0, double z1, double f[3]) {
  double dr = 0, dzmax = 0;
  double *zv = malloc(sizeof *zv * (size_t)(3 * m->niface + 1));
  int64_t nz = 0;
  for (int64_t e = 0; e < 3 * m->niface; e++) {
    const double *x = m->xyz + 3 * m->iface[e];
    dr = fmax(dr, fabs(hypot(x[0], x[1]) - R));
    zv[nz++] = x[2];
  }
  qsort(zv, (size_t)nz, sizeof *zv, cmp_double);
  for (int64_t a = 1; a < nz; a++)
    if (zv[a] > z0 && zv[a - 1] < z1) dzmax = fmax(dzmax, zv[a] - zv[a - 1]);
  free(zv);
  const double exact = 0.5 * N * R * R * sin(2 * M_PI / N) * L;
  f[0] = dr, f[1] = fabs(mesh_region_volume(m, MESH_REGION_FLUID) - exact) / exact, f[2] = dzmax;
}

/* Least-squares slope of log e against log h. */
static double fitted_order(const double *h, const double *e, int n) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int l = 0; l < n; l++) {
    const double x = log(h[l]), y = log(e[l]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

static void test_converge(void) {
  double h[CONV_LEVELS], rms[CONV_LEVELS], loc[CONV_LEVELS];
  for (int l = 0; l < CONV_LEVELS; l++) {
    config c;
    level_config(l, &c);
    mesh m;
    CHECK(fsi_case_build_mesh(&c, &m));
    const int N = c.mesh.n_circ;
    double f[3];
    mesh_facts(&m, c.mesh.radius, c.mesh.length, N, c.stent.start, c.stent.start + c.stent.length, f);
    EXPECT(f[0] < 1e-14 && f[1] < 1e-12, "level %d: Γ off r = R by %.2e or fluid volume off the N-gon prism by %.2e", l,
           f[0], f[1]);
    EXPECT(f[2] <= c.mesh.stent_h_axial * (1 + 1e-9), "level %d: axial spacing %.4g over the stent > stent_h_axial %.4g",
           l, f[2], c.mesh.stent_h_axial);
    double e2 = 0, lsum = 0, exact0 = 0;
    for (int j = 0; j < CONV_SHIFTS; j++) { /* shifted copies of the pattern (same exact area) */
      config_stent cs = c.stent;
      cs.start += 0.05 * fmod(0.6180339887 * j, 1.0);
      fsi_stent st;
      CHECK(fsi_stent_init(&cs, c.mesh.radius, &st));
      double exact, a[2];
      CHECK(fsi_stent_union_area(&st, 100000, &exact));
      mesh_strut_area(&m, &st, j == 0, a); /* the L1 error of the unshifted pattern */
      e2 += (a[0] - exact) * (a[0] - exact) / (exact * exact);
      if (!j) exact0 = exact, lsum = a[1] / exact;
      fsi_stent_free(&st);
    }
    rms[l] = sqrt(e2 / CONV_SHIFTS), loc[l] = lsum;
    h[l] = 2 * M_PI * c.mesh.radius / N;
    printf("level %d: n_circ %3d, stent_h_axial %.3f, %7lld tets, %6lld Gamma triangles, max axial step over the stent "
           "%.4f; exact strut area %.5f cm^2; RMS error %.3f %%, L1 error %.2f %%\n", l, N, c.mesh.stent_h_axial,
           (long long)m.ntet, (long long)m.niface, f[2], exact0, 100 * rms[l], 100 * loc[l]);
    mesh_free(&m);
  }
  const double o_rms = fitted_order(h, rms, CONV_LEVELS), o_loc = fitted_order(h, loc, CONV_LEVELS);
  printf("fitted orders: RMS strut-area error %.2f (asserted >= 0.8), L1 error %.2f (asserted in [0.7, 1.5]); finest "
         "RMS error %.3f %% (asserted < 5 %%)\n", o_rms, o_loc, 100 * rms[CONV_LEVELS - 1]);
  EXPECT(o_rms >= 0.8, "RMS strut-area error order %.2f < 0.8", o_rms);
  EXPECT(o_loc >= 0.7 && o_loc <= 1.5, "L1 error order %.2f outside [0.7, 1.5]", o_loc);
  EXPECT(rms[CONV_LEVELS - 1] < 0.05, "finest RMS strut-area error %.3f %% >= 5 %%", 100 * rms[CONV_LEVELS - 1]);
  for (int l = 1; l < CONV_LEVELS; l++) EXPECT(loc[l] < loc[l - 1], "L1 error rises from level %d to %d", l - 1, l);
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
  mesh_strut_area(&m, &st, 1, a);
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
  else if (!strcmp(mode, "converge")) test_converge();
  else {
    fprintf(stderr, "usage: test_stent_mesh sweep KEY=VALUE...|converge\n");
    fails++;
  }
  printf("%s: %s\n", mode, fails ? "FAILED" : "passed");
  util_finalize();
  return fails ? 1 : 0;
}
