/* partition: METIS k-way on the tet dual graph with two balance constraints, a contiguous per-kind
 * split, and the balance measure (docs/parallel.md "Partitioning"). */
#include "partition/partition.h"

#include <limits.h>
#include <metis.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

int partition_tet_kinds(const mesh *m, int *kind) {
  for (int64_t t = 0; t < m->ntet; t++) {
    int k = -1;
    for (int r = 0; r < m->nregion; r++)
      if (m->region[r].tag == m->tet_region[t]) k = m->region[r].kind;
    if (k != MESH_KIND_FLUID && k != MESH_KIND_SOLID)
      return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld has region tag %d, which is not in the region table",
                        (long long)t, m->tet_region[t]);
    kind[t] = k;
  }
  return 0;
}

static int check_args(const mesh *m, int nparts, const int *tet_part) {
  if (!m || !tet_part) return UTIL_ERROR(UTIL_ERR_INPUT, "NULL mesh or part array");
  if (nparts < 1) return UTIL_ERROR(UTIL_ERR_INPUT, "nparts = %d, must be >= 1", nparts);
  if (m->ntet > INT_MAX / 4)
    return UTIL_ERROR(UTIL_ERR_INPUT, "mesh has %lld tets, more than METIS 32-bit indices allow",
                      (long long)m->ntet);
  return 0;
}

/* One tet face: sorted vertex triple and the tet it belongs to. */
typedef struct {
  int64_t v[3];
  int64_t tet;
} part_face;

static int part_face_cmp(const void *pa, const void *pb) {
  const part_face *a = pa, *b = pb;
  for (int i = 0; i < 3; i++)
    if (a->v[i] != b->v[i]) return a->v[i] < b->v[i] ? -1 : 1;
  return (a->tet > b->tet) - (a->tet < b->tet);
}

/* Sort the 4 ntet tet faces; on return key[i] identifies a face (equal keys = same face) and tet[i]
 * its tet. Meshes with < 2^21 vertices pack the sorted triple in one 63-bit key and radix sort;
 * larger ones sort (triple, tet) records with qsort and number the distinct triples. O(n log n). */
static int sorted_faces(const mesh *m, uint64_t **key_out, int64_t **tet_out) {
  int64_t nf = 4 * m->ntet;
  uint64_t *key;
  int64_t *tet;
  UTIL_ALLOC(key, nf + 1);
  tet = util_malloc((size_t)nf + 1, sizeof *tet);
  if (!tet) { free(key); return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__); }
  int st = 0;
  if (m->nv < ((int64_t)1 << 21)) {
    for (int64_t t = 0; t < m->ntet; t++)
      for (int i = 0; i < 4; i++) { /* face i opposite vertex i */
        int64_t v[3];
        for (int j = 0, k = 0; j < 4; j++)
          if (j != i) v[k++] = m->tet[4 * t + j];
        util_sort3_int64(v);
        key[4 * t + i] = (uint64_t)v[0] << 42 | (uint64_t)v[1] << 21 | (uint64_t)v[2];
        tet[4 * t + i] = t;
      }
    st = util_sort_kv_uint64(key, tet, (size_t)nf);
  } else {
    part_face *f = util_malloc((size_t)nf + 1, sizeof *f);
    if (!f) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    for (int64_t t = 0; t < m->ntet && !st; t++)
      for (int i = 0; i < 4; i++) {
        part_face *x = &f[4 * t + i];
        for (int j = 0, k = 0; j < 4; j++)
          if (j != i) x->v[k++] = m->tet[4 * t + j];
        util_sort3_int64(x->v);
        x->tet = t;
      }
    if (!st) qsort(f, (size_t)nf, sizeof *f, part_face_cmp);
    for (int64_t i = 0, id = 0; i < nf && !st; i++) {
      if (i > 0 && memcmp(f[i].v, f[i - 1].v, sizeof f[i].v)) id++;
      key[i] = (uint64_t)id, tet[i] = f[i].tet;
    }
    free(f);
  }
  if (st) { free(key), free(tet); return st; }
  *key_out = key, *tet_out = tet;
  return 0;
}

