/* Boundary loading tests (tests/load.cmake; docs/waveforms.md, docs/registry.md "Waveforms", docs/output.md):
 *   test_load waveform  impulse sum_n p_n dt of a pulse = amplitude x duration to 1e-12 at three dt (one
 *                       dividing the duration, two not), also with a ramp (the exact integral of r);
 *                       ramp r(0) = 0, r(T/2) = 1/2, r(T) = 1, C1 (one-sided slopes at 0 and T -> 0);
 *                       step load of constant/sine2/csv = the point value at t1; the periodic coronary CSV
 *                       on the outlet through the registry ([boundary outlet] waveform = csv, periodic,
 *                       ramp): rows read, wrapped with period 0.8 s
 *   test_load flux      fsi_flux on the tube: u = U (1 - r^2/R^2) e_z, p = const; Q_outlet = -Q_inlet =
 *                       the exact integral over the inscribed N-gon (P2 is exact for the quadratic) and
 *                       -> pi R^2 U / 2 at FOURTH order in 1/N (the N-gon misses an O(h^2) area where the
 *                       profile is O(h^2): N sin(a) (1/2 - (2 + cos a)/12) = pi/2 + O(a^4), a = 2 pi/N);
 *                       mean pressure = the constant; 1 and 2 ranks
 *   test_load ends      both ends loaded by the same sine2: Q_inlet = Q_outlet (symmetry), mid-section
 *                       axial velocity ~ 0, inflow at both ends while the wall expands (see run_ends)
 *   test_load ends_refine  the same at n_axial 4 and 8: both asymmetries decrease (label long)
 *   test_load units     CSV header units (docs/waveforms.md "Units"), part of `waveform`: each pressure and
 *                       flow unit against the solver-unit rows to 1e-12, bad units refused with file:1:column
 *   test_load gauge     [fluid] reference_pressure (docs/registry.md "Reference pressure"): p = p_ref on every
 *                       section gives d_s = 0 and p_<name> = p_ref; p_ref + dp with a resistance outlet at
 *                       pd = p_ref + pd0 moves the wall as the absolute run with dp, pd0 (to 1e-9), with
 *                       p_<name> and P0d higher by p_ref (measured: 0 cm; 9.4e-16 relative; p_ref to 1e-10) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flux.h"
#include "fsi.h"
#include "registry.h"
#include "solver/solver.h"
#include "util/util.h"
#include "waveform.h"
#include "lamina_test.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const char *src_dir(void) { return lamina_test_src_dir("../.."); }

/* ---- waveform ------------------------------------------------------------------------------------ */

/* sum_n p_n dt over the steps [n dt, (n+1) dt] covering [0, 2 duration], as the assembly asks for it
 * (t0 = t1 - dt, t1 = (n+1) dt). */
static double impulse(const fsi_waveform *w, double dt, double tend) {
  double s = 0;
  for (int n = 1; n * dt <= tend * (1 + 1e-12); n++) {
    double t1 = n * dt;
    s += fsi_waveform_step(w, t1 - dt, t1) * dt;
  }
  return s;
}

