/* la_chol (core/la/la_chol.h): CHOLMOD block solves with identity rows, on 1 and 2 ranks.
 *
 * Matrices: P2 finite elements on a box [0,2]x[0,1]x[0,1] of nx x ny x nz cubes, 6 tets each (Kuhn split),
 * 3 DoFs per node interleaved node-major (gid = 3 node + c), assembled FE-style (off-rank rows):
 *   - "vector Laplacian" (like G of the harmonic extension): the scalar P2 stiffness on each component,
 *     explicit zero entries between components (full 30x30 element blocks);
 *   - "elasticity" (like S): P2 linear elasticity (lambda, mu).
 * Identity rows (la_mat_set_rows_identity) on the face x = 0; their columns keep the coupling entries, so
 * the matrices are not symmetric. Checks:
 *   1. la_chol_apply equals the direct solve (UMFPACK on 1 rank, KLU on 2; local = 0 gathers on rank 0)
 *      to 1e-10 relative, and reproduces x on the identity rows bit for bit; in-place apply; reuse;
 *   2. the scalar-component path (vector Laplacian) equals the full path to 1e-12, factorising n/3 rows;
 *      it falls back to the full path for elasticity (coupled) and for per-component identity rows;
 *   3. local = 1 equals the owned rows x owned columns solve computed with a dense LU (partial pivoting)
 *      of the extracted block, to 1e-10; on 1 rank it is the exact solve;
 *   4. a non-symmetric A_II and an indefinite A_II are refused with their messages;
 *   5. as a GMRES preconditioner (la_apply_fn) of its own matrix: 1 iteration. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe/fe.h"
#include "la/la.h"
#include "la/la_chol.h"
#include "chol/chol_dense.h"
#include "lamina_test.h"
#include "util/util.h"
#include "test_must.h"
#include "test_vec.h"

enum { KIND_LAPLACE = 0, KIND_ELASTIC = 1 };
enum { DIR_FACE = 0, DIR_MIXED = 1 }; /* identity rows: all components on x = 0; plus component 0 on y = 0 */

typedef struct {
  int nx, ny, nz, kind, dir;
  int NX, NY, NZ;          /* P2 node lattice (2n + 1 per direction) */
  int64_t node_lo, node_hi; /* owned nodes */
  la_map map;
  la_graph graph;
  la_mat a;
} box;

static int64_t box_nodes(const box *b) { return (int64_t)b->NX * b->NY * b->NZ; }

/* Fine-lattice coordinates of the 10 P2 nodes of tet t (0..5) of cube (cx, cy, cz): Kuhn path
 * v0 -> v0 + e_p0 -> + e_p1 -> + e_p2 for permutation t of the axes, reoriented to det J > 0. */
static void tet_nodes(const box *b, int cx, int cy, int cz, int t, int f[10][3]) {
  static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  int v[4][3] = {{2 * cx, 2 * cy, 2 * cz}};
  for (int s = 0; s < 3; s++) {
    for (int d = 0; d < 3; d++) v[s + 1][d] = v[s][d];
    v[s + 1][perm[t][s]] += 2;
  }
  double e[3][3];
  for (int s = 0; s < 3; s++)
    for (int d = 0; d < 3; d++) e[s][d] = v[s + 1][d] - v[0][d];
  if (fe_mat3_det(e) < 0)
    for (int d = 0; d < 3; d++) {
      int tmp = v[2][d];
      v[2][d] = v[3][d], v[3][d] = tmp;
    }
  for (int a = 0; a < 4; a++)
    for (int d = 0; d < 3; d++) f[a][d] = v[a][d];
  for (int k = 0; k < 6; k++)
    for (int d = 0; d < 3; d++) f[4 + k][d] = (v[fe_tet_edge[k][0]][d] + v[fe_tet_edge[k][1]][d]) / 2;
  (void)b;
}

