/* physics tests of the monolithic FSI problem (tests/physics.cmake; docs/verification-physics.md
 * "Physics of the monolithic problem"):
 *   test_physics materials   two-layer tube: the wall elastic energy of d = a (x, y, 0) equals
 *                            sum_k 2 a^2 (mu_k + lambda_k) V_k over the layers (each region uses its own
 *                            (E, nu)); differs from both single-material values; atheroma default
 *   test_physics membrane    checkerboard of two membrane materials on Gamma: the membrane energy of
 *                            d = a (x, y, 0) equals sum_e h_e a^2 E_e / (2 (1 - nu_e^2)) |e|
 *   test_physics totalp      inlet/outlet kind = total_pressure: Jacobian vs central finite differences
 *   test_physics order_wall  BDF1/BDF2 self-convergence of the wall alone under a smooth internal pressure
 *   test_physics order_fsi   BDF1/BDF2 self-convergence of the coupled problem, smooth inlet (sine2
 *                            lasting 2 T_END; env PHYS_T, PHYS_DUR, PHYS_N0, PHYS_DAMP, PHYS_RTOL override)
 *   test_physics energy KIND SCHEME   energy (eq. 25) sequence after a pulse, prints the growth */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fluid.h"
#include "fsi.h"
#include "solver/solver.h"
#include "util/util.h"
#include "lamina_test.h"
#include "fsi_fixture.h" /* begin, end: the state S and solver SV of the problem */
#include "test_must.h"


/* Small tube (L = 1, 8 x n_axial cells) plus up to 8 extra settings. */
static void small_config(config *c, int n_axial, int nextra, const char *const *extra) {
  char ax[32];
  snprintf(ax, sizeof ax, "mesh.n_axial=%d", n_axial);
  const char *sets[20] = {"mesh.length=1", "mesh.n_circ=8", ax, "mesh.n_radial_lumen=1", "mesh.n_radial_layer=1",
                          "output.directory=out_physics", "output.log_level=warn", "solver.type=direct"};
  int n = 8;
  for (int k = 0; k < nextra && n < 20; k++) sets[n++] = extra[k];
  CHECK(config_init(NULL, n, sets, c));
}

/* d_s history level n = a (x, y, 0) at every owned wall node, v = 0; everything else zero. */
static void set_radial_linear(fsi_problem *P, double a) {
  const dof_field *fs = &P->field[FSI_DS];
  for (int i = 0; i < fs->nowned_nodes; i++) {
    const double *x = &fs->owned_xyz[3 * i];
    double *ds = la_vec_data(S.h[FSI_H_DS][0]);
    ds[3 * i] = a * x[0], ds[3 * i + 1] = a * x[1], ds[3 * i + 2] = 0;
  }
  memset(la_vec_data(S.h[FSI_H_VS][0]), 0, sizeof(double) * (size_t)fs->nowned);
}

