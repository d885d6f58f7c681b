/* facsi_sub: registry, option checks, `auto` and the sub-solver object (subsolver.h; docs/facsi.md
 * "Sub-solvers"). */
#include "subsolver.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "la/la_chol.h"
#include "util/util.h"

/* The built-in kinds: one file precond/sub_KIND.c each, one line here. */
extern const facsi_sub_kind facsi_sub_kind_hypre, facsi_sub_kind_ml, facsi_sub_kind_exact, facsi_sub_kind_cholesky,
    facsi_sub_kind_cholesky_schur, facsi_sub_kind_cholesky_local;
static const facsi_sub_kind *const BUILTIN[] = {&facsi_sub_kind_hypre,          &facsi_sub_kind_ml,
                                                &facsi_sub_kind_exact,          &facsi_sub_kind_cholesky,
                                                &facsi_sub_kind_cholesky_schur, &facsi_sub_kind_cholesky_local};
enum { NBUILTIN = sizeof BUILTIN / sizeof BUILTIN[0], MAX_EXTRA = 16 };
static const facsi_sub_kind *extra[MAX_EXTRA];
static int nextra;

static const char *const BLOCK_NAMES[FACSI_SUB_NBLOCKS] = {"structure", "geometry", "momentum", "schur"};
const char *facsi_sub_block_name(int block) {
  return block >= 0 && block < FACSI_SUB_NBLOCKS ? BLOCK_NAMES[block] : "?";
}

int facsi_sub_count(void) { return NBUILTIN + nextra; }
const facsi_sub_kind *facsi_sub_at(int i) {
  if (i < 0 || i >= facsi_sub_count()) return NULL;
  return i < NBUILTIN ? BUILTIN[i] : extra[i - NBUILTIN];
}
const facsi_sub_kind *facsi_sub_find(const char *name) {
  for (int i = 0; i < facsi_sub_count(); i++)
    if (!strcmp(facsi_sub_at(i)->name, name)) return facsi_sub_at(i);
  return NULL;
}

int facsi_sub_register(const facsi_sub_kind *k) {
  if (!k || !k->name || !k->create || !k->apply || !k->destroy)
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi_sub_register: a kind needs a name and create, apply and destroy");
  if (!strcmp(k->name, "auto") || facsi_sub_find(k->name))
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi_sub_register: a sub-solver named '%s' exists already", k->name);
  if (strlen(k->name) >= FACSI_SUB_NAME_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi_sub_register: name '%s' longer than %d characters", k->name,
                      FACSI_SUB_NAME_MAX - 1);
  if (nextra >= MAX_EXTRA)
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi_sub_register: more than %d added kinds", MAX_EXTRA);
  extra[nextra++] = k;
  return UTIL_OK;
}


void facsi_sub_list_names(int block, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  len += (size_t)snprintf(buf, n, "auto");
  for (int i = 0; i < facsi_sub_count() && len < n; i++)
    if (facsi_sub_at(i)->blocks & (1u << block))
      len += (size_t)snprintf(buf + len, n - len, "%s%s", len ? ", " : "", facsi_sub_at(i)->name);
}

/* ---- options ------------------------------------------------------------------------------------ */
static const facsi_sub_option *find_option(const facsi_sub_kind *k, const char *name) {
  for (int i = 0; i < k->noptions; i++)
    if (!strcmp(k->options[i].name, name)) return &k->options[i];
  return NULL;
}

static void list_options(const facsi_sub_kind *k, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < k->noptions && len < n; i++)
    len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", k->options[i].name);
  if (!k->noptions) snprintf(buf, n, "(none)");
}