static int64_t node_id(const box *b, const int f[3]) { return f[0] + (int64_t)b->NX * (f[1] + (int64_t)b->NY * f[2]); }

/* Element matrix (30 x 30, node-major): vector Laplacian K_(a c),(b c) = int grad phi_a . grad phi_b, or
 * elasticity K_(a i),(b j) = int mu (delta_ij grad phi_a . grad phi_b + d_j phi_a d_i phi_b)
 * + lambda d_i phi_a d_j phi_b (mu = 1, lambda = 1.5), with quadrature exact for degree 2. */
static int element(const box *b, int f[10][3], double K[30][30]) {
  double xv[4][3], h[3] = {2.0 / b->nx, 1.0 / b->ny, 1.0 / b->nz};
  for (int a = 0; a < 4; a++)
    for (int d = 0; d < 3; d++) xv[a][d] = 0.5 * f[a][d] * h[d];
  fe_tet_geom g;
  fe_quad q;
  UTIL_CHECK(fe_tet_geometry(xv, &g));
  UTIL_CHECK(fe_quad_tet(2, &q));
  memset(K, 0, sizeof(double) * 900);
  const double mu = 1.0, lam = 1.5;
  for (int p = 0; p < q.npts; p++) {
    double phi[10], dphi[10][3], G[10][3], w = q.w[p] * g.detJ;
    fe_tet_p2_basis(q.xi[p], phi, dphi);
    for (int a = 0; a < 10; a++) fe_tet_grad(&g, dphi[a], G[a]);
    for (int a = 0; a < 10; a++)
      for (int c = 0; c < 10; c++) {
        double gg = fe_vec3_dot(G[a], G[c]);
        for (int i = 0; i < 3; i++)
          for (int j = 0; j < 3; j++) {
            double v = b->kind == KIND_LAPLACE ? (i == j ? gg : 0.0)
                                               : mu * ((i == j) * gg + G[a][j] * G[c][i]) + lam * G[a][i] * G[c][j];
            K[3 * a + i][3 * c + j] += w * v;
          }
      }
  }
  return UTIL_OK;
}

/* Visit this rank's cubes (a contiguous range of cube indices): insert the graph or sum the values. */
static int box_assemble(box *b, int values) {
  int64_t ncube = (int64_t)b->nx * b->ny * b->nz, lo = ncube * util_rank() / util_size(),
          hi = ncube * (util_rank() + 1) / util_size();
  double K[30][30];
  for (int64_t e = lo; e < hi; e++) {
    int cx = (int)(e % b->nx), cy = (int)((e / b->nx) % b->ny), cz = (int)(e / ((int64_t)b->nx * b->ny));
    for (int t = 0; t < 6; t++) {
      int f[10][3];
      int64_t g[30];
      tet_nodes(b, cx, cy, cz, t, f);
      for (int a = 0; a < 10; a++)
        for (int c = 0; c < 3; c++) g[3 * a + c] = 3 * node_id(b, f[a]) + c;
      if (!values) {
        UTIL_CHECK(la_graph_insert(b->graph, 30, g, 30, g));
        continue;
      }
      UTIL_CHECK(element(b, f, K));
      UTIL_CHECK(la_mat_sum_block(b->a, 30, g, 30, g, &K[0][0]));
    }
  }
  return UTIL_OK;
}

/* Identity rows: all components of the owned nodes on x = 0; DIR_MIXED adds component 0 on y = 0. */
static int box_dirichlet(box *b) {
  int64_t n = 0, *gid = util_malloc((size_t)(3 * (b->node_hi - b->node_lo)) + 1, sizeof *gid);
  if (!gid) return UTIL_ERROR(UTIL_ERR_MEMORY, "test: no memory");
  for (int64_t p = b->node_lo; p < b->node_hi; p++) {
    int i = (int)(p % b->NX), j = (int)((p / b->NX) % b->NY);
    for (int c = 0; c < 3; c++)
      if (i == 0 || (b->dir == DIR_MIXED && c == 0 && j == 0)) gid[n++] = 3 * p + c;
  }
  int st = la_mat_set_rows_identity(b->a, (int)n, gid);
  free(gid);
  return st;
}

