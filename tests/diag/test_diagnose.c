/* Tests of the failure indicators and the lateral shift (fsi/diagnose.h, docs/running.md "Failure
 * diagnosis", docs/output.md "steps.csv: lateral shift"), on 1 or 2 ranks:
 *
 *   test_diagnose inflow   u = (V, 0, U) on the straight tube: W_inlet = (rho/2) U (U^2 + V^2) A_inlet,
 *                          W_outlet = 0, E = (rho/2) (U^2 + V^2) A L (1e-12); u = (0, 0, -U): the inflow moves
 *                          to the outlet; a flow_rate inlet is not an open section (W = 0)
 *   test_diagnose ale      d_f = 0: J_min = 1; d_f = s x: J_min = (1 + s)^3 (1e-12); one vertex reflected
 *                          through its tet's opposite face: J_min <= 0 in a tet that has that vertex, named by
 *                          its global id and centroid
 *   test_diagnose lateral  the tube axis: a radial displacement eps (x, y, 0) gives lateral_shift 0 (1e-14 eps)
 *                          and an amplitude in [eps R cos(pi/8), eps R] (the polygonal interface's nodes); a
 *                          rigid shift delta (1, 0.5, 0) + an axial part gives |delta (1, 0.5)| (1e-12); a half-sine bending delta sin(pi z / L) e_x gives a shift in
 *                          [cos(pi/10), 1] delta; the section axis (inlet/outlet centroids, as for a Gmsh mesh) and
 *                          the principal axis of the wall nodes are e_z through the axis (1e-12, 1e-9)
 *   test_diagnose hints    solver_diag_failure (solver/diagnosis.c) on prescribed states: nothing found for a
 *                          state at rest; an inflow share dt U / L = 0.167 through the inlet (0.033 at the start)
 *                          named with its backflow keys; a concentrated inflow at one inlet node (share < 10 %)
 *                          named as such with the same keys; an inverted element named before the inflow; a GMRES
 *                          breakdown at 5 x the accepted level named as round-off; a bending that grows from
 *                          0.1 % to 50 % of the inflation over the recorded steps named as a lateral mode */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi/diagnose.h"
#include "fsi/flux.h"
#include "lamina_test.h"
#include "solver/solver.h"
#include "test_must.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const double TB_L = 3.0, TB_R = 0.5, RHO = 1.3;

static void tube(fsi_problem *P, fsi_state *S, const char *extra) {
  const char *sets[] = {"mesh.length=3", "mesh.n_circ=8", "mesh.n_axial=3", "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "mesh.wall_thickness=0.2", "mesh.radius=0.5",
                        "output.log_level=warn", "fluid.density=1.3", extra ? extra : "mesh.refinement=1"};
  config c;
  CHECK(config_init(NULL, 10, sets, &c));
  CHECK(fsi_problem_create(&c, P));
  CHECK(fsi_state_create(P, S));
}

static int boundary_index(const fsi_problem *P, const char *name) {
  for (int i = 0; i < fsi_registry_nboundary(&P->reg); i++)
    if (!strcmp(P->reg.boundary[i].name, name)) return i;
  return -1;
}

/* u = v at every owned u node of X. */
static void set_u(fsi_problem *P, la_vec X, const double v[3]) {
  double *u = fsi_state_field(P, X, FSI_U);
  for (int i = 0; i < P->field[FSI_U].nowned_nodes; i++)
    for (int c = 0; c < 3; c++) u[3 * i + c] = v[c];
}

