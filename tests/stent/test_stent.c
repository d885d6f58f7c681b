/* stent tests (tests/stent.cmake): the strut pattern of fsi/stent.h and the per-quadrature-point
 * membrane materials (docs/formulation-structure.md "Stent").
 *   test_stent pattern    unit checks of the pattern geometry (centre-line inside, 0.51 width outside,
 *                         2πR-periodic, links = 0 has no link, ring count, input errors)
 *   test_stent area       strut area fraction of Γ through the membrane quadrature points vs the exact
 *                         fraction of the pattern (exact chords in s, midpoint rule in z with its error
 *                         bound) on tube meshes n_circ = 16 .. 128: RMS error over 16 shifted/turned
 *                         copies of the pattern, fitted order >= 1 (measured 1.58)
 *   test_stent identical  stent disabled: the new point-wise kernels and the assembled S, residual and energy
 *                         are bit-identical to the per-triangle kernels of before (a verbatim copy below)
 *   test_stent uniform    a stent covering the whole tube = a uniform membrane of the strut material
 *                         (S and the membrane residual to 1e-12 relative); a partial stent lies in between */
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

/* ---- pattern ------------------------------------------------------------------------------------- */
static config_stent pattern_keys(void) {
  config_stent c = {.enabled = true, .start = 2.0, .length = 2.0, .rings = 5, .crowns = 6, .gap = 0.1,
                    .links = 3, .strut_width = 0.01, .young = 2.43e12, .density = 8.5, .poisson = 0.31};
  return c;
}

/* Number of separate stent intervals met along the axial line s = const, z in [z0, z1] (fine steps). */
static int count_bands(const fsi_stent *st, double s, double z0, double z1) {
  int n = 0, prev = 0;
  const int steps = 200000;
  for (int k = 0; k <= steps; k++) {
    const int in = fsi_stent_contains_zs(st, z0 + (z1 - z0) * k / steps, s);
    n += in && !prev;
    prev = in;
  }
  return n;
}