static int box_create(box *b, int nx, int ny, int nz, int kind, int dir) {
  memset(b, 0, sizeof *b);
  b->nx = nx, b->ny = ny, b->nz = nz, b->kind = kind, b->dir = dir;
  b->NX = 2 * nx + 1, b->NY = 2 * ny + 1, b->NZ = 2 * nz + 1;
  int64_t nn = box_nodes(b);
  b->node_lo = nn * util_rank() / util_size(), b->node_hi = nn * (util_rank() + 1) / util_size();
  UTIL_CHECK(la_map_create_contiguous((int)(3 * (b->node_hi - b->node_lo)), &b->map));
  UTIL_CHECK(la_graph_create(b->map, 400, &b->graph));
  UTIL_CHECK(box_assemble(b, 0));
  UTIL_CHECK(la_graph_finalize(b->graph, b->map, b->map));
  UTIL_CHECK(la_mat_create(b->graph, &b->a));
  UTIL_CHECK(box_assemble(b, 1));
  UTIL_CHECK(la_mat_assemble(b->a));
  UTIL_CHECK(box_dirichlet(b));
  return UTIL_OK;
}

static void box_free(box *b) {
  la_mat_destroy(&b->a);
  la_graph_destroy(&b->graph);
  la_map_destroy(&b->map);
}

/* ---- vector helpers ---------------------------------------------------------------------------- */
/* ||A y - x|| / ||x|| (collective) */
static double residual(la_mat a, la_vec y, la_vec x, la_vec t) {
  CHECK(la_mat_apply(a, y, t));
  return test_rel_diff(t, x);
}

static la_chol *chol_new(la_mat a, int scalar, int local, la_chol_stats *st) {
  la_chol_params p;
  la_chol_params_default(&p);
  p.scalar_components = scalar, p.local = local;
  la_chol *c = NULL;
  CHECK(la_chol_create(a, &p, &c));
  la_chol_get_stats(c, st);
  return c;
}

static const char *KIND[2] = {"vector Laplacian", "elasticity"};

/* ---- 1. exact solve vs the direct solver; identity rows; in place; reuse; GMRES ------------------- */
/* The matrix with identity rows is not symmetric: |A x - A^T x| > 0. */
static double asymmetry(box *b, la_vec x, la_vec t1, la_vec t2) {
  CHECK(la_mat_apply(b->a, x, t1));
  CHECK(la_mat_apply_transpose(b->a, x, t2));
  return test_rel_diff(t1, t2);
}

/* 1 if y_i == x_i bit for bit on every locally owned identity row of b (x = 0 face), summed over ranks. */
static int64_t identity_rows_mismatch(const box *b, la_vec x, la_vec y) {
  const double *xd = la_vec_data(x), *yd = la_vec_data(y);
  int64_t bad = 0;
  for (int64_t p = b->node_lo; p < b->node_hi; p++)
    if (p % b->NX == 0)
      for (int c = 0; c < 3; c++) bad += xd[3 * (p - b->node_lo) + c] != yd[3 * (p - b->node_lo) + c];
  TEST_MUST(util_allreduce_sum_int64(&bad, 1));
  return bad;
}

