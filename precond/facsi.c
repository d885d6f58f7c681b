/* facsi: FaCSI block preconditioner (facsi.h; docs/architecture.md "Block system"; docs/facsi.md).
 *
 * Block names (facsi.h):
 *        u      p      d_s      lambda  d_f
 *   u   [ F      Bt     .       C1t     SDu ]
 *   p   [ B      .      .       .       SDp ]
 *   d_s [ .      .      S       C1s_t   .   ]
 *   lam [ C1     .      C2      .       .   ]
 *   d_f [ .      .      C3      .       G   ]
 * FaCSI drops C1s_t; the rest is lower block-triangular in (structure, geometry, fluid+lambda). */
#include "facsi.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lowrank.h"
#include "util/util.h"

enum { NV = 6 }; /* scratch vectors per field */

struct facsi {
  facsi_system sys;
  facsi_params prm;
  char kind[16];           /* direct kind used for exact sub-solves */
  facsi_sub *ps, *pg;      /* S^-1, G^-1 (built once; precond/subsolver.h) */
  facsi_sub *pf, *pschur;  /* F^-1 (SIMPLE), S_p^-1 */
  la_mat Fh, Bth, Sp;      /* F^ (coupled rows identity), B^t (coupled rows zero), S_p = B D^-1 B^t */
  la_vec D, Dinv;          /* on the u owned map */
  /* scratch field vectors v[k][f] on the owned maps */
  la_vec v[NV][FACSI_NFIELDS];
  /* exact saddle point [F^ B^t; B 0] on the (u, p) map */
  la_map up_map;
  la_graph up_graph;
  la_mat Aup;
  la_direct up_direct;
  la_vec up_b, up_x, up_r, up_d;
  facsi_stats st;
  /* reuse: GMRES iterations per decade of residual reduction of the first solve after the last fresh
   * build (< 0 = none yet) and of the last solve, and whether the next update must rebuild */
  double ref_rate, last_rate;
  int stale;
  int auto_fallback[2]; /* S, G: auto's hypre could not be set up, cholesky_schur is used from then on */
  facsi_lowrank lr;     /* the rank-k term of the u-u block in the fluid solve (lowrank.h) */
};

/* ---- the block table ----------------------------------------------------------------------------- */
static const char *const BLOCK_NAMES[FACSI_NBLOCKS] = {"F", "Bt", "B", "SDu", "SDp", "S", "G",
                                                       "C1", "C1t", "C2", "C1s_t", "C3"};
static const int BLOCK_RC[FACSI_NBLOCKS][2] = {
    {FACSI_U, FACSI_U},   {FACSI_U, FACSI_P},   {FACSI_P, FACSI_U},     {FACSI_U, FACSI_DF},
    {FACSI_P, FACSI_DF},  {FACSI_DS, FACSI_DS}, {FACSI_DF, FACSI_DF},   {FACSI_LAM, FACSI_U},
    {FACSI_U, FACSI_LAM}, {FACSI_LAM, FACSI_DS}, {FACSI_DS, FACSI_LAM}, {FACSI_DF, FACSI_DS}};
int facsi_block_row(int b) { return BLOCK_RC[b][0]; }
int facsi_block_col(int b) { return BLOCK_RC[b][1]; }
const char *facsi_block_name(int b) { return BLOCK_NAMES[b]; }

/* ---- parameters -------------------------------------------------------------------------------- */
/* The program's defaults ([facsi] keys, docs/facsi.md): auto for every block. */
static void block_default(facsi_block_params *b, const char *kind) {
  memset(b, 0, sizeof *b);
  snprintf(b->kind, sizeof b->kind, "%s", kind);
}

void facsi_params_default(facsi_params *p) {
  memset(p, 0, sizeof *p);
  p->variant = FACSI_VARIANT_FACSI;
  p->fluid = FACSI_FLUID_SIMPLE;
  block_default(&p->structure, "auto");
  block_default(&p->geometry, "auto");
  block_default(&p->momentum, "auto");
  block_default(&p->schur, "auto");
  p->direct[0] = '\0';
  p->shape_derivatives = 1;
  p->reuse = 1;
  p->reuse_factor = 1.5;
  p->lowrank_correction = 1;
}

/* The sub-solver of block `block` (FACSI_SUB_*) on matrix a: auto resolved (the choice and
 * its reason go into the stats), created through the registry (subsolver.h). */