/* 0 if text is a valid value of option o; else the allowed range in allowed. */
static int option_value_ok(const facsi_sub_option *o, const char *text, char *allowed, size_t n) {
  char *end;
  errno = 0;
  if (o->type == FACSI_SUB_OPT_CHOICE) {
    size_t len = 0;
    for (int i = 0; o->choices[i]; i++) {
      if (!strcmp(o->choices[i], text)) return 0;
      len += (size_t)snprintf(allowed + len, n > len ? n - len : 0, "%s%s", i ? ", " : "", o->choices[i]);
    }
    return 1;
  }
  double v = strtod(text, &end);
  int ok = end != text && !*end && errno == 0 && isfinite(v) && v >= o->min && v <= o->max;
  if (o->type == FACSI_SUB_OPT_INT) ok = ok && v == floor(v);
  snprintf(allowed, n, "%s in [%g, %g]", o->type == FACSI_SUB_OPT_INT ? "an integer" : "a number", o->min, o->max);
  return !ok;
}

/* Option `name` = value of kind k for block. */
static int check_one_option(int block, const facsi_sub_kind *k, const char *name, const char *value) {
  const facsi_sub_option *op = find_option(k, name);
  char allowed[512];
  if (!op) {
    list_options(k, allowed, sizeof allowed);
    return UTIL_ERROR(UTIL_ERR_INPUT, "[facsi] %s.%s.%s = %s: unknown option of sub-solver '%s'; allowed: %s",
                      facsi_sub_block_name(block), k->name, name, value, k->name, allowed);
  }
  if (option_value_ok(op, value, allowed, sizeof allowed))
    return UTIL_ERROR(UTIL_ERR_INPUT, "[facsi] %s.%s.%s = %s: bad value; allowed: %s", facsi_sub_block_name(block),
                      k->name, name, value, allowed);
  return UTIL_OK;
}

/* The kind named by the first `len` characters of name, allowed for block; else an input error. */
static int kind_for_block(int block, const char *name, size_t len, const facsi_sub_kind **out) {
  char kname[FACSI_SUB_NAME_MAX], names[512];
  snprintf(kname, sizeof kname, "%.*s", (int)len, name);
  const facsi_sub_kind *k = facsi_sub_find(kname);
  *out = k;
  if (k && (k->blocks & (1u << block))) return UTIL_OK;
  facsi_sub_list_names(block, names, sizeof names);
  return UTIL_ERROR(UTIL_ERR_INPUT, "[facsi] %s_solver = %s: %s; allowed: %s", facsi_sub_block_name(block), kname,
                    k ? "this sub-solver does not apply to this block (it needs a symmetric positive definite block)"
                      : "unknown sub-solver",
                    names);
}

int facsi_sub_check(int block, const char *kind, const facsi_sub_opts *o) {
  const facsi_sub_kind *k = NULL;
  int is_auto = !strcmp(kind, "auto");
  if (!is_auto) UTIL_CHECK(kind_for_block(block, kind, strlen(kind), &k));
  for (int i = 0; o && i < o->n; i++) {
    const char *dot = strchr(o->name[i], '.');
    const facsi_sub_kind *ki = k;
    const char *name = o->name[i];
    if (dot) {
      UTIL_CHECK(kind_for_block(block, o->name[i], (size_t)(dot - o->name[i]), &ki));
      name = dot + 1;
    } else if (is_auto) {
      return UTIL_ERROR(UTIL_ERR_INPUT, "[facsi] %s option '%s': with %s_solver = auto an option names its kind "
                        "(BLOCK.KIND.OPTION, e.g. %s.hypre.cycles)", facsi_sub_block_name(block), o->name[i],
                        facsi_sub_block_name(block), facsi_sub_block_name(block));
    }
    UTIL_CHECK(check_one_option(block, ki, name, o->value[i]));
  }
  return UTIL_OK;
}

void facsi_sub_opts_for(const facsi_sub_opts *all, const char *kind, facsi_sub_opts *out) {
  size_t kl = strlen(kind);
  out->n = 0;
  for (int i = 0; all && i < all->n; i++) {
    const char *dot = strchr(all->name[i], '.'), *name = all->name[i];
    if (dot) {
      if ((size_t)(dot - all->name[i]) != kl || strncmp(all->name[i], kind, kl)) continue;
      name = dot + 1;
    }
    snprintf(out->name[out->n], sizeof out->name[out->n], "%s", name);
    snprintf(out->value[out->n], sizeof out->value[out->n], "%s", all->value[i]);
    out->n++;
  }
}