static void test_exact(int kind, int nx, int ny, int nz) {
  box b;
  CHECK(box_create(&b, nx, ny, nz, kind, DIR_FACE));
  la_vec x, y, z, t, t2;
  CHECK(la_vec_create(b.map, &x)); CHECK(la_vec_create(b.map, &y)); CHECK(la_vec_create(b.map, &z));
  CHECK(la_vec_create(b.map, &t)); CHECK(la_vec_create(b.map, &t2));
  test_fill(x, b.map, 11);
  double asym = asymmetry(&b, x, t, t2);
  EXPECT(asym > 1e-3, "%s: identity rows should make A non-symmetric, |Ax - A^T x|/|A^T x| = %.2e", KIND[kind], asym);
  la_chol_stats st;
  la_chol *c = chol_new(b.a, 0, 0, &st);
  CHECK(la_chol_apply(c, x, y));
  la_direct d;
  const char *kd = util_size() == 1 ? "UMFPACK" : "KLU";
  CHECK(la_direct_create(b.a, kd, &d));
  CHECK(la_direct_solve(d, x, z));
  double e = test_rel_diff(y, z), r = residual(b.a, y, x, t);
  int64_t nd = (int64_t)b.NY * b.NZ * 3, N = 3 * box_nodes(&b);
  if (util_rank() == 0)
    printf("%s %d x %d x %d (%lld DoFs, %lld identity rows), %d rank(s): |chol - %s| / |%s| = %.2e, residual %.2e; "
           "asymmetry %.2e; nnz(A_II lower) %lld, nnz(L) %lld, %.2f MB, ordering %s, supernodal %d, analyse %.4f s, "
           "factor %.4f s\n",
           KIND[kind], nx, ny, nz, (long long)N, (long long)nd, util_size(), kd, kd, e, r, asym, (long long)st.nnz_a,
           (long long)st.nnz_l, (double)st.memory_bytes / 1048576.0, st.ordering, st.supernodal, st.analyse_seconds,
           st.factor_seconds);
  EXPECT(e <= 1e-10, "%s: la_chol vs %s: %.3e", KIND[kind], kd, e);
  EXPECT(r <= 1e-10, "%s: residual %.3e", KIND[kind], r);
  EXPECT(identity_rows_mismatch(&b, x, y) == 0, "%s: y_D != x_D on identity rows", KIND[kind]);
  EXPECT(st.n == N && st.n_dirichlet == nd, "%s: stats n %lld (expected %lld), identity rows %lld (expected %lld)",
         KIND[kind], (long long)st.n, (long long)N, (long long)st.n_dirichlet, (long long)nd);
  EXPECT(st.supernodal == 1 && st.scalar_components == 1 && st.local == 0, "%s: supernodal %d, components %d, local %d",
         KIND[kind], st.supernodal, st.scalar_components, st.local);
  EXPECT(st.nnz_l >= st.nnz_a && st.nnz_a > N - nd && st.memory_bytes > 8 * st.nnz_l,
         "%s: nnz(A) %lld, nnz(L) %lld, memory %lld", KIND[kind], (long long)st.nnz_a, (long long)st.nnz_l,
         (long long)st.memory_bytes);
  EXPECT(!strcmp(st.ordering, "AMD") || !strcmp(st.ordering, "METIS") || !strcmp(st.ordering, "NESDIS"),
         "%s: ordering '%s'", KIND[kind], st.ordering);
  /* reuse with another right-hand side, then in place (x = y): identical to the out-of-place result */
  test_fill(x, b.map, 12);
  CHECK(la_chol_apply(c, x, y));
  CHECK(la_direct_solve(d, x, z));
  e = test_rel_diff(y, z);
  EXPECT(e <= 1e-10, "%s: second apply vs %s: %.3e", KIND[kind], kd, e);
  CHECK(la_vec_copy(t, x));
  CHECK(la_chol_apply(c, t, t));
  e = test_rel_diff(t, y);
  EXPECT(e == 0.0, "%s: in-place apply differs: %.3e", KIND[kind], e);
  /* GMRES on A preconditioned by la_chol (an la_apply_fn): one iteration */
  la_apply_fn fn = la_chol_apply;
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = 1e-10;
  la_gmres_result gr;
  CHECK(la_vec_set(z, 0.0));
  CHECK(la_gmres_solve(b.a, NULL, NULL, b.map, NULL, fn, c, x, z, &gp, &gr));
  EXPECT(gr.converged && gr.iterations <= 1, "%s: GMRES + la_chol: %d iterations, residual %.2e", KIND[kind],
         gr.iterations, gr.residual);
  la_direct_destroy(&d);
  la_chol_destroy(&c);
  la_vec_destroy(&x), la_vec_destroy(&y), la_vec_destroy(&z), la_vec_destroy(&t), la_vec_destroy(&t2);
  box_free(&b);
}