static int block_prec(facsi *fc, la_mat a, int block, const facsi_block_params *b, facsi_sub **out) {
  const char *kind = b->kind;
  if (!strcmp(kind, "auto") && block <= FACSI_SUB_GEOMETRY && fc->auto_fallback[block]) {
    kind = "cholesky_schur"; /* hypre failed at an earlier set-up of this block (below): not tried again */
  } else if (!strcmp(kind, "auto")) {
    facsi_auto_input in = {.block = block, .nranks = util_size(), .nglobal = la_map_num_global(la_mat_row_map(a)),
                           .node_memory_bytes = (double)util_phys_memory()};
    int first = !fc->st.auto_why[block][0];
    kind = facsi_sub_resolve(&in, fc->st.auto_why[block], sizeof fc->st.auto_why[block]);
    if (first) /* once per block: S is rebuilt when the BDF coefficients change, F^ and S_p every rebuild */
      util_log(UTIL_LOG_INFO, "facsi: %s_solver = auto -> %s: %s", facsi_sub_block_name(block), kind,
               fc->st.auto_why[block]);
  }
  snprintf(fc->st.kind[block], sizeof fc->st.kind[block], "%s", kind);
  facsi_sub_block sb = {.block = block, .a = a, .pde_equations = block == FACSI_SUB_SCHUR ? 1 : 3,
                        .coords = block == FACSI_SUB_STRUCTURE ? fc->sys.structure_coords : NULL,
                        .scalar_components = block == FACSI_SUB_GEOMETRY ? 3 : 0, .direct = fc->kind};
  int st = facsi_sub_create(kind, &sb, &b->opts, out); /* collective: the same status on every rank */
  if (st && !strcmp(b->kind, "auto") && !strcmp(kind, "hypre") && block <= FACSI_SUB_GEOMETRY) {
    /* auto's distributed choice could not be set up (BoomerAMG refused the stented S on 4 ranks, docs/facsi.md
     * "auto"): the exact substructured factor still solves S and G, at rank 0's memory */
    util_log(UTIL_LOG_WARN, "facsi: %s_solver = auto: hypre could not be set up (%s); using cholesky_schur instead",
             facsi_sub_block_name(block), util_error_message());
    util_error_clear();
    fc->auto_fallback[block] = 1;
    kind = "cholesky_schur";
    snprintf(fc->st.kind[block], sizeof fc->st.kind[block], "%s", kind);
    snprintf(fc->st.auto_why[block], sizeof fc->st.auto_why[block], "hypre could not be set up: cholesky_schur");
    st = facsi_sub_create(kind, &sb, &b->opts, out);
  }
  UTIL_CHECK(st);
  if (block <= FACSI_SUB_GEOMETRY) {
    facsi_sub_stats ss;
    facsi_sub_get_stats(*out, &ss);
    fc->st.chol_nnz_l[block] = ss.chol_nnz_l;
    fc->st.chol_bytes[block] = ss.memory_bytes;
  }
  return UTIL_OK;
}

/* y = S^-1 x (which = 0) or G^-1 x (which = 1) with the block's sub-solver. */
static int sg_solve(facsi *fc, int which, la_vec x, la_vec y) { return facsi_sub_apply(which ? fc->pg : fc->ps, x, y); }

/* ---- create / destroy ---------------------------------------------------------------------------- */
int facsi_update_structure(facsi *fc) {
  facsi_sub_destroy(&fc->ps);
  double t0 = util_wtime();
  UTIL_CHECK(block_prec(fc, fc->sys.block[FACSI_BLK_S], FACSI_SUB_STRUCTURE, &fc->prm.structure, &fc->ps));
  fc->st.setup_structure = util_wtime() - t0;
  return UTIL_OK;
}

static int facsi_init(facsi *fc) {
  const facsi_system *s = &fc->sys;
  for (int k = 0; k < NV; k++)
    for (int f = 0; f < FACSI_NFIELDS; f++) UTIL_CHECK(la_vec_create(s->field_map[f], &fc->v[k][f]));
  UTIL_CHECK(la_vec_create(s->field_map[FACSI_U], &fc->D));
  UTIL_CHECK(la_vec_create(s->field_map[FACSI_U], &fc->Dinv));
  UTIL_CHECK(facsi_update_structure(fc));
  double t0 = util_wtime();
  UTIL_CHECK(block_prec(fc, s->block[FACSI_BLK_G], FACSI_SUB_GEOMETRY, &fc->prm.geometry, &fc->pg));
  fc->st.setup_geometry = util_wtime() - t0;
  const la_map lr_maps[FACSI_LOWRANK_NF] = {s->field_map[FACSI_U], s->field_map[FACSI_P], s->field_map[FACSI_LAM]};
  UTIL_CHECK(facsi_lowrank_create(&fc->lr, fc->prm.lowrank_correction ? s->nlowrank : 0, lr_maps));
  return UTIL_OK;
}

