/* fsi post: wall strain, wall shear stress, TAWSS and OSI (fsi/post.h; docs/output.md "Derived fields"). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fe/fe.h"
#include "post.h"
#include "util/util.h"

/* ---- the work list: interface triangles whose fluid tet is local ----------------------------------- */
static int tet_index(const dof_mesh *dm, int64_t gid) {
  int lo = 0, hi = dm->ntet - 1;
  while (lo <= hi) {
    int mid = (lo + hi) / 2;
    if (dm->tet_gid[mid] == gid) return mid;
    if (dm->tet_gid[mid] < gid) lo = mid + 1;
    else hi = mid - 1;
  }
  return -1;
}

/* Local face of tet t with the vertices v[0..2]: the one opposite the tet vertex not among them. */
static int tet_face_of(const dof_mesh *dm, int t, const double v[3]) {
  int face = -1, nout = 0;
  for (int a = 0; a < 4; a++) {
    double g = (double)dm->tet_node[10 * t + a];
    if (g != v[0] && g != v[1] && g != v[2]) face = a, nout++;
  }
  return nout == 1 ? face : -1;
}

/* Every rank publishes (fluid tet gid + 1, 3 vertex gids) of its interface triangles in a global table
 * (gids < 2^53 are exact in doubles); the rank holding the fluid tet takes the triangle. */
