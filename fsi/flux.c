/* flux: flow rate, mean pressure and pressure drop of the fluid face groups (flux.h, docs/output.md). */
#include "flux.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

void fsi_flux_free(fsi_flux *fx) {
  free(fx->tag), free(fx->name), free(fx->Q), free(fx->pmean), free(fx->area);
  memset(fx, 0, sizeof *fx);
  fx->inlet = fx->outlet = -1;
}

int fsi_flux_setup(const fsi_problem *P, fsi_flux *fx) {
  memset(fx, 0, sizeof *fx);
  fx->inlet = fx->outlet = -1;
  int nb = fsi_registry_nboundary(&P->reg), n = 0;
  for (int i = 0; i < nb; i++) n += P->reg.boundary[i].kind == MESH_KIND_FLUID;
  if (n == 0) return UTIL_OK;
  fx->tag = util_calloc((size_t)n, sizeof *fx->tag);
  fx->name = util_calloc((size_t)n, sizeof *fx->name);
  fx->Q = util_calloc((size_t)n, sizeof *fx->Q);
  fx->pmean = util_calloc((size_t)n, sizeof *fx->pmean);
  fx->area = util_calloc((size_t)n, sizeof *fx->area);
  if (!fx->tag || !fx->name || !fx->Q || !fx->pmean || !fx->area) {
    fsi_flux_free(fx);
    return UTIL_ERROR(UTIL_ERR_MEMORY, "flux: no memory for %d face groups", n);
  }
  for (int i = 0; i < nb; i++) {
    const fsi_registry_boundary_info *b = &P->reg.boundary[i];
    if (b->kind != MESH_KIND_FLUID) continue;
    fx->tag[fx->n] = b->tag;
    snprintf(fx->name[fx->n], sizeof fx->name[fx->n], "%s", b->name);
    if (!strcmp(b->name, "inlet")) fx->inlet = fx->n;
    if (!strcmp(b->name, "outlet")) fx->outlet = fx->n;
    fx->n++;
  }
  return UTIL_OK;
}

/* Group index of face tag `tag`, -1 if it is not a fluid group. */
static int flux_group(const fsi_flux *fx, int tag) {
  for (int g = 0; g < fx->n; g++)
    if (fx->tag[g] == tag) return g;
  return -1;
}

/* Field f of X imported to its overlap view P->ovl[f]. */
static int flux_import(fsi_problem *P, la_vec X, int f) {
  UTIL_CHECK(fsi_mono_get(P, X, f, P->own[f]));
  UTIL_CHECK(la_vec_import(P->ovl[f], P->own[f], P->field[f].import));
  return UTIL_OK;
}

/* One face: acc[0] += int u.n, acc[1] += int p, acc[2] += area (reference geometry, flux.h). */
static int flux_face(const fsi_problem *P, int f, const fe_quad *q, fe_tri_p2_table *T, double acc[3]) {
  const dof_mesh *dm = &P->dm;
  const int *ln = &dm->face_lnode[6 * f];
  const double *uo = la_vec_data(P->ovl[FSI_U]), *po = la_vec_data(P->ovl[FSI_P]);
  double xv[3][3], ue[6][3], pe[3];
  for (int a = 0; a < 3; a++)
    for (int c = 0; c < 3; c++) xv[a][c] = dm->node_xyz[3 * ln[a] + c];
  for (int a = 0; a < 6; a++)
    for (int c = 0; c < 3; c++) {
      int lid = dof_field_lid(&P->field[FSI_U], ln[a], c);
      ue[a][c] = lid >= 0 ? uo[lid] : 0.0;
    }
  for (int a = 0; a < 3; a++) {
    int lid = dof_field_lid(&P->field[FSI_P], ln[a], 0);
    pe[a] = lid >= 0 ? po[lid] : 0.0;
  }
  UTIL_CHECK(fe_tri_p2_eval(xv, q, T));
  const double *n = T->geom.n; /* outward: face vertices in the fluid tet's outward order (dof.h) */
  for (int k = 0; k < T->npts; k++) {
    double un = 0, p = 0;
    for (int a = 0; a < 6; a++) un += T->phi2[k][a] * (ue[a][0] * n[0] + ue[a][1] * n[1] + ue[a][2] * n[2]);
    for (int a = 0; a < 3; a++) p += T->phi1[k][a] * pe[a];
    acc[0] += T->wda[k] * un, acc[1] += T->wda[k] * p, acc[2] += T->wda[k];
  }
  return UTIL_OK;
}

