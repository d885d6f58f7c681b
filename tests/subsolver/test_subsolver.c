/* Sub-solver interface (precond/subsolver.h, docs/facsi.md "Sub-solvers") on the S, G, F^-like and S_p-like
 * blocks of a small tube, on 1, 2 and 3 ranks:
 *   - every kind allowed for S and G against the gathered Cholesky solve: the exact kinds to 1e-10, the others
 *     as GMRES preconditioners (iterations bounded, solution equal to the exact one to the GMRES tolerance);
 *   - the fluid blocks with hypre and ml as GMRES preconditioners of F (momentum) and of a scalar block;
 *   - an unknown kind, a kind not allowed for a block, an unknown option and a bad value refused, naming
 *     the allowed ones; a kind registered from outside the registry is found and used; a duplicate refused;
 *   - `auto` picks cholesky_schur on a small estimate and few ranks, hypre on many ranks or a large estimate;
 *   - [facsi] BLOCK.KIND.OPTION keys parsed, printed and reloaded, a bad block refused. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "facsi.h"
#include "fsi/memcheck.h"
#include "io/config.h"
#include "solver/solver.h"
#include "subsolver.h"
#include "util/util.h"
#include "lamina_test.h"

_Static_assert(FSI_MEM_AUTO_EXACT_RANKS == FACSI_AUTO_MAX_RANKS,
               "fsi/memcheck.h counts auto as cholesky_schur up to the rank count precond/subsolver.h uses");

static void fill(la_vec v, uint64_t seed) {
  double *x = la_vec_data(v);
  for (int i = 0; i < la_vec_local_size(v); i++) x[i] = sin(0.37 * (double)(i + 1) + (double)seed + 13.0 * util_rank());
}

static double rel_err(la_vec a, la_vec b, la_vec t) {
  double nd, nb;
  CHECK(la_vec_copy(t, a));
  CHECK(la_vec_axpby(t, -1.0, b, 1.0));
  CHECK(la_vec_norm2(t, &nd));
  CHECK(la_vec_norm2(b, &nb));
  return nd / (nb > 0 ? nb : 1);
}

/* Four vectors on map m (right-hand side, reference, solution, scratch). */
static void vecs4(la_map m, la_vec *a, la_vec *b, la_vec *c, la_vec *d) {
  CHECK(la_vec_create(m, a));
  CHECK(la_vec_create(m, b));
  CHECK(la_vec_create(m, c));
  CHECK(la_vec_create(m, d));
}

static int sub_apply_cb(void *ctx, la_vec x, la_vec y) { return facsi_sub_apply(ctx, x, y); }

/* y = A^-1 b by kind on block `block`: exact kinds applied once, the others inside GMRES (1e-6). Returns
 * the GMRES iterations (0 for a direct application). */
static int solve_with(const char *kind, int block, la_mat a, const double *coords, la_vec b, la_vec y) {
  facsi_sub_block sb = {.block = block, .a = a, .pde_equations = block == FACSI_SUB_SCHUR ? 1 : 3,
                        .coords = coords, .scalar_components = block == FACSI_SUB_GEOMETRY ? 3 : 0,
                        .direct = util_size() == 1 ? "UMFPACK" : "KLU"};
  facsi_sub_opts none = {0};
  facsi_sub *s;
  CHECK(facsi_sub_create(kind, &sb, &none, &s));
  int its = 0;
  if (facsi_sub_kind_of(s)->exact && !(util_size() > 1 && !strcmp(kind, "cholesky_local"))) {
    CHECK(facsi_sub_apply(s, b, y));
  } else {
    la_gmres_params gp;
    la_gmres_params_default(&gp);
    gp.rtol = 1e-6; /* S mixes identity rows with entries ~rho/dt^2: AztecOO loses the true residual below */
    gp.max_iters = 300;
    la_gmres_result r;
    CHECK(la_vec_set(y, 0.0));
    CHECK(la_gmres_solve(a, NULL, NULL, NULL, NULL, sub_apply_cb, s, b, y, &gp, &r));
    /* AztecOO may stop at its loss-of-precision test on S (identity rows next to entries ~rho/dt^2): the
     * callers assert the error against the exact solve instead of the status */
    EXPECT(r.converged || r.status == LA_GMRES_LOSS, "%s on %s: GMRES stopped (status %d, %d iterations, %.2e)", kind,
           facsi_sub_block_name(block), r.status, r.iterations, r.residual);
    its = r.iterations;
  }
  facsi_sub_destroy(&s);
  return its;
}

