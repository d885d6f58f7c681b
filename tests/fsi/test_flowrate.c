/* Flow-rate sections (fsi/profile.h, tests/fsi.cmake; docs/formulation-fluid.md "Flow-rate sections").
 *   test_flowrate unit     fsi_profile_compute on face-triangle sets built here: P2 discs and ellipses of
 *                          growing resolution; the discrete flux of every profile is -1 (1e-12); poisson
 *                          against parabolic on the disc and against the exact elliptic Poiseuille
 *                          profile on the ellipse, the errors decreasing (order > 1, >= 1.8 from n = 4 on,
 *                          below 1 % at n = 16); parabolic on the
 *                          ellipse refused (UTIL_ERR_INPUT naming the alternatives), auto picks poisson there
 *   test_flowrate flux     a small tube with a sine2 flow-rate inlet: after every step the measured inlet
 *                          flux (fsi/flux.h, = steps.csv Q_inlet) is -Q(t^{n+1}) within 1e-6 |Q|max (the Newton
 *                          tolerance); 1 and 2 ranks
 *   test_flowrate tube     the profiles on the tube's inlet section at refinement 1, 2, 3: poisson against
 *                          parabolic, the difference decreasing */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe/fe.h"
#include "flux.h"
#include "fsi.h"
#include "profile.h"
#include "solver/solver.h"
#include "util/util.h"
#include "lamina_test.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- face-triangle sets ------------------------------------------------------------------------ */

/* A P2 triangle soup of the ellipse x^2/a^2 + y^2/b^2 <= 1 in the plane z = 0: rings k = 1..n of 6k
 * vertices at radius k/n (the centre is vertex 0), zipped ring by ring, mapped by (x, y) -> (a x, b y);
 * edge midpoints at the chord midpoints (affine triangles), numbered nv + index of the vertex pair.
 * Triangles oriented with normal -z (an inlet at z = 0 of a domain in z > 0). */
typedef struct {
  int ntri, cap;
  int64_t *gid;
  double *xyz;
  double (*v)[2];
  int nv;
} soup;

static int ring_start(int k) { return k == 0 ? 0 : 1 + 3 * k * (k - 1); }

static void soup_tri(soup *s, int i0, int i1, int i2) {
  const double *p0 = s->v[i0], *p1 = s->v[i1], *p2 = s->v[i2];
  double cr = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p1[1] - p0[1]) * (p2[0] - p0[0]);
  if (cr > 0) { /* make the normal -z */
    int t = i1;
    i1 = i2, i2 = t;
  }
  int vi[3] = {i0, i1, i2}, pair[3][2] = {{0, 1}, {1, 2}, {0, 2}};
  int64_t *g = &s->gid[6 * s->ntri];
  double *x = &s->xyz[18 * s->ntri];
  for (int a = 0; a < 3; a++) {
    g[a] = vi[a];
    x[3 * a] = s->v[vi[a]][0], x[3 * a + 1] = s->v[vi[a]][1], x[3 * a + 2] = 0;
  }
  for (int e = 0; e < 3; e++) {
    int p = vi[pair[e][0]], q = vi[pair[e][1]], lo = p < q ? p : q, hi = p < q ? q : p;
    g[3 + e] = (int64_t)s->nv + (int64_t)lo * s->nv + hi;
    for (int c = 0; c < 2; c++) x[3 * (3 + e) + c] = 0.5 * (s->v[p][c] + s->v[q][c]);
    x[3 * (3 + e) + 2] = 0;
  }
  s->ntri++;
}

