/* solver linsys: FaCSI's block-system view of an fsi_problem (precond/facsi.h facsi_system;
 * docs/architecture.md "Block system") and the FaCSI parameters from [facsi] (docs/facsi.md). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver.h"
#include "util/util.h"

/* FaCSI block b <- fsi block (the two tables name the same blocks; matched by name, not by number). */
static int block_of(const fsi_problem *P, int b) {
  for (int k = 0; k < FSI_NBLOCKS; k++)
    if (!strcmp(P->blk[k].name, facsi_block_name(b))) return k;
  return -1;
}

/* The u DoF of lambda owned DoF 3i+c is dof_field_gid(u, lambda.owned_lnode[i], c): the column of C1's
 * row (fsi/coupling.c). Both live on this rank (dof.h ownership rule). */
static int coupled_rows(const fsi_problem *P, int *n, int **lid, int64_t **gid) {
  const dof_field *lam = &P->field[FSI_LAM], *fu = &P->field[FSI_U];
  int64_t first = la_map_min_gid(fu->owned);
  *n = lam->nowned;
  UTIL_ALLOC(*lid, *n + 1);
  UTIL_ALLOC(*gid, *n + 1);
  for (int i = 0; i < lam->nowned_nodes; i++)
    for (int c = 0; c < 3; c++) {
      int64_t g = dof_field_gid(fu, lam->owned_lnode[i], c), l = g - first;
      if (g < 0 || l < 0 || l >= fu->nowned)
        return UTIL_ERROR(UTIL_ERR_INTERNAL, "block system: lambda node %d (comp %d) has u gid %lld not owned here", i,
                          c, (long long)g);
      (*lid)[3 * i + c] = (int)l;
      (*gid)[3 * i + c] = g;
    }
  return UTIL_OK;
}

int solver_block_system(const fsi_problem *P, facsi_system *sys, int **lid, int64_t **gid) {
  memset(sys, 0, sizeof *sys);
  *lid = NULL, *gid = NULL;
  static const int field_of[FACSI_NFIELDS] = {FSI_U, FSI_P, FSI_DS, FSI_LAM, FSI_DF};
  sys->mono_map = P->mono.map;
  for (int f = 0; f < FACSI_NFIELDS; f++) {
    sys->field_map[f] = P->field[field_of[f]].owned;
    sys->field_offset[f] = (int)P->mono.offset[field_of[f]];
    sys->field_nlocal[f] = P->field[field_of[f]].nowned;
  }
  for (int b = 0; b < FACSI_NBLOCKS; b++) {
    int k = block_of(P, b);
    if (k < 0 || field_of[facsi_block_row(b)] != P->blk[k].row || field_of[facsi_block_col(b)] != P->blk[k].col)
      return UTIL_ERROR(UTIL_ERR_INTERNAL, "block system: FaCSI block %s has no matching FSI block", facsi_block_name(b));
    sys->block[b] = P->blk[k].mat;
  }
  UTIL_CHECK(coupled_rows(P, &sys->ncoupled, lid, gid));
  sys->coupled_u_lid = *lid;
  sys->coupled_u_gid = *gid;
  sys->structure_coords = dof_field_owned_xyz(&P->field[FSI_DS]);
  sys->shape_derivatives = P->shape_derivatives;
  _Static_assert(FSI_OUTLETS_MAX <= FACSI_LOWRANK_MAX, "every 0D outlet fits FaCSI's low-rank term");
  sys->nlowrank = P->zd.n; /* the 0D outlets' alpha_k v_k v_k^T (fsi/outlets.h) */
  sys->lowrank_v = P->zd.v;
  sys->lowrank_alpha = P->zd.alpha;
  sys->nranks = P->mono.nranks;
  sys->u_first = P->mono.field_first + (size_t)FSI_U * (size_t)(P->mono.nranks + 1);
  sys->p_first = P->mono.field_first + (size_t)FSI_P * (size_t)(P->mono.nranks + 1);
  return UTIL_OK;
}

/* The legacy [facsi] BLOCK_type/_cycles/... keys are the options of the `ml` kind (docs/facsi.md
 * "Sub-solvers"); an explicit BLOCK.ml.OPTION key takes precedence over them. They are passed as "ml.OPTION",
 * so they reach the ml kind only (also when auto picks it). */
static void opts_add(facsi_sub_opts *o, const char *name, const char *value) {
  for (int i = 0; i < o->n; i++)
    if (!strcmp(o->name[i], name)) return; /* given explicitly */
  if (o->n >= FACSI_SUB_MAX_OPTS) return;
  snprintf(o->name[o->n], sizeof o->name[o->n], "%s", name);
  snprintf(o->value[o->n], sizeof o->value[o->n], "%s", value);
  o->n++;
}