static void inflow_case(const char *extra) {
  static fsi_problem P;
  fsi_state S;
  tube(&P, &S, extra);
  int in = boundary_index(&P, "inlet"), out = boundary_index(&P, "outlet"), nb = fsi_registry_nboundary(&P.reg);
  EXPECT(in >= 0 && out >= 0, "no inlet/outlet group");
  fsi_flux fx;
  CHECK(fsi_flux_setup(&P, &fx));
  CHECK(fsi_flux_compute(&P, S.X, &fx));
  double A = fx.area[fx.inlet];
  fsi_flux_free(&fx);
  const double U = 3.0, V = 2.0;
  double *W = calloc((size_t)nb, sizeof *W), E = 0;
  set_u(&P, S.X, (double[3]){V, 0, U});
  CHECK(fsi_diag_inflow(&P, S.X, W, &E));
  int flow_rate = extra && strstr(extra, "flow_rate");
  double win = flow_rate ? 0 : 0.5 * RHO * U * (U * U + V * V) * A, e = 0.5 * RHO * (U * U + V * V) * A * TB_L;
  EXPECT(fabs(W[in] - win) <= 1e-12 * (win + 1), "W_inlet %.15g, expected %.15g", W[in], win);
  EXPECT(fabs(W[out]) <= 1e-14, "W_outlet %.3g, expected 0 (outflow)", W[out]);
  EXPECT(fabs(E - e) <= 1e-12 * e, "E %.15g, expected %.15g", E, e);
  set_u(&P, S.X, (double[3]){0, 0, -U});
  CHECK(fsi_diag_inflow(&P, S.X, W, &E));
  double wout = 0.5 * RHO * U * U * U * A;
  EXPECT(fabs(W[out] - wout) <= 1e-12 * wout && fabs(W[in]) <= 1e-14, "reversed: W_outlet %.15g (expected %.15g), "
         "W_inlet %.3g (expected 0)", W[out], wout, W[in]);
  for (int i = 0; i < nb; i++)
    if (i != in && i != out) EXPECT(W[i] == 0, "W of %s = %g (not an open section)", P.reg.boundary[i].name, W[i]);
  if (util_rank() == 0)
    printf("inflow%s: A_inlet %.6f, W_inlet %.6g (expected %.6g), W_outlet reversed %.6g, E %.6g\n",
           flow_rate ? " (flow_rate inlet)" : "", A, win, win, wout, E);
  free(W);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

static void test_inflow(void) {
  inflow_case(NULL);
  inflow_case("boundary.inlet.condition=flow_rate");
}

/* ---- ALE ------------------------------------------------------------------------------------------- */
static void set_df_linear(fsi_problem *P, la_vec X, double s) {
  double *d = fsi_state_field(P, X, FSI_DF);
  const dof_field *f = &P->field[FSI_DF];
  for (int i = 0; i < f->nowned_nodes; i++)
    for (int c = 0; c < 3; c++) d[3 * i + c] = s * f->owned_xyz[3 * i + c];
}

/* Rank 0's first fluid tet: its vertex 0 (x) and the reflection of x through the plane of the other three
 * (*refl), broadcast. */
static void pick_vertex(const fsi_problem *P, double x[3], double refl[3]) {
  double v[6] = {0};
  const dof_mesh *dm = &P->dm;
  for (int t = 0; util_rank() == 0 && t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    const double *p[4];
    for (int a = 0; a < 4; a++) p[a] = &dm->node_xyz[3 * dm->tet_lnode[10 * t + a]];
    double e1[3], e2[3], n[3], w[3];
    for (int c = 0; c < 3; c++) e1[c] = p[2][c] - p[1][c], e2[c] = p[3][c] - p[1][c], w[c] = p[0][c] - p[1][c];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2], h = (w[0] * n[0] + w[1] * n[1] + w[2] * n[2]) / nn;
    for (int c = 0; c < 3; c++) v[c] = p[0][c], v[3 + c] = p[0][c] - 2 * h * n[c];
    break;
  }
  CHECK(util_allreduce_sum_double(v, 6));
  memcpy(x, v, 3 * sizeof *x), memcpy(refl, v + 3, 3 * sizeof *refl);
}

static int same_point(const double *a, const double *b) {
  return fabs(a[0] - b[0]) + fabs(a[1] - b[1]) + fabs(a[2] - b[2]) < 1e-12;
}