static double tet_volume(const dof_mesh *dm, int t) {
  const double *x[4];
  for (int a = 0; a < 4; a++) x[a] = &dm->node_xyz[3 * dm->tet_lnode[10 * t + a]];
  double u[3], v[3], w[3];
  for (int c = 0; c < 3; c++) u[c] = x[1][c] - x[0][c], v[c] = x[2][c] - x[0][c], w[c] = x[3][c] - x[0][c];
  return fabs(u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6;
}

/* ---- 1. materials per region ---------------------------------------------------------------------- */
static double wall_energy_of(const char *young, const char *poisson, double V[2], double *expect) {
  const char *ex[] = {"mesh.wall_thickness=0.06,0.04", young, poisson};
  config c;
  small_config(&c, 2, 3, ex);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  const double a = 1e-3;
  set_radial_linear(&P, a);
  double e[5];
  CHECK(fsi_energy(&P, &S, e));
  /* independent: per-layer volumes and the energy density of eps = a diag(1,1,0) */
  double vol[2] = {0, 0};
  for (int t = 0; t < P.dm.ntet; t++) {
    int k = P.dm.tet_region[t] - MESH_REGION_WALL;
    if (P.dm.tet_kind[t] == MESH_KIND_SOLID && (k == 0 || k == 1)) vol[k] += tet_volume(&P.dm, t);
  }
  CHECK(util_allreduce_sum_double(vol, 2));
  *expect = 0;
  for (int k = 0; k < 2; k++) {
    wall_material m;
    CHECK(fsi_registry_wall_material(&P.reg, MESH_REGION_WALL + k, &m));
    *expect += 2 * a * a * (m.mu + m.lambda) * vol[k];
    V[k] = vol[k];
  }
  end(&P);
  return e[2];
}

static void test_materials(void) {
  double V[2], exp2, exp1a, exp1b;
  double e2 = wall_energy_of("wall.young=2e6,8e6", "wall.poisson=0.3,0.45", V, &exp2);
  double e1a = wall_energy_of("wall.young=2e6", "wall.poisson=0.3", V, &exp1a);
  double e1b = wall_energy_of("wall.young=8e6", "wall.poisson=0.45", V, &exp1b);
  if (util_rank() == 0)
    printf("layer volumes %.6e %.6e; wall energy: two layers %.10e (expected %.10e), all E=2e6 %.6e, all "
           "E=8e6 %.6e\n",
           V[0], V[1], e2, exp2, e1a, e1b);
  EXPECT(fabs(e2 - exp2) <= 1e-10 * exp2, "two-layer energy %.12e vs %.12e", e2, exp2);
  EXPECT(fabs(e1a - exp1a) <= 1e-10 * exp1a && fabs(e1b - exp1b) <= 1e-10 * exp1b, "single-material energies");
  EXPECT(e1a < e2 && e2 < e1b, "two-layer energy %.6e not between %.6e and %.6e", e2, e1a, e1b);
  /* atheroma default (paper Table 4) and a missing layer value */
  config c;
  small_config(&c, 2, 0, NULL);
  wall_material m;
  c.wall.n_young = 2, c.wall.young_layer[1] = 7e6;
  /* the registry of a hand-made region table (fsi/registry.h): atheroma and layer 1 have materials */
  mesh_region regs[2] = {{.tag = MESH_REGION_ATHEROMA, .kind = MESH_KIND_SOLID, .name = "atheroma"},
                         {.tag = MESH_REGION_WALL + 1, .kind = MESH_KIND_SOLID, .name = "wall1"}};
  fsi_registry reg;
  CHECK(fsi_registry_build(&c, regs, 2, NULL, 0, &reg));
  CHECK(fsi_registry_wall_material(&reg, MESH_REGION_ATHEROMA, &m));
  EXPECT(m.E == 5.02e6, "atheroma E %g", m.E);
  CHECK(fsi_registry_wall_material(&reg, MESH_REGION_WALL + 1, &m));
  EXPECT(m.E == 7e6, "layer 1 E %g", m.E);
  fsi_registry_free(&reg);
  mesh_region reg2 = {.tag = MESH_REGION_WALL + 2, .kind = MESH_KIND_SOLID, .name = "wall2"};
  EXPECT(fsi_registry_build(&c, &reg2, 1, NULL, 0, &reg) == UTIL_ERR_INPUT, "layer 2 has no young value");
  util_error_clear();
  const char *bad[] = {"mesh.wall_thickness=0.06,0.04", "wall.young=1e6,2e6,3e6"};
  config cb;
  int st = config_init(NULL, 2, bad, &cb);
  EXPECT(st == UTIL_ERR_INPUT, "3 young values for 2 layers accepted");
  util_error_clear();
}

/* ---- 2. membrane materials per triangle ----------------------------------------------------------- */
static void test_membrane(void) {
  const char *ex[] = {"membrane.thickness=0.01"};
  config c;
  small_config(&c, 2, 1, ex);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  membrane_material A, B;
  CHECK(membrane_material_init(2e6, 0.3, 1.0, 0.01, MEMBRANE_PAPER, &A));
  CHECK(membrane_material_init(9e6, 0.45, 1.0, 0.02, MEMBRANE_PAPER, &B));
  const double a = 1e-3;
  double expect[3] = {0, 0, 0}; /* checkerboard, all A, all B */
  for (int e = 0; e < P.dm.niface; e++) {
    const double *x[3];
    for (int k = 0; k < 3; k++) x[k] = &P.dm.node_xyz[3 * P.dm.iface_lnode[6 * e + k]];
    double u[3], v[3], n[3];
    for (int k = 0; k < 3; k++) u[k] = x[1][k] - x[0][k], v[k] = x[2][k] - x[0][k];
    n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
    double area = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    /* facets of the tube have horizontal normals: eps_gamma = a t t^T, energy h/2 E/(1-nu^2) a^2 |e| */
    int which = (int)(P.dm.iface_gid[e] % 2);
    const membrane_material *m = which ? &B : &A;
    expect[0] += 0.5 * m->h * m->E / (1 - m->nu * m->nu) * a * a * area;
    expect[1] += 0.5 * A.h * A.E / (1 - A.nu * A.nu) * a * a * area;
    expect[2] += 0.5 * B.h * B.E / (1 - B.nu * B.nu) * a * a * area;
    P.membrane_tri[e] = *m;
  }
  CHECK(util_allreduce_sum_double(expect, 3));
  set_radial_linear(&P, a);
  double e[5];
  CHECK(fsi_energy(&P, &S, e));
  if (util_rank() == 0)
    printf("membrane energy: checkerboard %.10e (expected %.10e); all A %.6e, all B %.6e\n", e[3], expect[0], expect[1],
           expect[2]);
  EXPECT(fabs(e[3] - expect[0]) <= 1e-9 * expect[0], "checkerboard membrane energy %.12e vs %.12e", e[3], expect[0]);
  EXPECT(expect[1] < e[3] && e[3] < expect[2], "checkerboard not between the uniform energies");
  /* the assembled residual uses the same per-triangle materials: d.R_s(d) = 2 (E_wall + E_membrane)
   * for this static field (dt huge: mass terms ~ 1e-24) on the rows that are not clamped */
  end(&P);
}

/* ---- 3. total-pressure boundary: Jacobian vs finite differences ------------------------------------ */
static double urand(void) { return 2.0 * rand() / RAND_MAX - 1.0; }

static void test_totalp(void) {
  const char *ex[] = {"inlet.kind=total_pressure", "outlet.kind=total_pressure", "outlet.pressure=300"};
  config c;
  small_config(&c, 2, 3, ex);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  P.time = 1e-3;
  CHECK(fsi_problem_update_history(&P, &S));
  srand(5 + util_rank());
  double *x = la_vec_data(S.X);
  for (int i = P.mono.offset[FSI_U]; i < P.mono.offset[FSI_U + 1]; i++) x[i] = 30 * urand();
  la_vec X0, v, Jv, Rp, Rm;
  la_vec *vs[] = {&X0, &v, &Jv, &Rp, &Rm};
  for (int k = 0; k < 5; k++) CHECK(la_vec_create(P.mono.map, vs[k]));
  CHECK(la_vec_copy(X0, S.X));
  CHECK(fsi_assemble(&P, X0, Rp, 1));
  CHECK(solver_jacobian_monolithic(&SV));
  double *vv = la_vec_data(v);
  for (int i = P.mono.offset[FSI_U]; i < P.mono.offset[FSI_U + 1]; i++) vv[i] = urand();
  CHECK(la_mat_apply(SV.J, v, Jv));
  const double eps = 1e-4;
  CHECK(la_vec_axpby(X0, eps, v, 1.0));
  CHECK(fsi_assemble(&P, X0, Rp, 0));
  CHECK(la_vec_axpby(X0, -2 * eps, v, 1.0));
  CHECK(fsi_assemble(&P, X0, Rm, 0));
  CHECK(la_vec_axpby(Rp, -1.0 / (2 * eps), Rm, 1.0 / (2 * eps)));
  CHECK(la_vec_axpby(Rp, -1.0, Jv, 1.0));
  double ne = 0, nj = 0;
  CHECK(la_vec_norm2(Rp, &ne));
  CHECK(la_vec_norm2(Jv, &nj));
  if (util_rank() == 0) printf("total pressure: |Jv - FD|/|Jv| = %.3e\n", ne / nj);
  EXPECT(ne <= 1e-7 * nj, "total-pressure Jacobian FD error %.3e", ne / nj);
  for (int k = 0; k < 5; k++) la_vec_destroy(vs[k]);
  end(&P);
}

/* ---- 4. temporal order ----------------------------------------------------------------------------- */
static double T_END = 4e-3; /* = inlet duration T0: p = A sin^2(pi t / T0) */

/* Smooth interface pressure load of the wall alone: f = p(t) int phi n over Gamma (n fluid -> solid). */
static int wall_load(fsi_problem *P, double p, la_vec f) {
  const dof_mesh *dm = &P->dm;
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(4, &q));
  static fe_tri_p2_table S;
  UTIL_CHECK(la_vec_set(f, 0.0));
  for (int e = 0; e < dm->niface; e++) {
    double xv[3][3], R[18];
    int64_t g[18];
    for (int a = 0; a < 3; a++)
      for (int k = 0; k < 3; k++) xv[a][k] = dm->node_xyz[3 * dm->iface_lnode[6 * e + a] + k];
    UTIL_CHECK(fe_tri_p2_eval(xv, &q, &S));
    fluid_neumann_face(&S, p, R);
    for (int a = 0; a < 6; a++)
      for (int k = 0; k < 3; k++) g[3 * a + k] = dof_field_gid(&P->field[FSI_DS], dm->iface_lnode[6 * e + a], k);
    UTIL_CHECK(la_vec_sum_values(f, 18, g, R));
  }
  UTIL_CHECK(la_vec_assemble(f));
  return UTIL_OK;
}