static void test_pattern(void) {
  const double R = 0.5;
  config_stent c = pattern_keys();
  fsi_stent st;
  CHECK(fsi_stent_init(&c, R, &st));
  const double w = c.strut_width, H = (c.length - (c.rings - 1) * c.gap) / c.rings;
  EXPECT(st.nstrut == 2 * c.rings * c.crowns && st.nseg == st.nstrut + (c.rings - 1) * c.links,
         "segments %d (struts %d), expected %d + %d", st.nseg, st.nstrut, 2 * c.rings * c.crowns,
         (c.rings - 1) * c.links);
  EXPECT(fabs(st.height - H) < 1e-15, "ring height %.17g, expected %.17g", st.height, H);
  /* every segment: its midpoint and points at 0.49 width normal to it inside, 0.51 width outside
   * (away from the ends, where another strut may come close) */
  int bad_in = 0, bad_out = 0;
  for (int k = 0; k < st.nseg; k++) {
    const fsi_stent_segment *g = &st.seg[k];
    const double dz = g->z[1] - g->z[0], ds = g->s[1] - g->s[0], L = hypot(dz, ds);
    const double nz = -ds / L, ns = dz / L, zm = 0.5 * (g->z[0] + g->z[1]), sm = 0.5 * (g->s[0] + g->s[1]);
    bad_in += !fsi_stent_contains_zs(&st, zm, sm) + !fsi_stent_contains_zs(&st, zm + 0.49 * w * nz, sm + 0.49 * w * ns);
    bad_out += fsi_stent_contains_zs(&st, zm + 0.51 * w * nz, sm + 0.51 * w * ns) +
               fsi_stent_contains_zs(&st, zm - 0.51 * w * nz, sm - 0.51 * w * ns);
    EXPECT(fabs(fsi_stent_distance(&st, zm + 0.3 * w * nz, sm + 0.3 * w * ns) - 0.3 * w) < 1e-14,
           "segment %d: distance %.17g, expected %.17g", k, fsi_stent_distance(&st, zm + 0.3 * w * nz, sm + 0.3 * w * ns),
           0.3 * w);
  }
  EXPECT(bad_in == 0, "%d centre-line / 0.49 width points outside", bad_in);
  EXPECT(bad_out == 0, "%d points at 0.51 width inside", bad_out);
  /* 2πR-periodic in s: the indicator and the distance agree at s and s ± 2πR, k 2πR */
  int bad_per = 0, bad_cull = 0;
  double worst = 0;
  srand(5);
  for (int k = 0; k < 20000; k++) {
    const double z = c.start - 0.1 + (c.length + 0.2) * rand() / RAND_MAX, s = st.period * (rand() / (double)RAND_MAX - 0.5);
    bad_cull += fsi_stent_contains_zs(&st, z, s) != (fsi_stent_distance(&st, z, s) <= 0.5 * w);
    for (int m = -2; m <= 2; m++) {
      bad_per += fsi_stent_contains_zs(&st, z, s) != fsi_stent_contains_zs(&st, z, s + m * st.period);
      worst = fmax(worst, fabs(fsi_stent_distance(&st, z, s) - fsi_stent_distance(&st, z, s + m * st.period)));
    }
  }
  EXPECT(bad_cull == 0, "%d points where the culled test differs from distance <= width/2", bad_cull);
  EXPECT(bad_per == 0 && worst < 1e-12, "periodicity: %d indicator mismatches, distance difference %.3e", bad_per, worst);
  /* the 3D entry: θ = atan2(y, x) of the reference point; a point at angle θ with s = Rθ on a centre-line */
  const fsi_stent_segment *g0 = &st.seg[1];
  const double zm = 0.5 * (g0->z[0] + g0->z[1]), th = 0.5 * (g0->s[0] + g0->s[1]) / R;
  EXPECT(fsi_stent_contains(&st, (const double[3]){R * cos(th), R * sin(th), zm}), "3D point on a strut outside");
  EXPECT(fsi_stent_contains(&st, (const double[3]){0.9 * R * cos(th + 2 * M_PI), 0.9 * R * sin(th + 2 * M_PI), zm}),
         "3D point on a strut (other image, smaller radius) outside");
  /* links: the midpoint of a link lies mid-gap on the stent; with links = 0 it does not */
  const fsi_stent_segment *lk = &st.seg[st.nstrut];
  const double lz = 0.5 * (lk->z[0] + lk->z[1]), ls = lk->s[0];
  EXPECT(fabs(lk->z[1] - lk->z[0] - c.gap) < 1e-15 && lk->s[0] == lk->s[1], "link not axial of length gap");
  EXPECT(fsi_stent_contains_zs(&st, lz, ls), "link midpoint outside");
  /* along the axial line through the first gap's link, over rings 0 and 1: the link joins the facing
   * crowns into one band (two bands without links) */
  const double z01 = c.start + 2 * H + c.gap;
  const int joined = count_bands(&st, ls, c.start - 0.5, z01);
  EXPECT(joined == 1, "the link does not join rings 0 and 1: %d bands", joined);
  fsi_stent_free(&st);
  c.links = 0;
  CHECK(fsi_stent_init(&c, R, &st));
  EXPECT(st.nseg == st.nstrut, "links = 0 but %d link segments", st.nseg - st.nstrut);
  EXPECT(!fsi_stent_contains_zs(&st, lz, ls), "links = 0: the link midpoint is on the stent");
  const int apart = count_bands(&st, ls, c.start - 0.5, z01);
  EXPECT(apart == 2, "links = 0: rings 0 and 1 give %d bands at the crown line, expected 2", apart);
  /* ring count: the crown line and a line a quarter period away cross every ring once */
  const int bands = count_bands(&st, ls, c.start - 0.5, c.start + c.length + 0.5);
  const int bands_q = count_bands(&st, ls + 0.25 * st.period / c.crowns, c.start - 0.5, c.start + c.length + 0.5);
  EXPECT(bands == c.rings && bands_q == c.rings, "rings: %d / %d bands, expected %d", bands, bands_q, c.rings);
  printf("pattern: %d struts, %d bands at a crown line, %d at a quarter period (rings = %d)\n", st.nstrut, bands,
         bands_q, c.rings);
  /* nothing outside the stent's axial extent */
  EXPECT(!fsi_stent_contains_zs(&st, c.start - 0.51 * w, ls) && !fsi_stent_contains_zs(&st, c.start + c.length + 0.51 * w, ls),
         "pattern outside [start, start + length]");
  fsi_stent_free(&st);
  /* disabled: empty */
  c.enabled = false;
  CHECK(fsi_stent_init(&c, R, &st));
  EXPECT(st.nseg == 0 && !fsi_stent_contains_zs(&st, lz, ls), "disabled stent not empty");
  /* bad input: UTIL_ERR_INPUT naming the key */
  const struct {
    config_stent c;
    const char *key;
  } bad[] = {{{.enabled = true, .start = 0, .length = 1, .rings = 3, .crowns = 4, .gap = 0.5, .links = 1, .strut_width = 0.01}, "gap"},
             {{.enabled = true, .start = 0, .length = 1, .rings = 3, .crowns = 4, .gap = 0.1, .links = 5, .strut_width = 0.01}, "links"},
             {{.enabled = true, .start = 0, .length = 1, .rings = 0, .crowns = 4, .gap = 0.1, .links = 1, .strut_width = 0.01}, "rings"},
             {{.enabled = true, .start = 0, .length = 1, .rings = 3, .crowns = 4, .gap = 0.1, .links = 1, .strut_width = 0}, "strut_width"}};
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    fsi_stent sb;
    const int rc = fsi_stent_init(&bad[k].c, R, &sb);
    EXPECT(rc == UTIL_ERR_INPUT && strstr(util_error_message(), bad[k].key), "bad %s: status %d, message '%s'",
           bad[k].key, rc, util_error_message());
    if (!rc) fsi_stent_free(&sb);
  }
}