/* Dual graph in CSR (METIS idx_t): tets t, s adjacent iff they share a face (3 vertices). */
static int dual_graph(const mesh *m, idx_t **xadj_out, idx_t **adj_out) {
  int64_t nf = 4 * m->ntet;
  uint64_t *key = NULL;
  int64_t *tet = NULL;
  UTIL_CHECK(sorted_faces(m, &key, &tet));
  idx_t *xadj = util_calloc((size_t)m->ntet + 1, sizeof *xadj);
  if (!xadj) { free(key), free(tet); return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__); }
  for (int64_t i = 0; i + 1 < nf; i++)
    if (key[i] == key[i + 1]) {
      if (i + 2 < nf && key[i] == key[i + 2]) {
        int64_t t = tet[i];
        free(key), free(tet), free(xadj);
        return UTIL_ERROR(UTIL_ERR_MESH, "a face of tet %lld is shared by more than two tets", (long long)t);
      }
      xadj[tet[i] + 1]++, xadj[tet[i + 1] + 1]++;
    }
  for (int64_t t = 0; t < m->ntet; t++) xadj[t + 1] += xadj[t];
  idx_t *adj = util_malloc((size_t)xadj[m->ntet] + 1, sizeof *adj);
  idx_t *fill = util_malloc((size_t)m->ntet + 1, sizeof *fill);
  if (!adj || !fill) {
    free(key), free(tet), free(xadj), free(adj), free(fill);
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  memcpy(fill, xadj, ((size_t)m->ntet + 1) * sizeof *fill);
  for (int64_t i = 0; i + 1 < nf; i++)
    if (key[i] == key[i + 1]) {
      adj[fill[tet[i]]++] = (idx_t)tet[i + 1];
      adj[fill[tet[i + 1]]++] = (idx_t)tet[i];
    }
  free(key), free(tet), free(fill);
  *xadj_out = xadj, *adj_out = adj;
  return 0;
}

static const char *metis_status_name(int s) {
  switch (s) {
    case METIS_ERROR_INPUT: return "METIS_ERROR_INPUT";
    case METIS_ERROR_MEMORY: return "METIS_ERROR_MEMORY";
    default: return "METIS_ERROR";
  }
}

int partition_metis(const mesh *m, int nparts, double imbalance, int *tet_part) {
  UTIL_CHECK(check_args(m, nparts, tet_part));
  if (imbalance < 1.0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "imbalance = %g, must be >= 1 (max part weight / average)", imbalance);
  if (nparts == 1 || m->ntet == 0) {
    for (int64_t t = 0; t < m->ntet; t++) tet_part[t] = 0;
    return 0;
  }
  if (nparts > m->ntet)
    return UTIL_ERROR(UTIL_ERR_INPUT, "nparts = %d exceeds the number of tets %lld", nparts, (long long)m->ntet);
  int *kind;
  UTIL_ALLOC(kind, m->ntet);
  int st = partition_tet_kinds(m, kind);
  if (st) { free(kind); return util_error_trace(st, __func__, __FILE__, __LINE__); }
  int64_t nk[2] = {0, 0};
  for (int64_t t = 0; t < m->ntet; t++) nk[kind[t]]++;
  /* two constraints (fluid work, solid work); drop a constraint with zero total weight */
  idx_t ncon = (nk[0] > 0 && nk[1] > 0) ? 2 : 1;
  idx_t nvtxs = (idx_t)m->ntet, np = nparts, objval = 0;
  idx_t *xadj = NULL, *adj = NULL, *vwgt = NULL, *part = NULL;
  UTIL_CHECK_GOTO(st, dual_graph(m, &xadj, &adj), done);
  vwgt = util_malloc((size_t)m->ntet * (size_t)ncon, sizeof *vwgt);
  part = util_malloc((size_t)m->ntet, sizeof *part);
  if (!vwgt || !part) { st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__); goto done; }
  for (int64_t t = 0; t < m->ntet; t++) {
    if (ncon == 2) vwgt[2 * t] = kind[t] == MESH_KIND_FLUID, vwgt[2 * t + 1] = kind[t] == MESH_KIND_SOLID;
    else vwgt[t] = 1;
  }
  real_t ubvec[2] = {(real_t)imbalance, (real_t)imbalance};
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_NUMBERING] = 0;
  options[METIS_OPTION_SEED] = 1; /* deterministic */
  int ms = METIS_PartGraphKway(&nvtxs, &ncon, xadj, adj, vwgt, NULL, NULL, &np, NULL, ubvec, options,
                               &objval, part);
  if (ms != METIS_OK) {
    st = UTIL_ERROR(UTIL_ERR_LIBRARY, "METIS_PartGraphKway(%lld tets, %d parts, %d constraints) returned %d (%s)",
                    (long long)m->ntet, nparts, (int)ncon, ms, metis_status_name(ms));
    goto done;
  }
  for (int64_t t = 0; t < m->ntet; t++) tet_part[t] = (int)part[t];
  util_log(UTIL_LOG_DEBUG, "partition_metis: %d parts, %d constraints, edge cut %lld\n", nparts, (int)ncon,
           (long long)objval);