static void test_impulse(void) {
  const double A = 1.33e4, D = 0.003, dts[3] = {5e-4, 7e-4, 1.1e-3}; /* 5e-4 divides 3 ms, the others do not */
  for (int ramped = 0; ramped <= 1; ramped++) {
    fsi_waveform w;
    double T = ramped ? 0.002 : 0.0;
    fsi_waveform_params p = {.type = CONFIG_WAVE_PULSE, .amplitude = A, .duration = D, .ramp = T};
    CHECK(fsi_waveform_init(&p, &w));
    /* exact: A int_0^D r = A R(D), R(D) = D - T/2 for D >= T */
    double want = ramped ? A * fsi_waveform_ramp_integral(T, D) : A * D;
    if (ramped) EXPECT(fabs(want - A * (D - T / 2)) < 1e-12 * A * D, "ramp integral %.17g", want / A);
    for (int k = 0; k < 3; k++) {
      double got = impulse(&w, dts[k], 2 * D), rel = fabs(got - want) / want;
      printf("pulse%s dt = %g: impulse %.15e, want %.15e, relative error %.2e\n", ramped ? " + ramp 2 ms" : "",
             dts[k], got, want, rel);
      EXPECT(rel <= 1e-12, "impulse at dt %g: %.17g vs %.17g", dts[k], got, want);
    }
    /* the old convention (the point value at t^{n+1}) loaded only 5 steps of 5e-4 in 3 ms */
    if (!ramped) {
      double old = 0;
      for (int n = 1; n <= 12; n++) old += fsi_waveform_eval(&w, n * 5e-4) * 5e-4;
      EXPECT(fabs(old - A * 2.5e-3) < 1e-9, "point-value impulse %.17g (want 2.5 ms x A)", old);
      /* tube.ini: step 6 = [2.5, 3] ms is fully loaded, step 7 not; dt 7e-4: step 5 = [2.8, 3.5] ms 2/7 */
      EXPECT(fsi_waveform_step(&w, 2.5e-3, 3e-3) == A && fsi_waveform_step(&w, 3e-3, 3.5e-3) == 0, "tube steps");
      EXPECT(fabs(fsi_waveform_step(&w, 4 * 7e-4, 5 * 7e-4) - A * 2.0 / 7.0) < 1e-9 * A, "partial step");
    }
    fsi_waveform_free(&w);
    /* a reference p_ref (waveform.h): the gauge step loads step - p_ref sum to int_0^{2D} r (p - p_ref) =
     * A R(D) - p_ref R(2D), the ramp starting from p_ref */
    const double pr = 1.2e5;
    fsi_waveform_params pg = {.type = CONFIG_WAVE_PULSE, .amplitude = A, .duration = D, .ramp = T, .reference = pr};
    CHECK(fsi_waveform_init(&pg, &w));
    double want_g = A * fsi_waveform_ramp_integral(T, D) - pr * fsi_waveform_ramp_integral(T, 2 * D);
    for (int k = 0; k < 3; k++) {
      double got = impulse(&w, dts[k], 2 * D) - pr * 2 * D, err = fabs(got - want_g) / (pr * D);
      printf("pulse%s with p_ref %g, dt = %g: gauge impulse %.15e, want %.15e, error %.2e of p_ref D\n",
             ramped ? " + ramp 2 ms" : "", pr, dts[k], got, want_g, err);
      EXPECT(err <= 1e-12, "gauge impulse at dt %g: %.17g vs %.17g", dts[k], got, want_g);
    }
    EXPECT(fabs(fsi_waveform_eval(&w, 0.0) - (ramped ? pr : A)) <= 1e-12 * pr, "p(0) = %g", fsi_waveform_eval(&w, 0.0));
    fsi_waveform_free(&w);
  }
}

static void test_ramp(void) {
  const double T = 0.05, h = 1e-6;
  double r0 = fsi_waveform_ramp(T, 0), rh = fsi_waveform_ramp(T, T / 2), r1 = fsi_waveform_ramp(T, T);
  printf("ramp T = %g: r(0) = %g, r(T/2) = %.17g, r(T) = %g\n", T, r0, rh, r1);
  EXPECT(r0 == 0 && fabs(rh - 0.5) < 1e-15 && r1 == 1 && fsi_waveform_ramp(T, 2 * T) == 1, "ramp values");
  EXPECT(fsi_waveform_ramp(0, 0) == 1 && fsi_waveform_ramp(0, -1) == 1, "no ramp: r = 1");
  /* C1: one-sided difference quotients at 0 and T are O(h) (the slope is 0 on both sides); a C0-only
   * ramp (linear) would give 1/T = 20 here; the peak slope pi/(2T) at T/2 */
  double s0 = (fsi_waveform_ramp(T, h) - r0) / h, s1 = (r1 - fsi_waveform_ramp(T, T - h)) / h;
  double smid = (fsi_waveform_ramp(T, T / 2 + h) - fsi_waveform_ramp(T, T / 2 - h)) / (2 * h);
  printf("ramp slopes: r'(0+) ~ %.3e, r'(T-) ~ %.3e, r'(T/2) ~ %.6f (pi/(2T) = %.6f)\n", s0, s1, smid, M_PI / (2 * T));
  EXPECT(fabs(s0) < 1e-2 && fabs(s1) < 1e-2, "ramp not C1: slopes %g %g", s0, s1);
  EXPECT(fabs(smid - M_PI / (2 * T)) < 1e-6 * M_PI / (2 * T), "ramp slope at T/2 %g", smid);
  /* the ramp multiplies every waveform; the step load of non-pulse types is the point value at t1 */
  fsi_waveform w;
  fsi_waveform_params p = {.type = CONFIG_WAVE_CONSTANT, .value = 80, .ramp = T};
  CHECK(fsi_waveform_init(&p, &w));
  EXPECT(fabs(fsi_waveform_eval(&w, T / 2) - 40) < 1e-12 && fsi_waveform_step(&w, 0.01, T / 2) == fsi_waveform_eval(&w, T / 2) &&
         fsi_waveform_eval(&w, 1) == 80, "constant with ramp");
  p = (fsi_waveform_params){.type = CONFIG_WAVE_SINE2, .amplitude = 4, .duration = 2, .ramp = 1};
  CHECK(fsi_waveform_init(&p, &w));
  EXPECT(fabs(fsi_waveform_step(&w, 0.4, 0.5) - 0.5 * 2) < 1e-14 && fsi_waveform_step(&w, 0.9, 1.0) == 4, "sine2 step");
}