/* ---- 2. scalar-component path ------------------------------------------------------------------------ */
/* Full vs scalar_components = 3 on the same matrix; *used = components the scalar request used. */
static double scalar_vs_full(box *b, int local, int *used, la_chol_stats *ss) {
  la_vec x, y1, y3;
  CHECK(la_vec_create(b->map, &x)); CHECK(la_vec_create(b->map, &y1)); CHECK(la_vec_create(b->map, &y3));
  test_fill(x, b->map, 21);
  la_chol_stats sf;
  la_chol *cf = chol_new(b->a, 0, local, &sf), *cs = chol_new(b->a, 3, local, ss);
  CHECK(la_chol_apply(cf, x, y1));
  CHECK(la_chol_apply(cs, x, y3));
  *used = ss->scalar_components;
  double e = test_rel_diff(y3, y1);
  if (util_rank() == 0)
    printf("%s (identity rows %s), local %d: scalar_components 3 -> %d: |y_scalar - y_full| / |y_full| = %.2e; "
           "rows factorised %lld vs %lld, nnz(L) %lld vs %lld, factor %.4f s vs %.4f s\n",
           KIND[b->kind], b->dir == DIR_FACE ? "all components" : "per component", local, *used, e, (long long)ss->n,
           (long long)sf.n, (long long)ss->nnz_l, (long long)sf.nnz_l, ss->factor_seconds, sf.factor_seconds);
  la_chol_destroy(&cf), la_chol_destroy(&cs);
  la_vec_destroy(&x), la_vec_destroy(&y1), la_vec_destroy(&y3);
  return e;
}

static void test_scalar(void) {
  box b;
  int used;
  la_chol_stats ss;
  CHECK(box_create(&b, 4, 3, 3, KIND_LAPLACE, DIR_FACE));
  int64_t N = 3 * box_nodes(&b);
  double e = scalar_vs_full(&b, 0, &used, &ss);
  EXPECT(used == 3 && e <= 1e-12, "vector Laplacian: scalar path used %d components, differs by %.3e", used, e);
  EXPECT(ss.n == N / 3 && ss.n_dirichlet == (int64_t)b.NY * b.NZ, "scalar path factorised %lld rows (%lld identity)",
         (long long)ss.n, (long long)ss.n_dirichlet);
  e = scalar_vs_full(&b, 1, &used, &ss);
  EXPECT(used == 3 && e <= 1e-12, "vector Laplacian, local: scalar path used %d components, differs by %.3e", used, e);
  box_free(&b);
  /* coupled components: fall back to the full factorisation (same result) */
  CHECK(box_create(&b, 4, 3, 3, KIND_ELASTIC, DIR_FACE));
  e = scalar_vs_full(&b, 0, &used, &ss);
  EXPECT(used == 1 && e == 0.0, "elasticity: scalar request used %d components, differs by %.3e", used, e);
  box_free(&b);
  /* identity rows differ between components: fall back */
  CHECK(box_create(&b, 4, 3, 3, KIND_LAPLACE, DIR_MIXED));
  e = scalar_vs_full(&b, 0, &used, &ss);
  EXPECT(used == 1 && e == 0.0, "per-component identity rows: scalar request used %d components, differs by %.3e",
         used, e);
  box_free(&b);
}