done:
  free(kind), free(xadj), free(adj), free(vwgt), free(part);
  return st;
}

int partition_block(const mesh *m, int nparts, int *tet_part) {
  UTIL_CHECK(check_args(m, nparts, tet_part));
  int *kind;
  UTIL_ALLOC(kind, m->ntet);
  int st = partition_tet_kinds(m, kind);
  if (st) { free(kind); return util_error_trace(st, __func__, __FILE__, __LINE__); }
  int64_t nk[2] = {0, 0}, seen[2] = {0, 0};
  for (int64_t t = 0; t < m->ntet; t++) nk[kind[t]]++;
  /* the i-th tet of kind k (0-based) goes to part floor(i * nparts / n_k): chunk sizes differ by <= 1 */
  for (int64_t t = 0; t < m->ntet; t++) {
    int k = kind[t];
    tet_part[t] = (int)((seen[k]++ * (int64_t)nparts) / nk[k]);
  }
  free(kind);
  return 0;
}

int partition_balance(const mesh *m, const int *tet_part, int nparts, double imb[2]) {
  UTIL_CHECK(check_args(m, nparts, tet_part));
  int64_t *w;
  UTIL_CALLOC(w, 2 * (size_t)nparts);
  int *kind;
  kind = util_malloc((size_t)m->ntet, sizeof *kind);
  if (!kind && m->ntet) { free(w); return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__); }
  int st = partition_tet_kinds(m, kind);
  for (int64_t t = 0; t < m->ntet && !st; t++) {
    if (tet_part[t] < 0 || tet_part[t] >= nparts)
      st = UTIL_ERROR(UTIL_ERR_INPUT, "tet %lld has part %d, outside [0, %d)", (long long)t, tet_part[t], nparts);
    else
      w[2 * tet_part[t] + kind[t]]++;
  }
  for (int k = 0; k < 2 && !st; k++) {
    int64_t tot = 0, mx = 0;
    for (int p = 0; p < nparts; p++) tot += w[2 * p + k], mx = w[2 * p + k] > mx ? w[2 * p + k] : mx;
    imb[k] = tot > 0 ? (double)mx * nparts / (double)tot : 1.0;
  }
  free(w), free(kind);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  return 0;
}

int partition_edge_cut(const mesh *m, const int *tet_part, int nparts, int64_t *cut) {
  UTIL_CHECK(check_args(m, nparts, tet_part));
  if (!cut) return UTIL_ERROR(UTIL_ERR_INPUT, "NULL edge-cut output");
  *cut = 0;
  for (int64_t t = 0; t < m->ntet; t++)
    if (tet_part[t] < 0 || tet_part[t] >= nparts)
      return UTIL_ERROR(UTIL_ERR_INPUT, "tet %lld has part %d, outside [0, %d)", (long long)t, tet_part[t], nparts);
  if (m->ntet < 2) return 0;
  idx_t *xadj = NULL, *adj = NULL;
  UTIL_CHECK(dual_graph(m, &xadj, &adj));
  int64_t n = 0;
  for (int64_t t = 0; t < m->ntet; t++)
    for (idx_t k = xadj[t]; k < xadj[t + 1]; k++)
      n += adj[k] > t && tet_part[adj[k]] != tet_part[t]; /* each edge once, from its smaller tet */
  free(xadj), free(adj);
  *cut = n;
  return 0;
}

int partition_node_owner(int64_t node, int pmin, int pmax) {
  if (pmin >= pmax) return pmin;
  uint64_t h = (uint64_t)node * UINT64_C(0x9E3779B97F4A7C15); /* Fibonacci hashing */
  return (h >> 63) ? pmax : pmin;
}
