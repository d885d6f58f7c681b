/* facsi_sub: the block sub-solvers of FaCSI (docs/facsi.md "Sub-solvers").
 *
 * A sub-solver approximates y = A^-1 x for one block A of the preconditioner: the structure block S, the
 * geometry block G, the fluid momentum block F^ or the pressure Schur complement S_p. Every kind is one
 * file precond/sub_KIND.c that defines one facsi_sub_kind (create / apply / stats / destroy and a table
 * of its options) and one line in the registry table of precond/subsolver.c; a program can add kinds of
 * its own with facsi_sub_register before it creates the preconditioner (examples/).
 *
 * Options are text "BLOCK.KIND.OPTION = value" ([facsi] of the data file, or -s facsi.BLOCK.KIND.OPTION=v):
 * each kind declares its options with type, default, range and meaning; facsi_sub_check refuses an unknown
 * kind, a kind not allowed for the block, an unknown option or a bad value, naming what is allowed.
 * A kind reads its options with facsi_sub_opt_int / _double / _str (the default when not given).
 *
 * The `auto` kind is not a solver: facsi_sub_resolve replaces it by a concrete kind from the block, the
 * rank count and a memory estimate (docs/facsi.md "auto"), and says why; it is the default of every block.
 * All create / apply / destroy calls are collective over the matrix's ranks. */
#ifndef LAMINA_SUBSOLVER_H
#define LAMINA_SUBSOLVER_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>

#include "la/la.h"

#define FACSI_SUB_MUST_CHECK __attribute__((warn_unused_result))
#define FACSI_SUB_NAME_MAX 32
#define FACSI_SUB_MAX_OPTS 32
#define FACSI_SUB_OPT_MAX 64

/* The blocks a sub-solver can serve (bit mask of facsi_sub_kind.blocks). */
enum {
  FACSI_SUB_STRUCTURE = 0, FACSI_SUB_GEOMETRY = 1, FACSI_SUB_MOMENTUM = 2, FACSI_SUB_SCHUR = 3, FACSI_SUB_NBLOCKS = 4
};
#define FACSI_SUB_ALL_BLOCKS 0xFu
#define FACSI_SUB_SPD_BLOCKS ((1u << FACSI_SUB_STRUCTURE) | (1u << FACSI_SUB_GEOMETRY))
const char *facsi_sub_block_name(int block); /* "structure", "geometry", "momentum", "schur" */

/* One option a kind accepts. */
enum { FACSI_SUB_OPT_INT = 0, FACSI_SUB_OPT_DOUBLE = 1, FACSI_SUB_OPT_CHOICE = 2 };
typedef struct facsi_sub_option {
  const char *name;               /* "strong_threshold" */
  int type;                       /* FACSI_SUB_OPT_* */
  const char *def;                /* default as text */
  double min, max;                /* inclusive range of INT / DOUBLE */
  const char *const *choices;     /* CHOICE: NULL-terminated names */
  const char *doc;
  const char *block_def[FACSI_SUB_NBLOCKS]; /* per-block default where not NULL (else def) */
} facsi_sub_option;

/* The option values given for one block and kind (text, as read). */
typedef struct facsi_sub_opts {
  int n;
  char name[FACSI_SUB_MAX_OPTS][FACSI_SUB_OPT_MAX];  /* OPTION (without BLOCK.KIND.) */
  char value[FACSI_SUB_MAX_OPTS][FACSI_SUB_OPT_MAX];
} facsi_sub_opts;

/* What a kind is given to build its solver. */
typedef struct facsi_sub_block {
  int block;                /* FACSI_SUB_* */
  la_mat a;                 /* the block (referenced; outlives the sub-solver unless the kind copies it) */
  int pde_equations;        /* unknowns per node: 3 (S, G, F^) or 1 (S_p); node-major interleaved rows */
  const double *coords;     /* S: 3 coordinates per owned node (rigid-body modes), else NULL */
  int scalar_components;    /* G: 3 identical decoupled scalar blocks (the vector Laplacian), else 0 */
  const char *direct;       /* direct kind for exact factorisations ("UMFPACK", "KLU", ...) */
} facsi_sub_block;

typedef struct facsi_sub_stats {
  double setup_seconds;     /* the last create (max over ranks where the kind reduces it) */
  int64_t memory_bytes;     /* bytes the kind holds on this rank (factors, hierarchy), 0 if unknown */
  int64_t chol_nnz_l;       /* Cholesky kinds: non-zeros of the factor (sum), else 0 */
  int levels;               /* multigrid kinds: levels of the hierarchy, else 0 */
  double complexity;        /* multigrid kinds: operator complexity, else 0 */
  char detail[160];         /* one line for the log: ordering, levels, ... */
} facsi_sub_stats;

