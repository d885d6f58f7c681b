/* solver time loop: BDF2 (BDF1 on the first step, or throughout), Newton per step (solver_step), the
 * outputs steps.csv, newton.csv, probe_theta<deg>.csv and XDMF (fluid, wall, interface), checkpoints
 * every [checkpoint] every steps / seconds, restart (--restart), SIGTERM/SIGINT/SIGUSR1 handling and
 * the provenance files run.ini / run.json (docs/running.md, docs/architecture.md "One time step"). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fsi/flux.h"
#include "fsi/post.h"
#include "io/checkpoint.h"
#include "io/csv.h"
#include "io/provenance.h"
#include "io/xdmf.h"
#include "solver.h"
#include "cycles.h"
#include "timings.h"
#include "util/usignal.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- probes: lines of constant theta on Gamma ------------------------------------------------------ */
typedef struct {
  double theta;     /* radians */
  int n;            /* owned d_s nodes on the line */
  int *node;        /* owned d_s node indices */
  int64_t ntotal, offset;
  io_csv *csv;
} probe;

static int probe_setup(fsi_problem *P, double deg, int restart, double t_restart, probe *pr) {
  memset(pr, 0, sizeof *pr);
  pr->theta = deg * M_PI / 180;
  const dof_field *fs = &P->field[FSI_DS];
  UTIL_ALLOC(pr->node, fs->nowned_nodes + 1);
  for (int i = 0; i < fs->nowned_nodes; i++) {
    int l = fs->owned_lnode[i];
    if (!(P->dm.node_flags[l] & DOF_NODE_FACE(MESH_FACE_INTERFACE))) continue;
    const double *x = &fs->owned_xyz[3 * i];
    double dth = remainder(atan2(x[1], x[0]) - pr->theta, 2 * M_PI);
    if (fabs(dth) < 1e-3) pr->node[pr->n++] = i;
  }
  int np = util_size();
  double *cnt;
  UTIL_CALLOC(cnt, np);
  cnt[util_rank()] = pr->n;
  UTIL_CHECK(util_allreduce_sum_double(cnt, np));
  for (int r = 0; r < np; r++) {
    if (r < util_rank()) pr->offset += (int64_t)cnt[r];
    pr->ntotal += (int64_t)cnt[r];
  }
  free(cnt);
  char path[CONFIG_PATH_MAX + 64];
  char name[32];
  snprintf(name, sizeof name, "%g", deg);
  snprintf(path, sizeof path, "%s/probe_theta%s.csv", P->cfg.output.directory, name);
  if (restart) UTIL_CHECK(io_csv_truncate_after(path, t_restart));
  UTIL_CHECK(io_csv_open(path, "time,z,x,y,u_r,u_theta,u_z,v_r", restart, &pr->csv));
  return UTIL_OK;
}

static int cmp_z(const void *a, const void *b) {
  double za = ((const double *)a)[1], zb = ((const double *)b)[1];
  return (za > zb) - (za < zb);
}

static int probe_write(fsi_problem *P, const fsi_state *S, probe *pr) {
  double *rows;
  UTIL_CALLOC(rows, 8 * pr->ntotal + 1);
  const dof_field *fs = &P->field[FSI_DS];
  for (int k = 0; k < pr->n; k++) {
    int i = pr->node[k];
    const double *x = &fs->owned_xyz[3 * i], *d = la_vec_data(S->h[FSI_H_DS][0]) + 3 * i,
                 *v = la_vec_data(S->h[FSI_H_VS][0]) + 3 * i;
    double th = atan2(x[1], x[0]), c = cos(th), s = sin(th), *r = &rows[8 * (pr->offset + k)];
    r[0] = S->time, r[1] = x[2], r[2] = x[0], r[3] = x[1];
    r[4] = c * d[0] + s * d[1], r[5] = -s * d[0] + c * d[1], r[6] = d[2], r[7] = c * v[0] + s * v[1];
  }
  int st = util_allreduce_sum_double(rows, (int)(8 * pr->ntotal));
  if (!st && util_rank() == 0) {
    qsort(rows, (size_t)pr->ntotal, 8 * sizeof(double), cmp_z);
    for (int64_t k = 0; !st && k < pr->ntotal; k++) st = io_csv_row(pr->csv, 8, &rows[8 * k]);
  }
  free(rows);
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

/* ---- XDMF: fluid (u numbering), wall (d_s numbering), interface (Gamma node set) ------------------- */
typedef struct {
  io_xdmf *fluid, *wall, *iface;
  dof_field gamma;
  int have_gamma;
  int64_t first_step; /* XDMF steps kept from the run a restart continues */
  int64_t steps;      /* XDMF steps in the series */
  fsi_post *post;     /* strain, WSS, TAWSS/OSI cell fields (fsi/post.h; set after xdmf_setup) */
} xdmf_out;

static int xdmf_block(fsi_problem *P, const dof_field *f, int kind, const char *name, int64_t first, io_xdmf **w) {
  const dof_mesh *dm = &P->dm;
  int nc = 0;
  for (int t = 0; t < dm->ntet; t++) nc += dm->tet_kind[t] == kind;
  int64_t *conn;
  UTIL_ALLOC(conn, 10 * nc + 1);
  nc = 0;
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != kind) continue;
    for (int a = 0; a < 10; a++) conn[10 * nc + a] = f->node_fid[dm->tet_lnode[10 * t + a]];
    nc++;
  }
  int st = io_xdmf_create_restart(P->cfg.output.directory, name, IO_CELL_TET10, f->nowned_nodes,
                                  dof_field_owned_xyz(f), nc, conn, first, w);
  free(conn);
  UTIL_CHECK(st);
  return UTIL_OK;
}

static int xdmf_setup(fsi_problem *P, int64_t first, xdmf_out *o) {
  memset(o, 0, sizeof *o);
  o->first_step = o->steps = first;
  UTIL_CHECK(xdmf_block(P, &P->field[FSI_U], MESH_KIND_FLUID, "fluid", first, &o->fluid));
  UTIL_CHECK(xdmf_block(P, &P->field[FSI_DS], MESH_KIND_SOLID, "wall", first, &o->wall));
  const dof_mesh *dm = &P->dm;
  char *in;
  UTIL_CALLOC(in, dm->nnode + 1);
  for (int l = 0; l < dm->nnode; l++) in[l] = (dm->node_flags[l] & DOF_NODE_FACE(MESH_FACE_INTERFACE)) != 0;
  int st = dof_field_create_nodeset(dm, "gamma", 3, in, &o->gamma);
  free(in);
  UTIL_CHECK(st);
  o->have_gamma = 1;
  int64_t *conn;
  UTIL_ALLOC(conn, 6 * dm->niface + 1);
  for (int e = 0; e < dm->niface; e++)
    for (int a = 0; a < 6; a++) conn[6 * e + a] = o->gamma.node_fid[dm->iface_lnode[6 * e + a]];
  st = io_xdmf_create_restart(P->cfg.output.directory, "interface", IO_CELL_TRI6, o->gamma.nowned_nodes,
                              dof_field_owned_xyz(&o->gamma), dm->niface, conn, first, &o->iface);
  free(conn);
  UTIL_CHECK(st);
  return UTIL_OK;
}

/* Restart: remove the step files of the three series after the checkpoint's XDMF steps (0..first-1 are
 * kept; the index already lists only those, xdmf_setup), so the .h5 data agree with the index. */
static int xdmf_prune(fsi_problem *P, int64_t first) {
  static const char *const names[3] = {"fluid", "wall", "interface"};
  int64_t removed = 0, n;
  for (int k = 0; k < 3; k++) {
    UTIL_CHECK(io_xdmf_restart_prune(P->cfg.output.directory, names[k], first, &n));
    removed += n;
  }
  if (removed)
    util_log(UTIL_LOG_INFO, "restart: removed %lld XDMF step file(s) after the checkpoint's step %lld of the series",
             (long long)removed, (long long)first - 1);
  return UTIL_OK;
}