/* ---- exact strut area: fsi_stent_union_area (exact chords in s, midpoint rule in z), checked here against a
 * sampling of fsi_stent_contains_zs (the distance-based test, another code path) ---------------------------- */
static double exact_area(const fsi_stent *st, int nz) {
  double a = 0;
  CHECK(fsi_stent_union_area(st, nz, &a));
  return a;
}

/* The strut area by the midpoint rule on an n x n grid of the unrolled (z, s) rectangle of one period. */
static double sampled_area(const fsi_stent *st, int n) {
  const double dz = (st->zmax - st->zmin) / n, ds = st->period / n;
  int64_t in = 0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) in += fsi_stent_contains_zs(st, st->zmin + (i + 0.5) * dz, (j + 0.5) * ds);
  return (double)in * dz * ds;
}

/* ---- area fraction through the membrane quadrature points ------------------------------------------ */
static void tube_config(config *c, int n_circ, int n_axial, const char *const *extra, int nextra) {
  char s_circ[64], s_axial[64];
  snprintf(s_circ, sizeof s_circ, "mesh.n_circ=%d", n_circ);
  snprintf(s_axial, sizeof s_axial, "mesh.n_axial=%d", n_axial);
  const char *sets[24] = {"mesh.length=1", "mesh.radius=0.5", s_circ, s_axial, "mesh.n_radial_lumen=1",
                          "mesh.n_radial_layer=1", "mesh.wall_thickness=0.1", "output.directory=out_stent",
                          "output.log_level=warn", "membrane.thickness=0.012",
                          /* only the mesh is built (no FSI problem): the memory estimate of a full run
                           * (docs/running.md "Memory check") does not apply to the 128 x 64 tube */
                          "mesh.memory_check=false"};
  int n = 11;
  for (int k = 0; k < nextra; k++) sets[n++] = extra[k];
  CHECK(config_init(NULL, n, sets, c));
}

/* Σ w |J| on struts / Σ w |J| over the Γ triangles of the tube mesh of c, for each of the n patterns
 * st[k] (the membrane rule and the P2 table of the assembly, fsi_stent_contains at the reference
 * quadrature points). */