/* The legacy keys of block k, formatted by the config module itself (the choice names of the enums). */
static int ml_legacy_opts(const config *c, int k, facsi_sub_opts *o) {
  static const char *const keys[] = {"type", "smoother", "aggregation", "cycles", "sweeps", "max_levels", "threshold"};
  for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
    char key[96], name[64], value[64];
    snprintf(key, sizeof key, "facsi.%s_%s", facsi_sub_block_name(k), keys[i]);
    UTIL_CHECK(config_get(c, key, value, sizeof value));
    snprintf(name, sizeof name, "ml.%s", keys[i]);
    opts_add(o, name, value);
  }
  return UTIL_OK;
}

/* Where an option came from, for messages: "FILE:LINE" or "-s". */
static void opt_origin(const config *c, const config_facsi_opt *o, char *buf, size_t n) {
  if (o->line > 0) snprintf(buf, n, "%s:%d", c->source_file, o->line);
  else snprintf(buf, n, "-s facsi.%s", o->name);
}

/* Block k's kind and its options: the dotted keys BLOCK.KIND.OPTION of that block whose KIND is the
 * block's kind (or, for auto, either kind auto may pick), then the legacy ML keys. Every dotted key is
 * checked against its kind (unknown kind or option, bad value: UTIL_ERR_INPUT naming the allowed ones). */
static int block_from_config(const config *c, int k, const config_facsi_block *b, int quiet, facsi_block_params *out) {
  memset(out, 0, sizeof *out);
  snprintf(out->kind, sizeof out->kind, "%s", b->solver);
  UTIL_CHECK(facsi_sub_check(k, b->solver, NULL));
  const char *bname = facsi_sub_block_name(k);
  size_t bl = strlen(bname);
  for (int i = 0; i < c->facsi.nopt; i++) {
    const config_facsi_opt *o = &c->facsi.opt[i];
    if (strncmp(o->name, bname, bl) || o->name[bl] != '.') continue;
    const char *kind = o->name + bl + 1, *dot = strchr(kind, '.');
    char kname[FACSI_SUB_NAME_MAX], where[CONFIG_PATH_MAX + 64];
    snprintf(kname, sizeof kname, "%.*s", (int)(dot - kind), kind);
    opt_origin(c, o, where, sizeof where);
    facsi_sub_opts one = {.n = 1};
    snprintf(one.name[0], sizeof one.name[0], "%s", dot + 1);
    snprintf(one.value[0], sizeof one.value[0], "%s", o->value);
    int st = facsi_sub_check(k, kname, &one);
    if (st) {
      char cause[1024];
      snprintf(cause, sizeof cause, "%s", util_error_message());
      return UTIL_ERROR(st, "%s: %s", where, cause);
    }
    int used = !strcmp(kname, out->kind) || (!strcmp(out->kind, "auto") && facsi_sub_auto_may_pick(k, kname));
    if (!used) {
      if (quiet) continue;
      util_log(UTIL_LOG_WARN, "%s: [facsi] %s = %s is not used: %s_solver = %s", where, o->name, o->value, bname,
               out->kind);
      continue;
    }
    if (out->opts.n >= FACSI_SUB_MAX_OPTS)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s: more than %d options for the %s block", where, FACSI_SUB_MAX_OPTS, bname);
    out->opts.n++;
    snprintf(out->opts.name[out->opts.n - 1], FACSI_SUB_OPT_MAX, "%s", kind); /* KIND.OPTION */
    snprintf(out->opts.value[out->opts.n - 1], FACSI_SUB_OPT_MAX, "%s", o->value);
  }
  if (!strcmp(out->kind, "ml") || !strcmp(out->kind, "auto")) UTIL_CHECK(ml_legacy_opts(c, k, &out->opts));
  return UTIL_OK;
}

/* quiet: no warning for an unused option (lamina run checks the keys first, then builds FaCSI). */
static int facsi_params_build(const config *c, int quiet, facsi_params *p) {
  facsi_params_default(p);
  p->variant = c->facsi.variant;
  p->fluid = c->facsi.fluid;
  p->shape_derivatives = c->facsi.shape_derivatives;
  p->reuse = c->facsi.reuse;
  p->reuse_factor = c->facsi.reuse_factor;
  p->lowrank_correction = c->facsi.outlet_correction;
  UTIL_CHECK(block_from_config(c, FACSI_SUB_STRUCTURE, &c->facsi.structure, quiet, &p->structure));
  UTIL_CHECK(block_from_config(c, FACSI_SUB_GEOMETRY, &c->facsi.geometry, quiet, &p->geometry));
  UTIL_CHECK(block_from_config(c, FACSI_SUB_MOMENTUM, &c->facsi.momentum, quiet, &p->momentum));
  UTIL_CHECK(block_from_config(c, FACSI_SUB_SCHUR, &c->facsi.schur, quiet, &p->schur));
  return UTIL_OK;
}

int solver_facsi_params(const config *c, facsi_params *p) { return facsi_params_build(c, 0, p); }

int solver_facsi_check(const config *c) {
  facsi_params *p = util_malloc(1, sizeof *p);
  if (!p) return UTIL_ERROR(UTIL_ERR_MEMORY, "no memory for the FaCSI parameters");
  int st = facsi_params_build(c, 1, p);
  free(p);
  return st;
}
