/* kernel_bench: time of one fluid element kernel (fsi/fluid.c fluid_element), residual only, with the
 * Jacobian blocks F, B, Bt, and with the shape derivatives SDu, SDp too (docs/formulation-fluid.md
 * "Jacobian blocks", "Shape derivatives"), on one deformed P2 tet with a random state. Prints the minimum over
 * `repeats` rounds of `calls` calls (the minimum is the figure least disturbed by other load; bench/perf.md).
 *
 *   kernel_bench [calls [repeats]] [--dump FILE | --compare FILE]
 *
 * --dump writes the residual and Jacobian blocks of the element (binary doubles) and --compare reads such a
 * file and prints the largest difference relative to the largest entry of each block: an A/B check of a
 * rewritten kernel against the one before it. Not a test; built with the tests (tests/fluid.cmake). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include "fluid.h"
#include "util/util.h"

static unsigned long long rng = 0x9E3779B97F4A7C15ull;
static double rnd(void) { /* uniform in [-1, 1) */
  rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
  return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}

typedef struct {
  double u[10][3], p[4], df[10][3], uh[10][3], dh[10][3];
} state;

static double time_calls(const fluid_params *prm, const fe_tet_p2_table *t, const state *s, int calls, int mode,
                         fluid_elem_jac *jac, double *sink) {
  double Ru[30], Rp[4], t0 = util_wtime();
  for (int c = 0; c < calls; c++) {
    if (fluid_element(prm, t, s->u, s->p, s->df, s->uh, s->dh, Ru, Rp, mode ? jac : NULL, mode == 2)) return -1;
    *sink += Ru[c % 30] + (mode ? jac->F[c % 30][(c + 7) % 30] : 0.0);
  }
  return (util_wtime() - t0) / calls;
}

static double block_diff(const double *a, const double *b, int n) {
  double m = 0, d = 0;
  for (int i = 0; i < n; i++) m = fmax(m, fabs(a[i])), d = fmax(d, fabs(a[i] - b[i]));
  return m > 0 ? d / m : d;
}

static int dump_or_compare(const char *mode, const char *path, const double *Ru, const double *Rp, const fluid_elem_jac *j) {
  size_t n = 30 + 4 + sizeof *j / sizeof(double);
  double *buf = malloc(n * sizeof *buf);
  if (!buf) return 1;
  if (!strcmp(mode, "--dump")) {
    memcpy(buf, Ru, 30 * sizeof *buf), memcpy(buf + 30, Rp, 4 * sizeof *buf), memcpy(buf + 34, j, sizeof *j);
    FILE *f = fopen(path, "wb");
    int bad = !f || fwrite(buf, sizeof *buf, n, f) != n;
    if (f) bad |= fclose(f) != 0;
    free(buf);
    if (bad) fprintf(stderr, "kernel_bench: cannot write %s\n", path);
    return bad;
  }
  FILE *f = fopen(path, "rb");
  int bad = !f || fread(buf, sizeof *buf, n, f) != n;
  if (f) fclose(f);
  if (bad) {
    fprintf(stderr, "kernel_bench: cannot read %s (written by --dump of the same build layout)\n", path);
    free(buf);
    return 1;
  }
  const fluid_elem_jac *o = (const fluid_elem_jac *)(buf + 34);
  printf("relative max difference: Ru %.2e Rp %.2e F %.2e Bt %.2e B %.2e SDu %.2e SDp %.2e\n", block_diff(buf, Ru, 30),
         block_diff(buf + 30, Rp, 4), block_diff(&o->F[0][0], &j->F[0][0], 900), block_diff(&o->Bt[0][0], &j->Bt[0][0], 120),
         block_diff(&o->B[0][0], &j->B[0][0], 120), block_diff(&o->SDu[0][0], &j->SDu[0][0], 900),
         block_diff(&o->SDp[0][0], &j->SDp[0][0], 120));
  free(buf);
  return 0;
}

int main(int argc, char **argv) {
  int calls = argc > 1 && argv[1][0] != '-' ? atoi(argv[1]) : 2000;
  int repeats = argc > 2 && argv[2][0] != '-' ? atoi(argv[2]) : 20;
  const char *io_mode = NULL, *io_path = NULL;
  for (int i = 1; i + 1 < argc; i++)
    if (!strcmp(argv[i], "--dump") || !strcmp(argv[i], "--compare")) io_mode = argv[i], io_path = argv[i + 1];
  if (calls < 1 || repeats < 1) {
    fprintf(stderr, "usage: kernel_bench [calls >= 1 [repeats >= 1]] [--dump FILE | --compare FILE]\n");
    return 2;
  }
  fe_quad q;
  fe_tet_p2_table t;
  double xv[4][3] = {{0.31, 0.02, -0.05}, {1.12, 0.07, 0.03}, {0.27, 0.83, 0.11}, {0.35, -0.04, 0.92}};
  if (fluid_quadrature(&q) || fe_tet_p2_eval(xv, &q, &t)) return 1;
  state s;
  for (int a = 0; a < 10; a++)
    for (int i = 0; i < 3; i++) s.u[a][i] = rnd(), s.uh[a][i] = rnd(), s.df[a][i] = 0.05 * rnd(), s.dh[a][i] = 0.3 * rnd();
  for (int a = 0; a < 4; a++) s.p[a] = rnd();
  const fluid_params prm = {1.06, 0.035, 1.5, 5e-4};
  static fluid_elem_jac jac;
  double sink = 0, best[3] = {1e30, 1e30, 1e30};
  for (int r = 0; r < repeats; r++)
    for (int m = 0; m < 3; m++) {
      double dt = time_calls(&prm, &t, &s, calls, m, &jac, &sink);
      if (dt < 0) return 1;
      best[m] = fmin(best[m], dt);
    }
  printf("fluid_element, %d calls x %d repeats, minimum per call: residual %.2f us, + F/B/Bt %.2f us, + SDu/SDp %.2f us"
         " (checksum %.6e)\n", calls, repeats, 1e6 * best[0], 1e6 * best[1], 1e6 * best[2], sink);
  if (!io_mode) return 0;
  double Ru[30], Rp[4];
  if (fluid_element(&prm, &t, s.u, s.p, s.df, s.uh, s.dh, Ru, Rp, &jac, 1)) return 1;
  return dump_or_compare(io_mode, io_path, Ru, Rp, &jac);
}