/* Close the three series (the first failure is returned; every writer is freed). */
static int xdmf_free(xdmf_out *o) {
  int st = UTIL_OK, s;
  io_xdmf **w[3] = {&o->fluid, &o->wall, &o->iface};
  for (int k = 0; k < 3; k++)
    if (*w[k] && (s = io_xdmf_close(w[k])) && !st) st = s;
  if (o->have_gamma) dof_field_free(&o->gamma);
  o->have_gamma = 0;
  return st;
}

/* Absolute pressure at the owned P2 fluid nodes: vertex values, edge midpoints = mean of the two ends, plus
 * [fluid] reference_pressure (the unknown is the gauge p - p_ref, docs/registry.md "Reference pressure"). */
static void pressure_p2(fsi_problem *P, double *pv) {
  const dof_mesh *dm = &P->dm;
  const double pref = P->cfg.fluid.reference_pressure;
  const dof_field *fu = &P->field[FSI_U], *fp = &P->field[FSI_P];
  const double *po = la_vec_data(P->ovl[FSI_P]);
  static const int edge[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    const int *ln = &dm->tet_lnode[10 * t];
    for (int a = 0; a < 10; a++) {
      int64_t i = fu->node_fid[ln[a]] - fu->first_node;
      if (i < 0 || i >= fu->nowned_nodes) continue;
      if (a < 4) pv[i] = po[dof_field_lid(fp, ln[a], 0)] + pref;
      else
        pv[i] = 0.5 * (po[dof_field_lid(fp, ln[edge[a - 4][0]], 0)] + po[dof_field_lid(fp, ln[edge[a - 4][1]], 0)]) +
                pref;
    }
  }
}

/* The fields of X^n (S->X after fsi_state_advance) and the wall history level n at t^n. */
static int xdmf_write(fsi_problem *P, const fsi_state *S, xdmf_out *o) {
  for (int f = 0; f < FSI_NFIELDS; f++) {
    UTIL_CHECK(fsi_mono_get(P, S->X, f, P->own[f]));
    UTIL_CHECK(la_vec_import(P->ovl[f], P->own[f], P->field[f].import));
  }
  double *pv, *gd, *gl;
  int nfu = P->field[FSI_U].nowned_nodes, ng = o->gamma.nowned_nodes;
  UTIL_CALLOC(pv, nfu + 1);
  UTIL_CALLOC(gd, 3 * ng + 1);
  UTIL_CALLOC(gl, 3 * ng + 1);
  pressure_p2(P, pv);
  const double *dso = la_vec_data(P->ovl[FSI_DS]), *lo = la_vec_data(P->ovl[FSI_LAM]);
  for (int i = 0; i < ng; i++) {
    int l = o->gamma.owned_lnode[i];
    for (int c = 0; c < 3; c++) {
      int ls = dof_field_lid(&P->field[FSI_DS], l, c), ll = dof_field_lid(&P->field[FSI_LAM], l, c);
      gd[3 * i + c] = ls >= 0 ? dso[ls] : 0;
      gl[3 * i + c] = ll >= 0 ? lo[ll] : 0;
    }
  }
  int *region = util_malloc((size_t)P->dm.ntet + 1, sizeof *region), nr = 0;
  for (int t = 0; region && t < P->dm.ntet; t++)
    if (P->dm.tet_kind[t] == MESH_KIND_SOLID) region[nr++] = P->dm.tet_region[t];
  int st = region ? UTIL_OK : UTIL_ERR_MEMORY;
  st = util_agree(st);
  if (!st) st = io_xdmf_begin_step(o->fluid, S->time);
  if (!st) st = io_xdmf_node_field(o->fluid, "velocity", 3, la_vec_data(P->own[FSI_U]));
  if (!st) st = io_xdmf_node_field(o->fluid, "pressure", 1, pv);
  if (!st) st = io_xdmf_node_field(o->fluid, "mesh_displacement", 3, la_vec_data(P->own[FSI_DF]));
  if (!st) st = io_xdmf_end_step(o->fluid);
  if (!st) st = io_xdmf_begin_step(o->wall, S->time);
  if (!st) st = io_xdmf_node_field(o->wall, "displacement", 3, la_vec_data(S->h[FSI_H_DS][0]));
  if (!st) st = io_xdmf_node_field(o->wall, "velocity", 3, la_vec_data(S->h[FSI_H_VS][0]));
  if (!st) st = io_xdmf_cell_field_int(o->wall, "region", region);
  if (!st && o->post) st = fsi_post_write_wall(o->post, P, S->X, o->wall);
  if (!st) st = io_xdmf_end_step(o->wall);
  if (!st) st = io_xdmf_begin_step(o->iface, S->time);
  if (!st) st = io_xdmf_node_field(o->iface, "displacement", 3, gd);
  if (!st) st = io_xdmf_node_field(o->iface, "lambda", 3, gl);
  if (!st && P->stent_frac) st = io_xdmf_cell_field(o->iface, "stent", 1, P->stent_frac); /* docs/output.md */
  if (!st && o->post) st = fsi_post_write_interface(o->post, P, S->X, S->step, o->iface);
  if (!st) st = io_xdmf_end_step(o->iface);
  if (!st) o->steps++;
  free(pv), free(gd), free(gl), free(region);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ---- the loop ------------------------------------------------------------------------------------- */
static void log_dofs(const fsi_problem *P) {
  util_log(UTIL_LOG_INFO, "DoFs: u %lld, p %lld, d_s %lld, lambda %lld, d_f %lld, total %lld (%d rank(s))",
           (long long)P->field[FSI_U].nglobal, (long long)P->field[FSI_P].nglobal,
           (long long)P->field[FSI_DS].nglobal, (long long)P->field[FSI_LAM].nglobal,
           (long long)P->field[FSI_DF].nglobal, (long long)P->mono.nglobal, util_size());
}

/* Memory line (collective): the resident set now or its peak, largest rank and sum, and bytes per DoF
 * (docs/running.md "Progress line"); *m gets the numbers. */
static int log_memory(const fsi_problem *P, const char *when, int peak, util_rss_stats *m) {
  UTIL_CHECK(util_rss_summary(m));
  double mx = (double)(peak ? m->peak_max : m->rss_max), sm = (double)(peak ? m->peak_sum : m->rss_sum);
  util_log(UTIL_LOG_INFO, "memory %s: %s %.0f MB on the largest rank, %.0f MB on all ranks, %.0f bytes/DoF", when,
           peak ? "peak resident" : "resident", mx / 1048576.0, sm / 1048576.0,
           P->mono.nglobal > 0 ? sm / (double)P->mono.nglobal : 0.0);
  return UTIL_OK;
}

/* newton.csv: one row per Newton correction (solver.type = facsi); a failed attempt also gets the row of
 * its last residual (no GMRES columns), so the iterations of a failed step are recorded. */
static int newton_rows(io_csv *f, int64_t n, const solver_newton_result *nr, int attempt, int substep, double dt) {
  int last = nr->converged ? nr->iterations : nr->iterations + 1, st = UTIL_OK;
  for (int k = 0; !st && k < last && k < SOLVER_NEWTON_HIST; k++) { /* GMRES columns are 0 where no solve ran */
    double row[13] = {(double)n, k, nr->hist[k], nr->gmres_its[k], nr->gmres_res[k], nr->gmres_rtol[k],
                      nr->prec_setup[k], nr->gmres_sec[k], nr->rho[k], nr->rho_field[k], attempt, substep, dt};
    st = io_csv_row(f, 13, row);
  }
  UTIL_CHECK(util_agree(st)); /* rank 0 writes: every rank leaves on its failure (docs/running.md "I/O errors") */
  return UTIL_OK;
}

/* "12;11;9": GMRES iterations of each Newton correction (progress line). */
static void gmres_list(const solver_newton_result *nr, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int k = 0; k < nr->iterations && k < 64 && len < n; k++)
    len += (size_t)snprintf(buf + len, n - len, "%s%d", k ? ";" : "", nr->gmres_its[k]);
}