#define AREA_SHIFTS 16
#define AREA_TURN 0.37 /* rad */
static void mesh_fraction(const config *c, const fsi_stent *st, int n, double *frac, int64_t *ntri) {
  mesh m;
  fe_quad q;
  fe_tri_p2_table t;
  CHECK(fsi_case_build_mesh(c, &m));
  CHECK(membrane_quadrature(&q));
  double on[AREA_SHIFTS] = {0}, all = 0;
  for (int64_t e = 0; e < m.niface; e++) {
    double xv[3][3];
    for (int a = 0; a < 3; a++)
      for (int k = 0; k < 3; k++) xv[a][k] = m.xyz[3 * m.iface[3 * e + a] + k];
    CHECK(fe_tri_p2_eval(xv, &q, &t));
    for (int k = 0; k < t.npts; k++) {
      all += t.wda[k];
      for (int j = 0; j < n; j++) { /* pattern j is also turned by the angle AREA_TURN j about the axis */
        const double cj = cos(AREA_TURN * j), sj = sin(AREA_TURN * j), *x = t.x[k];
        if (fsi_stent_contains(&st[j], (const double[3]){cj * x[0] - sj * x[1], sj * x[0] + cj * x[1], x[2]}))
          on[j] += t.wda[k];
      }
    }
  }
  for (int j = 0; j < n; j++) frac[j] = on[j] / all;
  *ntri = m.niface;
  mesh_free(&m);
}