/* The periodic coronary CSV on the OUTLET through the registry: [boundary outlet] waveform = csv. */
static void test_outlet_csv(void) {
  char file[1024], set[4][1100];
  snprintf(file, sizeof file, "%s/data/waveforms/coronary_outlet.csv", src_dir());
  snprintf(set[0], sizeof set[0], "boundary.outlet.waveform=csv");
  snprintf(set[1], sizeof set[1], "boundary.outlet.file=%s", file);
  snprintf(set[2], sizeof set[2], "boundary.outlet.periodic=true");
  snprintf(set[3], sizeof set[3], "boundary.outlet.ramp=0.05");
  const char *sets[4] = {set[0], set[1], set[2], set[3]};
  config c;
  CHECK(config_init(NULL, 4, sets, &c));
  mesh_region reg[2] = {{.tag = MESH_REGION_FLUID, .kind = MESH_KIND_FLUID, .name = "fluid"},
                        {.tag = MESH_REGION_WALL, .kind = MESH_KIND_SOLID, .name = "wall0"}};
  mesh_boundary bnd[5] = {{.tag = MESH_FACE_INLET, .kind = MESH_KIND_FLUID, .name = "inlet"},
                          {.tag = MESH_FACE_OUTLET, .kind = MESH_KIND_FLUID, .name = "outlet"},
                          {.tag = MESH_FACE_WALL_INLET, .kind = MESH_KIND_SOLID, .name = "wall_inlet"},
                          {.tag = MESH_FACE_WALL_OUTLET, .kind = MESH_KIND_SOLID, .name = "wall_outlet"},
                          {.tag = MESH_FACE_OUTER, .kind = MESH_KIND_SOLID, .name = "outer_wall"}};
  fsi_registry r;
  CHECK(fsi_registry_build(&c, reg, 2, bnd, 5, &r));
  const fsi_registry_boundary_info *b = fsi_registry_boundary(&r, MESH_FACE_OUTLET);
  EXPECT(b && b->pressure.type == CONFIG_WAVE_CSV && b->pressure.periodic && b->pressure.n == 101 &&
         b->pressure.ramp == 0.05, "outlet waveform: type %d, %d rows", b ? b->pressure.type : -1, b ? b->pressure.n : -1);
  if (b && b->pressure.n == 101) {
    const fsi_waveform *w = &b->pressure;
    double per = w->t[100] - w->t[0], worst = 0;
    EXPECT(fabs(per - 0.8) < 1e-12 && w->p[0] == w->p[100], "period %g, first %g last %g", per, w->p[0], w->p[100]);
    for (int k = 0; k <= 40; k++) { /* wrapped: p(t + m period) = p(t), and the rows are hit exactly */
      double t = 0.1 + 0.0173 * k, p = fsi_registry_pressure(b, t);
      for (int m = 1; m <= 3; m++) worst = fmax(worst, fabs(fsi_registry_pressure(b, t + m * per) - p) / p);
    }
    printf("outlet csv: %d rows, period %g s, p(0.3) = %.3f dyne/cm^2, largest wrap difference %.2e\n", w->n, per,
           fsi_registry_pressure(b, 0.3), worst);
    EXPECT(worst < 1e-12, "periodic wrap differs by %.3e", worst);
    EXPECT(fabs(fsi_registry_pressure(b, 0.8 + w->t[37]) - w->p[37]) < 1e-9 * w->p[37], "row 37 after one period");
    EXPECT(fabs(fsi_registry_pressure(b, 0.025) - fsi_waveform_ramp(0.05, 0.025) * fsi_waveform_eval(&(fsi_waveform){
        .type = CONFIG_WAVE_CSV, .periodic = 1, .n = w->n, .t = w->t, .p = w->p}, 0.025)) < 1e-9, "ramp on csv");
    EXPECT(fsi_registry_pressure_step(b, 0.7, 0.8 + 0.3) == fsi_registry_pressure(b, 1.1), "csv step = point value");
  }
  fsi_registry_free(&r);
}

/* ---- units of a CSV waveform (docs/waveforms.md "Units") ------------------------------------------- */

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f || fputs(text, f) < 0) fails++, fprintf(stderr, "cannot write %s\n", path);
  if (f) fclose(f);
}

/* Read a CSV waveform (quantity NULL: pressure, "flow"); the status. */
static int read_csv(const char *path, const char *quantity, fsi_waveform *w) {
  fsi_waveform_params p = {.type = CONFIG_WAVE_CSV, .file = path, .quantity = quantity};
  return fsi_waveform_init(&p, w);
}