static int post_work_list(const fsi_problem *P, fsi_post *o) {
  const dof_mesh *dm = &P->dm;
  int64_t ng = dm->niface_global;
  double *g;
  UTIL_CALLOC(g, 4 * ng + 1);
  for (int e = 0; e < dm->niface; e++) {
    int64_t k = dm->iface_gid[e];
    g[4 * k] = (double)dm->iface_fluid_tet_gid[e] + 1;
    for (int a = 0; a < 3; a++) g[4 * k + 1 + a] = (double)dm->iface_node[6 * e + a];
  }
  int st = util_allreduce_sum_double(g, (int)(4 * ng));
  int n = 0;
  for (int pass = 0; pass < 2 && !st; pass++) {
    for (int64_t k = 0; k < ng && !st; k++) {
      int t = g[4 * k] > 0 ? tet_index(dm, (int64_t)g[4 * k] - 1) : -1;
      if (t < 0) continue;
      int f = tet_face_of(dm, t, &g[4 * k + 1]);
      if (f < 0 || dm->tet_kind[t] != MESH_KIND_FLUID)
        st = UTIL_ERROR(UTIL_ERR_MESH, "post: interface triangle %lld does not match a face of its fluid tet %lld",
                        (long long)k, (long long)dm->tet_gid[t]);
      else if (pass == 1) o->work_gid[n] = k, o->work_tet[n] = t, o->work_face[n] = f, n++;
      else n++;
    }
    if (pass == 0 && !st) {
      o->nwork = n, n = 0;
      o->work_gid = util_malloc((size_t)o->nwork + 1, sizeof *o->work_gid);
      o->work_tet = util_malloc((size_t)o->nwork + 1, sizeof *o->work_tet);
      o->work_face = util_malloc((size_t)o->nwork + 1, sizeof *o->work_face);
      if (!o->work_gid || !o->work_tet || !o->work_face) st = UTIL_ERR_MEMORY;
    }
  }
  free(g);
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

int fsi_post_create(const fsi_problem *P, fsi_post *o) {
  memset(o, 0, sizeof *o);
  const config *c = &P->cfg;
  o->strain = c->output.strain, o->wss = c->output.wss, o->cycle = c->output.cycle, o->done_step = -1;
  if (o->cycle > 0) {
    double k = floor(o->cycle / c->time.dt + 0.5);
    if (k < 1 || fabs(k * c->time.dt - o->cycle) > 1e-9 * o->cycle)
      return UTIL_ERROR(UTIL_ERR_INPUT,
                        "[output] cycle = %g s is not a whole multiple of [time] dt = %g s (allowed: k * dt with an "
                        "integer k >= 1, or 0 = no TAWSS/OSI)",
                        o->cycle, c->time.dt);
    o->cycle_steps = (int64_t)k;
  }
  int n = P->dm.niface;
  UTIL_CALLOC(o->tau, 3 * n + 1);
  UTIL_CALLOC(o->tau_global, 3 * P->dm.niface_global + 1);
  if (o->cycle > 0) UTIL_CHECK(fsi_post_cycle_create(n, &o->cyc));
  if (o->wss || o->cycle > 0) UTIL_CHECK(post_work_list(P, o));
  return UTIL_OK;
}

void fsi_post_free(fsi_post *o) {
  free(o->work_gid), free(o->work_tet), free(o->work_face), free(o->tau_global), free(o->tau);
  fsi_post_cycle_free(&o->cyc);
  memset(o, 0, sizeof *o);
}

/* ---- evaluation ------------------------------------------------------------------------------------ */
static void gather(const dof_field *f, const int *lnode, int nn, const double *ovl, double *out) {
  for (int a = 0; a < nn; a++)
    for (int c = 0; c < f->ncomp; c++) {
      int lid = dof_field_lid(f, lnode[a], c);
      out[a * f->ncomp + c] = lid >= 0 ? ovl[lid] : 0.0;
    }
}

static void tet_xv(const dof_mesh *dm, int t, double xv[4][3]) {
  for (int a = 0; a < 4; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * dm->tet_lnode[10 * t + a] + c];
}

static int import_fields(fsi_problem *P, la_vec X) {
  static const int fl[3] = {FSI_U, FSI_P, FSI_DF};
  for (int k = 0; k < 3; k++) {
    UTIL_CHECK(fsi_mono_get(P, X, fl[k], P->own[fl[k]]));
    UTIL_CHECK(la_vec_import(P->ovl[fl[k]], P->own[fl[k]], P->field[fl[k]].import));
  }
  return UTIL_OK;
}

int fsi_post_eval_wss(fsi_post *o, fsi_problem *P, la_vec X) {
  UTIL_CHECK(import_fields(P, X));
  const dof_mesh *dm = &P->dm;
  const double *uo = la_vec_data(P->ovl[FSI_U]), *po = la_vec_data(P->ovl[FSI_P]), *dfo = la_vec_data(P->ovl[FSI_DF]);
  int64_t ng = dm->niface_global;
  memset(o->tau_global, 0, sizeof(double) * (size_t)(3 * ng + 1));
  int st = UTIL_OK;
  for (int w = 0; w < o->nwork && !st; w++) {
    int t = o->work_tet[w];
    const int *ln = &dm->tet_lnode[10 * t];
    double xv[4][3], u[10][3], p[4], df[10][3];
    tet_xv(dm, t, xv);
    gather(&P->field[FSI_U], ln, 10, uo, &u[0][0]);
    gather(&P->field[FSI_P], ln, 4, po, p);
    gather(&P->field[FSI_DF], ln, 10, dfo, &df[0][0]);
    st = fsi_post_wss_face(xv, o->work_face[w], u, p, df, P->cfg.fluid.viscosity, &o->tau_global[3 * o->work_gid[w]]);
  }
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(util_allreduce_sum_double(o->tau_global, (int)(3 * ng)));
  for (int e = 0; e < dm->niface; e++)
    memcpy(&o->tau[3 * e], &o->tau_global[3 * dm->iface_gid[e]], 3 * sizeof(double));
  return UTIL_OK;
}

int fsi_post_start(fsi_post *o, fsi_problem *P, const fsi_state *S) {
  if (o->cycle <= 0 || o->started) return UTIL_OK;
  UTIL_CHECK(fsi_post_eval_wss(o, P, S->X));
  fsi_post_cycle_begin(&o->cyc, o->tau);
  o->started = 1;
  return UTIL_OK;
}

int fsi_post_step(fsi_post *o, fsi_problem *P, const fsi_state *S, int *done) {
  *done = 0;
  if (o->cycle <= 0) return UTIL_OK;
  UTIL_CHECK(fsi_post_eval_wss(o, P, S->X));
  if (!o->started) {
    fsi_post_cycle_begin(&o->cyc, o->tau);
    o->started = 1;
    return UTIL_OK;
  }
  fsi_post_cycle_add(&o->cyc, o->tau, P->cfg.time.dt);
  if (S->step % o->cycle_steps == 0) {
    fsi_post_cycle_finish(&o->cyc, o->cycle);
    o->done_step = S->step;
    *done = 1;
  }
  return UTIL_OK;
}

/* ---- XDMF ------------------------------------------------------------------------------------------ */
/* Strain, principal strains and gamma_max of every local solid tet (the wall block's cell order). */
int fsi_post_wall_strain(fsi_problem *P, la_vec X, double *e9, double *pr3, double *gm) {
  UTIL_CHECK(fsi_mono_get(P, X, FSI_DS, P->own[FSI_DS]));
  UTIL_CHECK(la_vec_import(P->ovl[FSI_DS], P->own[FSI_DS], P->field[FSI_DS].import));
  const dof_mesh *dm = &P->dm;
  const double *dso = la_vec_data(P->ovl[FSI_DS]);
  int nc = 0, st = UTIL_OK;
  for (int t = 0; t < dm->ntet && !st; t++) {
    if (dm->tet_kind[t] != MESH_KIND_SOLID) continue;
    double xv[4][3], d[10][3], eps[3][3];
    tet_xv(dm, t, xv);
    gather(&P->field[FSI_DS], &dm->tet_lnode[10 * t], 10, dso, &d[0][0]);
    st = fsi_post_strain_tet(xv, d, eps);
    memcpy(&e9[9 * nc], eps, sizeof eps);
    fsi_post_principal(eps, &pr3[3 * nc], &gm[nc]);
    nc++;
  }
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

int fsi_post_write_wall(const fsi_post *o, fsi_problem *P, la_vec X, io_xdmf *w) {
  if (!o->strain) return UTIL_OK;
  int nc = 0;
  for (int t = 0; t < P->dm.ntet; t++) nc += P->dm.tet_kind[t] == MESH_KIND_SOLID;
  double *e9 = util_malloc((size_t)(13 * nc + 1), sizeof(double));
  int st = util_agree(e9 ? UTIL_OK : UTIL_ERR_MEMORY);
  if (!st) st = fsi_post_wall_strain(P, X, e9, e9 + 9 * nc, e9 + 12 * nc);
  if (!st) st = io_xdmf_cell_field(w, "strain", 9, e9);
  if (!st) st = io_xdmf_cell_field(w, "principal_strain", 3, e9 + 9 * nc);
  if (!st) st = io_xdmf_cell_field(w, "max_shear_strain", 1, e9 + 12 * nc);
  free(e9);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int fsi_post_write_interface(fsi_post *o, fsi_problem *P, la_vec X, int64_t step, io_xdmf *w) {
  int n = P->dm.niface;
  if (o->wss) {
    UTIL_CHECK(fsi_post_eval_wss(o, P, X));
    double *mag;
    UTIL_ALLOC(mag, n + 1);
    for (int e = 0; e < n; e++) mag[e] = sqrt(fe_vec3_dot(&o->tau[3 * e], &o->tau[3 * e]));
    int st = io_xdmf_cell_field(w, "wss", 3, o->tau);
    if (!st) st = io_xdmf_cell_field(w, "wss_magnitude", 1, mag);
    free(mag);
    UTIL_CHECK(st);
  }
  if (o->cycle > 0 && step == o->done_step) {
    UTIL_CHECK(io_xdmf_cell_field(w, "tawss", 1, o->cyc.tawss));
    UTIL_CHECK(io_xdmf_cell_field(w, "osi", 1, o->cyc.osi));
  }
  return UTIL_OK;
}

/* ---- checkpoint ------------------------------------------------------------------------------------ */
int fsi_post_checkpoint_write(const fsi_post *o, const fsi_problem *P, io_ckpt *c) {
  if (o->cycle <= 0) return UTIL_OK;
  UTIL_CHECK(io_ckpt_put_double(c, "post.cycle", o->cycle));
  UTIL_CHECK(io_ckpt_put_int(c, "post.started", o->started));
  UTIL_CHECK(io_ckpt_put_int(c, "post.done_step", o->done_step));
  UTIL_CHECK(io_ckpt_put_rows(c, "post.cycle_acc", P->dm.niface_global, FSI_POST_NACC, P->dm.niface,
                              P->dm.iface_gid, o->cyc.acc));
  return UTIL_OK;
}

int fsi_post_checkpoint_read(fsi_post *o, const fsi_problem *P, io_ckpt *c, int64_t step) {
  if (o->cycle <= 0) return UTIL_OK;
  int boundary = step % o->cycle_steps == 0;
  double stored = 0;
  if (io_ckpt_has(c, "post.cycle")) UTIL_CHECK(io_ckpt_get_double(c, "post.cycle", &stored));
  int same = io_ckpt_has(c, "post.cycle_acc") && fabs(stored - o->cycle) <= 1e-12 * o->cycle;
  if (!same && boundary) {
    o->started = 0; /* the cycle starts at the checkpoint's step (fsi_post_start) */
    return UTIL_OK;
  }
  if (!same && stored > 0)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' (step %lld) was written with [output] cycle = %g s, the case has cycle = %g s, "
                      "and step %lld is inside a cycle: restart with output.cycle = %g, or from a checkpoint at a "
                      "multiple of %lld steps",
                      io_ckpt_file(c), (long long)step, stored, o->cycle, (long long)step, stored,
                      (long long)o->cycle_steps);
  if (!same)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' (step %lld) holds no TAWSS/OSI accumulators (written with output.cycle = 0 or "
                      "by an older version) and step %lld is inside a cycle of [output] cycle = %g s = %lld steps: "
                      "restart with output.cycle = 0, or from a checkpoint at a multiple of %lld steps",
                      io_ckpt_file(c), (long long)step, (long long)step, o->cycle, (long long)o->cycle_steps,
                      (long long)o->cycle_steps);
  int64_t v = 0;
  UTIL_CHECK(io_ckpt_get_int(c, "post.started", &v));
  o->started = v != 0;
  UTIL_CHECK(io_ckpt_get_int(c, "post.done_step", &o->done_step));
  UTIL_CHECK(io_ckpt_get_rows(c, "post.cycle_acc", P->dm.niface_global, FSI_POST_NACC, P->dm.niface,
                              P->dm.iface_gid, o->cyc.acc));
  return UTIL_OK;
}
