/* facsi_sub kinds `cholesky`, `cholesky_schur`, `cholesky_local`: CHOLMOD factors of the symmetric positive
 * definite blocks S and G (core/la/la_chol.h; docs/facsi.md "Cholesky block solves"):
 *   cholesky        gathered and factorised on rank 0 (exact);
 *   cholesky_schur  substructured over the ranks, the interface Schur complement on rank 0 (exact);
 *   cholesky_local  each rank's owned block (block Jacobi; exact on 1 rank).
 * G is factorised as one scalar matrix applied to its three components (scalar_components). */
#include <stdio.h>

#include "la/la_chol.h"
#include "subsolver.h"
#include "util/util.h"

static int chol_create_mode(const facsi_sub_block *b, int local, int schur, void **state) {
  la_chol_params p;
  la_chol_params_default(&p);
  p.scalar_components = b->scalar_components;
  p.local = local;
  p.schur = schur;
  la_chol *c;
  UTIL_CHECK(la_chol_create(b->a, &p, &c));
  *state = c;
  return UTIL_OK;
}
static int gathered_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **s) {
  (void)o;
  return chol_create_mode(b, 0, 0, s);
}
static int schur_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **s) {
  (void)o;
  return chol_create_mode(b, 0, 1, s);
}
static int local_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **s) {
  (void)o;
  return chol_create_mode(b, 1, 0, s);
}
static int chol_apply(void *s, la_vec x, la_vec y) { return la_chol_apply(s, x, y); }
static void chol_stats(const void *s, facsi_sub_stats *st) {
  la_chol_stats cs;
  la_chol_get_stats(s, &cs);
  st->setup_seconds = cs.setup_seconds;
  st->memory_bytes = cs.memory_bytes;
  st->chol_nnz_l = cs.nnz_l;
  snprintf(st->detail, sizeof st->detail, "%s, %s, nnz(L) %lld, %.1f MB%s", cs.ordering,
           cs.supernodal ? "supernodal" : "simplicial", (long long)cs.nnz_l, cs.memory_bytes / 1048576.0,
           cs.schur ? ", substructured" : cs.local ? ", owned blocks" : "");
}
static void chol_destroy(void *s) {
  la_chol *c = s;
  la_chol_destroy(&c);
}

#define CHOL_KIND(NAME, CREATE, EXACT, DOC)                                                                       \
  const facsi_sub_kind facsi_sub_kind_##NAME = {.name = #NAME, .doc = DOC, .blocks = FACSI_SUB_SPD_BLOCKS,        \
                                               .exact = EXACT, .options = NULL, .noptions = 0, .create = CREATE,  \
                                               .apply = chol_apply, .stats = chol_stats, .destroy = chol_destroy};
CHOL_KIND(cholesky, gathered_create, 1, "CHOLMOD factor gathered on rank 0 (exact; S, G)")
CHOL_KIND(cholesky_schur, schur_create, 1, "CHOLMOD substructured over the ranks, interface on rank 0 (exact; S, G)")
CHOL_KIND(cholesky_local, local_create, 0, "CHOLMOD of each rank's owned block (block Jacobi; S, G)")