/* Every S/G kind against the gathered Cholesky solve. Iteration bounds to 1e-6 on this coarse tube (a kind
 * that stops reducing the error or loses its coarse space fails them); cholesky_local only on 1 rank, where
 * it is exact (on more ranks it is block Jacobi, covered by test_facsi's not-exact check). */
static void test_spd_kinds(la_mat A, int block, const double *coords) {
  la_map m = la_mat_row_map(A);
  la_vec b, ref, y, t;
  vecs4(m, &b, &ref, &y, &t);
  fill(b, (uint64_t)block);
  (void)solve_with("cholesky", block, A, coords, b, ref);
  const char *kinds[] = {"exact", "cholesky_schur", "cholesky_local", "hypre", "ml"};
  for (int k = 0; k < 5; k++) {
    if (util_size() > 1 && !strcmp(kinds[k], "cholesky_local")) continue;
    int its = solve_with(kinds[k], block, A, coords, b, y);
    double e = rel_err(y, ref, t);
    int bound = block == FACSI_SUB_STRUCTURE ? 80 : 12;
    if (!strcmp(kinds[k], "ml")) bound = block == FACSI_SUB_STRUCTURE ? 80 : 20; /* grows with the ranks */
    if (util_rank() == 0)
      printf("%s on %d rank(s): %-15s GMRES %3d, |y - y_cholesky| / |y| = %.2e\n", facsi_sub_block_name(block),
             util_size(), kinds[k], its, e);
    EXPECT(e < (its ? 1e-5 : 1e-10), "%s on %s: error %.2e", kinds[k], facsi_sub_block_name(block), e);
    EXPECT(its <= bound, "%s on %s: %d GMRES iterations > %d", kinds[k], facsi_sub_block_name(block), its, bound);
  }
  la_vec_destroy(&b), la_vec_destroy(&ref), la_vec_destroy(&y), la_vec_destroy(&t);
}

/* The momentum block F (non-symmetric) with hypre and ml, against the direct solve. */
static void test_momentum(la_mat F) {
  la_map m = la_mat_row_map(F);
  la_vec b, ref, y, t;
  vecs4(m, &b, &ref, &y, &t);
  fill(b, 5);
  (void)solve_with("exact", FACSI_SUB_MOMENTUM, F, NULL, b, ref);
  const char *kinds[] = {"hypre", "ml"};
  for (int k = 0; k < 2; k++) {
    int its = solve_with(kinds[k], FACSI_SUB_MOMENTUM, F, NULL, b, y);
    double e = rel_err(y, ref, t);
    if (util_rank() == 0) printf("momentum on %d rank(s): %-6s GMRES %3d, error %.2e\n", util_size(), kinds[k], its, e);
    EXPECT(e < 1e-5 && its <= 40, "%s on momentum: %d iterations, error %.2e", kinds[k], its, e);
  }
  la_vec_destroy(&b), la_vec_destroy(&ref), la_vec_destroy(&y), la_vec_destroy(&t);
}

/* An external kind: y = x / diag (Jacobi), registered from here. */
typedef struct { la_vec d; } jac_state;
static int jac_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **state) {
  (void)o;
  jac_state *j = calloc(1, sizeof *j);
  if (!j) return UTIL_ERROR(UTIL_ERR_MEMORY, "no memory");
  UTIL_CHECK(la_vec_create(la_mat_row_map(b->a), &j->d));
  UTIL_CHECK(la_mat_get_diagonal(b->a, j->d));
  UTIL_CHECK(la_vec_reciprocal(j->d, j->d));
  *state = j;
  return UTIL_OK;
}
static int jac_apply(void *s, la_vec x, la_vec y) { return la_vec_pointwise_mult(y, ((jac_state *)s)->d, x); }
static void jac_destroy(void *s) {
  jac_state *j = s;
  la_vec_destroy(&j->d);
  free(j);
}
static const facsi_sub_option JAC_OPTS[] = {{"omega", FACSI_SUB_OPT_DOUBLE, "1", 0, 2, NULL, "damping", {0}}};
static const facsi_sub_kind JAC = {.name = "test_jacobi", .doc = "diagonal (test)", .blocks = FACSI_SUB_ALL_BLOCKS,
                                   .options = JAC_OPTS, .noptions = 1, .create = jac_create, .apply = jac_apply,
                                   .destroy = jac_destroy};