/* Every pressure and flow unit against the file in dyne/cm^2 (cm^3/s): the rows in the unit are the
 * solver-unit rows divided by the factor, so after the conversion they must agree to 1e-12; a file
 * without a unit and one with [dyne/cm^2] are read alike; an unknown unit and a missing ']' are refused
 * naming file:1:column, the unit and the allowed ones. */
static void test_units(void) {
  const double tv[4] = {0, 0.1, 0.25, 0.4}, pv[4] = {1.0e5, 1.33322e5, 9.7e4, 1.2e5}, qv[4] = {0, 1.5, 2.25, -0.5};
  static const struct {
    const char *hdr;
    double factor;
    int flow;
  } U[] = {{"time,pressure", 1, 0},          {"time,pressure[dyne/cm^2]", 1, 0}, {"time,pressure[Pa]", 10, 0},
           {"time[s], pressure [kPa]", 1e4, 0}, {"time,pressure[mmHg]", 1333.22, 0}, {"time,flow", 1, 1},
           {"time,flow[cm^3/s]", 1, 1},      {"time,flow[ml/s]", 1, 1},         {"time,flow[ml/min]", 1.0 / 60, 1},
           {"time,flow[l/min]", 1000.0 / 60, 1}};
  for (size_t k = 0; k < sizeof U / sizeof U[0]; k++) {
    char text[1024], path[64];
    int len = snprintf(text, sizeof text, "%s\n# rows in the header's unit\n", U[k].hdr);
    for (int i = 0; i < 4; i++)
      len += snprintf(text + len, sizeof text - (size_t)len, "%.17g,%.17g\n", tv[i],
                      (U[k].flow ? qv[i] : pv[i]) / U[k].factor);
    snprintf(path, sizeof path, "units_%zu.csv", k);
    write_file(path, text);
    fsi_waveform w;
    int st = read_csv(path, U[k].flow ? "flow" : NULL, &w);
    EXPECT(st == UTIL_OK && w.n == 4, "'%s': status %d, %d rows (%s)", U[k].hdr, st, w.n,
           st ? util_error_message() : "");
    double worst = 0;
    for (int i = 0; !st && i < 4; i++) {
      double want = U[k].flow ? qv[i] : pv[i];
      worst = fmax(worst, fabs(w.p[i] - want) / (want != 0 ? fabs(want) : 1.0));
      worst = fmax(worst, fabs(w.t[i] - tv[i]));
    }
    printf("units: '%s' -> largest relative difference to the solver-unit rows %.2e\n", U[k].hdr, worst);
    EXPECT(!st && worst <= 1e-12, "'%s': rows differ by %.3e", U[k].hdr, worst);
    fsi_waveform_free(&w);
  }
  static const struct {
    const char *text, *quantity, *want;
  } B[] = {{"time,pressure[psi]\n0,1\n1,2\n", NULL,
            "units_bad.csv:1:15: unknown unit 'psi' of the pressure column; allowed: [dyne/cm^2], [Pa], [kPa], "
            "[mmHg], or no unit (dyne/cm^2)"},
           {"time,flow[ml/h]\n0,1\n1,2\n", "flow",
            "units_bad.csv:1:11: unknown unit 'ml/h' of the flow column; allowed: [cm^3/s], [ml/s], [ml/min], "
            "[l/min], or no unit (cm^3/s)"},
           {"time,pressure[mmHg\n0,1\n1,2\n", NULL, "units_bad.csv:1:14: unit '[mmHg' has no closing ']'"},
           {"time[ms],pressure\n0,1\n1,2\n", NULL, "units_bad.csv:1:6: unknown unit 'ms' of the time column"},
           {"time,pressure[mmHg]\n0,1\n1,1e6\n", NULL, "units_bad.csv:3:3: pressure = 1.33322e+09; allowed"}};
  for (size_t k = 0; k < sizeof B / sizeof B[0]; k++) {
    write_file("units_bad.csv", B[k].text);
    fsi_waveform w;
    int st = read_csv("units_bad.csv", B[k].quantity, &w);
    const char *msg = st ? util_error_message() : "";
    EXPECT(st == UTIL_ERR_INPUT && strstr(msg, B[k].want), "bad header %zu: status %d, message '%s'", k, st, msg);
    if (st) printf("units: refused: %s\n", msg);
    fsi_waveform_free(&w);
  }
}

/* ---- flux ---------------------------------------------------------------------------------------- */