/* ---- 3. local = 1 vs a dense LU of the owned block ------------------------------------------------ */
static void test_local(int kind) {
  box b;
  CHECK(box_create(&b, 4, 3, 3, kind, DIR_FACE));
  la_vec x, y, z;
  CHECK(la_vec_create(b.map, &x)); CHECK(la_vec_create(b.map, &y)); CHECK(la_vec_create(b.map, &z));
  test_fill(x, b.map, 31);
  la_chol_stats st;
  la_chol *c = chol_new(b.a, 0, 1, &st);
  CHECK(la_chol_apply(c, x, y));
  CHECK(owned_block_solve(b.a, b.map, x, z));
  double e = test_rel_diff(y, z);
  if (util_rank() == 0)
    printf("%s, local = 1 on %d rank(s) (stats.local %d): |chol - dense owned-block LU| / |LU| = %.2e; nnz(L) summed "
           "over ranks %lld\n",
           KIND[kind], util_size(), st.local, e, (long long)st.nnz_l);
  EXPECT(e <= 1e-10, "%s: local la_chol vs the dense owned-block solve: %.3e", KIND[kind], e);
  EXPECT(st.local == (util_size() > 1), "%s: stats.local %d on %d ranks", KIND[kind], st.local, util_size());
  if (util_size() > 1) { /* block Jacobi is not the exact inverse */
    la_chol *ce = chol_new(b.a, 0, 0, &st);
    CHECK(la_chol_apply(ce, x, z));
    double d = test_rel_diff(y, z);
    EXPECT(d > 1e-6, "%s: block Jacobi should differ from the exact solve on 2 ranks (%.2e)", KIND[kind], d);
    la_chol_destroy(&ce);
  }
  la_chol_destroy(&c);
  la_vec_destroy(&x), la_vec_destroy(&y), la_vec_destroy(&z);
  box_free(&b);
}

/* ---- 3b. substructured exact solve (schur = 1) ----------------------------------------------------- */
/* Against the direct solver (UMFPACK / KLU) to 1e-10; on 2 ranks the interface must be non-empty (else the
 * test would not exercise the Schur complement), the stats say so, and the scalar request for the vector
 * Laplacian takes the scalar path and agrees with the full one to 1e-12; the apply in place is identical. */
static la_chol *chol_schur(la_mat a, int scalar, la_chol_stats *st) {
  la_chol_params p;
  la_chol_params_default(&p);
  p.scalar_components = scalar, p.schur = 1;
  la_chol *c = NULL;
  CHECK(la_chol_create(a, &p, &c));
  la_chol_get_stats(c, st);
  return c;
}

static void test_schur(int kind, int nx, int ny, int nz) {
  box b;
  CHECK(box_create(&b, nx, ny, nz, kind, DIR_FACE));
  la_vec x, y, z, t;
  CHECK(la_vec_create(b.map, &x)); CHECK(la_vec_create(b.map, &y)); CHECK(la_vec_create(b.map, &z));
  CHECK(la_vec_create(b.map, &t));
  test_fill(x, b.map, 41);
  la_chol_stats st, s3;
  la_chol *c = chol_schur(b.a, 0, &st);
  CHECK(la_chol_apply(c, x, y));
  la_direct d;
  const char *kd = util_size() == 1 ? "UMFPACK" : "KLU";
  CHECK(la_direct_create(b.a, kd, &d));
  CHECK(la_direct_solve(d, x, z));
  double e = test_rel_diff(y, z);
  CHECK(la_vec_copy(t, x));
  CHECK(la_chol_apply(c, t, t));
  double ei = test_rel_diff(t, y);
  la_chol *c3 = chol_schur(b.a, 3, &s3);
  CHECK(la_chol_apply(c3, x, t));
  double e3 = test_rel_diff(t, y);
  if (util_rank() == 0)
    printf("%s %d x %d x %d, schur = 1 on %d rank(s): |chol - %s| / |%s| = %.2e, interface %lld units, nnz(L) %lld; "
           "scalar request: %d components, interface %lld, |scalar - full| = %.2e\n",
           KIND[kind], nx, ny, nz, util_size(), kd, kd, e, (long long)st.n_interface, (long long)st.nnz_l,
           s3.scalar_components, (long long)s3.n_interface, e3);
  EXPECT(e <= 1e-10, "%s: substructured la_chol vs %s: %.3e", KIND[kind], kd, e);
  EXPECT(ei == 0.0, "%s: substructured apply in place differs: %.3e", KIND[kind], ei);
  EXPECT(e3 <= 1e-10, "%s: substructured scalar request vs full: %.3e", KIND[kind], e3);
  EXPECT(s3.scalar_components == (kind == KIND_LAPLACE ? 3 : 1), "%s: scalar request used %d components", KIND[kind],
         s3.scalar_components);
  if (util_size() > 1)
    EXPECT(st.schur == 1 && st.n_interface > 0 && st.local == 0, "%s: stats schur %d, interface %lld, local %d",
           KIND[kind], st.schur, (long long)st.n_interface, st.local);
  else EXPECT(st.schur == 0, "%s: schur on 1 rank is the plain factorisation (stats.schur %d)", KIND[kind], st.schur);
  la_direct_destroy(&d);
  la_chol_destroy(&c), la_chol_destroy(&c3);
  la_vec_destroy(&x), la_vec_destroy(&y), la_vec_destroy(&z), la_vec_destroy(&t);
  box_free(&b);
}

