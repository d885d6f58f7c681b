/* solver restart: the state of a run in one checkpoint file, in mesh-node numbering so a checkpoint
 * written on P ranks restarts on Q ranks (docs/checkpoint-format.md "What lamina stores").
 *
 * Stored: the monolithic X and X_prev split per field, the BDF history levels n and n-1 of u, d_f, d_s,
 * v_s, as rows keyed by the global P2 node id (dof_mesh.node_gid, partition-independent) with one column
 * per component; the step, time, BDF order, number of XDMF steps written; and the case it belongs to:
 * the mesh fingerprint (FNV-1a of the global mesh), the global DoF count of every field, and every
 * configuration key as "section.key=value" lines; with solver_checkpoint_write_control also the time-step
 * control and the Newton state that affect the next step (control.*), and with output.cycle > 0 the
 * TAWSS/OSI accumulators (post.*, fsi/post.h; docs/checkpoint-format.md). A restart refuses another mesh, other DoF counts,
 * another time.dt or time.scheme; it allows the end time, output, solver, Newton, FaCSI and checkpoint
 * settings to change and warns about any other changed key. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cycles.h"
#include "fsi/post.h"
#include "io/checkpoint.h"
#include "solver.h"
#include "util/util.h"

static const char *const FIELD_NAMES[FSI_NFIELDS] = {"u", "p", "d_s", "lambda", "d_f"};
static const char *const HIST_NAMES[FSI_NHIST] = {"u", "d_f", "d_s", "v_s"};
static const int HIST_FIELD[FSI_NHIST] = {FSI_U, FSI_DF, FSI_DS, FSI_DS};

/* Mesh-node keys of field f's owned nodes (owned lid = ncomp * i + c, i in owned node order). */
static int owned_keys(const fsi_problem *P, int f, int64_t **keys) {
  const dof_field *fd = &P->field[f];
  UTIL_ALLOC(*keys, fd->nowned_nodes + 1);
  for (int i = 0; i < fd->nowned_nodes; i++) (*keys)[i] = P->dm.node_gid[fd->owned_lnode[i]];
  return UTIL_OK;
}

/* Write (rd = 0) or read (rd = 1) the owned values v of field f as dataset name. */
static int field_rows(const fsi_problem *P, io_ckpt *c, const char *name, int f, double *v, int rd) {
  const dof_field *fd = &P->field[f];
  int64_t *keys = NULL;
  UTIL_CHECK(owned_keys(P, f, &keys));
  int64_t n = P->dm.nnode_global;
  int st = rd ? io_ckpt_get_rows(c, name, n, fd->ncomp, fd->nowned_nodes, keys, v)
              : io_ckpt_put_rows(c, name, n, fd->ncomp, fd->nowned_nodes, keys, v);
  free(keys);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Every vector of S, through field_rows. */
/* The 0D outlet states of levels n and n-1 (fsi/outlets.h), replicated: "zerod.n", "zerod.nm1" with nstate values
 * each (docs/checkpoint-format.md). */
static int zerod_rows(const fsi_problem *P, io_ckpt *c, const fsi_state *S, int rd) {
  static const char *const name[2] = {"zerod.n", "zerod.nm1"};
  int n = P->zd.nstate;
  if (!n) return UTIL_OK;
  for (int l = 0; l < 2; l++) {
    if (!rd) {
      UTIL_CHECK(io_ckpt_put_doubles(c, name[l], n, S->zd[l]));
      continue;
    }
    if (!io_ckpt_has(c, name[l]))
      return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' has no 0D outlet states (%s) but the case has %d 0D outlet(s) "
                        "with %d state(s); allowed: a checkpoint of this case (written with the same outlets)",
                        io_ckpt_file(c), name[l], P->zd.n, n);
    UTIL_CHECK(io_ckpt_get_doubles(c, name[l], n, S->zd[l]));
  }
  return UTIL_OK;
}