/* One run to T_END with N steps; the final d_s (and u for the coupled problem) copied to out. */
static void run_to_end(int wall_only, int scheme, int N, double *out_ds, double *out_u, double *wall_time) {
  char dt[64], sch[32];
  snprintf(dt, sizeof dt, "time.dt=%.17g", T_END / N);
  snprintf(sch, sizeof sch, "time.scheme=%s", scheme == 1 ? "bdf1" : "bdf2");
  char dur[64], damp[64];
  snprintf(damp, sizeof damp, "wall.robin_damping=0");
  /* coupled: the sine^2 pulse lasts 2 T_END, so the forcing is smooth over the whole run */
  double dur_f = getenv("PHYS_DUR") ? atof(getenv("PHYS_DUR")) : wall_only ? 1.0 : 2.0;
  snprintf(dur, sizeof dur, "inlet.duration=%.17g", T_END * dur_f);
  /* wall alone: the tube.ini wall (E 3e6, rho 1.2), undamped, amplitude 2e3, T0 = 4 ms: its elastic
   * modes need dt <~ 3e-5 to be in the asymptotic range. Coupled (physics_order_fsi, ~60 s): a slow
   * wall (E/rho 1e4 times smaller, every elastic wave 100 times slower) with an outer damper,
   * amplitude 20, T_END = 4 ms, T0 = 8 ms, 4..32 steps (docs/verification-physics.md). */
  if (!wall_only) snprintf(damp, sizeof damp, "wall.robin_damping=%s", getenv("PHYS_DAMP") ? getenv("PHYS_DAMP") : "600");
  const char *ex[] = {dt, sch, "inlet.type=sine2", dur, wall_only ? "inlet.amplitude=2e3" : "inlet.amplitude=20",
                      wall_only ? "wall.young=3e6" : "wall.young=3e4", wall_only ? "wall.density=1.2" : "wall.density=12",
                      getenv("PHYS_RTOL") ? getenv("PHYS_RTOL") : "newton.reltol=1e-9",
                      getenv("PHYS_ATOL") ? getenv("PHYS_ATOL") : "newton.abstol=1e-14", damp};
  config c;
  small_config(&c, 2, 10, ex);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  la_vec R = NULL, f = NULL, d = NULL;
  la_direct D = NULL;
  int order_built = 0;
  if (wall_only) {
    CHECK(la_vec_create(P.mono.map, &R));
    CHECK(la_vec_create(P.field[FSI_DS].owned, &f));
    CHECK(la_vec_create(P.field[FSI_DS].owned, &d));
  }
  double t0 = util_wtime();
  for (int n = 1; n <= N; n++) {
    int order = scheme == 2 && n > 1 ? 2 : 1;
    P.time = n * c.time.dt;
    CHECK(fsi_problem_set_bdf(&P, order));
    CHECK(fsi_problem_update_history(&P, &S));
    if (!wall_only) {
      solver_newton_result nr;
      CHECK(solver_newton(&SV, S.X, &nr));
    } else {
      /* linear wall: S d = f(t) - R_s(0) (R_s(0): the history terms), clamped rows 0 */
      if (order != order_built) {
        if (D) la_direct_destroy(&D);
        CHECK(la_direct_create(P.blk[FSI_BLK_S].mat, util_size() > 1 ? "MUMPS" : "KLU", &D));
        order_built = order;
      }
      CHECK(la_vec_set(S.X, 0.0));
      CHECK(fsi_assemble(&P, S.X, R, 0));
      CHECK(fsi_mono_get(&P, R, FSI_DS, d));
      CHECK(wall_load(&P, fsi_problem_inlet_pressure(&P, P.time), f));
      CHECK(la_vec_axpby(f, -1.0, d, 1.0));
      double *fv = la_vec_data(f);
      for (int i = 0; i < P.n_dir_s; i++) fv[P.dir_s_lid[i]] = 0;
      CHECK(la_direct_solve(D, f, d));
      CHECK(fsi_mono_set(&P, S.X, FSI_DS, d));
    }
    CHECK(fsi_state_advance(&P, &S));
  }
  *wall_time = util_wtime() - t0;
  memcpy(out_ds, la_vec_data(S.h[FSI_H_DS][0]), sizeof(double) * (size_t)P.field[FSI_DS].nowned);
  if (out_u) memcpy(out_u, la_vec_data(S.h[FSI_H_U][0]), sizeof(double) * (size_t)P.field[FSI_U].nowned);
  if (D) la_direct_destroy(&D);
  if (R) la_vec_destroy(&R), la_vec_destroy(&f), la_vec_destroy(&d);
  end(&P);
}

