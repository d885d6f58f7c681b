/* facsi_sub kind `exact`: a direct factorisation of the block used as its inverse (Amesos KLU or MUMPS on
 * more ranks, UMFPACK on one; core/la/la.h la_prec_direct_create; docs/facsi.md "Sub-solvers"). */
#include <stdio.h>

#include "subsolver.h"
#include "util/util.h"

static int exact_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **state) {
  (void)o;
  la_prec pr;
  UTIL_CHECK(la_prec_direct_create(b->a, b->direct, &pr));
  *state = pr;
  return UTIL_OK;
}
static int exact_apply(void *s, la_vec x, la_vec y) { return la_prec_apply(s, x, y); }
static void exact_stats(const void *s, facsi_sub_stats *st) {
  st->setup_seconds = la_prec_setup_seconds((la_prec)(void *)s);
}
static void exact_destroy(void *s) {
  la_prec p = s;
  la_prec_destroy(&p);
}

const facsi_sub_kind facsi_sub_kind_exact = {
    .name = "exact", .doc = "direct factorisation (UMFPACK on 1 rank, KLU otherwise; [facsi] direct)",
    .blocks = FACSI_SUB_ALL_BLOCKS, .exact = 1, .options = NULL, .noptions = 0,
    .create = exact_create, .apply = exact_apply, .stats = exact_stats, .destroy = exact_destroy};