static void tube_config(config *c, int refinement, const char *extra) {
  char ref[64];
  snprintf(ref, sizeof ref, "mesh.refinement=%d", refinement);
  const char *sets[] = {"mesh.length=0.5", "mesh.n_circ=8", "mesh.n_axial=1", "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "output.directory=out_load", "output.log_level=warn", ref,
                        extra ? extra : "time.dt=5e-4"};
  CHECK(config_init(NULL, 9, sets, c));
}

static void test_flux(void) {
  const double U = 3.0, p0 = 1234.5;
  double err[3];
  for (int k = 0; k < 3; k++) {
    config c;
    tube_config(&c, 1 << k, NULL);
    static fsi_problem P;
    CHECK(fsi_problem_create(&c, &P));
    fsi_state S;
    CHECK(fsi_state_create(&P, &S));
    double R = c.mesh.radius, *u = fsi_state_field(&P, S.X, FSI_U), *p = fsi_state_field(&P, S.X, FSI_P);
    const double *xu = dof_field_owned_xyz(&P.field[FSI_U]);
    for (int i = 0; i < P.field[FSI_U].nowned_nodes; i++) {
      double r2 = xu[3 * i] * xu[3 * i] + xu[3 * i + 1] * xu[3 * i + 1];
      u[3 * i + 2] = U * (1 - r2 / (R * R));
    }
    for (int i = 0; i < P.field[FSI_P].nowned; i++) p[i] = p0;
    fsi_flux fx;
    CHECK(fsi_flux_setup(&P, &fx));
    CHECK(fsi_flux_compute(&P, S.X, &fx));
    int N = c.mesh.n_circ * c.mesh.refinement;
    double a = 2 * M_PI / N, poly = U * N * sin(a) * R * R * (0.5 - (2 + cos(a)) / 12); /* int over the N-gon */
    double exact = M_PI * R * R * U / 2, qi = fx.Q[fx.inlet], qo = fx.Q[fx.outlet];
    err[k] = fabs(qo - exact) / exact;
    if (util_rank() == 0)
      printf("N = %3d: Q_outlet %.15e, Q_inlet %.15e, N-gon %.15e, pi R^2 U/2 %.15e (rel. error %.3e); p_inlet %.15g, "
             "p_outlet %.15g, dp %.3e\n", N, qo, qi, poly, exact, err[k], fx.pmean[fx.inlet], fx.pmean[fx.outlet], fx.dp);
    EXPECT(fx.n == 2 && fx.inlet == 0 && fx.outlet == 1 && fsi_flux_ncols(&fx) == 5, "groups %d", fx.n);
    EXPECT(fabs(qo - poly) <= 1e-12 * poly && fabs(qi + poly) <= 1e-12 * poly, "Q %.17g / %.17g vs N-gon %.17g", qo,
           qi, poly);
    EXPECT(fabs(fx.pmean[0] - p0) <= 1e-12 * p0 && fabs(fx.pmean[1] - p0) <= 1e-12 * p0 && fabs(fx.dp) <= 1e-12 * p0,
           "mean pressure %.17g %.17g", fx.pmean[0], fx.pmean[1]);
    char h[256] = "";
    CHECK(fsi_flux_header(&fx, h, sizeof h));
    EXPECT(!strcmp(h, ",Q_inlet,p_inlet,Q_outlet,p_outlet,dp"), "header '%s'", h);
    fsi_flux_free(&fx);
    fsi_state_free(&S);
    fsi_problem_free(&P);
  }
  double o1 = log2(err[0] / err[1]), o2 = log2(err[1] / err[2]);
  if (util_rank() == 0) printf("flux error order: %.3f, %.3f (expected 4)\n", o1, o2);
  EXPECT(o1 > 3.8 && o2 > 3.8 && o1 < 4.2 && o2 < 4.2, "orders %.3f %.3f", o1, o2);
}

/* ---- both ends loaded alike ---------------------------------------------------------------------- */

/* The same sine2 normal stress on the inlet and the outlet of a short tube (L = 1, n_axial cells). The
 * fluid is not at rest: the wall breathes, the lumen volume V(t) changes and fluid enters or leaves through
 * BOTH ends, Q_in + Q_out = -dV/dt (outward Q, incompressible); while the pressure first rises (steps 1-3)
 * the wall expands, so both Q < 0 (inflow at both ends). What symmetry about z = L/2 requires:
 * Q_inlet = Q_outlet and u_z = 0 on the mid-section. The mesh is NOT mirror-symmetric (every prism is
 * split by the minimum-index rule, docs/mesh.md, the same way in every slab), so both hold only to
 * discretisation level, not to the solver tolerance; measured (n_circ 8, one radial cell):
 *   n_axial 4: |Q_in - Q_out| / max|Q| = 1.86e-2, mid-section max|u_z| / max|u_z| = 0.297
 *   n_axial 8:                          1.04e-2,                                     0.181
 * The CI test asserts the n_axial = 4 values with a margin (<= 3e-2, <= 0.4); `ends_refine` (label long)
 * asserts that both ratios decrease with the axial refinement. dV/dt is not computed (it needs the lumen
 * volume on the P2 current configuration). Results in r[0] (Q ratio), r[1] (u_z ratio). */