static double diff_norm(const double *a, const double *b, int n) {
  double s[2] = {0, 0};
  for (int i = 0; i < n; i++) s[0] += (a[i] - b[i]) * (a[i] - b[i]), s[1] += b[i] * b[i];
  TEST_MUST(util_allreduce_sum_double(s, 2));
  return sqrt(s[0]);
}

static void test_order(int wall_only) {
  T_END = 4e-3;
  if (getenv("PHYS_T")) T_END = atof(getenv("PHYS_T"));
  /* sizes: one problem gives the owned counts */
  config c;
  small_config(&c, 2, 0, NULL);
  static fsi_problem P0;
  CHECK(fsi_problem_create(&c, &P0));
  begin(&P0);
  int ns = P0.field[FSI_DS].nowned, nu = P0.field[FSI_U].nowned;
  end(&P0);
  const int N0 = getenv("PHYS_N0") ? atoi(getenv("PHYS_N0")) : wall_only ? 128 : 4, K = 4;
  for (int scheme = 1; scheme <= 2; scheme++) {
    double *ds[4], *u[4], err_d[3], err_u[3], secs = 0;
    for (int k = 0; k < K; k++) {
      ds[k] = malloc(sizeof(double) * (size_t)(ns + 1));
      u[k] = malloc(sizeof(double) * (size_t)(nu + 1));
      double w;
      run_to_end(wall_only, scheme, N0 << k, ds[k], wall_only ? NULL : u[k], &w);
      secs += w;
    }
    for (int k = 0; k + 1 < K; k++) {
      err_d[k] = diff_norm(ds[k], ds[k + 1], ns);
      err_u[k] = wall_only ? 0 : diff_norm(u[k], u[k + 1], nu);
    }
    for (int k = 0; k + 2 < K; k++) {
      double od = log2(err_d[k] / err_d[k + 1]), ou = wall_only ? 0 : log2(err_u[k] / err_u[k + 1]);
      if (util_rank() == 0)
        printf("%s BDF%d: dt %.4e/%.4e/%.4e: |d_s diff| %.4e %.4e order %.3f%s", wall_only ? "wall" : "fsi", scheme,
               T_END / (N0 << k), T_END / (N0 << (k + 1)), T_END / (N0 << (k + 2)), err_d[k], err_d[k + 1], od,
               wall_only ? "\n" : "");
      if (!wall_only && util_rank() == 0) printf("; |u diff| %.4e %.4e order %.3f\n", err_u[k], err_u[k + 1], ou);
      if (scheme == 2 && k == K - 3) {
        EXPECT(od >= 1.9, "BDF2 d_s order %.3f < 1.9", od);
        if (!wall_only) EXPECT(ou >= 1.9, "BDF2 u order %.3f < 1.9", ou);
      }
      if (scheme == 1 && k == K - 3) {
        EXPECT(od >= 0.7 && od <= 1.3, "BDF1 d_s order %.3f not ~1", od); /* pre-asymptotic: 0.79 measured */
        if (!wall_only) EXPECT(ou >= 0.8 && ou <= 1.3, "BDF1 u order %.3f not ~1", ou);
      }
    }
    if (util_rank() == 0) printf("BDF%d: %d runs in %.1f s\n", scheme, K, secs);
    for (int k = 0; k < K; k++) free(ds[k]), free(u[k]);
  }
}

