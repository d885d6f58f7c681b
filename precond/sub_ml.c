/* facsi_sub kind `ml`: Trilinos ML smoothed aggregation, one or more V-cycles per application
 * (core/la/la.h la_prec_ml_create; docs/facsi.md "Sub-solvers"). S gets the rigid-body null space from the
 * structure coordinates; F^ is non-symmetric (NSSA by default). Any block; an empty rank falls back to KLU
 * (la_prec_ml_create). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "subsolver.h"
#include "util/util.h"

static const char *const TYPES[] = {"sa", "nssa", NULL};
static const char *const SMOOTHERS[] = {"symmetric_gauss_seidel", "gauss_seidel", "jacobi", "chebyshev", "ilu", NULL};
static const char *const ML_SMOOTHERS[] = {"symmetric Gauss-Seidel", "Gauss-Seidel", "Jacobi", "Chebyshev", "ILU"};
static const char *const AGGREGATIONS[] = {"uncoupled", "mis", "uncoupled_mis", NULL};
static const char *const ML_AGGREGATIONS[] = {"Uncoupled", "MIS", "Uncoupled-MIS"};

/* The defaults are those of the program's [facsi] BLOCK_* keys (docs/facsi.md "Sub-solvers"). */
#define STRUCTURE_ONLY(v) {[FACSI_SUB_STRUCTURE] = v}
static const facsi_sub_option OPTIONS[] = {
    {"type", FACSI_SUB_OPT_CHOICE, "sa", 0, 0, TYPES, "smoothed aggregation (sa) or non-symmetric SA (nssa)",
     {[FACSI_SUB_MOMENTUM] = "nssa"}},
    {"cycles", FACSI_SUB_OPT_INT, "1", 1, 20, NULL, "V-cycles per application", STRUCTURE_ONLY("3")},
    {"sweeps", FACSI_SUB_OPT_INT, "2", 1, 20, NULL, "smoother sweeps per level", STRUCTURE_ONLY("3")},
    {"smoother", FACSI_SUB_OPT_CHOICE, "symmetric_gauss_seidel", 0, 0, SMOOTHERS, "smoother on every level", {0}},
    {"max_levels", FACSI_SUB_OPT_INT, "10", 1, 20, NULL, "maximum number of levels", {0}},
    {"aggregation", FACSI_SUB_OPT_CHOICE, "uncoupled", 0, 0, AGGREGATIONS, "aggregation scheme", {0}},
    {"threshold", FACSI_SUB_OPT_DOUBLE, "0", 0, 1, NULL, "aggregation drop threshold", STRUCTURE_ONLY("0.1")},
    {"coarse_max_size", FACSI_SUB_OPT_INT, "128", 1, 100000, NULL, "largest coarse level (factorised by KLU)", {0}},
};

extern const facsi_sub_kind facsi_sub_kind_ml;
static const char *opt(const facsi_sub_block *b, const facsi_sub_opts *o, const char *name) {
  return facsi_sub_opt_str(&facsi_sub_kind_ml, b->block, o, name);
}

static int ml_create(const facsi_sub_block *b, const facsi_sub_opts *o, void **state) {
  la_ml_params p;
  la_ml_params_default(&p);
  snprintf(p.type, sizeof p.type, "%s", strcmp(opt(b, o, "type"), "nssa") ? "SA" : "NSSA");
  snprintf(p.smoother, sizeof p.smoother, "%s", ML_SMOOTHERS[facsi_sub_opt_choice(&facsi_sub_kind_ml, b->block, o, "smoother")]);
  snprintf(p.aggregation, sizeof p.aggregation, "%s",
           ML_AGGREGATIONS[facsi_sub_opt_choice(&facsi_sub_kind_ml, b->block, o, "aggregation")]);
  p.cycles = atoi(opt(b, o, "cycles"));
  p.sweeps = atoi(opt(b, o, "sweeps"));
  p.max_levels = atoi(opt(b, o, "max_levels"));
  p.threshold = atof(opt(b, o, "threshold"));
  p.coarse_max_size = atoi(opt(b, o, "coarse_max_size"));
  p.pde_equations = b->pde_equations;
  la_prec pr;
  UTIL_CHECK(la_prec_ml_create(b->a, &p, b->block == FACSI_SUB_STRUCTURE ? b->coords : NULL, &pr));
  *state = pr;
  return UTIL_OK;
}

static int ml_apply(void *s, la_vec x, la_vec y) { return la_prec_apply(s, x, y); }

static void ml_stats(const void *s, facsi_sub_stats *st) {
  la_prec p = (la_prec)(void *)s;
  st->setup_seconds = la_prec_setup_seconds(p);
  st->complexity = la_prec_ml_complexity(p, &st->levels);
  snprintf(st->detail, sizeof st->detail, "%d levels, operator complexity %.2f", st->levels, st->complexity);
}

static void ml_destroy(void *s) {
  la_prec p = s;
  la_prec_destroy(&p);
}

const facsi_sub_kind facsi_sub_kind_ml = {
    .name = "ml", .doc = "Trilinos ML smoothed-aggregation AMG (V-cycles; rigid-body modes for S)",
    .blocks = FACSI_SUB_ALL_BLOCKS, .exact = 0, .options = OPTIONS, .noptions = sizeof OPTIONS / sizeof OPTIONS[0],
    .create = ml_create, .apply = ml_apply, .stats = ml_stats, .destroy = ml_destroy};