/* Local sums over this rank's faces: s[3g + 0..2] = int u.n, int p, area of group g. */
static int flux_local(const fsi_problem *P, const fsi_flux *fx, double *s) {
  fe_quad q;
  UTIL_CHECK(fe_quad_tri(4, &q));
  fe_tri_p2_table *T = util_calloc(1, sizeof *T);
  if (!T) return UTIL_ERROR(UTIL_ERR_MEMORY, "flux: no memory for a face table");
  int st = UTIL_OK;
  for (int f = 0; !st && f < P->dm.nface; f++) {
    int g = flux_group(fx, P->dm.face_tag[f]);
    if (g >= 0) st = flux_face(P, f, &q, T, &s[3 * g]);
  }
  free(T);
  return st;
}

int fsi_flux_compute(fsi_problem *P, la_vec X, fsi_flux *fx) {
  UTIL_CHECK(flux_import(P, X, FSI_U));
  UTIL_CHECK(flux_import(P, X, FSI_P));
  int n = fx->n > 0 ? fx->n : 1;
  double *s = util_calloc(3 * (size_t)n, sizeof *s);
  int st = s ? UTIL_OK : UTIL_ERROR(UTIL_ERR_MEMORY, "flux: no memory for %d sums", 3 * n);
  if (!st) st = flux_local(P, fx, s);
  st = util_agree(st);
  if (!st) st = util_allreduce_sum_double(s, 3 * fx->n);
  for (int g = 0; !st && g < fx->n; g++) {
    fx->Q[g] = s[3 * g], fx->area[g] = s[3 * g + 2];
    /* absolute: the pressure unknown is the gauge p - p_ref (docs/registry.md "Reference pressure") */
    fx->pmean[g] = (s[3 * g + 2] > 0 ? s[3 * g + 1] / s[3 * g + 2] : 0.0) + P->cfg.fluid.reference_pressure;
  }
  fx->dp = fx->inlet >= 0 && fx->outlet >= 0 ? fx->pmean[fx->inlet] - fx->pmean[fx->outlet] : 0.0;
  free(s);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int fsi_flux_ncols(const fsi_flux *fx) { return 2 * fx->n + (fx->inlet >= 0 && fx->outlet >= 0); }

int fsi_flux_header(const fsi_flux *fx, char *buf, size_t size) {
  size_t len = strlen(buf);
  for (int g = 0; g <= fx->n; g++) {
    int w = g < fx->n ? snprintf(buf + len, size - len, ",Q_%s,p_%s", fx->name[g], fx->name[g])
            : fsi_flux_ncols(fx) > 2 * fx->n ? snprintf(buf + len, size - len, ",dp")
                                             : 0;
    if (w < 0 || (size_t)w >= size - len)
      return UTIL_ERROR(UTIL_ERR_INPUT, "steps.csv header: %d fluid face groups do not fit in %zu characters", fx->n,
                        size);
    len += (size_t)w;
  }
  return UTIL_OK;
}

void fsi_flux_row(const fsi_flux *fx, double *vals) {
  for (int g = 0; g < fx->n; g++) vals[2 * g] = fx->Q[g], vals[2 * g + 1] = fx->pmean[g];
  if (fsi_flux_ncols(fx) > 2 * fx->n) vals[2 * fx->n] = fx->dp;
}