static int state_rows(const fsi_problem *P, io_ckpt *c, const fsi_state *S, int rd) {
  char name[IO_CKPT_NAME_MAX];
  for (int f = 0; f < FSI_NFIELDS; f++) {
    snprintf(name, sizeof name, "X.%s", FIELD_NAMES[f]);
    UTIL_CHECK(field_rows(P, c, name, f, fsi_state_field(P, S->X, f), rd));
    snprintf(name, sizeof name, "X_prev.%s", FIELD_NAMES[f]);
    UTIL_CHECK(field_rows(P, c, name, f, fsi_state_field(P, S->X_prev, f), rd));
  }
  for (int k = 0; k < FSI_NHIST; k++)
    for (int l = 0; l < 2; l++) {
      snprintf(name, sizeof name, "history.%s.%s", HIST_NAMES[k], l ? "nm1" : "n");
      UTIL_CHECK(field_rows(P, c, name, HIST_FIELD[k], la_vec_data(S->h[k][l]), rd));
    }
  UTIL_CHECK(zerod_rows(P, c, S, rd));
  return UTIL_OK;
}

/* "section.key=value\n" for every configuration key (malloc'ed). */
static int config_lines(const config *cfg, char **out) {
  size_t cap = 0;
  FILE *f = open_memstream(out, &cap);
  if (!f) return UTIL_ERROR(UTIL_ERR_MEMORY, "checkpoint: no memory for the configuration text");
  char name[160], val[CONFIG_PATH_MAX + 64];
  int st = UTIL_OK;
  for (int i = 0; i < config_key_count() && !st; i++) {
    const char *sec, *key;
    st = config_key_at(i, &sec, &key);
    snprintf(name, sizeof name, "%s.%s", sec, key);
    if (!st) st = config_get(cfg, name, val, sizeof val);
    if (!st) fprintf(f, "%s=%s\n", name, val);
  }
  fclose(f);
  if (st) free(*out), *out = NULL;
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* The step control and the solver quantities that affect the next step (docs/running.md "Robust solves"):
 * cut level, good sub-steps, retries, the BDF history spacing h_prev and the Newton reference scales. */
static int control_write(io_ckpt *c, const solver_step_control *ctl, const solver *s) {
  UTIL_CHECK(io_ckpt_put_int(c, "control.level", ctl->level));
  UTIL_CHECK(io_ckpt_put_int(c, "control.good", ctl->good));
  UTIL_CHECK(io_ckpt_put_int(c, "control.retries", ctl->retries));
  UTIL_CHECK(io_ckpt_put_double(c, "control.h_prev", s->h_prev));
  UTIL_CHECK(io_ckpt_put_doubles(c, "control.s_ref", FSI_NFIELDS, s->s_ref));
  return UTIL_OK;
}

static int control_read(io_ckpt *c, solver_step_control *ctl, solver *s) {
  memset(ctl, 0, sizeof *ctl);
  s->h_prev = 0;
  memset(s->s_ref, 0, sizeof s->s_ref);
  if (!io_ckpt_has(c, "control.level")) return UTIL_OK; /* written before the step control existed */
  int64_t v = 0;
  UTIL_CHECK(io_ckpt_get_int(c, "control.level", &v));
  const int max_cuts = s->P->cfg.time.max_cuts;
  if (v < 0 || v > max_cuts)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': control.level = %lld outside 0..%d; allowed: a cut level up to "
                      "time.max_cuts = %d (restart with time.max_cuts >= %lld)", io_ckpt_file(c), (long long)v,
                      max_cuts, max_cuts, (long long)v);
  ctl->level = (int)v;
  UTIL_CHECK(io_ckpt_get_int(c, "control.good", &v));
  ctl->good = (int)v;
  UTIL_CHECK(io_ckpt_get_int(c, "control.retries", &ctl->retries));
  UTIL_CHECK(io_ckpt_get_double(c, "control.h_prev", &s->h_prev));
  UTIL_CHECK(io_ckpt_get_doubles(c, "control.s_ref", FSI_NFIELDS, s->s_ref));
  return UTIL_OK;
}