static void test_ale(void) {
  static fsi_problem P;
  fsi_state S;
  tube(&P, &S, NULL);
  fsi_diag_ale a;
  CHECK(fsi_diag_ale_min(&P, S.X, &a));
  EXPECT(fabs(a.jmin - 1) <= 1e-14, "d_f = 0: J_min %.17g, expected 1", a.jmin);
  const double s = 0.1;
  set_df_linear(&P, S.X, s);
  CHECK(fsi_diag_ale_min(&P, S.X, &a));
  EXPECT(fabs(a.jmin - pow(1 + s, 3)) <= 1e-12, "d_f = s x: J_min %.17g, expected %.17g", a.jmin, pow(1 + s, 3));
  set_df_linear(&P, S.X, 0);
  double x[3], refl[3];
  pick_vertex(&P, x, refl);
  double *d = fsi_state_field(&P, S.X, FSI_DF);
  const dof_field *f = &P.field[FSI_DF];
  double moved = 0;
  for (int i = 0; i < f->nowned_nodes; i++)
    if (same_point(&f->owned_xyz[3 * i], x))
      for (int c = 0; c < 3; c++) d[3 * i + c] = refl[c] - x[c], moved = 1;
  CHECK(util_allreduce_sum_double(&moved, 1));
  EXPECT(moved == 1, "the vertex is owned %g times", moved);
  CHECK(fsi_diag_ale_min(&P, S.X, &a));
  /* the named tet: on the rank that has it, it has the vertex x and the reported centroid */
  double ok = 0;
  const dof_mesh *dm = &P.dm;
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_gid[t] != a.tet_gid) continue;
    double c[3] = {0, 0, 0};
    int has = 0;
    for (int k = 0; k < 4; k++) {
      const double *p = &dm->node_xyz[3 * dm->tet_lnode[10 * t + k]];
      has |= same_point(p, x);
      for (int j = 0; j < 3; j++) c[j] += 0.25 * p[j];
    }
    ok = has && same_point(c, a.centroid) && dm->tet_kind[t] == MESH_KIND_FLUID;
  }
  CHECK(util_allreduce_max_double(&ok, 1));
  EXPECT(a.jmin <= 0, "reflected vertex: J_min %.6g, expected <= 0", a.jmin);
  EXPECT(ok == 1, "the named tet %lld (centroid %g %g %g) does not have the moved vertex (%g %g %g)",
         (long long)a.tet_gid, a.centroid[0], a.centroid[1], a.centroid[2], x[0], x[1], x[2]);
  const fsi_registry_region_info *reg = fsi_registry_region(&P.reg, a.region_tag);
  EXPECT(reg && !strcmp(reg->name, "fluid"), "region %s", reg ? reg->name : "?");
  if (util_rank() == 0)
    printf("ale: J_min identity 1, s x %.15g; reflected vertex (%.4g %.4g %.4g): J_min %.4g in tet %lld\n",
           pow(1 + s, 3), x[0], x[1], x[2], a.jmin, (long long)a.tet_gid);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

/* ---- lateral shift ----------------------------------------------------------------------------------- */
typedef void (*disp_fn)(const double x[3], double d[3], double amp);
static void radial(const double x[3], double d[3], double e) { d[0] = e * x[0], d[1] = e * x[1], d[2] = 0; }
static void rigid(const double x[3], double d[3], double e) { d[0] = e, d[1] = 0.5 * e, d[2] = 3 * e * x[2]; }
static void bend(const double x[3], double d[3], double e) { d[0] = e * sin(M_PI * x[2] / TB_L), d[1] = d[2] = 0; }

static void lateral_of(fsi_problem *P, fsi_state *S, const fsi_diag_axis *ax, disp_fn fn, double e, double *shift,
                       double *amp) {
  double *d = fsi_state_field(P, S->X, FSI_DS);
  const dof_field *f = &P->field[FSI_DS];
  for (int i = 0; i < f->nowned_nodes; i++) fn(&f->owned_xyz[3 * i], &d[3 * i], e);
  CHECK(fsi_diag_lateral(P, ax, d, shift, amp));
}

static void expect_axis_z(const fsi_diag_axis *ax, double tol, const char *what) {
  double off = hypot(ax->x0[0], ax->x0[1]), dev = hypot(ax->a[0], ax->a[1]) + fabs(fabs(ax->a[2]) - 1);
  EXPECT(off <= tol && dev <= tol, "%s axis: point (%g %g %g), direction (%g %g %g)", what, ax->x0[0], ax->x0[1],
         ax->x0[2], ax->a[0], ax->a[1], ax->a[2]);
  EXPECT(fabs(ax->smax - ax->smin - TB_L) <= 1e-9, "%s axis: extent %g .. %g, expected length %g", what, ax->smin,
         ax->smax, TB_L);
}