static const char *given(const facsi_sub_opts *o, const char *name) {
  for (int i = 0; o && i < o->n; i++)
    if (!strcmp(o->name[i], name)) return o->value[i];
  return NULL;
}
const char *facsi_sub_opt_str(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name) {
  const char *v = given(o, name);
  if (v) return v;
  const facsi_sub_option *op = find_option(k, name);
  if (!op) return "";
  return block >= 0 && block < FACSI_SUB_NBLOCKS && op->block_def[block] ? op->block_def[block] : op->def;
}
int facsi_sub_opt_choice(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name) {
  const facsi_sub_option *op = find_option(k, name);
  const char *v = facsi_sub_opt_str(k, block, o, name);
  for (int i = 0; op && op->choices && op->choices[i]; i++)
    if (!strcmp(op->choices[i], v)) return i;
  return 0;
}
double facsi_sub_opt_double(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name) {
  return strtod(facsi_sub_opt_str(k, block, o, name), NULL);
}
int facsi_sub_opt_int(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name) {
  return (int)lround(facsi_sub_opt_double(k, block, o, name));
}

void facsi_sub_print_registry(FILE *f) {
  for (int i = 0; i < facsi_sub_count(); i++) {
    const facsi_sub_kind *k = facsi_sub_at(i);
    fprintf(f, "%s: %s\n  blocks:", k->name, k->doc);
    for (int b = 0; b < FACSI_SUB_NBLOCKS; b++)
      if (k->blocks & (1u << b)) fprintf(f, " %s", facsi_sub_block_name(b));
    fprintf(f, "%s\n", k->exact ? " (exact)" : "");
    for (int j = 0; j < k->noptions; j++) {
      const facsi_sub_option *op = &k->options[j];
      fprintf(f, "  BLOCK.%s.%s = %s", k->name, op->name, op->def);
      for (int b = 0; b < FACSI_SUB_NBLOCKS; b++)
        if (op->block_def[b]) fprintf(f, " (%s: %s)", facsi_sub_block_name(b), op->block_def[b]);
      if (op->type == FACSI_SUB_OPT_CHOICE) {
        fprintf(f, "  {");
        for (int c = 0; op->choices[c]; c++) fprintf(f, "%s%s", c ? ", " : "", op->choices[c]);
        fprintf(f, "}");
      } else {
        fprintf(f, "  [%g, %g]", op->min, op->max);
      }
      fprintf(f, "  %s\n", op->doc);
    }
  }
  fprintf(f, "auto: on at most %d ranks cholesky_schur for S and G (while the exact factor fits in %.0f %% of a node's "
          "memory) and ml for F^ and S_p; hypre beyond (docs/facsi.md \"auto\")\n", FACSI_AUTO_MAX_RANKS,
          100 * FACSI_AUTO_MEMORY_FRACTION);
}

/* ---- auto ----------------------------------------------------------------------------------------- */
/* Bytes of the serial factor that ends on rank 0 with cholesky_schur: the interface approaches the whole
 * block as the ranks grow (51 % of S on 16 ranks), so the serial factor (la_chol_estimate_bytes) is the
 * bound used; G is factorised as one scalar matrix applied to its 3 components. */
double facsi_auto_rank0_bytes(const facsi_auto_input *in) {
  return la_chol_estimate_bytes(in->nglobal, in->block == FACSI_SUB_GEOMETRY ? 3 : 1);
}

/* The kind auto uses on one node for block (facsi_sub_resolve below). */
static const char *auto_one_node_kind(int block) {
  return block == FACSI_SUB_MOMENTUM || block == FACSI_SUB_SCHUR ? "ml" : "cholesky_schur";
}

int facsi_sub_auto_may_pick(int block, const char *kind) {
  return !strcmp(kind, "hypre") || !strcmp(kind, auto_one_node_kind(block));
}