/* Everything one run carries through its loop. */
typedef struct run_ctx {
  fsi_problem *P;
  const solver_run_options *opt;
  solver s;
  fsi_state S;
  io_csv *steps, *newton;
  fsi_flux flux;      /* steps.csv Q_<name>, p_<name>, dp columns (fsi/flux.h) */
  probe pr[CONFIG_MAX_PROBES];
  int npr;
  xdmf_out xo;
  int64_t nsteps;     /* last step of the run */
  int64_t first;      /* S.step when this invocation started (0, or the restart step) */
  double t_start;     /* wall clock at the loop start */
  double t_ckpt;      /* wall clock of the last checkpoint (or the start) */
  int64_t ckpt_step;  /* step of the last checkpoint written (-1: none) */
  int restarted;
  int stopped;        /* a signal stopped the run after its checkpoint */
  char restart_path[CONFIG_PATH_MAX + 64];
  io_prov *prov;      /* run.json */
  int solvers_recorded; /* facsi_solvers written into run.json (run_record_solvers) */
  /* robust stepping (docs/running.md "Robust solves") */
  solver_step_control ctl;
  fsi_state saved;    /* the state before the current (sub-)step, for a retry */
  fsi_state good;     /* the state at the start of the current step (the last good step) */
  solver_step_control good_ctl;              /* the step control, */
  double good_h_prev, good_s_ref[FSI_NFIELDS]; /* the BDF spacing and Newton reference scales there */
  int have_saved;
  solver_timings tm;  /* per-phase seconds of this invocation (timings.csv) */
  fsi_post post;      /* derived outputs and the TAWSS/OSI accumulators (fsi/post.h) */
  int have_post;
  solver_cycles cyc;  /* time.cycles: the periodic-state tracker (cycles.h) */
  int have_cyc;
  io_csv *cycles_csv; /* cycles.csv: the change of every completed cycle */
  int periodic;       /* the periodic state was reached: the loop ends */
} run_ctx;

static const char STEPS_HEADER[] =
    "step,time,newton_iterations,linear_iterations,residual_initial,residual_final,wall_seconds,assembly_seconds,"
    "solve_seconds,energy,inlet_pressure,gmres_per_newton,prec_setup_seconds,gmres_seconds,retries,dt,substeps,jacobians,"
    "lateral_shift";
static const char NEWTON_HEADER[] =
    "step,newton_iteration,residual,gmres_iterations,gmres_residual,gmres_rtol,prec_setup_seconds,gmres_seconds,"
    "scaled_residual,field,attempt,substep,dt";

/* steps.csv: STEPS_HEADER, then Q_<name>, p_<name> per fluid face group and dp (fsi/flux.h; the same
 * columns on a restart, since they follow from the mesh's groups). */