static int refused_with(int st, const char *word) {
  return st == UTIL_ERR_INPUT && strstr(util_error_message(), word) != NULL;
}

static void test_registry(la_mat G) {
  facsi_sub_opts o = {0};
  EXPECT(refused_with(facsi_sub_check(FACSI_SUB_STRUCTURE, "hypr", &o), "cholesky_schur"), "unknown kind: %s",
         util_error_message());
  EXPECT(refused_with(facsi_sub_check(FACSI_SUB_MOMENTUM, "cholesky", &o), "hypre"), "cholesky for F: %s",
         util_error_message());
  EXPECT(facsi_sub_check(FACSI_SUB_SCHUR, "auto", &o) == UTIL_OK, "auto for S_p refused: %s", util_error_message());
  o.n = 1;
  snprintf(o.name[0], sizeof o.name[0], "cycles"); /* with auto an option names its kind */
  snprintf(o.value[0], sizeof o.value[0], "2");
  EXPECT(refused_with(facsi_sub_check(FACSI_SUB_STRUCTURE, "auto", &o), "KIND"), "auto, bare option: %s",
         util_error_message());
  snprintf(o.name[0], sizeof o.name[0], "hypre.cycles");
  EXPECT(facsi_sub_check(FACSI_SUB_STRUCTURE, "auto", &o) == UTIL_OK, "auto, hypre.cycles: %s", util_error_message());
  facsi_sub_opts sel;
  facsi_sub_opts_for(&o, "hypre", &sel);
  EXPECT(sel.n == 1 && !strcmp(sel.name[0], "cycles"), "hypre's options: %d", sel.n);
  facsi_sub_opts_for(&o, "cholesky_schur", &sel);
  EXPECT(sel.n == 0, "cholesky_schur's options: %d", sel.n);
  snprintf(o.name[0], sizeof o.name[0], "cholesky.cycles");
  EXPECT(refused_with(facsi_sub_check(FACSI_SUB_STRUCTURE, "auto", &o), "(none)"), "cholesky.cycles: %s",
         util_error_message());
  snprintf(o.name[0], sizeof o.name[0], "strong_treshold");
  snprintf(o.value[0], sizeof o.value[0], "0.5");
  EXPECT(refused_with(facsi_sub_check(FACSI_SUB_STRUCTURE, "hypre", &o), "strong_threshold"), "unknown option: %s",
         util_error_message());
  snprintf(o.name[0], sizeof o.name[0], "cycles");
  snprintf(o.value[0], sizeof o.value[0], "2.5");
  EXPECT(refused_with(facsi_sub_check(FACSI_SUB_STRUCTURE, "hypre", &o), "integer"), "bad value: %s",
         util_error_message());
  snprintf(o.value[0], sizeof o.value[0], "3");
  EXPECT(facsi_sub_check(FACSI_SUB_STRUCTURE, "hypre", &o) == UTIL_OK, "cycles = 3 refused");
  EXPECT(facsi_sub_find("test_jacobi") == NULL, "not registered yet");
  EXPECT(facsi_sub_register(&JAC) == UTIL_OK, "register: %s", util_error_message());
  EXPECT(refused_with(facsi_sub_register(&JAC), "exists"), "duplicate: %s", util_error_message());
  FILE *f = tmpfile(); /* the registry listing names every kind with its options and defaults */
  char listing[8192] = "";
  if (f) {
    facsi_sub_print_registry(f);
    rewind(f);
    size_t len = fread(listing, 1, sizeof listing - 1, f);
    listing[len] = '\0';
    fclose(f);
  }
  EXPECT(strstr(listing, "BLOCK.hypre.strong_threshold = 0.5 (structure: 0.8)") && strstr(listing, "test_jacobi:") &&
             strstr(listing, "BLOCK.ml.type = sa (momentum: nssa)"),
         "registry listing: %.300s", listing);
  char names[512];
  facsi_sub_list_names(FACSI_SUB_GEOMETRY, names, sizeof names);
  EXPECT(strstr(names, "test_jacobi") && strstr(names, "auto") && strstr(names, "hypre"), "names: %s", names);
  /* the external kind inside GMRES on G */
  la_map m = la_mat_row_map(G);
  la_vec b, y;
  CHECK(la_vec_create(m, &b));
  CHECK(la_vec_create(m, &y));
  fill(b, 9);
  int its = solve_with("test_jacobi", FACSI_SUB_GEOMETRY, G, NULL, b, y);
  EXPECT(its > 0, "external kind: %d iterations", its);
  la_vec_destroy(&b), la_vec_destroy(&y);
}