static void test_lateral(void) {
  static fsi_problem P;
  fsi_state S;
  tube(&P, &S, NULL);
  fsi_diag_axis ax;
  CHECK(fsi_diag_axis_setup(&P, &ax));
  EXPECT(ax.from == FSI_DIAG_AXIS_TUBE, "generated tube: axis kind %d", ax.from);
  expect_axis_z(&ax, 0, "tube");
  double shift, amp;
  const double eps = 1e-3, delta = 2e-3;
  lateral_of(&P, &S, &ax, radial, eps, &shift, &amp);
  /* the interface nodes lie at r = R (vertices, circumferential edges) and R cos(pi / 8) (facet midpoints) */
  EXPECT(shift <= 1e-14 * eps && amp >= eps * TB_R * cos(M_PI / 8) && amp <= eps * TB_R * (1 + 1e-12),
         "radial: shift %.3g (expected 0), amplitude %.6g", shift, amp);
  double r0 = shift, a0 = amp;
  lateral_of(&P, &S, &ax, rigid, delta, &shift, &amp);
  double want = delta * hypot(1, 0.5);
  EXPECT(fabs(shift - want) <= 1e-12 * want, "rigid: shift %.15g, expected %.15g", shift, want);
  double r1 = shift;
  lateral_of(&P, &S, &ax, bend, delta, &shift, &amp);
  EXPECT(shift >= cos(M_PI / 10) * delta && shift <= delta * (1 + 1e-12), "bending: shift %.6g, expected in [%.6g, %.6g]",
         shift, cos(M_PI / 10) * delta, delta);
  /* the other two axis definitions (a Gmsh mesh): through the section centroids, and the principal axis */
  P.cfg.mesh.type = CONFIG_MESH_GMSH;
  fsi_diag_axis ag, ap;
  CHECK(fsi_diag_axis_setup(&P, &ag));
  EXPECT(ag.from == FSI_DIAG_AXIS_SECTIONS, "gmsh: axis kind %d", ag.from);
  expect_axis_z(&ag, 1e-12, "sections");
  int in = boundary_index(&P, "inlet");
  snprintf(P.reg.boundary[in].name, sizeof P.reg.boundary[in].name, "inflow");
  CHECK(fsi_diag_axis_setup(&P, &ap));
  EXPECT(ap.from == FSI_DIAG_AXIS_PRINCIPAL, "no inlet: axis kind %d", ap.from);
  expect_axis_z(&ap, 1e-9, "principal");
  double rg;
  lateral_of(&P, &S, &ag, radial, eps, &rg, &amp);
  EXPECT(rg <= 1e-12 * eps, "radial, section axis: shift %.3g", rg);
  if (util_rank() == 0)
    printf("lateral: radial shift %.3g (amplitude %.6g), rigid %.15g (expected %.15g), half-sine %.6g of delta %g; "
           "section axis radial %.3g\n", r0, a0, r1, want, shift, delta, rg);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

/* ---- the hints of solver_diag_failure -------------------------------------------------------------- */
static void bend_plus_radial(fsi_problem *P, double *d, double eps, double bend_frac) {
  const dof_field *f = &P->field[FSI_DS];
  for (int i = 0; i < f->nowned_nodes; i++) {
    const double *x = &f->owned_xyz[3 * i];
    radial(x, &d[3 * i], eps);
    d[3 * i] += bend_frac * eps * sin(M_PI * x[2] / TB_L);
  }
}

static void expect_kind(const solver_diagnosis *d, int kind, const char *text, const char *what) {
  EXPECT(d->kind == kind && (!text || strstr(d->text, text)), "%s: kind %d (expected %d), text '%s' (expected '%s')",
         what, d->kind, kind, d->text, text ? text : "");
  if (util_rank() == 0) printf("hints: %s: kind %d: %.200s\n", what, d->kind, d->text);
}

static void test_hints(void) {
  static fsi_problem P;
  fsi_state S, S0;
  tube(&P, &S, "mesh.refinement=3"); /* 24 facets: a section fine enough for a one-node inflow mode */
  CHECK(fsi_state_create(&P, &S0));
  solver sv;
  CHECK(solver_create(&P, &sv));
  solver_newton_result nr;
  memset(&nr, 0, sizeof nr);
  nr.failure = SOLVER_FAIL_NEWTON, nr.rho_floor = 1000 * 2.220446049250313e-16;
  solver_diagnosis d;
  const double dt = 0.1;
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_NONE, "", "at rest");
  set_u(&P, S0.X, (double[3]){0, 0, 1});
  set_u(&P, S.X, (double[3]){0, 0, 5});
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_INFLOW, "inflow through [boundary inlet]: 17 % of the fluid kinetic energy", "inflow");
  EXPECT(fabs(d.share - dt * 5 / TB_L) <= 1e-12, "share %.15g, expected %.15g", d.share, dt * 5 / TB_L);
  EXPECT(strstr(d.text, "raise [boundary inlet] backflow_gradient (now 0.01, default 0.01)") &&
         strstr(d.text, "[boundary inlet] backflow = 1 (now 0)") && strstr(d.text, "3.3 % at the start"),
         "inflow text: %s", d.text);
  /* a concentrated inflow: u = (0, 0, 1) and, at one inlet node off the axis, (20, 0, 50); dt small enough that
   * the share stays below 10 % */
  set_u(&P, S.X, (double[3]){0, 0, 1});
  double *u = fsi_state_field(&P, S.X, FSI_U), who = -1;
  const dof_field *fu = &P.field[FSI_U];
  int cand = -1;
  for (int i = 0; i < fu->nowned_nodes && cand < 0; i++) {
    const double *x = &fu->owned_xyz[3 * i];
    if (x[2] == 0 && hypot(x[0], x[1]) > 0.1 && hypot(x[0], x[1]) < 0.4) cand = i;
  }
  if (cand >= 0) who = util_rank();
  CHECK(util_allreduce_max_double(&who, 1));
  if (who == util_rank()) u[3 * cand] = 20, u[3 * cand + 2] = 50;
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, 1e-4, &d));
  expect_kind(&d, SOLVER_DIAG_INFLOW, "concentrated inflow through [boundary inlet]", "concentrated inflow");
  EXPECT(d.share < 0.1 && strstr(d.text, "raise [boundary inlet] backflow_gradient"), "share %g, text %s", d.share,
         d.text);
  set_df_linear(&P, S.X, -2); /* J = -1 everywhere */
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_ALE_INVERTED, "is inverted (J = -1)", "inverted ALE before inflow");
  set_df_linear(&P, S.X, 0);
  set_u(&P, S.X, (double[3]){0, 0, 0});
  nr.failure = SOLVER_FAIL_BREAKDOWN, nr.worst_rho = 5 * 100 * nr.rho_floor;
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_ROUNDOFF, "GMRES broke down at round-off", "breakdown at round-off");
  nr.worst_rho = 1e-3;
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_NONE, "", "breakdown far from round-off");
  /* four completed steps with an inflation and a 0.1 % bending, then a failed iterate bent by 50 % */
  set_u(&P, S0.X, (double[3]){0, 0, 0});
  for (int k = 1; k <= 4; k++) {
    double shift;
    bend_plus_radial(&P, la_vec_data(S.h[FSI_H_DS][0]), 1e-3 * k, 1e-3);
    CHECK(solver_diag_step(&sv, &S, &shift));
  }
  EXPECT(sv.diag_nhist == SOLVER_DIAG_HIST, "history %d", sv.diag_nhist);
  nr.failure = SOLVER_FAIL_NEWTON;
  bend_plus_radial(&P, fsi_state_field(&P, S.X, FSI_DS), 5e-3, 0.5);
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_LATERAL, "a lateral mode of the wall grows", "growing bending");
  bend_plus_radial(&P, fsi_state_field(&P, S.X, FSI_DS), 5e-3, 1e-3);
  CHECK(solver_diag_failure(&sv, &S, &S0, &nr, dt, &d));
  expect_kind(&d, SOLVER_DIAG_NONE, "", "steady 0.1 % bending");
  solver_free(&sv);
  fsi_state_free(&S0);
  fsi_state_free(&S);
  fsi_problem_free(&P);
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: test_diagnose inflow|ale|lateral|hints\n");
    return 2;
  }
  CHECK(util_init(&argc, &argv));
  setvbuf(stdout, NULL, _IOLBF, 0);
  if (!strcmp(argv[1], "inflow")) test_inflow();
  else if (!strcmp(argv[1], "ale")) test_ale();
  else if (!strcmp(argv[1], "lateral")) test_lateral();
  else if (!strcmp(argv[1], "hints")) test_hints();
  else EXPECT(0, "unknown mode %s", argv[1]);
  int total = fails;
  util_finalize();
  if (total == 0) printf("test_diagnose %s: passed\n", argv[1]);
  return total ? 1 : 0;
}