static void test_area(void) {
  /* a coarse pattern on a 1 cm tube: 3 rings of 4 crowns, 2 links, struts 0.06 cm wide */
  const char *keys[] = {"stent.enabled=true", "stent.start=0.2", "stent.length=0.6", "stent.rings=3",
                        "stent.crowns=4", "stent.gap=0.06", "stent.links=2", "stent.strut_width=0.06"};
  const int nk = 8;
  config c;
  tube_config(&c, 16, 4, keys, nk);
  fsi_stent st;
  CHECK(fsi_stent_init(&c.stent, c.mesh.radius, &st));
  /* exact area: exact chords in s, midpoint rule in z; the error bound is the change from nz to 2 nz */
  const double a1 = exact_area(&st, 100000), a2 = exact_area(&st, 200000);
  const double gamma_area = st.period * c.mesh.length, exact = a2 / gamma_area, exact_err = fabs(a2 - a1) / gamma_area;
  /* capsule sum minus nothing: an upper bound that the union must not exceed */
  double sum = 0;
  for (int k = 0; k < st.nseg; k++) {
    const fsi_stent_segment *g = &st.seg[k];
    sum += st.width * hypot(g->z[1] - g->z[0], g->s[1] - g->s[0]) + M_PI * 0.25 * st.width * st.width;
  }
  printf("exact strut fraction %.10f (bound on its error %.2e; union area %.8f <= capsule sum %.8f)\n", exact,
         exact_err, a2, sum);
  EXPECT(a2 < sum && a2 > 0.7 * sum && exact_err < 1e-7, "exact area implausible");
  /* the sampled area converges to it at first order in the grid step (strut edges cut the cells) */
  const double s1 = sampled_area(&st, 1000), s2 = sampled_area(&st, 2000);
  printf("sampled strut area %.8f (1000^2 points), %.8f (2000^2), exact %.8f\n", s1, s2, a2);
  EXPECT(fabs(s2 - a2) < 2e-3 * a2 && fabs(s2 - a2) <= fabs(s1 - a2) + 1e-6 * a2,
         "sampled area %.8f / %.8f vs exact %.8f", s1, s2, a2);
  /* the sampling error of one pattern on one mesh has a sign that depends on how the strut edges cut the
   * triangles; the RMS error over AREA_SHIFTS axial shifts and turns of the pattern (same exact area) is
   * the measured quantity */
  fsi_stent sh[AREA_SHIFTS];
  for (int j = 0; j < AREA_SHIFTS; j++) {
    config_stent cs = c.stent;
    cs.start += 0.1 * fmod(0.6180339887 * j, 1.0); /* quasi-random shifts in [0, 0.1) */
    CHECK(fsi_stent_init(&cs, c.mesh.radius, &sh[j]));
  }
  const int lev[][2] = {{16, 8}, {32, 16}, {64, 32}, {128, 64}};
  const int nl = 4;
  double err[4], h[4];
  for (int l = 0; l < nl; l++) {
    config cl;
    tube_config(&cl, lev[l][0], lev[l][1], keys, nk);
    int64_t ntri;
    double f[AREA_SHIFTS], e2 = 0, emax = 0;
    mesh_fraction(&cl, sh, AREA_SHIFTS, f, &ntri);
    for (int j = 0; j < AREA_SHIFTS; j++) e2 += (f[j] - exact) * (f[j] - exact), emax = fmax(emax, fabs(f[j] - exact));
    err[l] = sqrt(e2 / AREA_SHIFTS);
    h[l] = 1.0 / lev[l][0];
    printf("n_circ %4d n_axial %3d: %7lld Gamma triangles, fraction %.8f (shift 0), RMS error %.3e, max %.3e%s",
           lev[l][0], lev[l][1], (long long)ntri, f[0], err[l], emax, l ? "" : "\n");
    if (l) printf(", observed order %.2f\n", log(err[l - 1] / err[l]) / log(2.0));
  }
  /* least-squares slope of log err against log h over the levels */
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int l = 0; l < nl; l++) {
    const double x = log(h[l]), y = log(err[l]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double rate = (nl * sxy - sx * sy) / (nl * sxx - sx * sx);
  printf("area fraction: fitted order %.2f (asserted >= 1.0), finest RMS error %.3e (asserted < 5e-4)\n", rate, err[nl - 1]);
  EXPECT(rate >= 1.0, "observed order %.2f < 1.0", rate);
  EXPECT(err[nl - 1] < 5e-4 && err[nl - 1] > 10 * exact_err, "finest error %.3e", err[nl - 1]);
  fsi_stent_free(&st);
  for (int j = 0; j < AREA_SHIFTS; j++) fsi_stent_free(&sh[j]);
}

/* ---- disabled stent: bit-identical to the per-triangle kernels of before ---------------------------- */
/* Verbatim copy of fsi/membrane.c's per-triangle stiffness, mass and residual before the per-point
 * materials (commit f614c29), the reference for the bit-for-bit comparison. */
static void ref_projector(const membrane_material *m, const double n[3], double P[3][3]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      P[i][j] = (i == j ? 1.0 : 0.0) - (m->model == MEMBRANE_INPLANE ? n[i] * n[j] : 0.0);
}
static void ref_stiffness(const fe_tri_p2_table *t, const membrane_material *m, double K[18][18]) {
  double P[3][3];
  memset(K, 0, sizeof(double) * 18 * 18);
  if (m->h == 0.0) return;
  ref_projector(m, t->geom.n, P);
  const double mu = m->h * m->mu, lam = m->h * m->lambda;
  for (int q = 0; q < t->npts; q++) {
    const double w = t->wda[q];
    const double(*g)[3] = t->dphi2[q];
    for (int a = 0; a < 6; a++)
      for (int b = a; b < 6; b++) {
        const double gg = mu * w * (g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2]);
        for (int i = 0; i < 3; i++)
          for (int j = 0; j < 3; j++)
            K[3 * a + i][3 * b + j] += gg * P[i][j] + w * (mu * g[a][j] * g[b][i] + lam * g[a][i] * g[b][j]);
      }
  }
  for (int a = 0; a < 6; a++)
    for (int b = a + 1; b < 6; b++)
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) K[3 * b + j][3 * a + i] = K[3 * a + i][3 * b + j];
}
static void ref_mass(const fe_tri_p2_table *t, const membrane_material *m, double M[18][18]) {
  double s[6][6] = {{0}};
  const double c = m->rho * m->h;
  memset(M, 0, sizeof(double) * 18 * 18);
  if (c == 0.0) return;
  for (int q = 0; q < t->npts; q++)
    for (int a = 0; a < 6; a++)
      for (int b = 0; b < 6; b++) s[a][b] += c * t->wda[q] * t->phi2[q][a] * t->phi2[q][b];
  for (int a = 0; a < 6; a++)
    for (int b = 0; b < 6; b++)
      for (int i = 0; i < 3; i++) M[3 * a + i][3 * b + i] = s[a][b];
}
static void ref_jacobian(const fe_tri_p2_table *t, const membrane_material *m, double c_a, double A[18][18]) {
  double M[18][18];
  ref_stiffness(t, m, A);
  ref_mass(t, m, M);
  for (int r = 0; r < 18; r++)
    for (int c = 0; c < 18; c++) A[r][c] += c_a * M[r][c];
}
static void ref_residual(const fe_tri_p2_table *t, const membrane_material *m, double c_a, const double eta[18],
                         const double a_hist[18], double R[18]) {
  double P[3][3];
  memset(R, 0, sizeof(double) * 18);
  if (m->h == 0.0) return;
  ref_projector(m, t->geom.n, P);
  for (int q = 0; q < t->npts; q++) {
    const double w = t->wda[q];
    const double(*g)[3] = t->dphi2[q];
    const double *phi = t->phi2[q];
    double G[3][3], H[3][3] = {{0}}, Pi[3][3], acc[3] = {0, 0, 0};
    for (int a = 0; a < 6; a++)
      for (int i = 0; i < 3; i++)
        for (int l = 0; l < 3; l++) H[i][l] += eta[3 * a + i] * g[a][l];
    for (int i = 0; i < 3; i++)
      for (int l = 0; l < 3; l++) G[i][l] = P[i][0] * H[0][l] + P[i][1] * H[1][l] + P[i][2] * H[2][l];
    const double tr = G[0][0] + G[1][1] + G[2][2];
    for (int i = 0; i < 3; i++)
      for (int l = 0; l < 3; l++) Pi[i][l] = m->mu * (G[i][l] + G[l][i]) + m->lambda * tr * P[i][l];
    for (int a = 0; a < 6; a++)
      for (int i = 0; i < 3; i++)
        acc[i] += phi[a] * (c_a * eta[3 * a + i] + (a_hist ? a_hist[3 * a + i] : 0.0));
    for (int a = 0; a < 6; a++)
      for (int i = 0; i < 3; i++) {
        const double pg = Pi[i][0] * g[a][0] + Pi[i][1] * g[a][1] + Pi[i][2] * g[a][2];
        R[3 * a + i] += w * m->h * (m->rho * acc[i] * phi[a] + pg);
      }
  }
}

