/* la_chol on the real FaCSI blocks of a small tube (fsi_problem_create): the structure block S (P2 wall
 * elasticity + membrane + Robin, clamped identity rows) and the geometry block G (harmonic extension,
 * identity rows on Gamma and the sections). Run on 1 and 2 ranks:
 *   - la_chol_apply (exact; gathered on rank 0 on 2 ranks) equals the direct solve (UMFPACK / KLU) to 1e-10;
 *   - G qualifies for the scalar-component path (3 identical decoupled Laplacians) and it equals the full
 *     path to 1e-12; S (coupled) falls back to the full factorisation;
 *   - local = 1 (block Jacobi on 2 ranks) equals the dense LU solve of the owned block to 1e-10; as GMRES
 *     preconditioner it converges on G (to 1e-8 within 60 iterations); on S the iterations are only printed:
 *     block Jacobi without overlap barely reduces the residual of the thin wall on 2 ranks (see
 *     docs/facsi.md, "Cholesky block solves"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "la/la.h"
#include "la/la_chol.h"
#include "chol/chol_dense.h"
#include "lamina_test.h"
#include "util/util.h"
#include "test_must.h"
#include "test_vec.h"

static la_chol *chol_new(la_mat a, int scalar, int local, la_chol_stats *st) {
  la_chol_params p;
  la_chol_params_default(&p);
  p.scalar_components = scalar, p.local = local;
  la_chol *c = NULL;
  CHECK(la_chol_create(a, &p, &c));
  la_chol_get_stats(c, st);
  return c;
}

/* Exact path vs the direct solver, scalar request, block Jacobi vs dense and in GMRES. expect_scalar: 3 for
 * G, 1 for S; gmres_bound: iterations GMRES + block Jacobi must converge in (0: not checked). */
static void test_block(la_mat a, const char *name, int expect_scalar, int gmres_bound) {
  la_map m = la_mat_row_map(a);
  la_vec x, y, z, w;
  CHECK(la_vec_create(m, &x)); CHECK(la_vec_create(m, &y)); CHECK(la_vec_create(m, &z)); CHECK(la_vec_create(m, &w));
  test_fill(x, m, 5);
  la_chol_stats sf, ss, sl;
  la_chol *cf = chol_new(a, 0, 0, &sf), *cs = chol_new(a, 3, 0, &ss), *cl = chol_new(a, 0, 1, &sl);
  CHECK(la_chol_apply(cf, x, y));
  const char *kd = util_size() == 1 ? "UMFPACK" : "KLU";
  la_direct d;
  CHECK(la_direct_create(a, kd, &d));
  CHECK(la_direct_solve(d, x, z));
  double e = test_rel_diff(y, z);
  CHECK(la_chol_apply(cs, x, w));
  double es = test_rel_diff(w, y);
  CHECK(la_chol_apply(cl, x, w));
  CHECK(owned_block_solve(a, m, x, z));
  double el = test_rel_diff(w, z);
  la_gmres_params gp;
  la_gmres_params_default(&gp);
  gp.rtol = 1e-8;
  gp.krylov = 100;
  gp.verbose = getenv("CHOL_DEBUG") ? 1 : 0;
  la_gmres_result gr;
  CHECK(la_vec_set(w, 0.0));
  CHECK(la_gmres_solve(a, NULL, NULL, m, NULL, la_chol_apply, cl, x, w, &gp, &gr));
  if (util_rank() == 0)
    printf("%s: %lld rows (%lld identity), %d rank(s): |chol - %s| = %.2e; scalar request -> %d components, "
           "|scalar - full| = %.2e; nnz(L) %lld (scalar %lld), %s; local %d: |chol - dense owned-block LU| = %.2e, "
           "GMRES + it: %d iterations, residual %.1e%s\n",
           name, (long long)sf.n, (long long)sf.n_dirichlet, util_size(), kd, e, ss.scalar_components, es,
           (long long)sf.nnz_l, (long long)ss.nnz_l, sf.ordering, sl.local, el, gr.iterations, gr.residual,
           gr.converged ? "" : " (not converged)");
  EXPECT(e <= 1e-10, "%s: la_chol vs %s: %.3e", name, kd, e);
  EXPECT(sf.n_dirichlet > 0, "%s: no identity rows found", name);
  EXPECT(ss.scalar_components == expect_scalar, "%s: scalar path used %d components, expected %d", name,
         ss.scalar_components, expect_scalar);
  EXPECT(es <= 1e-12, "%s: scalar request differs from the full path by %.3e", name, es);
  EXPECT(el <= 1e-10, "%s: local la_chol vs the dense owned-block solve: %.3e", name, el);
  if (util_size() == 1) EXPECT(gr.converged && gr.iterations <= 1, "%s: GMRES + la_chol: %d iterations", name, gr.iterations);
  else if (gmres_bound)
    EXPECT(gr.converged && gr.iterations <= gmres_bound, "%s: GMRES + block-Jacobi la_chol: %d iterations (bound %d)",
           name, gr.iterations, gmres_bound);
  /* substructured exact solve (schur = 1): the same solution as the gathered one */
  la_chol_params pd;
  la_chol_params_default(&pd);
  pd.scalar_components = expect_scalar, pd.schur = 1;
  la_chol *cd = NULL;
  CHECK(la_chol_create(a, &pd, &cd));
  la_chol_stats sd;
  la_chol_get_stats(cd, &sd);
  CHECK(la_chol_apply(cd, x, w));
  double ed = test_rel_diff(w, y);
  if (util_rank() == 0)
    printf("%s: schur = 1: |chol_schur - chol| = %.2e, interface %lld units, %d component(s)\n", name, ed,
           (long long)sd.n_interface, sd.scalar_components);
  EXPECT(ed <= 1e-10, "%s: substructured la_chol vs gathered: %.3e", name, ed);
  EXPECT(sd.scalar_components == expect_scalar, "%s: substructured scalar path used %d components", name,
         sd.scalar_components);
  if (util_size() > 1) EXPECT(sd.n_interface > 0, "%s: empty interface on %d ranks", name, util_size());
  la_chol_destroy(&cd);
  la_direct_destroy(&d);
  la_chol_destroy(&cf), la_chol_destroy(&cs), la_chol_destroy(&cl);
  la_vec_destroy(&x), la_vec_destroy(&y), la_vec_destroy(&z), la_vec_destroy(&w);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  util_log_set_level(getenv("CHOL_DEBUG") ? UTIL_LOG_DEBUG : UTIL_LOG_WARN);
  const char *sets[] = {"mesh.n_circ=8", "mesh.n_axial=3", "mesh.n_radial_lumen=1", "mesh.n_radial_layer=1",
                        "mesh.length=1.5", "output.log_level=warn"};
  config c;
  CHECK(config_init(NULL, (int)(sizeof sets / sizeof sets[0]), sets, &c));
  fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  test_block(P.blk[FSI_BLK_S].mat, "S (structure)", 1, 0);
  test_block(P.blk[FSI_BLK_G].mat, "G (geometry)", 3, 60);
  fsi_problem_free(&P);
  int nf = fails;
  if (util_rank() == 0) printf("%s: %d failure(s)\n", nf ? "FAILED" : "OK", nf);
  util_finalize();
  return nf ? 1 : 0;
}
