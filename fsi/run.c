/* fsi time loop: BDF2 (BDF1 on the first step, or throughout), Newton per step, history, and the
 * outputs steps.csv, probe_theta<deg>.csv and XDMF (fluid, wall, interface) (docs/running.md). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "io/csv.h"
#include "io/xdmf.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

int fsi_advance_history(fsi_problem *P) {
  size_t nu = (size_t)P->field[FSI_U].nowned, nd = (size_t)P->field[FSI_DF].nowned;
  size_t ns = (size_t)P->field[FSI_DS].nowned;
  const double *x = la_vec_data(P->X);
  const double *u = x + P->mono.offset[FSI_U], *d = x + P->mono.offset[FSI_DS], *df = x + P->mono.offset[FSI_DF];
  double *v = util_malloc(ns + 1, sizeof *v);
  if (!v) return UTIL_ERROR(UTIL_ERR_MEMORY, "history: no memory");
  timeint_velocity(&P->bdf, ns, d, P->ds_n, P->ds_nm1, v);
  timeint_shift(ns, v, P->vs_n, P->vs_nm1);
  timeint_shift(ns, d, P->ds_n, P->ds_nm1);
  timeint_shift(nu, u, P->u_n, P->u_nm1);
  timeint_shift(nd, df, P->df_n, P->df_nm1);
  free(v);
  return UTIL_OK;
}

/* ---- probes: lines of constant theta on Gamma ------------------------------------------------------ */
typedef struct {
  double theta;     /* radians */
  int n;            /* owned d_s nodes on the line */
  int *node;        /* owned d_s node indices */
  int64_t ntotal, offset;
  io_csv *csv;
} probe;

static int probe_setup(fsi_problem *P, double deg, probe *pr) {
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
  UTIL_CHECK(io_csv_open(path, "time,z,x,y,u_r,u_theta,u_z,v_r", 0, &pr->csv));
  return UTIL_OK;
}

static int cmp_z(const void *a, const void *b) {
  double za = ((const double *)a)[1], zb = ((const double *)b)[1];
  return (za > zb) - (za < zb);
}