/* Element level: every Γ triangle of a tube, both models, h > 0 and h = 0. */
static void test_identical_elements(void) {
  config c;
  tube_config(&c, 16, 8, NULL, 0);
  mesh m;
  fe_quad q;
  fe_tri_p2_table t;
  CHECK(fsi_case_build_mesh(&c, &m));
  CHECK(membrane_quadrature(&q));
  membrane_material mat[3];
  CHECK(membrane_material_init(4e6, 0.4, 1.055, 0.012, MEMBRANE_PAPER, &mat[0]));
  CHECK(membrane_material_init(4e6, 0.4, 1.055, 0.012, MEMBRANE_INPLANE, &mat[1]));
  CHECK(membrane_material_init(4e6, 0.4, 1.055, 0.0, MEMBRANE_PAPER, &mat[2]));
  int64_t diff = 0, n = 0;
  srand(11);
  for (int64_t e = 0; e < m.niface; e++) {
    double xv[3][3], eta[18], ah[18];
    for (int a = 0; a < 3; a++)
      for (int k = 0; k < 3; k++) xv[a][k] = m.xyz[3 * m.iface[3 * e + a] + k];
    CHECK(fe_tri_p2_eval(xv, &q, &t));
    for (int k = 0; k < 18; k++) eta[k] = 1e-3 * (2.0 * rand() / RAND_MAX - 1), ah[k] = 2.0 * rand() / RAND_MAX - 1;
    for (int im = 0; im < 3; im++) {
      const membrane_material *mq[FE_QUAD_MAX];
      for (int k = 0; k < t.npts; k++) mq[k] = &mat[im];
      double A0[18][18], A1[18][18], R0[18], R1[18];
      ref_jacobian(&t, &mat[im], 1.7e6, A0);
      membrane_jacobian_pts(&t, mq, 1.7e6, A1);
      diff += memcmp(A0, A1, sizeof A0) != 0;
      ref_stiffness(&t, &mat[im], A0);
      membrane_stiffness_pts(&t, mq, A1);
      diff += memcmp(A0, A1, sizeof A0) != 0;
      ref_mass(&t, &mat[im], A0);
      membrane_mass_pts(&t, mq, A1);
      diff += memcmp(A0, A1, sizeof A0) != 0;
      ref_residual(&t, &mat[im], 1.7e6, eta, ah, R0);
      membrane_residual_pts(&t, mq, 1.7e6, eta, ah, R1);
      diff += memcmp(R0, R1, sizeof R0) != 0;
      membrane_residual(&t, &mat[im], 1.7e6, eta, NULL, R1);
      ref_residual(&t, &mat[im], 1.7e6, eta, NULL, R0);
      diff += memcmp(R0, R1, sizeof R0) != 0;
      n += 5;
    }
  }
  printf("identical: %lld of %lld element matrices/residuals differ from the per-triangle kernels (%lld triangles)\n",
         (long long)diff, (long long)n, (long long)m.niface);
  EXPECT(diff == 0 && n > 0, "%lld element results differ bitwise", (long long)diff);
  mesh_free(&m);
}