/* ---- 5. energy sequences ----------------------------------------------------------------------------- */
/* BDF2 G-norm E_G^{n+1} = 1/2 [E(X^{n+1}) + E(2 X^{n+1} - X^n)] of the stored history (after
 * fsi_state_advance: X^{n+1} = level n, X^n = level n-1). From (3a - 4b + c).a = 1/2 (|a|^2 + |2a-b|^2 - |b|^2
 * - |2b-c|^2) + 1/2 |a - 2b + c|^2 it does not grow for the linear problem without forcing. */
static void gnorm_energy(fsi_problem *P, double eg[5]) {
  const double *cur[4], *old[4];
  for (int k = 0; k < 4; k++) cur[k] = la_vec_data(S.h[k][0]), old[k] = la_vec_data(S.h[k][1]);
  const int fld[4] = {FSI_U, FSI_DF, FSI_DS, FSI_DS};
  double *ext[4], e1[5], e2[5];
  for (int k = 0; k < 4; k++) {
    int n = P->field[fld[k]].nowned;
    ext[k] = malloc(sizeof(double) * (size_t)(n + 1));
    for (int i = 0; i < n; i++) ext[k][i] = 2 * cur[k][i] - old[k][i];
  }
  CHECK(fsi_energy(P, &S, e1));
  CHECK(fsi_energy_state(P, ext[0], ext[1], ext[2], ext[3], e2));
  for (int k = 0; k < 5; k++) eg[k] = 0.5 * (e1[k] + e2[k]);
  for (int k = 0; k < 4; k++) free(ext[k]);
}