static void soup_ellipse(int n, double a, double b, soup *s) {
  s->nv = ring_start(n + 1);
  s->v = calloc((size_t)s->nv, sizeof *s->v);
  s->cap = 6 * n * n + 1;
  s->gid = calloc(6 * (size_t)s->cap, sizeof *s->gid);
  s->xyz = calloc(18 * (size_t)s->cap, sizeof *s->xyz);
  s->ntri = 0;
  for (int k = 1; k <= n; k++)
    for (int j = 0; j < 6 * k; j++) {
      double th = 2 * M_PI * j / (6.0 * k), r = (double)k / n;
      s->v[ring_start(k) + j][0] = a * r * cos(th), s->v[ring_start(k) + j][1] = b * r * sin(th);
    }
  for (int k = 1; k <= n; k++) { /* zip ring k-1 (m vertices) with ring k (6k vertices) by angle */
    int m = k == 1 ? 1 : 6 * (k - 1), nb = 6 * k, i = k == 1 ? 1 : 0, j = 0; /* the centre: fan only */
    int A0 = ring_start(k - 1), B0 = ring_start(k);
    while (i < m || j < nb) {
      double ta = k == 1 ? INFINITY : (i + 1.0) / m, tb = (j + 1.0) / nb;
      if (j < nb && (tb <= ta || i >= m)) {
        soup_tri(s, A0 + (i % m), B0 + j, B0 + (j + 1) % nb), j++;
      } else {
        soup_tri(s, A0 + (i % m), B0 + (j % nb), A0 + (i + 1) % m), i++;
      }
    }
  }
}

static void soup_free(soup *s) {
  free(s->gid), free(s->xyz), free(s->v);
  memset(s, 0, sizeof *s);
}

/* The discrete flux of g on F (the rule of fsi/flux.c, evaluated independently here). */
static double face_flux(const fsi_profile_face *F, const double *g) {
  fe_quad q;
  CHECK(fe_quad_tri(4, &q));
  static fe_tri_p2_table T;
  double s = 0;
  for (int t = 0; t < F->ntri; t++) {
    double xv[3][3];
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) xv[a][c] = F->xyz[3 * F->tri[6 * t + a] + c];
    CHECK(fe_tri_p2_eval(xv, &q, &T));
    for (int k = 0; k < T.npts; k++)
      for (int a = 0; a < 6; a++) {
        const double *ga = &g[3 * F->tri[6 * t + a]];
        s += T.wda[k] * T.phi2[k][a] * (ga[0] * T.geom.n[0] + ga[1] * T.geom.n[1] + ga[2] * T.geom.n[2]);
      }
  }
  return s;
}

/* Profile of kind on the ellipse (a, b) at resolution n; returns the status, g (3 nnode) and the face. */
static int ellipse_profile(int n, double a, double b, int kind, fsi_profile_face *F, double **g,
                           fsi_profile_info *info) {
  soup s;
  soup_ellipse(n, a, b, &s);
  CHECK(fsi_profile_face_build(s.ntri, s.gid, s.xyz, F));
  soup_free(&s);
  *g = calloc(3 * (size_t)F->nnode, sizeof **g);
  return fsi_profile_compute(F, kind, 0.02, "test", *g, info);
}

/* max over nodes |g_z - exact_z| / max |exact_z|, exact = -(1 - x^2/a^2 - y^2/b^2)_+ * 2 / (pi a b) * (-1)
 * along n = -z: g = -f n / int f, int f = pi a b / 2 on the ellipse. */
static double ellipse_error(const fsi_profile_face *F, const double *g, double a, double b) {
  double emax = 0, gmax = 0;
  for (int k = 0; k < F->nnode; k++) {
    double x = F->xyz[3 * k], y = F->xyz[3 * k + 1];
    double ex = fmax(0.0, 1 - x * x / (a * a) - y * y / (b * b)) * 2 / (M_PI * a * b); /* g_z = +f/int f */
    emax = fmax(emax, fabs(g[3 * k + 2] - ex)), gmax = fmax(gmax, fabs(ex));
  }
  return emax / gmax;
}