/* ---- 4. refusals ------------------------------------------------------------------------------------ */
/* Add v at (row, col) (gids owned by rank 0) and reassemble. */
static int perturb(box *b, int64_t row, int64_t col, double v) {
  if (util_rank() == 0) UTIL_CHECK(la_mat_sum_block(b->a, 1, &row, 1, &col, &v));
  UTIL_CHECK(la_mat_assemble(b->a));
  return UTIL_OK;
}

static void expect_refused(la_mat a, int code, const char *what1, const char *what2, const char *name) {
  la_chol_params p;
  la_chol_params_default(&p);
  la_chol *c = NULL;
  int st = util_agree(la_chol_create(a, &p, &c));
  const char *msg = util_error_message();
  if (util_rank() == 0) printf("%s: status %d (%s), message: %s\n", name, st, util_error_name(st), msg);
  EXPECT(st == code && c == NULL, "%s: status %d, expected %d", name, st, code);
  EXPECT(strstr(msg, what1) && strstr(msg, what2), "%s: message lacks '%s' / '%s': %s", name, what1, what2, msg);
  util_error_clear();
  la_chol_destroy(&c);
}

static void test_refusals(void) {
  box b;
  CHECK(box_create(&b, 4, 3, 3, KIND_ELASTIC, DIR_FACE));
  int64_t row = 3 * (b.NX - 1), col = row + 1; /* node (NX-1, 0, 0): interior, owned by rank 0 */
  CHECK(perturb(&b, row, col, 1e-6));
  expect_refused(b.a, UTIL_ERR_INPUT, "not symmetric", "a(", "non-symmetric A_II");
  CHECK(perturb(&b, row, col, -1e-6));
  CHECK(perturb(&b, row, row, -100.0));
  expect_refused(b.a, UTIL_ERR_SOLVER, "not positive definite", "column", "indefinite A_II");
  box_free(&b);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  test_exact(KIND_LAPLACE, 4, 3, 3);
  test_exact(KIND_ELASTIC, 4, 3, 3);
  test_exact(KIND_ELASTIC, 8, 4, 4);
  test_scalar();
  test_local(KIND_LAPLACE);
  test_local(KIND_ELASTIC);
  test_schur(KIND_LAPLACE, 6, 3, 3);
  test_schur(KIND_ELASTIC, 6, 3, 3);
  test_schur(KIND_ELASTIC, 8, 4, 4);
  test_refusals();
  int nf = fails;
  if (util_rank() == 0) printf("%s: %d failure(s)\n", nf ? "FAILED" : "OK", nf);
  util_finalize();
  return nf ? 1 : 0;
}