/* CSR copy of a block (owned rows, global columns) for comparisons. */
typedef struct {
  int nrows;
  int64_t *rows, *cols;
  int *ptr;
  double *vals;
} csr;

static csr block_csr(fsi_problem *P, int b) {
  csr a;
  CHECK(la_mat_extract_csr(P->blk[b].mat, &a.nrows, &a.rows, &a.ptr, &a.cols, &a.vals));
  return a;
}
static void csr_free(csr *a) { free(a->rows), free(a->cols), free(a->ptr), free(a->vals); }

/* Max |a - b| / max |b| over the entries (same pattern required, else +inf); bitwise: *ndiff entries differ. */
static double csr_diff(const csr *a, const csr *b, int64_t *ndiff) {
  *ndiff = 0;
  if (a->nrows != b->nrows || a->ptr[a->nrows] != b->ptr[b->nrows]) return HUGE_VAL;
  double d = 0, s = 0;
  for (int k = 0; k < a->ptr[a->nrows]; k++) {
    if (a->cols[k] != b->cols[k]) return HUGE_VAL;
    *ndiff += memcmp(&a->vals[k], &b->vals[k], sizeof(double)) != 0;
    d = fmax(d, fabs(a->vals[k] - b->vals[k]));
    s = fmax(s, fabs(b->vals[k]));
  }
  return s > 0 ? d / s : d;
}

/* Problem with the given settings: S (BDF2), the residual at a deterministic state and the energy. */
typedef struct {
  csr S;
  double *R;
  int nR;
  double e[5];
  double frac_sum;
} assembled;

static assembled assemble_case(const char *const *extra, int nextra) {
  config c;
  tube_config(&c, 8, 4, extra, nextra);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  CHECK(fsi_problem_set_bdf(&P, 2));
  assembled out;
  out.S = block_csr(&P, FSI_BLK_S);
  la_vec X, R;
  CHECK(la_vec_create(P.mono.map, &X));
  CHECK(la_vec_create(P.mono.map, &R));
  double *x = la_vec_data(X);
  for (int i = 0; i < la_vec_local_size(X); i++) x[i] = 1e-4 * sin(0.37 * (double)la_map_gid(P.mono.map, i));
  P.time = 1e-3;
  CHECK(fsi_assemble(&P, X, R, 0));
  out.nR = la_vec_local_size(R);
  out.R = malloc(sizeof(double) * (size_t)(out.nR + 1));
  memcpy(out.R, la_vec_data(R), sizeof(double) * (size_t)out.nR);
  const int nds = P.field[FSI_DS].nowned;
  double *ds = calloc((size_t)nds + 1, sizeof *ds);
  const double *pos = dof_field_owned_xyz(&P.field[FSI_DS]);
  for (int i = 0; i < nds / 3; i++) /* radial displacement 1e-3 x/r and a velocity */
    for (int k = 0; k < 2; k++) ds[3 * i + k] = 1e-3 * pos[3 * i + k] / hypot(pos[3 * i], pos[3 * i + 1]);
  CHECK(fsi_energy_state(&P, la_vec_data(P.own[FSI_U]), la_vec_data(P.own[FSI_DF]), ds, ds, out.e));
  out.frac_sum = 0;
  for (int e = 0; P.stent_frac && e < P.dm.niface; e++) out.frac_sum += P.stent_frac[e];
  free(ds);
  la_vec_destroy(&X), la_vec_destroy(&R);
  fsi_problem_free(&P);
  return out;
}

static void assembled_free(assembled *a) { csr_free(&a->S), free(a->R); }