const char *facsi_sub_resolve(const facsi_auto_input *in, char *why, size_t n) {
  if (in->block == FACSI_SUB_MOMENTUM || in->block == FACSI_SUB_SCHUR) {
    if (in->nranks > FACSI_AUTO_MAX_RANKS) {
      snprintf(why, n, "%d ranks > %d: ML's aggregation degrades on small parts, so BoomerAMG is used", in->nranks,
               FACSI_AUTO_MAX_RANKS);
      return "hypre";
    }
    snprintf(why, n, "%d rank%s <= %d: ML (the fastest on one node)", in->nranks, in->nranks == 1 ? "" : "s",
             FACSI_AUTO_MAX_RANKS);
    return auto_one_node_kind(in->block);
  }
  double est = facsi_auto_rank0_bytes(in), limit = FACSI_AUTO_MEMORY_FRACTION * in->node_memory_bytes;
  if (in->nranks > FACSI_AUTO_MAX_RANKS) {
    snprintf(why, n, "%d ranks > %d: the substructured factor would put %.0f MB on rank 0 while the others hold their "
             "share, so the distributed AMG is used", in->nranks, FACSI_AUTO_MAX_RANKS, est / 1048576.0);
    return "hypre";
  }
  if (in->node_memory_bytes > 0 && est > limit) {
    snprintf(why, n, "the exact factor (estimated %.0f MB on rank 0) exceeds %.0f %% of the node's %.1f GiB, so the "
             "distributed AMG is used", est / 1048576.0, 100 * FACSI_AUTO_MEMORY_FRACTION,
             in->node_memory_bytes / 1073741824.0);
    return "hypre";
  }
  snprintf(why, n, "%d rank%s <= %d and the exact factor (estimated %.0f MB on rank 0) fits in %.0f %% of the node's "
           "memory: exact substructured Cholesky", in->nranks, in->nranks == 1 ? "" : "s", FACSI_AUTO_MAX_RANKS,
           est / 1048576.0, 100 * FACSI_AUTO_MEMORY_FRACTION);
  return auto_one_node_kind(in->block);
}

/* ---- the object ------------------------------------------------------------------------------------ */
struct facsi_sub {
  const facsi_sub_kind *kind;
  void *state;
};

int facsi_sub_create(const char *kind, const facsi_sub_block *b, const facsi_sub_opts *o, facsi_sub **out) {
  *out = NULL;
  UTIL_CHECK(facsi_sub_check(b->block, kind, o));
  const facsi_sub_kind *k = facsi_sub_find(kind);
  if (!k) return UTIL_ERROR(UTIL_ERR_INPUT, "facsi_sub_create: '%s' is not a concrete sub-solver (resolve auto first)", kind);
  facsi_sub_opts *mine = util_calloc(1, sizeof *mine);
  facsi_sub *s = util_calloc(1, sizeof *s);
  if (!s || !mine) {
    free(s), free(mine);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "facsi_sub_create: no memory");
  }
  facsi_sub_opts_for(o, kind, mine);
  s->kind = k;
  double t0 = util_wtime();
  int st = k->create(b, mine, &s->state);
  free(mine);
  if (st) {
    free(s);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  facsi_sub_stats ss;
  facsi_sub_get_stats(s, &ss);
  util_log(UTIL_LOG_DEBUG, "facsi: %s sub-solver %s set up in %.3f s%s%s", facsi_sub_block_name(b->block), k->name,
           util_wtime() - t0, ss.detail[0] ? ": " : "", ss.detail);
  *out = s;
  return UTIL_OK;
}

int facsi_sub_apply(facsi_sub *s, la_vec x, la_vec y) { return s->kind->apply(s->state, x, y); }

void facsi_sub_get_stats(const facsi_sub *s, facsi_sub_stats *st) {
  memset(st, 0, sizeof *st);
  if (s && s->kind->stats) s->kind->stats(s->state, st);
}
const facsi_sub_kind *facsi_sub_kind_of(const facsi_sub *s) { return s ? s->kind : NULL; }
void *facsi_sub_state(const facsi_sub *s) { return s ? s->state : NULL; }

void facsi_sub_destroy(facsi_sub **ps) {
  facsi_sub *s = *ps;
  if (!s) return;
  s->kind->destroy(s->state);
  free(s);
  *ps = NULL;
}