static void test_unit(void) {
  const int levels[] = {2, 4, 8, 16};
  double e_disc[4], e_ell[4];
  for (int L = 0; L < 4; L++) {
    int n = levels[L];
    const int kinds[] = {CONFIG_PROFILE_PARABOLIC, CONFIG_PROFILE_POISSON, CONFIG_PROFILE_PLUG, CONFIG_PROFILE_AUTO};
    double *g[4];
    fsi_profile_face F[4];
    fsi_profile_info info[4];
    for (int k = 0; k < 4; k++) {
      EXPECT_OK(ellipse_profile(n, 0.5, 0.5, kinds[k], &F[k], &g[k], &info[k]));
      double fl = face_flux(&F[k], g[k]);
      EXPECT(fabs(fl + 1) < 1e-12, "disc n %d kind %d: discrete flux %.15g != -1", n, kinds[k], fl);
    }
    EXPECT(info[3].kind == CONFIG_PROFILE_PARABOLIC && info[0].spread < 1e-12,
           "disc n %d: auto chose %d (spread %.3g), not parabolic", n, info[3].kind, info[0].spread);
    EXPECT(fabs(info[0].radius - 0.5) < 1e-12 && fabs(info[0].normal[2] + 1) < 1e-12,
           "disc n %d: radius %.15g, normal z %.15g", n, info[0].radius, info[0].normal[2]);
    double emax = 0, gmax = 0;
    for (int i = 0; i < 3 * F[0].nnode; i++) emax = fmax(emax, fabs(g[1][i] - g[0][i])), gmax = fmax(gmax, fabs(g[0][i]));
    e_disc[L] = emax / gmax;
    for (int k = 0; k < 4; k++) free(g[k]), fsi_profile_face_free(&F[k]);
    /* ellipse a = 0.6, b = 0.4: poisson against the exact profile; parabolic refused; auto = poisson */
    fsi_profile_face E;
    fsi_profile_info ie;
    double *ge;
    EXPECT_OK(ellipse_profile(n, 0.6, 0.4, CONFIG_PROFILE_AUTO, &E, &ge, &ie));
    EXPECT(ie.kind == CONFIG_PROFILE_POISSON, "ellipse n %d: auto chose %d (spread %.3g), not poisson", n, ie.kind,
           ie.spread);
    EXPECT(fabs(face_flux(&E, ge) + 1) < 1e-12, "ellipse n %d: discrete flux %.15g", n, face_flux(&E, ge));
    e_ell[L] = ellipse_error(&E, ge, 0.6, 0.4);
    int cg = ie.cg_iterations;
    free(ge), fsi_profile_face_free(&E);
    int st = ellipse_profile(n, 0.6, 0.4, CONFIG_PROFILE_PARABOLIC, &E, &ge, &ie);
    const char *msg = util_error_message();
    EXPECT(st == UTIL_ERR_INPUT && strstr(msg, "profile = parabolic needs a circular section") &&
               strstr(msg, "profile = poisson"), "ellipse n %d parabolic: status %d, '%s'", n, st, msg);
    util_error_clear();
    free(ge), fsi_profile_face_free(&E);
    printf("unit: n %2d: poisson vs parabolic on the disc %.3e, poisson vs exact on the ellipse %.3e (CG %d)\n", n,
           e_disc[L], e_ell[L], cg);
  }
  for (int L = 1; L < 4; L++) {
    double od = log2(e_disc[L - 1] / e_disc[L]), oe = log2(e_ell[L - 1] / e_ell[L]);
    printf("unit: order %d->%d: disc %.2f, ellipse %.2f\n", levels[L - 1], levels[L], od, oe);
    EXPECT(od > 1 && oe > 1, "orders %.2f (disc), %.2f (ellipse) <= 1 at n %d", od, oe, levels[L]);
    EXPECT(L < 2 || (od >= 1.8 && oe >= 1.8), "orders %.2f (disc), %.2f (ellipse) < 1.8 at n %d", od, oe, levels[L]);
  }
  EXPECT(e_disc[3] < 0.01 && e_ell[3] < 0.01, "finest errors %.3e %.3e >= 1 %%", e_disc[3], e_ell[3]);
}

/* ---- the tube ----------------------------------------------------------------------------------- */

static void tube_config(config *c, int nset, const char *const *extra) {
  const char *sets[24] = {"mesh.length=1", "mesh.n_circ=8", "mesh.n_axial=4", "mesh.n_radial_lumen=1",
                          "mesh.n_radial_layer=1", "output.directory=out_flowrate", "output.log_level=warn",
                          "boundary.inlet.condition=flow_rate"};
  int n = 8;
  for (int k = 0; k < nset && n < 24; k++) sets[n++] = extra[k];
  CHECK(config_init(NULL, n, sets, c));
}