static double vec_diff(const assembled *a, const assembled *b, int64_t *ndiff) {
  double d = 0, s = 0;
  *ndiff = 0;
  for (int i = 0; i < a->nR; i++) {
    *ndiff += memcmp(&a->R[i], &b->R[i], sizeof(double)) != 0;
    d = fmax(d, fabs(a->R[i] - b->R[i])), s = fmax(s, fabs(b->R[i]));
  }
  return s > 0 ? d / s : d;
}

/* Problem level: disabled vs enabled with the pattern beyond the tube end (every point keeps the tissue
 * material through the set-up path of fsi_stent_setup): S, R and energy bitwise equal. */
static void test_identical(void) {
  test_identical_elements();
  const char *off[] = {"stent.enabled=false"};
  const char *away[] = {"stent.enabled=true", "stent.start=5", "stent.length=1"};
  assembled a = assemble_case(off, 1), b = assemble_case(away, 3);
  int64_t ns, nr;
  const double ds = csr_diff(&b.S, &a.S, &ns), dr = vec_diff(&b, &a, &nr);
  printf("identical: S %d rows, %lld entries differ (rel %.1e); residual %lld differ (rel %.1e); membrane energy %.17g vs %.17g\n",
         a.S.nrows, (long long)ns, ds, (long long)nr, dr, b.e[3], a.e[3]);
  EXPECT(ns == 0 && ds == 0 && nr == 0 && b.e[3] == a.e[3] && a.e[3] > 0, "disabled stent changes the assembly");
  assembled_free(&a), assembled_free(&b);
}

/* ---- full stent = uniform membrane of the strut material ------------------------------------------ */
static void test_uniform(void) {
  const char *full[] = {"stent.enabled=true", "stent.start=-1", "stent.length=3", "stent.rings=2", "stent.crowns=2",
                        "stent.gap=0.5", "stent.links=1", "stent.strut_width=20"};
  const char *strut[] = {"stent.enabled=false", "membrane.young=2.43e12", "membrane.density=8.5",
                         "membrane.poisson=0.31"};
  const char *tissue[] = {"stent.enabled=false"};
  const char *part[] = {"stent.enabled=true", "stent.start=0.2", "stent.length=0.6", "stent.rings=2",
                        "stent.crowns=4", "stent.gap=0.1", "stent.links=2", "stent.strut_width=0.08"};
  assembled a = assemble_case(full, 8), b = assemble_case(strut, 4), t = assemble_case(tissue, 1),
            p = assemble_case(part, 8);
  int64_t ns, nr;
  const double ds = csr_diff(&a.S, &b.S, &ns), dr = vec_diff(&a, &b, &nr);
  const double de = fabs(a.e[3] - b.e[3]) / b.e[3];
  printf("uniform: full stent vs uniform strut membrane: S rel diff %.2e, residual rel diff %.2e, membrane energy "
         "%.10e vs %.10e (rel %.2e); strut fraction sum %.3f\n", ds, dr, a.e[3], b.e[3], de, a.frac_sum);
  EXPECT(ds <= 1e-12 && dr <= 1e-12 && de <= 1e-12, "full stent differs from the uniform strut membrane");
  /* hoop stiffness: the membrane energy of the radial displacement of a partial stent lies strictly between
   * the tissue and the full-strut membrane */
  printf("uniform: membrane energy of the radial field: tissue %.6e < partial stent %.6e (fraction sum %.3f) < strut %.6e\n",
         t.e[3], p.e[3], p.frac_sum, b.e[3]);
  EXPECT(t.e[3] < p.e[3] && p.e[3] < b.e[3] && p.frac_sum > 0, "partial stent energy not between tissue and strut");
  assembled_free(&a), assembled_free(&b), assembled_free(&t), assembled_free(&p);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "";
  if (!strcmp(mode, "pattern")) test_pattern();
  else if (!strcmp(mode, "area")) test_area();
  else if (!strcmp(mode, "identical")) test_identical();
  else if (!strcmp(mode, "uniform")) test_uniform();
  else {
    fprintf(stderr, "usage: test_stent pattern|area|identical|uniform\n");
    fails++;
  }
  printf("%s: %s\n", mode, fails ? "FAILED" : "passed");
  util_finalize();
  return fails ? 1 : 0;
}