static void test_auto(void) {
  char why[256];
  facsi_auto_input in = {.block = FACSI_SUB_STRUCTURE, .nranks = 2, .nglobal = 100000, .node_memory_bytes = 24e9};
  EXPECT(!strcmp(facsi_sub_resolve(&in, why, sizeof why), "cholesky_schur"), "small, 2 ranks: %s", why);
  in.nranks = 1;
  EXPECT(!strcmp(facsi_sub_resolve(&in, why, sizeof why), "cholesky_schur"), "small, 1 rank: %s", why);
  in.nranks = FACSI_AUTO_MAX_RANKS + 1;
  EXPECT(!strcmp(facsi_sub_resolve(&in, why, sizeof why), "hypre") && strstr(why, "ranks"), "3 ranks: %s", why);
  in.nranks = 2;
  in.nglobal = 30000000; /* the estimate grows past a quarter of 24 GB */
  EXPECT(facsi_auto_rank0_bytes(&in) > FACSI_AUTO_MEMORY_FRACTION * 24e9, "estimate %.3g", facsi_auto_rank0_bytes(&in));
  EXPECT(!strcmp(facsi_sub_resolve(&in, why, sizeof why), "hypre") && strstr(why, "exceeds"), "large: %s", why);
  in.node_memory_bytes = 0; /* unknown memory: not limiting */
  EXPECT(!strcmp(facsi_sub_resolve(&in, why, sizeof why), "cholesky_schur"), "unknown memory: %s", why);
  for (int b = FACSI_SUB_MOMENTUM; b <= FACSI_SUB_SCHUR; b++) { /* fluid blocks: ml on one node, hypre beyond */
    facsi_auto_input f = {.block = b, .nranks = 2, .nglobal = 30000000, .node_memory_bytes = 24e9};
    EXPECT(!strcmp(facsi_sub_resolve(&f, why, sizeof why), "ml"), "%s on 2 ranks: %s", facsi_sub_block_name(b), why);
    f.nranks = 3;
    EXPECT(!strcmp(facsi_sub_resolve(&f, why, sizeof why), "hypre"), "%s on 3 ranks: %s", facsi_sub_block_name(b), why);
  }
}

/* fsi/memcheck.c counts rank 0's serial factor with the fit of facsi_auto_rank0_bytes: the two agree. */
static void test_memcheck_agrees(void) {
  config c;
  config_defaults(&c);
  snprintf(c.facsi.structure.solver, sizeof c.facsi.structure.solver, "cholesky_schur");
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh(2e5, 1e6, 0.0, 16, 16, FSI_MEM_BYTES_PER_DOF, &e); /* all solid: the rows of S */
  fsi_mem_add_rank0(&c, 16, &e);
  facsi_auto_input in = {.block = FACSI_SUB_STRUCTURE, .nranks = 16, .nglobal = (int64_t)e.solid_dofs};
  double want = facsi_auto_rank0_bytes(&in);
  EXPECT(fabs(e.rank0_bytes - want) <= 1e-6 * want, "memcheck %.6g against auto %.6g bytes", e.rank0_bytes, want);
  fsi_mem_estimate d;
  fsi_mem_estimate_mesh(2e5, 1e6, 0.0, 2, 2, FSI_MEM_BYTES_PER_DOF, &d);
  fsi_mem_add_rank0(&c, 2, &d); /* on 2 ranks cholesky_schur is counted by FSI_MEM_SCHUR_FACTOR instead */
  EXPECT(d.rank0_bytes == 0, "2 ranks: %.3g", d.rank0_bytes);
}