static int probe_write(fsi_problem *P, probe *pr) {
  double *rows;
  UTIL_CALLOC(rows, 8 * pr->ntotal + 1);
  const dof_field *fs = &P->field[FSI_DS];
  for (int k = 0; k < pr->n; k++) {
    int i = pr->node[k];
    const double *x = &fs->owned_xyz[3 * i], *d = &P->ds_n[3 * i], *v = &P->vs_n[3 * i];
    double th = atan2(x[1], x[0]), c = cos(th), s = sin(th), *r = &rows[8 * (pr->offset + k)];
    r[0] = P->time, r[1] = x[2], r[2] = x[0], r[3] = x[1];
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
} xdmf_out;

static int xdmf_block(fsi_problem *P, const dof_field *f, int kind, const char *name, io_xdmf **w) {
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
  int st = io_xdmf_create(P->cfg.output.directory, name, IO_CELL_TET10, f->nowned_nodes, dof_field_owned_xyz(f),
                          nc, conn, w);
  free(conn);
  UTIL_CHECK(st);
  return UTIL_OK;
}

static int xdmf_setup(fsi_problem *P, xdmf_out *o) {
  memset(o, 0, sizeof *o);
  UTIL_CHECK(xdmf_block(P, &P->field[FSI_U], MESH_KIND_FLUID, "fluid", &o->fluid));
  UTIL_CHECK(xdmf_block(P, &P->field[FSI_DS], MESH_KIND_SOLID, "wall", &o->wall));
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
  st = io_xdmf_create(P->cfg.output.directory, "interface", IO_CELL_TRI6, o->gamma.nowned_nodes,
                      dof_field_owned_xyz(&o->gamma), dm->niface, conn, &o->iface);
  free(conn);
  UTIL_CHECK(st);
  return UTIL_OK;
}

static void xdmf_free(xdmf_out *o) {
  if (o->fluid) io_xdmf_close(&o->fluid);
  if (o->wall) io_xdmf_close(&o->wall);
  if (o->iface) io_xdmf_close(&o->iface);
  if (o->have_gamma) dof_field_free(&o->gamma);
}

/* Pressure at the owned P2 fluid nodes: vertex values, edge midpoints = mean of the two ends. */
static void pressure_p2(fsi_problem *P, double *pv) {
  const dof_mesh *dm = &P->dm;
  const dof_field *fu = &P->field[FSI_U], *fp = &P->field[FSI_P];
  const double *po = la_vec_data(P->ovl[FSI_P]);
  static const int edge[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
  for (int t = 0; t < dm->ntet; t++) {
    if (dm->tet_kind[t] != MESH_KIND_FLUID) continue;
    const int *ln = &dm->tet_lnode[10 * t];
    for (int a = 0; a < 10; a++) {
      int64_t i = fu->node_fid[ln[a]] - fu->first_node;
      if (i < 0 || i >= fu->nowned_nodes) continue;
      if (a < 4) pv[i] = po[dof_field_lid(fp, ln[a], 0)];
      else
        pv[i] = 0.5 * (po[dof_field_lid(fp, ln[edge[a - 4][0]], 0)] + po[dof_field_lid(fp, ln[edge[a - 4][1]], 0)]);
    }
  }
}

static int xdmf_write(fsi_problem *P, xdmf_out *o) {
  UTIL_CHECK(la_vec_import(P->ovl[FSI_P], P->own[FSI_P], P->field[FSI_P].import));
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
  if (!st) st = io_xdmf_begin_step(o->fluid, P->time);
  if (!st) st = io_xdmf_node_field(o->fluid, "velocity", 3, la_vec_data(P->own[FSI_U]));
  if (!st) st = io_xdmf_node_field(o->fluid, "pressure", 1, pv);
  if (!st) st = io_xdmf_node_field(o->fluid, "mesh_displacement", 3, la_vec_data(P->own[FSI_DF]));
  if (!st) st = io_xdmf_end_step(o->fluid);
  if (!st) st = io_xdmf_begin_step(o->wall, P->time);
  if (!st) st = io_xdmf_node_field(o->wall, "displacement", 3, P->ds_n);
  if (!st) st = io_xdmf_node_field(o->wall, "velocity", 3, P->vs_n);
  if (!st) st = io_xdmf_cell_field_int(o->wall, "region", region);
  if (!st) st = io_xdmf_end_step(o->wall);
  if (!st) st = io_xdmf_begin_step(o->iface, P->time);
  if (!st) st = io_xdmf_node_field(o->iface, "displacement", 3, gd);
  if (!st) st = io_xdmf_node_field(o->iface, "lambda", 3, gl);
  if (!st) st = io_xdmf_end_step(o->iface);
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

/* newton.csv: one row per Newton correction (solver.type = facsi). */
static int newton_rows(io_csv *f, int n, const fsi_newton_result *nr) {
  for (int k = 0; k < nr->iterations && k < 64; k++) {
    double row[9] = {n, k, nr->hist[k], nr->gmres_its[k], nr->gmres_res[k], nr->gmres_rtol[k], nr->prec_setup[k],
                     nr->gmres_sec[k], 0};
    UTIL_CHECK(io_csv_row(f, 8, row));
  }
  return UTIL_OK;
}

/* "12;11;9": GMRES iterations of each Newton correction (progress line). */
static void gmres_list(const fsi_newton_result *nr, char *buf, size_t n) {
  size_t len = 0;
  buf[0] = '\0';
  for (int k = 0; k < nr->iterations && k < 64 && len < n; k++)
    len += (size_t)snprintf(buf + len, n - len, "%s%d", k ? ";" : "", nr->gmres_its[k]);
}

static int run_loop(fsi_problem *P, const fsi_run_options *opt, io_csv *steps, io_csv *newton, probe *pr, int npr,
                    xdmf_out *xo) {
  const config *c = &P->cfg;
  int nsteps = (int)floor(c->time.end / c->time.dt + 1e-9);
  if (opt->max_steps > 0 && opt->max_steps < nsteps) nsteps = opt->max_steps;
  la_vec Xprev = NULL;
  UTIL_CHECK(la_vec_create(P->mono.map, &Xprev));
  double t_start = util_wtime();
  int st = UTIL_OK;
  for (int n = 1; n <= nsteps && !st; n++) {
    double t0 = util_wtime();
    int order = (c->time.scheme == CONFIG_TIME_BDF2 && n > 1) ? 2 : 1;
    P->time = n * c->time.dt;
    st = fsi_problem_set_bdf(P, order);
    if (!st) st = fsi_problem_update_history(P);
    if (!st && c->newton.extrapolate && n > 1) { /* X = 2 X^n - X^{n-1}; keep X^n in Xprev */
      la_vec_axpby(Xprev, 2.0, P->X, -1.0); /* Xprev = 2X - Xprev */
      double *a = la_vec_data(Xprev), *b = la_vec_data(P->X);
      for (int i = 0; i < P->mono.nlocal; i++) {
        double xn = b[i];
        b[i] = a[i], a[i] = xn;
      }
    } else if (!st) {
      st = la_vec_copy(Xprev, P->X);
    }
    fsi_newton_result nr;
    if (!st) st = fsi_newton_solve(P, &nr);
    if (!st) st = fsi_advance_history(P);
    double e[5] = {0};
    if (!st) st = fsi_energy(P, e);
    double wall = util_wtime() - t0, elapsed = util_wtime() - t_start;
    if (!st) {
      double mean = nr.iterations > 0 ? (double)nr.linear_iterations / nr.iterations : 0;
      double row[15] = {n, P->time, nr.iterations, nr.linear_iterations, nr.r0, nr.rfinal, wall,
                        nr.assembly_seconds, nr.solve_seconds, e[4], fsi_case_inlet_pressure(&P->inlet, P->time),
                        mean, nr.prec_setup_seconds, nr.gmres_seconds, 0};
      st = io_csv_row(steps, 14, row);
    }
    if (!st && newton) st = newton_rows(newton, n, &nr);
    char gl[256] = "";
    if (P->cfg.solver.type == CONFIG_SOLVER_FACSI) {
      char its[200];
      gmres_list(&nr, its, sizeof its);
      snprintf(gl, sizeof gl, ", GMRES %s it", its);
    }
    if (!st && !opt->quiet)
      util_log(UTIL_LOG_INFO,
               "step %d/%d t = %.4e s: Newton %d it%s, |R| %.3e -> %.3e, %.2f s (assembly %.2f, solve %.2f), "
               "elapsed %.1f s, remaining ~%.1f s",
               n, nsteps, P->time, nr.iterations, gl, nr.r0, nr.rfinal, wall, nr.assembly_seconds, nr.solve_seconds,
               elapsed, elapsed / n * (nsteps - n));
    if (!st && (n % c->output.every == 0 || n == nsteps)) {
      for (int k = 0; k < npr && !st; k++) st = probe_write(P, &pr[k]);
      if (!st && opt->write_xdmf) st = xdmf_write(P, xo);
    }
  }
  la_vec_destroy(&Xprev);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int fsi_run(fsi_problem *P, const fsi_run_options *opt) {
  const config *c = &P->cfg;
  if (c->solver.type == CONFIG_SOLVER_DIRECT && c->solver.direct == CONFIG_DIRECT_UMFPACK && util_size() > 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[solver] direct = umfpack runs on 1 rank only (%d ranks); use mumps or klu",
                      util_size());
  log_dofs(P);
  char path[CONFIG_PATH_MAX + 32];
  snprintf(path, sizeof path, "%s/steps.csv", c->output.directory);
  io_csv *steps = NULL;
  UTIL_CHECK(io_csv_open(path, "step,time,newton_iterations,linear_iterations,residual_initial,residual_final,"
                               "wall_seconds,assembly_seconds,solve_seconds,energy,inlet_pressure,"
                               "gmres_per_newton,prec_setup_seconds,gmres_seconds",
                         0, &steps));
  io_csv *newton = NULL;
  if (c->solver.type == CONFIG_SOLVER_FACSI) {
    snprintf(path, sizeof path, "%s/newton.csv", c->output.directory);
    int s0 = io_csv_open(path, "step,newton_iteration,residual,gmres_iterations,gmres_residual,gmres_rtol,"
                               "prec_setup_seconds,gmres_seconds",
                         0, &newton);
    if (s0) {
      io_csv_close(&steps);
      return util_error_trace(s0, __func__, __FILE__, __LINE__);
    }
  }
  probe pr[CONFIG_MAX_PROBES];
  int npr = 0, st = UTIL_OK;
  for (int k = 0; k < c->probe.n_angles && !st; k++) {
    st = probe_setup(P, c->probe.angles[k], &pr[k]);
    if (!st) npr++;
  }
  xdmf_out xo;
  memset(&xo, 0, sizeof xo);
  if (!st && opt->write_xdmf) st = xdmf_setup(P, &xo);
  if (!st) st = run_loop(P, opt, steps, newton, pr, npr, &xo);
  fsi_newton_free(P);
  xdmf_free(&xo);
  for (int k = 0; k < npr; k++) io_csv_close(&pr[k].csv), free(pr[k].node);
  io_csv_close(&steps);
  if (newton) io_csv_close(&newton);
  if (!st)
    util_log(UTIL_LOG_INFO, "done: assembly %.2f s, solve %.2f s (rank 0); results in %s/", P->t_assembly, P->t_solve,
             c->output.directory);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