static int run_open_steps(run_ctx *r, const char *path) {
  UTIL_CHECK(fsi_flux_setup(r->P, &r->flux));
  size_t size = sizeof STEPS_HEADER + (size_t)(r->flux.n + fsi_outlets_ncols(r->P)) * (2 * MESH_NAME_MAX + 8) + 8;
  char *header = util_calloc(size, 1);
  if (!header) return UTIL_ERROR(UTIL_ERR_MEMORY, "steps.csv: no memory for the header (%zu bytes)", size);
  memcpy(header, STEPS_HEADER, sizeof STEPS_HEADER);
  int st = fsi_flux_header(&r->flux, header, size);
  if (!st) st = fsi_outlets_header(r->P, header, size); /* P0d_<name> and the 0D states (fsi/outlets.h) */
  if (!st) st = io_csv_open(path, header, r->restarted, &r->steps);
  free(header);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* steps.csv, newton.csv, probes and XDMF; on a restart they continue after the checkpoint's step. */
static int run_open_outputs(run_ctx *r) {
  const config *c = &r->P->cfg;
  char path[CONFIG_PATH_MAX + 32];
  double last = (double)r->S.step;
  snprintf(path, sizeof path, "%s/steps.csv", c->output.directory);
  if (r->restarted) UTIL_CHECK(io_csv_truncate_after(path, last));
  UTIL_CHECK(run_open_steps(r, path));
  /* every solver type (the direct solver's rows have zero GMRES columns); cut back also when the restart changed
   * the solver */
  snprintf(path, sizeof path, "%s/newton.csv", c->output.directory);
  if (r->restarted) UTIL_CHECK(io_csv_truncate_after(path, last));
  UTIL_CHECK(io_csv_open(path, NEWTON_HEADER, r->restarted, &r->newton));
  for (int k = 0; k < c->probe.n_angles; k++) {
    UTIL_CHECK(probe_setup(r->P, c->probe.angles[k], r->restarted, r->S.time, &r->pr[k]));
    r->npr++;
  }
  return UTIL_OK;
}

/* Close every output (the first failure is returned; everything is freed). */
static int run_close_outputs(run_ctx *r) {
  int st = xdmf_free(&r->xo), s;
  for (int k = 0; k < r->npr; k++) {
    if ((s = io_csv_close(&r->pr[k].csv)) && !st) st = s;
    free(r->pr[k].node);
  }
  r->npr = 0;
  if ((s = io_csv_close(&r->steps)) && !st) st = s;
  fsi_flux_free(&r->flux);
  if (r->newton && (s = io_csv_close(&r->newton)) && !st) st = s;
  return util_agree(st); /* the CSV files are rank 0's: every rank returns its status */
}

/* Write the checkpoint of S.step to output.directory and keep the checkpoint.keep newest. */
static int run_checkpoint(run_ctx *r) {
  const config *c = &r->P->cfg;
  char path[CONFIG_PATH_MAX + 64];
  UTIL_CHECK(io_ckpt_path(c->output.directory, r->S.step, path, sizeof path));
  double t0 = util_wtime();
  UTIL_CHECK(solver_checkpoint_write_control(r->P, &r->S, path, r->xo.steps, &r->ctl, &r->s));
  UTIL_CHECK(io_ckpt_prune(c->output.directory, c->checkpoint.keep));
  r->t_ckpt = util_wtime();
  r->tm.checkpoint += r->t_ckpt - t0;
  r->ckpt_step = r->S.step;
  /* a restart starts with fresh fluid preconditioners: so does the run that goes on (facsi.reuse), and
   * N steps + restart + N steps equal 2N steps (docs/checkpoint-format.md) */
  if (r->s.fc) facsi_invalidate(r->s.fc);
  util_log(UTIL_LOG_INFO, "checkpoint %s (step %lld, t = %.6g s) written in %.2f s", path, (long long)r->S.step,
           r->S.time, r->t_ckpt - t0);
  return UTIL_OK;
}

/* A checkpoint is due every checkpoint.every steps or after checkpoint.seconds of wall time (rank 0's
 * clock decides, so every rank agrees). */
static int run_checkpoint_due(const run_ctx *r, int *due) {
  const config_checkpoint *k = &r->P->cfg.checkpoint;
  double flag = 0;
  if (k->every > 0 && r->S.step % k->every == 0) flag = 1;
  if (k->seconds > 0 && util_rank() == 0 && util_wtime() - r->t_ckpt >= k->seconds) flag = 1;
  UTIL_CHECK(util_allreduce_max_double(&flag, 1));
  *due = flag > 0;
  return UTIL_OK;
}

/* The steps.csv row and progress line of a completed step; nr sums its sub-steps (the GMRES list of the
 * last attempt of each), with retries failed attempts and dt_min the smallest sub-step. */
static int run_step_outputs(run_ctx *r, const solver_newton_result *nr, double wall, int retries, double dt_min,
                            int substeps) {
  fsi_problem *P = r->P;
  const config *c = &P->cfg;
  double e[5] = {0};
  UTIL_CHECK(fsi_energy(P, &r->S, e));
  double mean = nr->iterations > 0 ? (double)nr->linear_iterations / nr->iterations : 0;
  UTIL_CHECK(fsi_flux_compute(P, r->S.X, &r->flux));
  double shift = 0; /* the wall's lateral shift (docs/output.md "steps.csv: lateral shift") */
  UTIL_CHECK(solver_diag_step(&r->s, &r->S, &shift));
  double base[19] = {(double)r->S.step, r->S.time, nr->iterations, nr->linear_iterations, nr->r0, nr->rfinal, wall,
                     nr->assembly_seconds, nr->solve_seconds, e[4], fsi_problem_inlet_load(P),
                     mean, nr->prec_setup_seconds, nr->gmres_seconds, retries, dt_min, substeps,
                     nr->jacobians, shift};
  int nf = fsi_flux_ncols(&r->flux), nz = fsi_outlets_ncols(P);
  const int nb = (int)(sizeof base / sizeof base[0]);
  double *row = util_calloc((size_t)(nb + nf + nz), sizeof *row);
  if (!row) return UTIL_ERROR(UTIL_ERR_MEMORY, "steps.csv: no memory for a row of %d values", nb + nf + nz);
  memcpy(row, base, sizeof base);
  fsi_flux_row(&r->flux, row + nb);
  int st = fsi_outlets_row(P, &r->S, row + nb + nf);
  if (!st) st = io_csv_row(r->steps, nb + nf + nz, row);
  free(row);
  UTIL_CHECK(util_agree(st)); /* rank 0 writes: every rank leaves on its failure (docs/running.md "I/O errors") */
  char gl[256] = "", rt[128] = "";
  if (c->solver.type == CONFIG_SOLVER_FACSI) {
    char its[200];
    gmres_list(nr, its, sizeof its);
    snprintf(gl, sizeof gl, ", GMRES %s it", its);
  }
  if (retries || substeps > 1)
    snprintf(rt, sizeof rt, " [%d retries, %d sub-step(s), smallest dt %.4g s]", retries, substeps, dt_min);
  double elapsed = util_wtime() - r->t_start;
  int64_t done = r->S.step - r->first;
  if (!r->opt->quiet)
    util_log(UTIL_LOG_INFO,
             "step %lld/%lld t = %.4e s: Newton %d it%s, |R| %.3e -> %.3e, %.2f s (assembly %.2f, solve %.2f), "
             "elapsed %.1f s, remaining ~%.1f s%s",
             (long long)r->S.step, (long long)r->nsteps, r->S.time, nr->iterations, gl, nr->r0, nr->rfinal, wall,
             nr->assembly_seconds, nr->solve_seconds, elapsed,
             done > 0 ? elapsed / (double)done * (double)(r->nsteps - r->S.step) : 0.0, rt);
  int cycle_done = 0; /* a step completing an output.cycle always writes XDMF (tawss, osi) */
  UTIL_CHECK(fsi_post_step(&r->post, P, &r->S, &cycle_done));
  int every = r->S.step % c->output.every == 0 || r->S.step == r->nsteps;
  for (int k = 0; every && k < r->npr; k++) UTIL_CHECK(probe_write(P, &r->S, &r->pr[k]));
  if (r->opt->write_xdmf && (every || cycle_done)) UTIL_CHECK(xdmf_write(P, &r->S, &r->xo));
  return UTIL_OK;
}

/* The sub-solver each FaCSI block uses (auto resolved) and why, into run.json's "facsi_solvers" once the
 * preconditioner exists (docs/facsi.md "auto"); written with the next run.json update. */
static int run_record_solvers(run_ctx *r) {
  if (!r->prov || r->solvers_recorded || !r->s.fc) return UTIL_OK;
  facsi_stats st;
  facsi_get_stats(r->s.fc, &st);
  for (int b = 0; b < FACSI_SUB_NBLOCKS; b++) {
    char key[64];
    if (!st.kind[b][0]) continue; /* F^, S_p: not built with the direct fluid solve */
    snprintf(key, sizeof key, "facsi_solvers.%s", facsi_sub_block_name(b));
    UTIL_CHECK(io_prov_set_string(r->prov, key, st.kind[b]));
    if (!st.auto_why[b][0]) continue;
    snprintf(key, sizeof key, "facsi_solvers.%s_auto", facsi_sub_block_name(b));
    UTIL_CHECK(io_prov_set_string(r->prov, key, st.auto_why[b]));
  }
  r->solvers_recorded = 1;
  return io_prov_write(r->prov);
}

/* After a step: checkpoint when due; on a signal (any rank) checkpoint and stop. */
static int run_after_step(run_ctx *r, int *stop) {
  int due = 0, sig = 0;
  UTIL_CHECK(run_record_solvers(r));
  UTIL_CHECK(run_checkpoint_due(r, &due));
  UTIL_CHECK(util_signal_agree(&sig));
  if ((due || sig) && r->ckpt_step != r->S.step) UTIL_CHECK(run_checkpoint(r));
  *stop = sig;
  if (sig) util_signal_mark_stopped(sig);
  if (due && r->prov) UTIL_CHECK(io_prov_write(r->prov)); /* refresh run.json's elapsed time */
  if (sig)
    util_log(UTIL_LOG_WARN,
             "stopped by %s after step %lld (t = %.6g s); the checkpoint of that step is in %s/; continue with: "
             "lamina run %s --restart latest",
             util_signal_name(sig), (long long)r->S.step, r->S.time, r->P->cfg.output.directory,
             r->P->cfg.source_file[0] ? r->P->cfg.source_file : "CASE.ini");
  return UTIL_OK;
}

/* ---- the periodic state: time.cycles (docs/running.md "Periodic state", cycles.h) -------------------- */
/* The radial displacement u_r at every node of probe line pr, in the line's global node order (collective; the
 * same values on every rank). */
static int probe_ur(fsi_problem *P, const fsi_state *S, const probe *pr, double *ur) {
  memset(ur, 0, (size_t)pr->ntotal * sizeof *ur);
  const dof_field *fs = &P->field[FSI_DS];
  for (int k = 0; k < pr->n; k++) {
    int i = pr->node[k];
    const double *x = &fs->owned_xyz[3 * i], *d = la_vec_data(S->h[FSI_H_DS][0]) + 3 * i;
    double th = atan2(x[1], x[0]);
    ur[pr->offset + k] = cos(th) * d[0] + sin(th) * d[1];
  }
  UTIL_CHECK(util_allreduce_sum_double(ur, (int)pr->ntotal));
  return UTIL_OK;
}

/* The signals of one step: Q and p of every fluid face group (r->flux of the step's outputs), then u_r of every
 * probe line's nodes. v = NULL: only the count into *n (and the groups into group, if given). */
static int run_cycles_values(run_ctx *r, double *v, int *group, int *n) {
  int k = 0;
  for (int g = 0; g < r->flux.n; g++) {
    if (group) group[k] = SOLVER_CYCLES_FLOW, group[k + 1] = SOLVER_CYCLES_PRESSURE;
    if (v) v[k] = r->flux.Q[g], v[k + 1] = r->flux.pmean[g];
    k += 2;
  }
  for (int p = 0; p < r->npr; p++) {
    for (int64_t j = 0; group && j < r->pr[p].ntotal; j++) group[k + j] = SOLVER_CYCLES_DISPLACEMENT;
    if (v) UTIL_CHECK(probe_ur(r->P, &r->S, &r->pr[p], v + k));
    k += (int)r->pr[p].ntotal;
  }
  *n = k;
  return UTIL_OK;
}

/* The tracker's accounting from the checkpoint a restart continues (cycles.h). */
static int run_cycles_restore(run_ctx *r) {
  io_ckpt *c = NULL;
  UTIL_CHECK(io_ckpt_open(r->restart_path, &c));
  int st = solver_cycles_checkpoint_read(&r->cyc, c, r->S.step);
  io_ckpt_close(&c);
  UTIL_CHECK(st);
  return UTIL_OK;
}

/* time.cycles > 0: the tracker, cycles.csv (continued after the restart step's time) and the run's last step
 * cycles x output.cycle. */
static int run_cycles_setup(run_ctx *r) {
  const config *c = &r->P->cfg;
  if (c->time.cycles <= 0) return UTIL_OK;
  int n = 0;
  UTIL_CHECK(run_cycles_values(r, NULL, NULL, &n));
  int *group = util_calloc((size_t)n + 1, sizeof *group);
  if (!group) return UTIL_ERROR(UTIL_ERR_MEMORY, "periodic state: no memory for %d signals", n);
  int st = run_cycles_values(r, NULL, group, &n);
  if (!st) st = solver_cycles_create(r->post.cycle_steps, n, group, &r->cyc);
  free(group);
  UTIL_CHECK(st);
  r->have_cyc = 1;
  r->s.cycles = &r->cyc; /* stored with every checkpoint (solver_checkpoint_write_control) */
  if (r->restarted) UTIL_CHECK(run_cycles_restore(r));
  char path[CONFIG_PATH_MAX + 32];
  snprintf(path, sizeof path, "%s/cycles.csv", c->output.directory);
  if (r->restarted) UTIL_CHECK(io_csv_truncate_after(path, r->S.time));
  UTIL_CHECK(io_csv_open(path, "time,cycle,change_flow,change_pressure,change_displacement,change,periodic",
                         r->restarted, &r->cycles_csv));
  /* the end: cycles x output.cycle, or a time.end given (not its table default) that comes first */
  int64_t end = (int64_t)c->time.cycles * r->post.cycle_steps;
  if (c->time.end != CONFIG_TIME_END_DEFAULT && r->nsteps < end) end = r->nsteps;
  r->nsteps = end;
  util_log(UTIL_LOG_INFO, "periodic state: at most %d cycles of %g s (%lld steps each), ending at the first cycle "
           "whose change from the previous one is <= %g (%d signals: Q, p of %d face groups, u_r of %d probe node(s))",
           c->time.cycles, c->output.cycle, (long long)r->post.cycle_steps, c->time.periodicity, n, r->flux.n,
           n - 2 * r->flux.n);
  return UTIL_OK;
}

/* The change of the cycle step S.step completed: the log line, a cycles.csv row, run.json. */
static int run_cycles_report(run_ctx *r) {
  const config *c = &r->P->cfg;
  const solver_cycles *cy = &r->cyc;
  int periodic = solver_cycles_periodic(cy, c->time.periodicity);
  double row[7] = {r->S.time, (double)cy->completed, cy->change[0], cy->change[1], cy->change[2], cy->change_max,
                   periodic};
  UTIL_CHECK(io_csv_row(r->cycles_csv, 7, row));
  if (cy->change_max < 0)
    util_log(UTIL_LOG_INFO, "cycle %lld of at most %d done (t = %.6g s): no previous cycle to compare",
             (long long)cy->completed, c->time.cycles, r->S.time);
  else
    util_log(UTIL_LOG_INFO, "cycle %lld of at most %d done (t = %.6g s): change from cycle %lld: flow %.3g %%, "
             "pressure %.3g %%, displacement %.3g %% (periodic at <= %g %%)%s", (long long)cy->completed,
             c->time.cycles, r->S.time, (long long)cy->completed - 1, 100 * cy->change[0], 100 * cy->change[1],
             100 * cy->change[2], 100 * c->time.periodicity, periodic ? ": periodic, the run ends here" : "");
  if (r->prov) {
    UTIL_CHECK(io_prov_set_int(r->prov, "cycles.completed", cy->completed));
    UTIL_CHECK(io_prov_set_double(r->prov, "cycles.change", cy->change_max));
    UTIL_CHECK(io_prov_set_int(r->prov, "cycles.periodic", periodic));
    UTIL_CHECK(io_prov_write(r->prov));
  }
  if (!periodic && cy->completed >= c->time.cycles && c->time.periodicity > 0)
    util_log(UTIL_LOG_WARN, "not periodic after the %d cycles of time.cycles: the last change is %.3g %% > %g %% "
             "(raise time.cycles and restart with --restart latest)", c->time.cycles, 100 * cy->change_max,
             100 * c->time.periodicity);
  r->periodic = periodic;
  return UTIL_OK;
}

/* After the outputs of step S.step: sample the signals; at a cycle end report the change. */
static int run_cycles_step(run_ctx *r) {
  if (!r->have_cyc) return UTIL_OK;
  int n = r->cyc.nsig, done = 0;
  double *v = util_calloc((size_t)n + 1, sizeof *v);
  if (!v) return UTIL_ERROR(UTIL_ERR_MEMORY, "periodic state: no memory for %d signals", n);
  int st = run_cycles_values(r, v, NULL, &n);
  if (!st) st = solver_cycles_sample(&r->cyc, r->S.step, v, &done);
  free(v);
  UTIL_CHECK(st);
  if (done) UTIL_CHECK(run_cycles_report(r));
  return UTIL_OK;
}

static int run_cycles_free(run_ctx *r) {
  int st = r->cycles_csv ? io_csv_close(&r->cycles_csv) : UTIL_OK;
  if (r->have_cyc) solver_cycles_free(&r->cyc), r->have_cyc = 0;
  r->s.cycles = NULL;
  return st;
}

/* ---- robust stepping: retries and sub-steps (docs/running.md "Robust solves") ---------------------- */
/* A time.dt step in units of the smallest sub-step, time.dt / 2^time.max_cuts. */
static int run_ticks(const config *c) { return 1 << c->time.max_cuts; }

/* Sum the sub-step result nr into the step's result a (first: a = nr). */
static void run_sum(solver_newton_result *a, const solver_newton_result *nr, int first) {
  if (first) {
    *a = *nr;
    return;
  }
  for (int k = 0; k < nr->iterations && a->iterations + k < SOLVER_NEWTON_HIST; k++)
    a->gmres_its[a->iterations + k] = nr->gmres_its[k];
  a->iterations += nr->iterations;
  a->linear_iterations += nr->linear_iterations;
  a->jacobians += nr->jacobians;
  a->rfinal = nr->rfinal;
  a->assembly_seconds += nr->assembly_seconds, a->solve_seconds += nr->solve_seconds;
  a->prec_setup_seconds += nr->prec_setup_seconds, a->gmres_seconds += nr->gmres_seconds;
}

/* What the retry of a failed (sub-)step does: 1 = rebuild the preconditioner and solve GMRES to the fixed
 * solver.rtol (once per sub-step, FaCSI, after a GMRES failure, or a Newton failure with an unconverged
 * GMRES solve or with the Eisenstat-Walker forcing: a stale or poor preconditioner and a too loose
 * forcing term are the cheap causes to rule out), 2 = cut dt (at once for other Newton failures, a
 * non-finite residual or an inverted ALE map, which neither changes; at once for every failure with
 * solver.retry_rebuild = false), 0 = give up (dt is already time.dt / 2^time.max_cuts). */
static int run_retry_action(const run_ctx *r, const solver_newton_result *nr, int rebuilt) {
  const config *c = &r->P->cfg;
  int failure = nr->failure;
  int loose = c->solver.eisenstat_walker && !r->s.fixed_forcing;
  int linear = failure == SOLVER_FAIL_GMRES || failure == SOLVER_FAIL_BREAKDOWN ||
               (failure == SOLVER_FAIL_NEWTON && (nr->gmres_unconverged > 0 || loose));
  if (linear && !rebuilt && c->solver.type == CONFIG_SOLVER_FACSI && c->solver.retry_rebuild) return 1;
  return r->ctl.level < c->time.max_cuts ? 2 : 0;
}

/* Settings that may help, by the cause of the last failure. */
static const char *run_failure_hint(int failure) {
  switch (failure) {
  case SOLVER_FAIL_NEWTON:
    return "raise newton.max_iterations, reduce time.dt, or check the materials, loads and mesh near that point; if "
           "flow enters through an open boundary (reversed flow at an outlet, an inlet of a long run), set "
           "[boundary NAME] backflow = 1 there (docs/running.md \"Backflow stabilisation\")";
  case SOLVER_FAIL_GMRES:
    return "raise solver.max_iterations or solver.krylov, set solver.on_failure = continue, or use a stronger "
           "[facsi] set-up; with reversed flow at an open boundary, [boundary NAME] backflow = 1";
  case SOLVER_FAIL_BREAKDOWN:
    return "check the materials (a vanishing wall.young makes the system singular), try another [facsi] variant "
           "or solver.type = direct";
  default:
    return "reduce the load (e.g. [inlet] amplitude) or time.dt; check the mesh quality (an inverted ALE map means the "
           "wall moved farther than the fluid mesh can follow: geometry.extension = elastic may help)";
  }
}

/* All retries failed: checkpoint the last good step (the start of this step) and stop with the cause,
 * where the worst residual was, and what may help: the diagnosis dg of the last failed attempt when it
 * found something, else the generic hint of the failure kind (docs/running.md "Failure diagnosis"). */
static int run_give_up(run_ctx *r, const solver_newton_result *nr, int st, int attempts, int rebuilt,
                       const solver_diagnosis *dg) {
  int level = r->ctl.level;
  char cause[1024];
  snprintf(cause, sizeof cause, "%s", util_error_cause());
  util_error_clear();
  r->s.fixed_forcing = 0;
  UTIL_CHECK(fsi_state_copy(&r->S, &r->good)); /* back to the last good step, with its control */
  int64_t retries = r->ctl.retries;
  r->ctl = r->good_ctl, r->ctl.retries = retries;
  r->s.h_prev = r->good_h_prev;
  memcpy(r->s.s_ref, r->good_s_ref, sizeof r->s.s_ref);
  char where[256] = "";
  if (nr->failure != SOLVER_FAIL_NONFINITE && nr->failure != SOLVER_FAIL_OTHER)
    snprintf(where, sizeof where, "; worst scaled residual %.3e in the %s rows (%s component %d) at (%.4g, %.4g, %.4g) cm",
             nr->worst_rho, solver_field_rows(nr->worst_field), solver_field_name(nr->worst_field), nr->worst_comp,
             nr->worst_xyz[0], nr->worst_xyz[1], nr->worst_xyz[2]);
  char ck[CONFIG_PATH_MAX + 160] = "";
  if (r->ckpt_step != r->S.step) UTIL_CHECK(run_checkpoint(r));
  if (r->ckpt_step == r->S.step)
    snprintf(ck, sizeof ck, "; the checkpoint of the last good step %lld (t = %.6g s) is in %s/ (lamina run ... "
             "--restart latest)", (long long)r->S.step, r->S.time, r->P->cfg.output.directory);
  return util_error(st, __func__, __FILE__, __LINE__,
                    "step %lld (t = %.6g s) failed after %d attempt(s) (%stime step down to %.4g s = time.dt/%d, the "
                    "smallest allowed): %s%s; %s%s",
                    (long long)r->S.step + 1, r->S.time + r->P->cfg.time.dt, attempts,
                    rebuilt ? "preconditioner rebuilt, " : "", r->P->cfg.time.dt / (1 << level), 1 << level, cause,
                    where, dg->kind ? dg->text : run_failure_hint(nr->failure), ck);
}

/* One sub-step of `ticks` from tick t0 of step n+1 with its retries: *nr the converged result; counts
 * failed attempts in *retries. */
static int run_substep(run_ctx *r, int t0, int substep, solver_newton_result *nr, int *retries) {
  const config *c = &r->P->cfg;
  int rebuilt = 0;
  UTIL_CHECK(fsi_state_copy(&r->saved, &r->S));
  for (;;) {
    int size = run_ticks(c) >> r->ctl.level;
    double dt = c->time.dt / (double)(1 << r->ctl.level);
    double t_new = ((double)r->good.step + (double)(t0 + size) / run_ticks(c)) * c->time.dt;
    int st = solver_step_dt(&r->s, &r->S, dt, t_new, nr);
    if (r->newton) UTIL_CHECK(newton_rows(r->newton, r->good.step + 1, nr, *retries, substep, dt));
    if (!st) {
      r->s.fixed_forcing = 0;
      return UTIL_OK;
    }
    if (st != UTIL_ERR_SOLVER) return util_error_trace(st, __func__, __FILE__, __LINE__);
    int action = run_retry_action(r, nr, rebuilt);
    (*retries)++;
    r->ctl.retries++;
    solver_diagnosis dg; /* what the failed iterate shows (docs/running.md "Failure diagnosis") */
    UTIL_CHECK(solver_diag_failure(&r->s, &r->S, &r->saved, nr, dt, &dg));
    if (!action) return run_give_up(r, nr, st, *retries, rebuilt, &dg);
    util_log(UTIL_LOG_WARN, "step %lld: attempt %d (sub-step to t = %.6g s, dt = %.4g s) failed, retrying %s: %s%s%s",
             (long long)r->good.step + 1, *retries, t_new, dt,
             action == 1 ? "with a rebuilt preconditioner and GMRES to solver.rtol" : "with half the time step",
             util_error_cause(), dg.kind ? "; diagnosis: " : "", dg.text);
    util_error_clear();
    UTIL_CHECK(fsi_state_copy(&r->S, &r->saved));
    if (action == 1) rebuilt = 1, r->s.fixed_forcing = 1, solver_reset_preconditioner(&r->s);
    else r->ctl.level++, r->ctl.good = 0;
  }
}

/* Step n -> n+1 of time.dt as sub-steps of time.dt / 2^level: the level rises on a failure (run_substep)
 * and drops by one after time.regrow_after good sub-steps where the doubled sub-step stays aligned, so
 * every step ends exactly at t = (n+1) time.dt. */
static int run_one_step(run_ctx *r, solver_newton_result *sum, int *retries, double *dt_min, int *substeps) {
  const config *c = &r->P->cfg;
  UTIL_CHECK(fsi_state_copy(&r->good, &r->S));
  r->good_ctl = r->ctl, r->good_h_prev = r->s.h_prev;
  memcpy(r->good_s_ref, r->s.s_ref, sizeof r->good_s_ref);
  memset(sum, 0, sizeof *sum);
  *retries = 0, *substeps = 0, *dt_min = c->time.dt;
  const int ticks = run_ticks(c);
  for (int tick = 0; tick < ticks;) {
    int size = ticks >> r->ctl.level;
    if (r->ctl.level > 0 && r->ctl.good >= c->time.regrow_after && tick % (2 * size) == 0)
      r->ctl.level--, r->ctl.good = 0;
    solver_newton_result nr;
    UTIL_CHECK(run_substep(r, tick, *substeps, &nr, retries));
    size = ticks >> r->ctl.level;
    double dt = c->time.dt / (double)(1 << r->ctl.level);
    if (dt < *dt_min) *dt_min = dt;
    run_sum(sum, &nr, *substeps == 0);
    (*substeps)++;
    tick += size;
    if (r->ctl.level > 0) r->ctl.good++;
    if (tick < ticks) r->S.step = r->good.step; /* sub-steps keep the step number */
  }
  return UTIL_OK;
}

static int run_loop(run_ctx *r) {
  const config *c = &r->P->cfg;
  UTIL_CHECK(run_cycles_setup(r)); /* time.cycles: the last step is cycles x output.cycle */
  int64_t last = r->nsteps;
  if (r->opt->max_steps > 0 && r->first + r->opt->max_steps < last) last = r->first + r->opt->max_steps;
  r->t_start = r->t_ckpt = util_wtime();
  UTIL_CHECK(fsi_state_create(r->P, &r->saved));
  UTIL_CHECK(fsi_state_create(r->P, &r->good));
  r->have_saved = 1;
  while (r->S.step < last) {
    double t0 = util_wtime(), dt_min = 0;
    int retries = 0, substeps = 0;
    solver_newton_result nr;
    UTIL_CHECK(run_one_step(r, &nr, &retries, &dt_min, &substeps));
    solver_timings_step(&r->tm, &nr);
    double t_out = util_wtime();
    UTIL_CHECK(run_step_outputs(r, &nr, t_out - t0, retries, dt_min, substeps));
    UTIL_CHECK(run_cycles_step(r));
    r->tm.io += util_wtime() - t_out;
    int stop = 0;
    UTIL_CHECK(run_after_step(r, &stop));
    if (stop) {
      r->stopped = 1;
      r->tm.total = util_wtime() - r->t_start;
      return UTIL_OK;
    }
    if (r->periodic) break; /* time.cycles: the periodic state is reached */
  }
  int final = (c->checkpoint.every > 0 || c->checkpoint.seconds > 0) && r->ckpt_step != r->S.step;
  if (final) UTIL_CHECK(run_checkpoint(r));
  r->tm.total = util_wtime() - r->t_start;
  return UTIL_OK;
}

/* Rank 0: remove checkpoint_<step>.h5 files of dir newer than step (they belong to the history the restart
 * replaces; left in place, a later --restart latest would pick them). */
static int remove_newer_checkpoints(const char *dir, int64_t step) {
  int st = UTIL_OK;
  if (util_rank() == 0) {
    DIR *d = opendir(dir);
    struct dirent *e;
    char path[CONFIG_PATH_MAX + 300];
    while (d && (e = readdir(d)) && !st) {
      long long s = -1;
      char tail[8] = "";
      if (sscanf(e->d_name, "checkpoint_%lld.%7s", &s, tail) != 2 || strcmp(tail, "h5") || s <= step) continue;
      snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
      if (unlink(path)) st = UTIL_ERROR(UTIL_ERR_IO, "restart: cannot remove the newer checkpoint '%s': %s", path,
                                        strerror(errno));
      else util_log(UTIL_LOG_INFO, "restart: removed %s (after the restart step %lld)", path, (long long)step);
    }
    if (d) closedir(d);
  }
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

/* ---- restart: the outputs it continues (docs/running.md "Checkpoint and restart") ------------------ */
/* " or restart from DIR/checkpoint_<s>.h5, the newest checkpoint at or before step `upto`" (empty if none). */
static void restart_older_hint(const char *dir, int64_t upto, char *buf, size_t n) {
  long long best = -1;
  DIR *d = opendir(dir);
  struct dirent *e;
  while (d && (e = readdir(d))) {
    long long s = -1;
    char tail[8] = "";
    if (sscanf(e->d_name, "checkpoint_%lld.%7s", &s, tail) == 2 && !strcmp(tail, "h5") && s <= upto && s > best)
      best = s;
  }
  if (d) closedir(d);
  buf[0] = '\0';
  if (best > 0) snprintf(buf, n, ", or restart from the checkpoint it covers: --restart %s/checkpoint_%08lld.h5", dir, best);
}

/* The refusal of a restart whose output `path` cannot continue: what is wrong, the checkpoint's step and
 * what to do (an input error, exit status 2). */
static int restart_refuse(const run_ctx *r, const char *path, const char *what, int64_t upto) {
  char older[CONFIG_PATH_MAX + 128], anew[CONFIG_PATH_MAX + 128] = "";
  restart_older_hint(r->P->cfg.output.directory, upto, older, sizeof older);
  size_t n = strlen(path);
  if (n > 4 && !strcmp(path + n - 4, ".csv")) /* a CSV log may start anew; an XDMF step cannot be rebuilt */
    snprintf(anew, sizeof anew, ", or create it empty (: > %s) to start it anew after step %lld", path,
             (long long)r->S.step);
  else
    snprintf(anew, sizeof anew, ", or restart from an older checkpoint written before that XDMF step");
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "restart from '%s' (step %lld, t = %.6g s): '%s' %s, so the outputs would disagree about what "
                    "the run contains; restore the file%s%s (docs/running.md \"Checkpoint and restart\")",
                    r->restart_path, (long long)r->S.step, r->S.time, path, what, older, anew);
}

/* A CSV log against the step (or time) `need` it must reach: missing or ending before it is refused (upto:
 * the newest step it covers, for the hint); an empty file starts anew, with a warning. */
static int restart_check_csv(const run_ctx *r, const char *path, const io_csv_tail *t, double need, int by_time) {
  char what[256];
  if (!t->exists) return restart_refuse(r, path, "is missing", 0);
  if (t->bytes == 0) {
    util_log(UTIL_LOG_WARN, "restart: '%s' is empty: it starts anew after step %lld (no rows before)", path,
             (long long)r->S.step);
    return UTIL_OK;
  }
  if (!t->header) return restart_refuse(r, path, "has no complete header line", 0);
  double slack = 1e-9 * fabs(need) + 1e-300;
  if (!(t->last_value >= need - slack)) {
    double dt = r->P->cfg.time.dt;
    int64_t upto = t->rows ? (int64_t)floor((by_time ? t->last_value / dt : t->last_value) + 1e-6) : 0;
    if (!t->rows) snprintf(what, sizeof what, "has no row, while the checkpoint's run wrote rows up to %s %.6g", by_time ? "t =" : "step", need);
    else if (by_time)
      snprintf(what, sizeof what, "ends at t = %.6g s (step %lld), before the last output time t = %.6g s of the "
               "checkpoint's step %lld", t->last_value, (long long)upto, need, (long long)r->S.step);
    else
      snprintf(what, sizeof what, "ends at step %lld, before the checkpoint's step %lld", (long long)upto,
               (long long)need);
    return restart_refuse(r, path, what, upto);
  }
  if (t->torn) util_log(UTIL_LOG_INFO, "restart: '%s': its torn last line is dropped", path);
  return UTIL_OK;
}

/* steps.csv: one row per step, consecutive, up to the checkpoint's step. */
static int restart_check_steps(const run_ctx *r, const char *path, io_csv_tail *t) {
  const int linear_col = 3; /* linear_iterations: > 0 in the steps FaCSI solved (newton.csv rows) */
  UTIL_CHECK(io_csv_scan(path, (double)r->S.step, linear_col, t));
  UTIL_CHECK(restart_check_csv(r, path, t, (double)r->S.step, 0));
  if (t->bytes == 0 || t->kept == 0) return UTIL_OK;
  if (!t->increasing || t->kept_last != (double)r->S.step || t->kept_last - t->kept_first + 1 != (double)t->kept) {
    char what[256];
    snprintf(what, sizeof what, "has %lld rows from step %.0f to step %.0f up to the checkpoint's step (a gap or a "
             "duplicate step)", (long long)t->kept, t->kept_first, t->kept_last);
    return restart_refuse(r, path, what, 0);
  }
  return UTIL_OK;
}

/* XDMF series: the steps 0..X-1 the checkpoint counts must be there; a missing or short index is rebuilt. */
static int restart_check_xdmf(const run_ctx *r, int64_t x, double *last_time) {
  static const char *const names[3] = {"fluid", "wall", "interface"};
  const char *dir = r->P->cfg.output.directory;
  for (int k = 0; k < 3; k++) {
    io_xdmf_restart_info in;
    UTIL_CHECK(io_xdmf_restart_scan(dir, names[k], x, &in));
    if (in.missing >= 0) {
      char what[1024];
      snprintf(what, sizeof what, "(XDMF step %lld of the %lld steps the checkpoint's run wrote) cannot be read: %s",
               (long long)in.missing, (long long)x, in.why);
      return restart_refuse(r, in.step_path, what, 0);
    }
    if (k == 0) *last_time = in.last_time;
    if (in.index_steps < x)
      util_log(UTIL_LOG_WARN, "restart: '%s' %s; rebuilt from its step files 0..%lld", in.index_path,
               in.index_steps < 0 ? "is missing" : "lists fewer steps than the checkpoint's run wrote",
               (long long)x - 1);
  }
  return UTIL_OK;
}

/* Rank 0: every output the restart continues against the checkpoint (steps.csv, newton.csv, probes, XDMF). */
static int restart_check_local(const run_ctx *r, int64_t xdmf_steps) {
  const config *c = &r->P->cfg;
  const char *dir = c->output.directory;
  char path[CONFIG_PATH_MAX + 64];
  io_csv_tail t;
  snprintf(path, sizeof path, "%s/steps.csv", dir);
  UTIL_CHECK(restart_check_steps(r, path, &t));
  double gmres_last = t.col_last; /* the last step with newton.csv rows */
  double probe_time = -HUGE_VAL;  /* the last probe time, where the XDMF says (probes with every XDMF step) */
  if (r->opt->write_xdmf && xdmf_steps > 0) {
    double tx = 0;
    UTIL_CHECK(restart_check_xdmf(r, xdmf_steps, &tx));
    if (xdmf_steps >= 2 && c->output.cycle == 0) probe_time = tx;
  }
  if (c->solver.type == CONFIG_SOLVER_FACSI && gmres_last > 0) {
    snprintf(path, sizeof path, "%s/newton.csv", dir);
    UTIL_CHECK(io_csv_scan(path, (double)r->S.step, -1, &t));
    UTIL_CHECK(restart_check_csv(r, path, &t, gmres_last, 0));
  }
  for (int k = 0; k < c->probe.n_angles; k++) {
    snprintf(path, sizeof path, "%s/probe_theta%g.csv", dir, c->probe.angles[k]);
    UTIL_CHECK(io_csv_scan(path, r->S.time, -1, &t));
    if (!t.exists) return restart_refuse(r, path, "is missing (if probe.angles gained this angle at the restart, "
                                         "create the file empty)", 0);
    UTIL_CHECK(restart_check_csv(r, path, &t, probe_time > 0 ? probe_time : -HUGE_VAL, 1));
  }
  return UTIL_OK;
}

/* Collective: the outputs of the run the restart continues, checked before anything is changed. */
static int restart_check_outputs(const run_ctx *r, int64_t xdmf_steps) {
  int st = util_rank() == 0 && r->S.step > 0 ? restart_check_local(r, xdmf_steps) : UTIL_OK;
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

/* --restart PATH | latest: the state of the checkpoint and the XDMF steps it had written; the outputs it
 * continues are checked (restart_check_outputs) before the newer checkpoints are removed. */
static int run_restart(run_ctx *r, int64_t *xdmf_steps) {
  const config *c = &r->P->cfg;
  if (!strcmp(r->opt->restart, "latest"))
    UTIL_CHECK(io_ckpt_latest(c->output.directory, r->restart_path, sizeof r->restart_path));
  else
    snprintf(r->restart_path, sizeof r->restart_path, "%s", r->opt->restart);
  if (access(r->restart_path, R_OK))
    return UTIL_ERROR(UTIL_ERR_INPUT, "--restart %s: cannot read the checkpoint '%s': %s", r->opt->restart,
                      r->restart_path, strerror(errno));
  double t0 = util_wtime();
  UTIL_CHECK(solver_checkpoint_read_control(r->P, &r->S, r->restart_path, xdmf_steps, &r->ctl, &r->s));
  r->restarted = 1;
  r->ckpt_step = r->S.step;
  UTIL_CHECK(restart_check_outputs(r, *xdmf_steps));
  UTIL_CHECK(remove_newer_checkpoints(c->output.directory, r->S.step));
  util_log(UTIL_LOG_INFO, "restart from %s: step %lld, t = %.6g s (read in %.2f s)", r->restart_path,
           (long long)r->S.step, r->S.time, util_wtime() - t0);
  return UTIL_OK;
}

/* State (fresh or from the checkpoint), outputs, the t = 0 XDMF step of a fresh run, then the loop. */
static int run_body(run_ctx *r) {
  const config *c = &r->P->cfg;
  UTIL_CHECK(solver_create(r->P, &r->s));
  UTIL_CHECK(fsi_state_create(r->P, &r->S));
  UTIL_CHECK(fsi_post_create(r->P, &r->post));
  r->have_post = 1, r->s.post = &r->post; /* the checkpoint stores the TAWSS/OSI accumulators */
  int64_t xdmf_steps = 0;
  r->ckpt_step = -1;
  if (r->opt->restart) UTIL_CHECK(run_restart(r, &xdmf_steps));
  UTIL_CHECK(fsi_post_start(&r->post, r->P, &r->S));
  r->first = r->S.step;
  r->nsteps = (int64_t)floor(c->time.end / c->time.dt + 1e-9);
  UTIL_CHECK(run_open_outputs(r));
  if (r->opt->write_xdmf) UTIL_CHECK(xdmf_setup(r->P, xdmf_steps, &r->xo));
  if (r->opt->write_xdmf && r->restarted) UTIL_CHECK(xdmf_prune(r->P, xdmf_steps));
  r->xo.post = &r->post;
  if (r->opt->write_xdmf && !r->restarted) UTIL_CHECK(xdmf_write(r->P, &r->S, &r->xo)); /* t = 0 */
  if (r->S.step >= r->nsteps)
    util_log(UTIL_LOG_WARN, "the checkpoint's step %lld already reaches time.end = %g s (%lld steps): nothing to do",
             (long long)r->S.step, c->time.end, (long long)r->nsteps);
  return run_loop(r);
}

/* run.ini (the effective configuration) and run.json (status "running") in output.directory. */
static int run_provenance_begin(run_ctx *r) {
  const fsi_problem *P = r->P;
  char path[CONFIG_PATH_MAX + 32];
  UTIL_CHECK(io_prov_path(path, sizeof path, P->cfg.output.directory, IO_PROV_INI_NAME));
  UTIL_CHECK(io_prov_write_ini(&P->cfg, path));
  UTIL_CHECK(io_prov_path(path, sizeof path, P->cfg.output.directory, IO_PROV_JSON_NAME));
  UTIL_CHECK(io_prov_create(path, r->opt->argc, r->opt->argv, &r->prov));
  static const char *const names[FSI_NFIELDS] = {"dofs.u", "dofs.p", "dofs.d_s", "dofs.lambda", "dofs.d_f"};
  for (int f = 0; f < FSI_NFIELDS; f++) UTIL_CHECK(io_prov_set_int(r->prov, names[f], P->field[f].nglobal));
  UTIL_CHECK(io_prov_set_int(r->prov, "dofs.total", P->mono.nglobal));
  UTIL_CHECK(io_prov_set_string(r->prov, "case", P->cfg.source_file[0] ? P->cfg.source_file : "(defaults)"));
  UTIL_CHECK(io_prov_set_string(r->prov, "restart", r->opt->restart ? r->opt->restart : ""));
  UTIL_CHECK(io_prov_write(r->prov));
  return UTIL_OK;
}

/* run.json's final status: completed, stopped by a signal, input error or failed. */
static int run_provenance_end(run_ctx *r, int st) {
  if (!r->prov) return UTIL_OK;
  int code = st == UTIL_OK ? (r->stopped ? UTIL_EXIT_SIGNAL : UTIL_EXIT_OK)
                           : (st == UTIL_ERR_INPUT ? UTIL_EXIT_USAGE : UTIL_EXIT_FAILURE);
  int ok = io_prov_set_int(r->prov, "steps_completed", r->S.step);
  if (!ok) ok = io_prov_set_double(r->prov, "time_reached", r->S.time);
  int wst = io_prov_finish(r->prov, code, NULL);
  io_prov_free(&r->prov);
  return ok ? ok : wst;
}

int solver_run(fsi_problem *P, const solver_run_options *opt) {
  const config *c = &P->cfg;
  if (c->solver.type == CONFIG_SOLVER_DIRECT && c->solver.direct == CONFIG_DIRECT_UMFPACK && util_size() > 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[solver] direct = umfpack runs on 1 rank only (%d ranks); use mumps or klu",
                      util_size());
  log_dofs(P);
  util_rss_stats mem;
  UTIL_CHECK(log_memory(P, "after set-up", 0, &mem));
  UTIL_CHECK(util_signal_install());
  run_ctx *r = util_calloc(1, sizeof *r);
  if (!r) return UTIL_ERROR(UTIL_ERR_MEMORY, "run: no memory");
  r->P = P;
  r->opt = opt;
  int st = run_provenance_begin(r);
  if (!st) st = run_body(r);
  if (st == UTIL_OK) {
    solver_timings_finish(&r->tm, &r->s);
    st = solver_timings_write(c->output.directory, &r->tm);
  }
  if (st == UTIL_OK)
    util_log(UTIL_LOG_INFO, "%s: assembly %.2f s, solve %.2f s (rank 0); results in %s/",
             r->stopped ? "stopped" : "done", r->s.t_assembly, r->s.t_solve, c->output.directory);
  if (st == UTIL_OK) st = log_memory(P, "of the run", 1, &mem);
  if (st == UTIL_OK && r->prov) st = io_prov_set_double(r->prov, "peak_rss_bytes_max", (double)mem.peak_max);
  if (st == UTIL_OK && r->prov) st = io_prov_set_double(r->prov, "peak_rss_bytes_sum", (double)mem.peak_sum);
  /* closing after a failure may fail too (a full disk): the first cause is the one reported and recorded */
  char *cause = st ? strdup(util_error_message()) : NULL;
  int cst = run_close_outputs(r), yst = run_cycles_free(r);
  if (!cst) cst = yst;
  if (!st) st = cst;
  else if (cause) util_error_set_message(cause);
  free(cause);
  int pst = run_provenance_end(r, st);
  if (!st) st = pst;
  solver_free(&r->s);
  fsi_state_free(&r->S);
  if (r->have_saved) fsi_state_free(&r->saved), fsi_state_free(&r->good);
  if (r->have_post) fsi_post_free(&r->post);
  free(r);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