/* The 0D outlets' stored energy 1/2 x.M x of level n (g = 0) or its G-norm 1/2 [E(x^n) + E(2 x^n - x^{n-1})]. */
static double zerod_stored(const fsi_problem *P, int g) {
  double e = 0;
  for (int k = 0; k < P->zd.n; k++) {
    const double *a = S.zd[0] + P->zd.off[k], *b = S.zd[1] + P->zd.off[k];
    double x2[FSI_ZEROD_MAX_STATE] = {0, 0};
    for (int i = 0; i < P->zd.kind[k]->nstate; i++) x2[i] = 2 * a[i] - b[i];
    const fsi_zerod_params *zp = &P->zd.b[k]->zerod;
    e += g ? 0.5 * (fsi_zerod_stored(P->zd.kind[k], zp, 0, a) + fsi_zerod_stored(P->zd.kind[k], zp, 0, x2))
           : fsi_zerod_stored(P->zd.kind[k], zp, 0, a);
  }
  return e;
}

/* outlet_kind normal_stress, total_pressure, or rcr (a 0D outlet with Pd = 0: its stored energy counts, E = E_fsi +
 * 1/2 C Pc^2; it dissipates in its resistors, docs/formulation-fluid.md "0D outlets"). */
static void test_energy(const char *kind, const char *scheme, const char *outlet_kind) {
  char k1[64], k2[64], s1[64];
  int rcr = !strcmp(outlet_kind, "rcr");
  snprintf(k1, sizeof k1, "inlet.kind=%s", kind);
  snprintf(k2, sizeof k2, rcr ? "boundary.outlet.condition=rcr" : "outlet.kind=%s", outlet_kind);
  snprintf(s1, sizeof s1, "time.scheme=%s", scheme);
  const char *ex[] = {k1, k2, s1, "time.dt=5e-4", "inlet.duration=1e-3" /* steps 1, 2 (step load) */, "newton.reltol=1e-10",
                      "newton.abstol=1e-13", "boundary.outlet.rp=500", "boundary.outlet.c=1e-4", "boundary.outlet.rd=2000"};
  config c;
  small_config(&c, 2, rcr ? 10 : 7, ex);
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  begin(&P);
  double prev = 0, prev_g = 0, worst = -1e300, worst_g = -1e300;
  const int N = getenv("PHYS_NSTEPS") ? atoi(getenv("PHYS_NSTEPS")) : 8;
  const double tol_g = 1e-8; /* relative: Newton-tolerance level (measured growth <= 1e-12 or negative) */
  /* tp: the G-norm criterion applies: total-pressure inlet with a total-pressure or 0D outlet */
  int is_bdf1 = !strcmp(scheme, "bdf1"),
      tp = !strcmp(kind, "total_pressure") && (!strcmp(outlet_kind, kind) || rcr);
  for (int n = 1; n <= N; n++) {
    P.time = n * c.time.dt;
    CHECK(fsi_problem_set_bdf(&P, (!is_bdf1 && n > 1) ? 2 : 1));
    CHECK(fsi_problem_update_history(&P, &S));
    solver_newton_result nr;
    CHECK(solver_newton(&SV, S.X, &nr));
    CHECK(fsi_state_advance(&P, &S));
    double e[5], eg[5] = {0, 0, 0, 0, 0};
    CHECK(fsi_energy(&P, &S, e));
    if (!is_bdf1) gnorm_energy(&P, eg);
    e[4] += zerod_stored(&P, 0);
    if (!is_bdf1) eg[4] += zerod_stored(&P, 1);
    double g = n > 1 ? (e[4] - prev) / prev : 0, gg = n > 1 ? (eg[4] - prev_g) / prev_g : 0;
    if (n >= 3 && g > worst) worst = g;
    if (n >= 3 && gg > worst_g) worst_g = gg;
    /* p_in = 0 from step 3 on. BDF1 (backward Euler) dissipates the energy (25) at every step, with
     * either boundary condition. BDF2: the plain energy is not its Lyapunov function, it grows at steps
     * 3-4 right after the discontinuous pulse; its G-norm E_G does not grow from step 3 on with the
     * total-pressure sections (eq. 24); with normal_stress the kinetic energy carried in through the
     * open sections can make it grow (docs/verification-physics.md). */
    if (is_bdf1 && n >= 3) EXPECT(g <= 0, "step %d: energy grows by %+.3e (%s %s)", n, g, kind, scheme);
    if (!is_bdf1 && tp && n >= 3)
      EXPECT(gg <= tol_g, "step %d: BDF2 G-norm energy grows by %+.3e (%s)", n, gg, kind);
    if (util_rank() == 0)
      printf("step %2d E %.9e (fluid %.3e wall kin %.3e el %.3e) growth %+.3e | E_G %.9e growth %+.3e | "
             "Newton %d its |R| %.2e\n",
             n, e[4], e[0], e[1], e[2], g, eg[4], gg, nr.iterations, nr.rfinal);
    prev = e[4], prev_g = eg[4];
  }
  if (util_rank() == 0)
    printf("energy inlet %s outlet %s %s: largest growth from step 3: E %+.3e, E_G %+.3e\n", kind, outlet_kind,
           scheme, worst, is_bdf1 ? 0.0 : worst_g);
  end(&P);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  const char *mode = argc > 1 ? argv[1] : "materials";
  if (!strcmp(mode, "materials")) test_materials();
  else if (!strcmp(mode, "membrane")) test_membrane();
  else if (!strcmp(mode, "totalp")) test_totalp();
  else if (!strcmp(mode, "order_wall")) test_order(1);
  else if (!strcmp(mode, "order_fsi")) test_order(0);
  else if (!strcmp(mode, "energy") && argc > 4) test_energy(argv[2], argv[3], argv[4]);
  else {
    fprintf(stderr, "usage: test_physics materials|membrane|totalp|order_wall|order_fsi|energy KIND SCHEME OUTLET\n");
    fails++;
  }
  int total = fails;
  util_finalize();
  if (!total && util_rank() == 0) printf("test_physics %s: passed\n", mode);
  return total ? 1 : 0;
}