static void test_flux(void) {
  const char *extra[] = {"boundary.inlet.waveform=sine2", "boundary.inlet.amplitude=3", "boundary.inlet.duration=4e-3",
                         "time.dt=5e-4"};
  config c;
  tube_config(&c, 4, extra);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  fsi_state S;
  solver sv;
  fsi_flux fx;
  CHECK(fsi_state_create(&P, &S));
  CHECK(solver_create(&P, &sv));
  CHECK(fsi_flux_setup(&P, &fx));
  const fsi_registry_boundary_info *b = fsi_registry_boundary(&P.reg, MESH_FACE_INLET);
  EXPECT(b && b->condition == CONFIG_COND_FLOW_RATE && fsi_registry_pressure(b, 1e-3) == 0.0 &&
             fabs(fsi_registry_flow(b, 2e-3) - 3) < 1e-12, "inlet: condition %d, p %g, Q(2e-3) %g", b ? b->condition : -1,
         b ? fsi_registry_pressure(b, 1e-3) : -1, b ? fsi_registry_flow(b, 2e-3) : -1);
  int64_t nrows = P.inflow.n;
  CHECK(util_allreduce_sum_int64(&nrows, 1));
  EXPECT(nrows > 0 && nrows % 3 == 0, "%lld flow_rate rows", (long long)nrows);
  double worst = 0;
  for (int n = 1; n <= 6; n++) {
    solver_newton_result nr;
    CHECK(solver_step(&sv, &S, &nr));
    CHECK(fsi_flux_compute(&P, S.X, &fx));
    double q = fsi_registry_flow(b, S.time), qm = -fx.Q[fx.inlet], e = fabs(qm - q) / 3;
    worst = fmax(worst, e);
    if (util_rank() == 0)
      printf("flux: step %d t %.4e: Q prescribed %.12f, measured -Q_inlet %.12f, |error| / Q_max %.3e, Q_outlet %.6f\n",
             n, S.time, q, qm, e, fx.Q[fx.outlet]);
  }
  EXPECT(worst <= 1e-6, "flux error %.3e > 1e-6 (Newton reltol)", worst);
  fsi_flux_free(&fx);
  solver_free(&sv);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

/* The u rows of profile `kind` on the tube's inlet at refinement ref: g into a freshly allocated array in row order. */
static void tube_profile(int ref, const char *kind, double **g, int *n) {
  char r[64], k[64];
  snprintf(r, sizeof r, "mesh.refinement=%d", ref);
  snprintf(k, sizeof k, "boundary.inlet.profile=%s", kind);
  const char *extra[] = {r, k, "mesh.n_axial=1", "mesh.length=0.25"};
  config c;
  tube_config(&c, 4, extra);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  *n = P.inflow.n;
  *g = calloc((size_t)*n + 1, sizeof **g);
  memcpy(*g, P.inflow.g, (size_t)*n * sizeof **g);
  fsi_problem_free(&P);
}

static void test_tube(void) {
  double err[3];
  for (int ref = 1; ref <= 3; ref++) {
    double *gp, *gq;
    int np, nq;
    tube_profile(ref, "parabolic", &gp, &np);
    tube_profile(ref, "poisson", &gq, &nq);
    EXPECT(np == nq, "refinement %d: %d parabolic rows, %d poisson rows", ref, np, nq);
    double e[2] = {0, 0};
    for (int i = 0; i < np && np == nq; i++) e[0] = fmax(e[0], fabs(gp[i] - gq[i])), e[1] = fmax(e[1], fabs(gp[i]));
    CHECK(util_allreduce_max_double(e, 2));
    err[ref - 1] = e[0] / e[1];
    if (util_rank() == 0)
      printf("tube: refinement %d: max |g_poisson - g_parabolic| / max |g_parabolic| = %.3e\n", ref, err[ref - 1]);
    free(gp), free(gq);
  }
  EXPECT(err[1] < err[0] && err[2] < err[1], "poisson-parabolic differences %.3e %.3e %.3e do not decrease", err[0],
         err[1], err[2]);
  EXPECT(err[2] < 0.05, "refinement 3: difference %.3e >= 5 %%", err[2]);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "unit";
  if (!strcmp(mode, "unit")) test_unit();
  else if (!strcmp(mode, "flux")) test_flux();
  else if (!strcmp(mode, "tube")) test_tube();
  else {
    fprintf(stderr, "usage: test_flowrate unit|flux|tube\n");
    fails++;
  }
  int total = fails;
  util_finalize();
  if (!total) printf("test_flowrate %s: passed\n", mode);
  return total ? 1 : 0;
}