int facsi_create(const facsi_system *sys, const facsi_params *prm, facsi **out) {
  *out = NULL;
  if (prm->variant < 0 || prm->variant > FACSI_VARIANT_BLOCK_GAUSS_SEIDEL)
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi: variant %d unknown (0 FaCSI, 1 block Jacobi, 2 block Gauss-Seidel)",
                      prm->variant);
  if (prm->fluid < 0 || prm->fluid > FACSI_FLUID_EXACT)
    return UTIL_ERROR(UTIL_ERR_INPUT, "facsi: fluid approximation %d unknown (0 SIMPLE, 1 SIMPLEC, 2 exact)",
                      prm->fluid);
  const facsi_block_params *bp[FACSI_SUB_NBLOCKS] = {&prm->structure, &prm->geometry, &prm->momentum, &prm->schur};
  for (int b = 0; b < FACSI_SUB_NBLOCKS; b++) UTIL_CHECK(facsi_sub_check(b, bp[b]->kind, &bp[b]->opts));
  facsi *fc = util_calloc(1, sizeof *fc);
  if (!fc) return UTIL_ERROR(UTIL_ERR_MEMORY, "facsi: no memory");
  fc->sys = *sys;
  fc->prm = *prm;
  fc->ref_rate = -1; /* no solve since a fresh build yet */
  snprintf(fc->kind, sizeof fc->kind, "%s", prm->direct[0] ? prm->direct : (util_size() == 1 ? "UMFPACK" : "KLU"));
  int st = facsi_init(fc);
  if (st) {
    facsi_destroy(&fc);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  *out = fc;
  return UTIL_OK;
}

static void fluid_free(facsi *fc) {
  facsi_sub_destroy(&fc->pf);
  facsi_sub_destroy(&fc->pschur);
  if (fc->Sp) la_mat_destroy(&fc->Sp);
  if (fc->Fh) la_mat_destroy(&fc->Fh);
  if (fc->Bth) la_mat_destroy(&fc->Bth);
}

void facsi_destroy(facsi **pfc) {
  facsi *fc = *pfc;
  if (!fc) return;
  fluid_free(fc);
  facsi_lowrank_free(&fc->lr);
  facsi_sub_destroy(&fc->ps);
  facsi_sub_destroy(&fc->pg);
  for (int k = 0; k < NV; k++)
    for (int f = 0; f < FACSI_NFIELDS; f++)
      if (fc->v[k][f]) la_vec_destroy(&fc->v[k][f]);
  if (fc->D) la_vec_destroy(&fc->D);
  if (fc->Dinv) la_vec_destroy(&fc->Dinv);
  if (fc->up_direct) la_direct_destroy(&fc->up_direct);
  if (fc->Aup) la_mat_destroy(&fc->Aup);
  if (fc->up_graph) la_graph_destroy(&fc->up_graph);
  if (fc->up_b) la_vec_destroy(&fc->up_b);
  if (fc->up_x) la_vec_destroy(&fc->up_x);
  if (fc->up_r) la_vec_destroy(&fc->up_r);
  if (fc->up_d) la_vec_destroy(&fc->up_d);
  if (fc->up_map) la_map_destroy(&fc->up_map);
  free(fc);
  *pfc = NULL;
}

void facsi_get_stats(const facsi *fc, facsi_stats *s) { *s = fc->st; }
void facsi_get_parts(const facsi *fc, facsi_parts *p) {
  *p = (facsi_parts){fc->Fh, fc->Bth, fc->Sp, fc->Aup, fc->ps, fc->pg, fc->pf, fc->pschur};
}

/* ---- exact fluid saddle point [F^ B^t; B 0] on the (u, p) map ------------------------------------- */
/* (u, p) numbering: rank r owns its u block then its p block, so with ff = dof_mono.field_first,
 * up(u gid g on rank r) = g + ffP[r] and up(p gid g on rank r) = ffU[r+1] + g. */