static void run_ends(int n_axial, double r[2]) {
  config c;
  char ax[64];
  snprintf(ax, sizeof ax, "mesh.n_axial=%d", n_axial);
  const char *sets[] = {"mesh.length=1", "mesh.n_circ=8", ax, "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "output.directory=out_load", "output.log_level=warn",
                        "time.dt=5e-4", "solver.type=direct", "boundary.inlet.waveform=sine2",
                        "boundary.inlet.amplitude=1.33e4", "boundary.inlet.duration=0.004",
                        "boundary.outlet.waveform=sine2", "boundary.outlet.amplitude=1.33e4",
                        "boundary.outlet.duration=0.004"};
  CHECK(config_init(NULL, (int)(sizeof sets / sizeof sets[0]), sets, &c));
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  fsi_state S;
  solver sv;
  CHECK(fsi_state_create(&P, &S));
  CHECK(solver_create(&P, &sv));
  fsi_flux fx;
  CHECK(fsi_flux_setup(&P, &fx));
  double qmax = 0, dqmax = 0, uzmax = 0, uzmid = 0;
  const double *xu = dof_field_owned_xyz(&P.field[FSI_U]), L = c.mesh.length;
  for (int n = 1; n <= 8; n++) {
    solver_newton_result nr;
    CHECK(solver_step(&sv, &S, &nr));
    CHECK(fsi_flux_compute(&P, S.X, &fx));
    double qi = fx.Q[fx.inlet], qo = fx.Q[fx.outlet];
    const double *u = fsi_state_field(&P, S.X, FSI_U);
    double m[2] = {0, 0}; /* max |u_z| everywhere, on the mid-section */
    for (int i = 0; i < P.field[FSI_U].nowned_nodes; i++) {
      double uz = fabs(u[3 * i + 2]);
      m[0] = fmax(m[0], uz);
      if (fabs(xu[3 * i + 2] - L / 2) < 1e-9 * L) m[1] = fmax(m[1], uz);
    }
    CHECK(util_allreduce_max_double(m, 2));
    qmax = fmax(qmax, fmax(fabs(qi), fabs(qo))), dqmax = fmax(dqmax, fabs(qi - qo));
    uzmax = fmax(uzmax, m[0]), uzmid = fmax(uzmid, m[1]);
    if (util_rank() == 0)
      printf("n_axial %d step %d t = %.4e: Q_in %+.6e Q_out %+.6e (Q_in + Q_out = -dV/dt %+.4e), p_in %.2f "
             "p_out %.2f, max|u_z| %.4e, mid-section %.4e\n", n_axial, n, P.time, qi, qo, qi + qo, fx.pmean[fx.inlet],
             fx.pmean[fx.outlet], m[0], m[1]);
    if (n <= 3) EXPECT(qi < 0 && qo < 0, "step %d: the lumen expands, so fluid enters at both ends: Q %g %g", n, qi, qo);
  }
  r[0] = dqmax / qmax, r[1] = uzmid / uzmax;
  if (util_rank() == 0)
    printf("n_axial %d: largest |Q_in - Q_out| / max|Q| = %.3e; mid-section max|u_z| / max|u_z| = %.3e\n", n_axial,
           r[0], r[1]);
  fsi_flux_free(&fx);
  solver_free(&sv);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

static void test_ends(void) {
  double r[2];
  run_ends(4, r);
  EXPECT(r[0] <= 3e-2, "Q_in - Q_out: %.3e of max |Q|", r[0]);
  EXPECT(r[1] <= 0.4, "mid-section u_z: %.3e of max |u_z|", r[1]);
}

static void test_ends_refine(void) {
  double a[2], b[2];
  run_ends(4, a);
  run_ends(8, b);
  EXPECT(b[0] < 0.8 * a[0] && b[1] < 0.8 * a[1], "asymmetry does not decrease: %.3e -> %.3e, %.3e -> %.3e", a[0], b[0],
         a[1], b[1]);
}

/* ---- gauge loading (docs/registry.md "Reference pressure") ----------------------------------------- */

typedef struct {
  double d[3];      /* max |d_s| over the wall nodes after the last step, and two sample components */
  double pin, pout; /* steps.csv p_inlet, p_outlet (absolute) after the last step */
  double p0d;       /* the outlet's P0d (absolute), 0 without a 0D outlet */
  double *ds;       /* the wall displacement (owned values, caller frees) */
  int nds;
} gauge_run;

/* 4 steps of 5e-4 s on a short tube (direct solver) with the given -s settings. */
static void run_gauge(const char *const *extra, int nextra, gauge_run *out) {
  const char *base[] = {"mesh.length=0.5", "mesh.n_circ=8", "mesh.n_axial=2", "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "output.directory=out_load", "output.log_level=warn",
                        "time.dt=5e-4", "solver.type=direct"};
  const char *sets[32];
  int n = 0;
  for (size_t i = 0; i < sizeof base / sizeof base[0]; i++) sets[n++] = base[i];
  for (int i = 0; i < nextra && n < 32; i++) sets[n++] = extra[i];
  config c;
  CHECK(config_init(NULL, n, sets, &c));
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  fsi_state S;
  solver sv;
  CHECK(fsi_state_create(&P, &S));
  CHECK(solver_create(&P, &sv));
  fsi_flux fx;
  CHECK(fsi_flux_setup(&P, &fx));
  for (int k = 1; k <= 4; k++) {
    solver_newton_result nr;
    CHECK(solver_step(&sv, &S, &nr));
  }
  CHECK(fsi_flux_compute(&P, S.X, &fx));
  out->pin = fx.pmean[fx.inlet], out->pout = fx.pmean[fx.outlet];
  double vals[8] = {0};
  if (fsi_outlets_ncols(&P) > 0 && fsi_outlets_ncols(&P) <= 8) CHECK(fsi_outlets_row(&P, &S, vals));
  out->p0d = vals[0];
  out->nds = P.field[FSI_DS].nowned;
  out->ds = malloc(sizeof(double) * (size_t)(out->nds + 1));
  const double *d = fsi_state_field(&P, S.X, FSI_DS);
  double m = 0;
  for (int i = 0; i < out->nds; i++) out->ds[i] = d[i], m = fmax(m, fabs(d[i]));
  CHECK(util_allreduce_max_double(&m, 1));
  out->d[0] = m;
  fsi_flux_free(&fx);
  solver_free(&sv);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

/* max |a - b| over the wall displacement, all ranks */
static double gauge_diff(const gauge_run *a, const gauge_run *b) {
  double m = 0;
  for (int i = 0; i < a->nds && i < b->nds; i++) m = fmax(m, fabs(a->ds[i] - b->ds[i]));
  CHECK(util_allreduce_max_double(&m, 1));
  return m;
}

/* (1) p = p_ref on every section (the outlet through its own reference_pressure = 0, pressure 0): no load,
 *     d_s = 0 to round-off, and steps.csv reports the absolute p_ref;
 * (2) p_ref + dp (ramped from p_ref) on the inlet and a resistance outlet with pd = p_ref + pd0 against the
 *     absolute run with dp and pd0: the same displacement to the Newton tolerance, p_<name> and P0d higher
 *     by p_ref. p_ref = 100 mmHg, dp = 10 mmHg, pd0 = 2 mmHg;
 * (3) below: a per-boundary reference_pressure = 0 under [fluid] p_ref reads that section's p as gauge. */
static void test_gauge(void) {
  const double mmHg = 1333.22, pref = 100 * mmHg, dp = 10 * mmHg, pd0 = 2 * mmHg;
  char s_pref[64], s_in[64], s_in_abs[64], s_pd[64], s_pd_abs[64];
  snprintf(s_pref, sizeof s_pref, "fluid.reference_pressure=%.17g", pref);
  snprintf(s_in, sizeof s_in, "boundary.inlet.pressure=%.17g", pref + dp);
  snprintf(s_in_abs, sizeof s_in_abs, "boundary.inlet.pressure=%.17g", dp);
  snprintf(s_pd, sizeof s_pd, "boundary.outlet.pd=%.17g", pref + pd0);
  snprintf(s_pd_abs, sizeof s_pd_abs, "boundary.outlet.pd=%.17g", pd0);
  char s_in0[64];
  snprintf(s_in0, sizeof s_in0, "boundary.inlet.pressure=%.17g", pref);
  const char *rest[] = {s_pref, "boundary.inlet.waveform=constant", s_in0, "boundary.outlet.pressure=0",
                        "boundary.outlet.reference_pressure=0"};
  const char *gauge[] = {s_pref, "boundary.inlet.waveform=constant", s_in, "boundary.inlet.ramp=0.001",
                         "boundary.outlet.condition=resistance", "boundary.outlet.r=1000", s_pd};
  const char *absolute[] = {"boundary.inlet.waveform=constant", s_in_abs, "boundary.inlet.ramp=0.001",
                            "boundary.outlet.condition=resistance", "boundary.outlet.r=1000", s_pd_abs};
  /* (3) the per-boundary datum: [fluid] p_ref, the outlet written as gauge (reference_pressure = 0, p = dp/2)
   *     against the absolute run with dp, dp/2: the same loads, so the same displacement */
  char s_out[64];
  snprintf(s_out, sizeof s_out, "boundary.outlet.pressure=%.17g", 0.5 * dp);
  const char *datum[] = {s_pref, "boundary.inlet.waveform=constant", s_in, "boundary.inlet.ramp=0.001", s_out,
                         "boundary.outlet.ramp=0.001", "boundary.outlet.reference_pressure=0"};
  const char *datum_abs[] = {"boundary.inlet.waveform=constant", s_in_abs, "boundary.inlet.ramp=0.001", s_out,
                             "boundary.outlet.ramp=0.001"};
  gauge_run r0, r1, r2, r3, r4;
  run_gauge(rest, 5, &r0);
  run_gauge(gauge, 7, &r1);
  run_gauge(absolute, 6, &r2);
  run_gauge(datum, 7, &r3);
  run_gauge(datum_abs, 5, &r4);
  double dd = gauge_diff(&r1, &r2), dd34 = gauge_diff(&r3, &r4);
  if (util_rank() == 0) {
    printf("gauge: p = p_ref = %g everywhere: max|d_s| = %.3e cm, p_inlet - p_ref = %.3e, p_outlet - p_ref = %.3e\n",
           pref, r0.d[0], r0.pin - pref, r0.pout - pref);
    printf("gauge: p_ref + dp: max|d_s| = %.6e cm, absolute dp: %.6e cm, max|difference| = %.3e (%.2e relative)\n",
           r1.d[0], r2.d[0], dd, dd / r2.d[0]);
    printf("gauge: p_inlet %.6f - %.6f = %.6f (p_ref %.2f), p_outlet difference %.6f, P0d difference %.6f\n", r1.pin,
           r2.pin, r1.pin - r2.pin, pref, r1.pout - r2.pout, r1.p0d - r2.p0d);
  }
  EXPECT(r0.d[0] <= 1e-14, "p = p_ref: max|d_s| = %.3e", r0.d[0]);
  EXPECT(fabs(r0.pin - pref) <= 1e-9 * pref && fabs(r0.pout - pref) <= 1e-9 * pref, "p = p_ref: p_inlet %.17g "
         "p_outlet %.17g, want %.17g", r0.pin, r0.pout, pref);
  EXPECT(r2.d[0] > 1e-6, "the absolute run moves the wall: %.3e", r2.d[0]);
  EXPECT(dd <= 1e-9 * r2.d[0], "gauge and absolute displacements differ by %.3e of %.3e", dd, r2.d[0]);
  EXPECT(fabs(r1.pin - r2.pin - pref) <= 1e-9 * pref && fabs(r1.pout - r2.pout - pref) <= 1e-9 * pref,
         "p_<name> differences %.9g %.9g, want p_ref %.9g", r1.pin - r2.pin, r1.pout - r2.pout, pref);
  EXPECT(fabs(r1.p0d - r2.p0d - pref) <= 1e-9 * pref, "P0d difference %.9g, want %.9g", r1.p0d - r2.p0d, pref);
  if (util_rank() == 0)
    printf("gauge: outlet datum 0 under [fluid] p_ref: max|d_s| = %.6e cm, absolute %.6e cm, max|difference| = %.3e; "
           "p_outlet %.6f - %.6f = %.6f\n", r3.d[0], r4.d[0], dd34, r3.pout, r4.pout, r3.pout - r4.pout);
  EXPECT(r4.d[0] > 1e-6 && dd34 <= 1e-9 * r4.d[0], "outlet datum: displacements differ by %.3e of %.3e", dd34, r4.d[0]);
  EXPECT(fabs(r3.pout - r4.pout - pref) <= 1e-9 * pref, "outlet datum: p_outlet difference %.9g, want p_ref %.9g",
         r3.pout - r4.pout, pref);
  free(r0.ds), free(r1.ds), free(r2.ds), free(r3.ds), free(r4.ds);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "waveform";
  if (!strcmp(mode, "waveform")) test_impulse(), test_ramp(), test_outlet_csv(), test_units();
  else if (!strcmp(mode, "flux")) test_flux();
  else if (!strcmp(mode, "ends")) test_ends();
  else if (!strcmp(mode, "gauge")) test_gauge();
  else if (!strcmp(mode, "ends_refine")) test_ends_refine();
  else {
    fprintf(stderr, "usage: test_load waveform|flux|ends|ends_refine|gauge\n");
    fails++;
  }
  int total = fails;
  util_finalize();
  if (!total) printf("test_load %s: passed\n", mode);
  return total ? 1 : 0;
}