int solver_checkpoint_write(const fsi_problem *P, const fsi_state *S, const char *path, int64_t xdmf_steps) {
  return solver_checkpoint_write_control(P, S, path, xdmf_steps, NULL, NULL);
}

int solver_checkpoint_write_control(const fsi_problem *P, const fsi_state *S, const char *path, int64_t xdmf_steps,
                                    const solver_step_control *ctl, const solver *s) {
  io_ckpt *c = NULL;
  UTIL_CHECK(io_ckpt_create(path, &c));
  char *text = NULL;
  int st = config_lines(&P->cfg, &text);
  if (!st && ctl && s) st = control_write(c, ctl, s);
  if (!st) st = io_ckpt_put_int(c, "step", S->step);
  if (!st) st = io_ckpt_put_double(c, "time", S->time);
  if (!st) st = io_ckpt_put_int(c, "bdf_order", P->bdf.order);
  if (!st) st = io_ckpt_put_double(c, "dt", P->cfg.time.dt);
  if (!st) st = io_ckpt_put_int(c, "xdmf_steps", xdmf_steps);
  if (!st) st = io_ckpt_put_int(c, "mesh_fingerprint", (int64_t)P->mesh_fingerprint);
  if (!st) st = io_ckpt_put_int(c, "nnode_global", P->dm.nnode_global);
  char name[IO_CKPT_NAME_MAX];
  for (int f = 0; f < FSI_NFIELDS && !st; f++) {
    snprintf(name, sizeof name, "ndof.%s", FIELD_NAMES[f]);
    st = io_ckpt_put_int(c, name, P->field[f].nglobal);
  }
  if (!st) st = io_ckpt_put_string(c, "configuration", text);
  free(text);
  if (!st) st = state_rows(P, c, S, 0);
  if (!st && s && s->post) st = fsi_post_checkpoint_write(s->post, P, c); /* TAWSS/OSI accumulators */
  if (!st && s && s->cycles) st = solver_cycles_checkpoint_write(s->cycles, c); /* time.cycles (cycles.h) */
  if (st) {
    io_ckpt_discard(&c);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  UTIL_CHECK(io_ckpt_commit(&c));
  return UTIL_OK;
}

/* Keys a restart may change without a warning (prefixes of "section.key"). */
static int key_may_change(const char *name) {
  /* mesh.type / mesh.file: the same mesh may come from another source (an in-memory tube and its offline
   * partitioning, docs/parallel.md "Offline partitioning"); check_case's fingerprint decides */
  static const char *const ok[] = {"time.end", "time.max_cuts", "time.regrow_after", "output.", "solver.", "newton.",
                                   "facsi.", "checkpoint.", "probe.", "partition.", "mesh.type", "mesh.file"};
  for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
    if (!strncmp(name, ok[i], strlen(ok[i]))) return 1;
  return 0;
}

/* Compare the stored configuration with the case: time.dt / time.scheme must agree (refuse), other
 * physics keys that differ are warned about. */
static int compare_config(const fsi_problem *P, const char *path, const char *text) {
  char line[CONFIG_PATH_MAX + 256], cur[CONFIG_PATH_MAX + 64];
  int nwarn = 0;
  for (const char *s = text; *s;) {
    const char *e = strchr(s, '\n');
    size_t n = e ? (size_t)(e - s) : strlen(s);
    if (n >= sizeof line) n = sizeof line - 1;
    memcpy(line, s, n), line[n] = '\0';
    s = e ? e + 1 : s + strlen(s);
    char *eq = strchr(line, '=');
    if (!eq) continue;
    *eq = '\0';
    if (config_get(&P->cfg, line, cur, sizeof cur)) {
      util_error_clear();
      continue; /* a key this version no longer has */
    }
    if (!strcmp(cur, eq + 1)) continue;
    if (!strcmp(line, "time.dt") || !strcmp(line, "time.scheme"))
      return UTIL_ERROR(UTIL_ERR_INPUT,
                        "checkpoint '%s' was written with %s = %s, the case has %s = %s: a restart keeps the time "
                        "discretisation (start a new run to change it)",
                        path, line, eq + 1, line, cur);
    if (!key_may_change(line)) {
      util_log(UTIL_LOG_WARN, "restart: %s changed from %s (checkpoint) to %s", line, eq + 1, cur);
      nwarn++;
    }
  }
  if (nwarn) util_log(UTIL_LOG_WARN, "restart: %d physics key(s) differ from the checkpoint's run", nwarn);
  return UTIL_OK;
}

/* Refuse a checkpoint of another mesh or discretisation, naming both. */
static int check_case(const fsi_problem *P, io_ckpt *c, const char *path) {
  int64_t fp = 0, nn = 0;
  UTIL_CHECK(io_ckpt_get_int(c, "mesh_fingerprint", &fp));
  UTIL_CHECK(io_ckpt_get_int(c, "nnode_global", &nn));
  if ((uint64_t)fp != P->mesh_fingerprint || nn != P->dm.nnode_global)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' belongs to another mesh: fingerprint %016" PRIx64 " with %lld P2 nodes, the "
                      "case's mesh (%s) has fingerprint %016" PRIx64 " with %lld P2 nodes",
                      path, (uint64_t)fp, (long long)nn,
                      P->cfg.mesh.type == CONFIG_MESH_GMSH || P->cfg.mesh.type == CONFIG_MESH_PARTITIONED
                          ? P->cfg.mesh.file : "tube generator",
                      P->mesh_fingerprint, (long long)P->dm.nnode_global);
  char name[IO_CKPT_NAME_MAX];
  for (int f = 0; f < FSI_NFIELDS; f++) {
    int64_t n = 0;
    snprintf(name, sizeof name, "ndof.%s", FIELD_NAMES[f]);
    UTIL_CHECK(io_ckpt_get_int(c, name, &n));
    if (n != P->field[f].nglobal)
      return UTIL_ERROR(UTIL_ERR_INPUT,
                        "checkpoint '%s' belongs to another discretisation: field %s has %lld DoFs there and %lld "
                        "in the case",
                        path, FIELD_NAMES[f], (long long)n, (long long)P->field[f].nglobal);
  }
  char *text = NULL;
  UTIL_CHECK(io_ckpt_get_string(c, "configuration", &text));
  int st = compare_config(P, path, text);
  free(text);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int solver_checkpoint_read(const fsi_problem *P, fsi_state *S, const char *path, int64_t *xdmf_steps) {
  return solver_checkpoint_read_control(P, S, path, xdmf_steps, NULL, NULL);
}

int solver_checkpoint_read_control(const fsi_problem *P, fsi_state *S, const char *path, int64_t *xdmf_steps,
                                   solver_step_control *ctl, solver *s) {
  io_ckpt *c = NULL;
  UTIL_CHECK(io_ckpt_open(path, &c));
  int64_t step = 0;
  double time = 0;
  int st = check_case(P, c, path);
  if (!st && ctl && s) st = control_read(c, ctl, s);
  if (!st) st = io_ckpt_get_int(c, "step", &step);
  if (!st) st = io_ckpt_get_double(c, "time", &time);
  if (!st) st = io_ckpt_get_int(c, "xdmf_steps", xdmf_steps);
  if (!st) st = state_rows(P, c, S, 1);
  if (!st && s && s->post) st = fsi_post_checkpoint_read(s->post, P, c, step); /* TAWSS/OSI accumulators */
  io_ckpt_close(&c);
  UTIL_CHECK(st);
  S->step = step;
  S->time = time;
  return UTIL_OK;
}