typedef struct facsi_sub_kind {
  const char *name;         /* "hypre" */
  const char *doc;          /* one line for --list and docs/facsi.md */
  unsigned blocks;          /* blocks it may serve (bit FACSI_SUB_*) */
  int exact;                /* 1: y = A^-1 x to round-off */
  const facsi_sub_option *options;
  int noptions;
  int (*create)(const facsi_sub_block *b, const facsi_sub_opts *o, void **state);
  int (*apply)(void *state, la_vec x, la_vec y);   /* y = A^-1 x (approximately); x, y on A's row map */
  void (*stats)(const void *state, facsi_sub_stats *s);
  void (*destroy)(void *state);
} facsi_sub_kind;

/* The registry: the built-in kinds and those added by facsi_sub_register (same name = error). */
FACSI_SUB_MUST_CHECK int facsi_sub_register(const facsi_sub_kind *k);
int facsi_sub_count(void);
const facsi_sub_kind *facsi_sub_at(int i);
const facsi_sub_kind *facsi_sub_find(const char *name); /* NULL if unknown ("auto" is not a kind) */
/* "auto, hypre, ml, ..." of the kinds allowed for block. */
void facsi_sub_list_names(int block, char *buf, size_t n);

/* Check kind name for block and the options (names and values); UTIL_ERR_INPUT naming what is allowed.
 * An option is "OPTION" (of `kind`) or "KIND.OPTION" (of KIND, used only when the block's kind is KIND, e.g.
 * after auto chose it); with kind "auto" every option must name its kind. */
FACSI_SUB_MUST_CHECK int facsi_sub_check(int block, const char *kind, const facsi_sub_opts *o);
/* The options of `all` that apply to `kind` (the unqualified ones and "kind.OPTION" stripped to OPTION). */
void facsi_sub_opts_for(const facsi_sub_opts *all, const char *kind, facsi_sub_opts *out);

/* Option accessors for a kind's create: the given value, else the kind's default for that block
 * (block_def, else def); values were checked by facsi_sub_check. */
int facsi_sub_opt_int(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name);
double facsi_sub_opt_double(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name);
const char *facsi_sub_opt_str(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name);
/* A CHOICE option's value as its index in the option's choices (0 for an unknown name or option). */
int facsi_sub_opt_choice(const facsi_sub_kind *k, int block, const facsi_sub_opts *o, const char *name);
/* Print the registry (kinds, blocks, options with defaults) for `lamina precond --list`. */
void facsi_sub_print_registry(FILE *f);

/* `auto` (docs/facsi.md "auto"): on at most FACSI_AUTO_MAX_RANKS ranks the measured single-node best, i.e.
 * for S and G the exact substructured factor (cholesky_schur) while the estimated factor on rank 0 fits in
 * FACSI_AUTO_MEMORY_FRACTION of one node's memory, for F^ and S_p ML; beyond, or when the factor does not fit,
 * the distributed BoomerAMG (hypre). Pure function of its inputs (tested). */
#define FACSI_AUTO_MAX_RANKS 2
#define FACSI_AUTO_MEMORY_FRACTION 0.25
typedef struct facsi_auto_input {
  int block;                  /* FACSI_SUB_* */
  int nranks;
  int64_t nglobal;            /* rows of the block */
  double node_memory_bytes;   /* physical memory of one node (0 = unknown: memory not limiting) */
} facsi_auto_input;
/* Estimated bytes of the exact factor that ends on rank 0 with cholesky_schur (docs/facsi.md "auto"). */
double facsi_auto_rank0_bytes(const facsi_auto_input *in);
/* 1 if auto may pick `kind` for block (hypre, or the one-node kind: cholesky_schur for S and G, ml for F^
 * and S_p): options of such a kind are kept under auto. */
int facsi_sub_auto_may_pick(int block, const char *kind);
/* The kind auto picks, and why (one sentence into why, for the log and run.json). */
const char *facsi_sub_resolve(const facsi_auto_input *in, char *why, size_t n);

/* One sub-solver object. */
typedef struct facsi_sub facsi_sub;
FACSI_SUB_MUST_CHECK int facsi_sub_create(const char *kind, const facsi_sub_block *b, const facsi_sub_opts *o,
                                          facsi_sub **out);
FACSI_SUB_MUST_CHECK int facsi_sub_apply(facsi_sub *s, la_vec x, la_vec y);
void facsi_sub_get_stats(const facsi_sub *s, facsi_sub_stats *st);
const facsi_sub_kind *facsi_sub_kind_of(const facsi_sub *s);
void *facsi_sub_state(const facsi_sub *s); /* the kind's own state (bench/gmres_cost.c reads ML, Cholesky) */
void facsi_sub_destroy(facsi_sub **s);

#endif