static void test_config_options(void) {
  config c;
  const char *sets[] = {"facsi.structure_solver=hypre", "facsi.structure.hypre.strong_threshold=0.7",
                        "facsi.structure.hypre.strong_threshold=0.6", "facsi.geometry.ml.sweeps=3"};
  CHECK(config_init(NULL, 4, sets, &c));
  EXPECT(c.facsi.nopt == 2 && !strcmp(c.facsi.opt[0].value, "0.6"), "%d options, first %s", c.facsi.nopt,
         c.facsi.opt[0].value);
  facsi_params p;
  CHECK(solver_facsi_params(&c, &p)); /* geometry.ml.sweeps is valid but unused (geometry = auto): a warning */
  EXPECT(p.structure.opts.n == 1 && !strcmp(p.structure.opts.name[0], "hypre.strong_threshold"), "structure options %d",
         p.structure.opts.n);
  EXPECT(!strcmp(p.momentum.kind, "auto") && p.momentum.opts.n == 7 && !strncmp(p.momentum.opts.name[0], "ml.", 3),
         "momentum: %s with %d legacy ML options",
         p.momentum.kind, p.momentum.opts.n);
  config bad;
  EXPECT(config_set(&c, "facsi.wall.hypre.cycles=2") == UTIL_ERR_INPUT && strstr(util_error_message(), "structure"),
         "bad block: %s", util_error_message());
  const char *bad_opt[] = {"facsi.structure.hypre.cycle=2"};
  CHECK(config_init(NULL, 1, bad_opt, &bad));
  EXPECT(refused_with(solver_facsi_params(&bad, &p), "cycles"), "unknown option: %s", util_error_message());
  const char *bad_kind[] = {"facsi.geometry_solver=boomer"};
  CHECK(config_init(NULL, 1, bad_kind, &bad));
  EXPECT(refused_with(solver_facsi_params(&bad, &p), "hypre"), "unknown kind: %s", util_error_message());
  /* print and reload */
  if (util_rank() == 0) {
    FILE *f = fopen("subsolver_print.ini", "w");
    EXPECT(f && config_print(&c, f) == 0, "print");
    if (f) fclose(f);
    config r;
    EXPECT(config_load("subsolver_print.ini", &r) == 0 && r.facsi.nopt == 2 && !strcmp(r.facsi.opt[0].value, "0.6"),
           "reload: %s", util_error_message());
  }
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  util_log_set_level(UTIL_LOG_WARN);
  const char *sets[] = {"mesh.n_circ=8", "mesh.n_axial=3", "mesh.n_radial_lumen=1", "mesh.n_radial_layer=2",
                        "mesh.length=1.5", "time.scheme=bdf1", "output.log_level=warn"};
  config c;
  CHECK(config_init(NULL, (int)(sizeof sets / sizeof sets[0]), sets, &c));
  fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  fsi_state S;
  solver SV;
  CHECK(fsi_state_create(&P, &S));
  CHECK(solver_create(&P, &SV));
  facsi_system sys;
  int *lid;
  int64_t *gid;
  CHECK(solver_block_system(&P, &sys, &lid, &gid));
  P.time = c.time.dt;
  CHECK(fsi_problem_update_history(&P, &S));
  CHECK(fsi_assemble(&P, S.X, NULL, 1));
  test_spd_kinds(sys.block[FACSI_BLK_S], FACSI_SUB_STRUCTURE, sys.structure_coords);
  test_spd_kinds(sys.block[FACSI_BLK_G], FACSI_SUB_GEOMETRY, NULL);
  test_momentum(sys.block[FACSI_BLK_F]);
  test_registry(sys.block[FACSI_BLK_G]);
  test_auto();
  test_memcheck_agrees();
  test_config_options();
  free(lid), free(gid);
  solver_free(&SV);
  fsi_state_free(&S);
  fsi_problem_free(&P);
  if (util_rank() == 0) printf("%s: %d failure(s)\n", argv[0], fails);
  util_finalize();
  return fails ? 1 : 0;
}