static int owner_rank(const int64_t *ff, int nranks, int64_t g) {
  int lo = 0, hi = nranks - 1;
  while (lo < hi) {
    int mid = (lo + hi + 1) / 2;
    if (ff[mid] <= g) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}
static int64_t up_gid(const facsi_system *s, int f, int64_t g) {
  int nr = s->nranks;
  const int64_t *ffu = s->u_first, *ffp = s->p_first;
  if (f == FACSI_U) return g + ffp[owner_rank(ffu, nr, g)];
  return ffu[owner_rank(ffp, nr, g) + 1] + g;
}

/* Insert (insert = 1) or sum the owned rows of a (rows of field rf, columns of field cf) into Aup. */
static int up_block(facsi *fc, la_mat a, int rf, int cf, int insert) {
  int nrows, *rowptr;
  int64_t *rg, *cg;
  double *vals;
  UTIL_CHECK(la_mat_extract_csr(a, &nrows, &rg, &rowptr, &cg, &vals));
  int st = UTIL_OK;
  for (int k = 0; k < rowptr[nrows]; k++) cg[k] = up_gid(&fc->sys, cf, cg[k]);
  for (int i = 0; !st && i < nrows; i++) {
    int64_t r = up_gid(&fc->sys, rf, rg[i]);
    int n = rowptr[i + 1] - rowptr[i];
    if (n == 0) continue;
    st = insert ? la_graph_insert(fc->up_graph, 1, &r, n, cg + rowptr[i])
                : la_mat_sum_block(fc->Aup, 1, &r, n, cg + rowptr[i], vals + rowptr[i]);
  }
  free(rg), free(rowptr), free(cg), free(vals);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static int up_update(facsi *fc) {
  la_mat B = fc->sys.block[FACSI_BLK_B];
  if (!fc->up_map) {
    UTIL_CHECK(la_map_create_contiguous(fc->sys.field_nlocal[FACSI_U] + fc->sys.field_nlocal[FACSI_P], &fc->up_map));
    UTIL_CHECK(la_graph_create(fc->up_map, 120, &fc->up_graph));
    UTIL_CHECK(up_block(fc, fc->Fh, FACSI_U, FACSI_U, 1));
    UTIL_CHECK(up_block(fc, fc->Bth, FACSI_U, FACSI_P, 1));
    UTIL_CHECK(up_block(fc, B, FACSI_P, FACSI_U, 1));
    UTIL_CHECK(la_graph_finalize(fc->up_graph, fc->up_map, fc->up_map));
    UTIL_CHECK(la_mat_create(fc->up_graph, &fc->Aup));
    UTIL_CHECK(la_vec_create(fc->up_map, &fc->up_b));
    UTIL_CHECK(la_vec_create(fc->up_map, &fc->up_x));
    UTIL_CHECK(la_vec_create(fc->up_map, &fc->up_r));
    UTIL_CHECK(la_vec_create(fc->up_map, &fc->up_d));
  }
  UTIL_CHECK(la_mat_zero(fc->Aup));
  UTIL_CHECK(up_block(fc, fc->Fh, FACSI_U, FACSI_U, 0));
  UTIL_CHECK(up_block(fc, fc->Bth, FACSI_U, FACSI_P, 0));
  UTIL_CHECK(up_block(fc, B, FACSI_P, FACSI_U, 0));
  UTIL_CHECK(la_mat_assemble(fc->Aup));
  if (!fc->up_direct) UTIL_CHECK(la_direct_create(fc->Aup, fc->kind, &fc->up_direct));
  else UTIL_CHECK(la_direct_refactor(fc->up_direct));
  return UTIL_OK;
}

/* up_x = Aup^-1 up_b with FACSI_UP_REFINE steps of iterative refinement x += A^-1 (b - A x): the
 * saddle point is badly scaled (F ~ rho/dt, B ~ 1) and KLU's pivoting loses digits without it. */
enum { FACSI_UP_REFINE = 2 };
static int up_solve(facsi *fc) {
  UTIL_CHECK(la_direct_solve(fc->up_direct, fc->up_b, fc->up_x));
  for (int k = 0; k < FACSI_UP_REFINE; k++) {
    UTIL_CHECK(la_mat_apply(fc->Aup, fc->up_x, fc->up_r));
    UTIL_CHECK(la_vec_axpby(fc->up_r, 1.0, fc->up_b, -1.0));
    UTIL_CHECK(la_direct_solve(fc->up_direct, fc->up_r, fc->up_d));
    UTIL_CHECK(la_vec_axpby(fc->up_x, 1.0, fc->up_d, 1.0));
  }
  return UTIL_OK;
}

/* ---- update (every Newton iteration) -------------------------------------------------------------- */
static int fluid_lambda_fn(void *ctx, la_vec *x, la_vec *y);
void facsi_invalidate(facsi *fc) { fc->stale = 1; }

/* Reuse test: a fluid part exists, reuse is on, nothing invalidated it, and the last solve needed at most
 * reuse_factor x the iterations per decade of residual reduction of the first solve after the fresh build
 * (docs/facsi.md "Reuse": per decade, because the forcing term asks 1 decade of one correction and 3 of
 * the next; the raw counts would differ with the same preconditioner). */
static int fluid_reusable(const facsi *fc) {
  if (!fc->prm.reuse || fc->stale || !fc->Fh || fc->ref_rate < 0) return 0;
  return fc->last_rate <= fc->prm.reuse_factor * fc->ref_rate;
}

/* GMRES iterations per decade of relative residual reduction of one solve; a solve that reduced the
 * residual by less than 10^-0.1 counts as 0.1 decade. */
double facsi_gmres_rate(const la_gmres_result *r) {
  double decades = r->residual > 0 ? -log10(r->residual) : 16.0;
  return r->iterations / fmax(decades, 0.1);
}

int facsi_update(facsi *fc) {
  const facsi_system *s = &fc->sys;
  fc->st.updates++;
  if (fluid_reusable(fc)) {
    fc->st.setup_fluid = 0;
    return UTIL_OK;
  }
  double t0 = util_wtime();
  fluid_free(fc);
  fc->ref_rate = -1, fc->stale = 0;
  fc->st.rebuilds++;
  /* F^ = F with the coupled Gamma velocity rows replaced by identity; B^t = Bt with them zeroed */
  UTIL_CHECK(la_mat_duplicate(s->block[FACSI_BLK_F], &fc->Fh));
  UTIL_CHECK(la_mat_duplicate(s->block[FACSI_BLK_BT], &fc->Bth));
  UTIL_CHECK(la_mat_set_rows_identity(fc->Fh, s->ncoupled, s->coupled_u_gid));
  UTIL_CHECK(la_mat_set_rows_zero(fc->Bth, s->ncoupled, s->coupled_u_gid));
  if (fc->prm.fluid == FACSI_FLUID_EXACT) {
    UTIL_CHECK(up_update(fc));
  } else {
    /* D = diag(F^) (SIMPLE) or |F^| row sums (SIMPLEC); S_p = B D^-1 B^t */
    if (fc->prm.fluid == FACSI_FLUID_SIMPLEC) UTIL_CHECK(la_mat_get_abs_row_sum(fc->Fh, fc->D));
    else UTIL_CHECK(la_mat_get_diagonal(fc->Fh, fc->D));
    UTIL_CHECK(la_vec_reciprocal(fc->Dinv, fc->D));
    UTIL_CHECK(la_mat_triple_bdbt(s->block[FACSI_BLK_B], fc->D, fc->Bth, &fc->Sp));
    UTIL_CHECK(block_prec(fc, fc->Fh, FACSI_SUB_MOMENTUM, &fc->prm.momentum, &fc->pf));
    UTIL_CHECK(block_prec(fc, fc->Sp, FACSI_SUB_SCHUR, &fc->prm.schur, &fc->pschur));
  }
  if (fc->lr.k) { /* Z_j = M^-1 [v_j; 0; 0] of the new fluid part (lowrank.h) */
    la_vec x[FACSI_LOWRANK_NF] = {fc->v[0][FACSI_U], fc->v[0][FACSI_P], fc->v[0][FACSI_LAM]};
    UTIL_CHECK(facsi_lowrank_setup(&fc->lr, fc->sys.lowrank_v, fluid_lambda_fn, fc, x));
  }
  fc->st.setup_fluid = util_wtime() - t0;
  fc->st.setup_fluid_total += fc->st.setup_fluid;
  return UTIL_OK;
}

/* ---- helpers on field vectors ---------------------------------------------------------------------- */
static void mono_get(const facsi *fc, la_vec X, int f, la_vec xf) {
  memcpy(la_vec_data(xf), la_vec_data(X) + fc->sys.field_offset[f], sizeof(double) * (size_t)fc->sys.field_nlocal[f]);
}
static void mono_set(const facsi *fc, la_vec X, int f, la_vec xf) {
  memcpy(la_vec_data(X) + fc->sys.field_offset[f], la_vec_data(xf), sizeof(double) * (size_t)fc->sys.field_nlocal[f]);
}
/* y = x - A b  (A a named block; t scratch on y's map) */
static int sub_apply(const facsi *fc, int blk, la_vec b, la_vec x, la_vec t, la_vec y) {
  UTIL_CHECK(la_mat_apply(fc->sys.block[blk], b, t));
  if (y != x) UTIL_CHECK(la_vec_copy(y, x));
  UTIL_CHECK(la_vec_axpby(y, -1.0, t, 1.0));
  return UTIL_OK;
}

/* Steps 5-7: fluid with Dirichlet Gamma rows, then the multiplier.
 * In: z_u, z_p, z_lam. Out: y_u, y_p, y_lam. s1, s2: u scratch; sp: p scratch. */
static int fluid_lambda_base(facsi *fc, la_vec zu, la_vec zp, la_vec zl, la_vec yu, la_vec yp, la_vec yl, la_vec s1,
                        la_vec s2, la_vec sp) {
  const facsi_system *s = &fc->sys;
  /* 5: w = z_u with the coupled rows replaced by z_lam (the rows C1 picks) */
  la_vec w = s1;
  UTIL_CHECK(la_vec_copy(w, zu));
  double *wd = la_vec_data(w);
  const double *zld = la_vec_data(zl);
  for (int k = 0; k < s->ncoupled; k++) wd[s->coupled_u_lid[k]] = zld[k];
  /* 6: [F^ B^t; B 0] [y_u; y_p] = [w; z_p] */
  if (fc->prm.fluid == FACSI_FLUID_EXACT) {
    int nu = s->field_nlocal[FACSI_U], np = s->field_nlocal[FACSI_P];
    double *b = la_vec_data(fc->up_b);
    memcpy(b, wd, sizeof(double) * (size_t)nu);
    memcpy(b + nu, la_vec_data(zp), sizeof(double) * (size_t)np);
    UTIL_CHECK(up_solve(fc));
    const double *xd = la_vec_data(fc->up_x);
    memcpy(la_vec_data(yu), xd, sizeof(double) * (size_t)nu);
    memcpy(la_vec_data(yp), xd + nu, sizeof(double) * (size_t)np);
  } else {
    /* SIMPLE: z = F^-1 w; y_p = S_p^-1 (B z - z_p); y_u = z - D^-1 B^t y_p */
    la_vec z = s2;
    UTIL_CHECK(facsi_sub_apply(fc->pf, w, z));
    UTIL_CHECK(la_mat_apply(s->block[FACSI_BLK_B], z, sp));
    UTIL_CHECK(la_vec_axpby(sp, -1.0, zp, 1.0));
    UTIL_CHECK(facsi_sub_apply(fc->pschur, sp, yp));
    UTIL_CHECK(la_mat_apply(fc->Bth, yp, s1));
    UTIL_CHECK(la_vec_pointwise_mult(s1, fc->Dinv, s1));
    UTIL_CHECK(la_vec_copy(yu, z));
    UTIL_CHECK(la_vec_axpby(yu, -1.0, s1, 1.0));
  }
  /* 7: y_lam = C1 (z_u - F y_u - Bt y_p) with the unmodified F and Bt */
  UTIL_CHECK(sub_apply(fc, FACSI_BLK_F, yu, zu, s2, s1));
  UTIL_CHECK(sub_apply(fc, FACSI_BLK_BT, yp, s1, s2, s1));
  UTIL_CHECK(la_mat_apply(s->block[FACSI_BLK_C1], s1, yl));
  return UTIL_OK;
}

/* Steps 5-7 with the low-rank term of the u-u block (lowrank.h): the base solve, then Woodbury's correction. */
static int fluid_lambda(facsi *fc, la_vec zu, la_vec zp, la_vec zl, la_vec yu, la_vec yp, la_vec yl, la_vec s1,
                        la_vec s2, la_vec sp) {
  UTIL_CHECK(fluid_lambda_base(fc, zu, zp, zl, yu, yp, yl, s1, s2, sp));
  la_vec y[FACSI_LOWRANK_NF] = {yu, yp, yl};
  UTIL_CHECK(facsi_lowrank_correct(&fc->lr, fc->sys.lowrank_v, fc->sys.lowrank_alpha, y));
  return UTIL_OK;
}

/* The base fluid solve as a facsi_lowrank_solve_fn (scratch: fc->v[3], v[4]). */
static int fluid_lambda_fn(void *ctx, la_vec *x, la_vec *y) {
  facsi *fc = ctx;
  la_vec *t = fc->v[3], *s = fc->v[4];
  return fluid_lambda_base(fc, x[0], x[1], x[2], y[0], y[1], y[2], t[FACSI_U], s[FACSI_U], t[FACSI_P]);
}

/* ---- apply ------------------------------------------------------------------------------------------ */
static int apply_facsi(facsi *fc, la_vec *x, la_vec *y, la_vec *z, la_vec *t, la_vec *s) {
  int sd = fc->prm.shape_derivatives && fc->sys.shape_derivatives;
  /* 1: y_s = S^-1 x_s */
  UTIL_CHECK(sg_solve(fc, 0, x[FACSI_DS], y[FACSI_DS]));
  /* 2: y_g = G^-1 (x_g - C3 y_s) */
  UTIL_CHECK(sub_apply(fc, FACSI_BLK_C3, y[FACSI_DS], x[FACSI_DF], t[FACSI_DF], z[FACSI_DF]));
  UTIL_CHECK(sg_solve(fc, 1, z[FACSI_DF], y[FACSI_DF]));
  /* 3: z_lam = x_lam - C2 y_s */
  UTIL_CHECK(sub_apply(fc, FACSI_BLK_C2, y[FACSI_DS], x[FACSI_LAM], t[FACSI_LAM], z[FACSI_LAM]));
  /* 4: z_u = x_u - SDu y_g, z_p = x_p - SDp y_g */
  if (sd) {
    UTIL_CHECK(sub_apply(fc, FACSI_BLK_SDU, y[FACSI_DF], x[FACSI_U], t[FACSI_U], z[FACSI_U]));
    UTIL_CHECK(sub_apply(fc, FACSI_BLK_SDP, y[FACSI_DF], x[FACSI_P], t[FACSI_P], z[FACSI_P]));
  } else {
    UTIL_CHECK(la_vec_copy(z[FACSI_U], x[FACSI_U]));
    UTIL_CHECK(la_vec_copy(z[FACSI_P], x[FACSI_P]));
  }
  /* 5-7 */
  UTIL_CHECK(fluid_lambda(fc, z[FACSI_U], z[FACSI_P], z[FACSI_LAM], y[FACSI_U], y[FACSI_P], y[FACSI_LAM], t[FACSI_U], s[FACSI_U],
                          t[FACSI_P]));
  return UTIL_OK;
}

/* Block Jacobi: the three diagonal groups only. */
static int apply_jacobi(facsi *fc, la_vec *x, la_vec *y, la_vec *t, la_vec *s) {
  UTIL_CHECK(sg_solve(fc, 0, x[FACSI_DS], y[FACSI_DS]));
  UTIL_CHECK(sg_solve(fc, 1, x[FACSI_DF], y[FACSI_DF]));
  UTIL_CHECK(fluid_lambda(fc, x[FACSI_U], x[FACSI_P], x[FACSI_LAM], y[FACSI_U], y[FACSI_P], y[FACSI_LAM], t[FACSI_U], s[FACSI_U],
                          t[FACSI_P]));
  return UTIL_OK;
}

/* Block Gauss-Seidel in the order (fluid+lambda, structure, geometry):
 * y_f = fluid(x_u, x_p, x_lam); y_s = S^-1 (x_s - C1s_t y_lam); y_g = G^-1 (x_g - C3 y_s). */
static int apply_gauss_seidel(facsi *fc, la_vec *x, la_vec *y, la_vec *z, la_vec *t, la_vec *s) {
  UTIL_CHECK(fluid_lambda(fc, x[FACSI_U], x[FACSI_P], x[FACSI_LAM], y[FACSI_U], y[FACSI_P], y[FACSI_LAM], t[FACSI_U], s[FACSI_U],
                          t[FACSI_P]));
  UTIL_CHECK(sub_apply(fc, FACSI_BLK_C1ST, y[FACSI_LAM], x[FACSI_DS], t[FACSI_DS], z[FACSI_DS]));
  UTIL_CHECK(sg_solve(fc, 0, z[FACSI_DS], y[FACSI_DS]));
  UTIL_CHECK(sub_apply(fc, FACSI_BLK_C3, y[FACSI_DS], x[FACSI_DF], t[FACSI_DF], z[FACSI_DF]));
  UTIL_CHECK(sg_solve(fc, 1, z[FACSI_DF], y[FACSI_DF]));
  return UTIL_OK;
}

int facsi_apply(void *ctx, la_vec X, la_vec Y) {
  facsi *fc = ctx;
  if (!fc->Fh) return UTIL_ERROR(UTIL_ERR_INTERNAL, "facsi_apply before facsi_update (fluid part not built)");
  double t0 = util_wtime();
  la_vec *x = fc->v[0], *y = fc->v[1], *z = fc->v[2], *t = fc->v[3], *s = fc->v[4];
  for (int f = 0; f < FACSI_NFIELDS; f++) mono_get(fc, X, f, x[f]);
  switch (fc->prm.variant) {
  case FACSI_VARIANT_BLOCK_JACOBI: UTIL_CHECK(apply_jacobi(fc, x, y, t, s)); break;
  case FACSI_VARIANT_BLOCK_GAUSS_SEIDEL: UTIL_CHECK(apply_gauss_seidel(fc, x, y, z, t, s)); break;
  default: UTIL_CHECK(apply_facsi(fc, x, y, z, t, s)); break;
  }
  for (int f = 0; f < FACSI_NFIELDS; f++) mono_set(fc, Y, f, y[f]);
  fc->st.applies++;
  fc->st.apply_seconds += util_wtime() - t0;
  return UTIL_OK;
}

/* y = J x: y_row = sum over the named blocks (row, col) of A_b x_col. */
int facsi_block_apply(void *ctx, la_vec X, la_vec Y) {
  facsi *fc = ctx;
  double t0 = util_wtime();
  la_vec *x = fc->v[0], *y = fc->v[5], *t = fc->v[3];
  for (int f = 0; f < FACSI_NFIELDS; f++) {
    mono_get(fc, X, f, x[f]);
    UTIL_CHECK(la_vec_set(y[f], 0.0));
  }
  for (int b = 0; b < FACSI_NBLOCKS; b++) {
    int r = BLOCK_RC[b][0], col = BLOCK_RC[b][1];
    UTIL_CHECK(la_mat_apply(fc->sys.block[b], x[col], t[r]));
    UTIL_CHECK(la_vec_axpby(y[r], 1.0, t[r], 1.0));
  }
  /* the rank-k term of the u-u block (0D outlets) */
  UTIL_CHECK(facsi_lowrank_add(fc->sys.nlowrank, fc->sys.lowrank_v, fc->sys.lowrank_alpha, x[FACSI_U], y[FACSI_U]));
  for (int f = 0; f < FACSI_NFIELDS; f++) mono_set(fc, Y, f, y[f]);
  fc->st.block_applies++;
  fc->st.block_apply_seconds += util_wtime() - t0;
  return UTIL_OK;
}

int facsi_solve(facsi *fc, la_vec rhs, la_vec dx, const la_gmres_params *gp, la_gmres_result *res) {
  UTIL_CHECK(la_gmres_solve(NULL, facsi_block_apply, fc, fc->sys.mono_map, NULL, facsi_apply, fc, rhs, dx, gp, res));
  fc->last_rate = facsi_gmres_rate(res);
  /* the reference is at least 1 iteration per decade, as the raw-count rule counted a 0-iteration first
   * solve as 1: otherwise a first solve that converged at once would force a rebuild at the next update */
  if (fc->ref_rate < 0) fc->ref_rate = fmax(fc->last_rate, 1.0);
  util_log(UTIL_LOG_DEBUG, "facsi: GMRES %d iterations to %.2e, %.2f per decade (fresh build: %.2f)", res->iterations,
           res->residual, fc->last_rate, fc->ref_rate);
  if (!res->converged) fc->stale = 1; /* never keep a preconditioner GMRES failed with */
  return UTIL_OK;
}
