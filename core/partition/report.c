/* partition report: per-part owned and halo DoFs of the FSI fields for a tet partition, without
 * per-part dof structures (report.h; docs/hpc.md). */
#include "partition/report.h"

#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "partition/partition.h"
#include "util/util.h"

static const char *const report_field_name[PARTITION_NFIELDS] = {"u", "p", "d_s", "lambda", "d_f"};
static const int report_field_ncomp[PARTITION_NFIELDS] = {3, 1, 3, 3, 3};

/* Tet-local P2 edges, the table of core/dof (dof.c dof_tet_edge) and core/fe (fe_tet_edge). */
static const int report_tet_edge[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};

/* Node property bits used while the fields are derived. */
enum { RP_FLUID = 1, RP_SOLID = 2, RP_GAMMA = 4, RP_END = 8 };

const char *partition_field_name(int f) { return f >= 0 && f < PARTITION_NFIELDS ? report_field_name[f] : "?"; }
int partition_field_ncomp(int f) { return f >= 0 && f < PARTITION_NFIELDS ? report_field_ncomp[f] : 0; }

/* key of the vertex pair {a, b} (vertex ids < 2^32), as core/dof orders edges */
static uint64_t rp_pair_key(int64_t a, int64_t b) {
  return a < b ? (uint64_t)a << 32 | (uint64_t)b : (uint64_t)b << 32 | (uint64_t)a;
}

/* The global P2 ids of every tet (10 per tet: vertices, then edge nodes nv + edge id with edges
 * numbered in increasing pair-key order) and the sorted unique edge keys. */
static int rp_number_edges(const mesh *m, int64_t **tet_p2_out, uint64_t **edge_key_out, int64_t *ne_out) {
  int64_t n = 6 * m->ntet, ne = 0;
  uint64_t *key = util_malloc((size_t)n + 1, sizeof *key);
  int64_t *slot = util_malloc((size_t)n + 1, sizeof *slot);
  int64_t *tet_p2 = util_malloc(10 * (size_t)m->ntet + 1, sizeof *tet_p2);
  uint64_t *edge_key = NULL;
  int st = key && slot && tet_p2 ? UTIL_OK : UTIL_ERR_MEMORY;
  for (int64_t t = 0; t < m->ntet && !st; t++) {
    const int64_t *v = m->tet + 4 * t;
    for (int i = 0; i < 4; i++) tet_p2[10 * t + i] = v[i];
    for (int k = 0; k < 6; k++) {
      key[6 * t + k] = rp_pair_key(v[report_tet_edge[k][0]], v[report_tet_edge[k][1]]);
      slot[6 * t + k] = 10 * t + 4 + k;
    }
  }
  if (!st) st = util_sort_kv_uint64(key, slot, (size_t)n);
  for (int64_t i = 0; i < n && !st; i++) ne += i == 0 || key[i] != key[i - 1];
  if (!st && !(edge_key = util_malloc((size_t)ne + 1, sizeof *edge_key))) st = UTIL_ERR_MEMORY;
  for (int64_t i = 0, id = -1; i < n && !st; i++) {
    if (i == 0 || key[i] != key[i - 1]) edge_key[++id] = key[i];
    tet_p2[slot[i]] = m->nv + id;
  }
  free(key), free(slot);
  if (st) {
    free(tet_p2), free(edge_key);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  *tet_p2_out = tet_p2, *edge_key_out = edge_key, *ne_out = ne;
  return UTIL_OK;
}

/* Edge id of the vertex pair {a, b} in the sorted key table, -1 if it is not a tet edge. */
static int64_t rp_edge_id(const uint64_t *edge_key, int64_t ne, int64_t a, int64_t b) {
  uint64_t k = rp_pair_key(a, b);
  int64_t lo = 0, hi = ne;
  while (lo < hi) {
    int64_t mid = lo + (hi - lo) / 2;
    if (edge_key[mid] < k) lo = mid + 1;
    else hi = mid;
  }
  return lo < ne && edge_key[lo] == k ? lo : -1;
}

/* Set bit on the 6 P2 nodes of the triangle v[0..2] (3 vertices, 3 edge midpoints). */
static int rp_mark_triangle(const partition_nodes *pn, const uint64_t *edge_key, const int64_t *v,
                            unsigned char *prop, unsigned char bit) {
  for (int i = 0; i < 3; i++) {
    int64_t e = rp_edge_id(edge_key, pn->ne, v[i], v[(i + 1) % 3]);
    if (v[i] < 0 || v[i] >= pn->nv || e < 0)
      return UTIL_ERROR(UTIL_ERR_MESH, "triangle (%lld %lld %lld) is not made of tet edges", (long long)v[0],
                        (long long)v[1], (long long)v[2]);
    prop[v[i]] |= bit;
    prop[pn->nv + e] |= bit;
  }
  return UTIL_OK;
}

/* Node properties: kinds of the tets containing each node, Gamma (the mesh's interface triangles) and
 * ends (tagged inlet, outlet and wall-end faces), as dof_mesh sets DOF_NODE_FLUID/SOLID/FACE. */
static int rp_node_props(const mesh *m, const partition_nodes *pn, const int64_t *tet_p2, const uint64_t *edge_key,
                         unsigned char *prop) {
  for (int64_t t = 0; t < pn->ntet; t++)
    for (int i = 0; i < 10; i++) prop[tet_p2[10 * t + i]] |= pn->tet_kind[t] == MESH_KIND_FLUID ? RP_FLUID : RP_SOLID;
  for (int64_t k = 0; k < m->niface; k++) UTIL_CHECK(rp_mark_triangle(pn, edge_key, m->iface + 3 * k, prop, RP_GAMMA));
  for (int64_t k = 0; k < m->nface; k++) {
    int tag = m->face_tag[k];
    int end = tag == MESH_FACE_INLET || tag == MESH_FACE_OUTLET || tag == MESH_FACE_WALL_INLET ||
              tag == MESH_FACE_WALL_OUTLET;
    if (end) UTIL_CHECK(rp_mark_triangle(pn, edge_key, m->face + 3 * k, prop, RP_END));
  }
  return UTIL_OK;
}

/* The fields of every node from its properties, and the global node and DoF counts per field. */
static void rp_node_fields(partition_nodes *pn, const unsigned char *prop) {
  memset(pn->field_nodes, 0, sizeof pn->field_nodes);
  for (int64_t n = 0; n < pn->nnode; n++) {
    unsigned char q = prop[n], f = 0;
    if (q & RP_FLUID) f |= 1 << PARTITION_FIELD_U | 1 << PARTITION_FIELD_DF;
    if ((q & RP_FLUID) && n < pn->nv) f |= 1 << PARTITION_FIELD_P;
    if (q & RP_SOLID) f |= 1 << PARTITION_FIELD_DS;
    if ((q & RP_GAMMA) && !(q & RP_END)) f |= 1 << PARTITION_FIELD_LAMBDA;
    pn->node_fields[n] = f;
    for (int k = 0; k < PARTITION_NFIELDS; k++) pn->field_nodes[k] += (f >> k) & 1;
  }
  pn->ndof = 0;
  for (int k = 0; k < PARTITION_NFIELDS; k++) {
    pn->field_dofs[k] = report_field_ncomp[k] * pn->field_nodes[k];
    pn->ndof += pn->field_dofs[k];
  }
}

/* CSR incidence node -> tets (counting sort of the 10 ntet (node, tet) pairs). */
static int rp_node_tets(partition_nodes *pn, const int64_t *tet_p2) {
  UTIL_CALLOC(pn->node_start, pn->nnode + 1);
  UTIL_ALLOC(pn->node_tet, 10 * pn->ntet + 1);
  int64_t *s = pn->node_start;
  for (int64_t i = 0; i < 10 * pn->ntet; i++) s[tet_p2[i] + 1]++;
  pn->max_node_tets = 0;
  for (int64_t n = 0; n < pn->nnode; n++) {
    if (s[n + 1] > pn->max_node_tets) pn->max_node_tets = (int)s[n + 1];
    s[n + 1] += s[n];
  }
  for (int64_t i = 0; i < 10 * pn->ntet; i++) pn->node_tet[s[tet_p2[i]]++] = (int)(i / 10);
  for (int64_t n = pn->nnode; n > 0; n--) s[n] = s[n - 1]; /* s[n] held the end of node n: shift back */
  s[0] = 0;
  return UTIL_OK;
}

void partition_nodes_free(partition_nodes *pn) {
  if (!pn) return;
  free(pn->tet_kind), free(pn->node_fields), free(pn->node_start), free(pn->node_tet);
  memset(pn, 0, sizeof *pn);
}

static int rp_check_mesh(const mesh *m) {
  if (!m) return UTIL_ERROR(UTIL_ERR_INPUT, "NULL mesh");
  if (m->ntet > INT_MAX / 10)
    return UTIL_ERROR(UTIL_ERR_INPUT, "mesh has %lld tets; the report indexes tets with int", (long long)m->ntet);
  if (m->nv >= ((int64_t)1 << 32))
    return UTIL_ERROR(UTIL_ERR_INPUT, "mesh has %lld vertices; edge keys need < 2^32", (long long)m->nv);
  for (int64_t i = 0; i < 4 * m->ntet; i++)
    if (m->tet[i] < 0 || m->tet[i] >= m->nv)
      return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld has vertex %lld outside [0, %lld)", (long long)(i / 4),
                        (long long)m->tet[i], (long long)m->nv);
  return UTIL_OK;
}

int partition_nodes_build(const mesh *m, partition_nodes *pn) {
  memset(pn, 0, sizeof *pn);
  UTIL_CHECK(rp_check_mesh(m));
  pn->nv = m->nv, pn->ntet = m->ntet;
  UTIL_ALLOC(pn->tet_kind, m->ntet + 1);
  int st = partition_tet_kinds(m, pn->tet_kind);
  for (int64_t t = 0; t < m->ntet && !st; t++) pn->ntet_kind[pn->tet_kind[t]]++;
  int64_t *tet_p2 = NULL;
  uint64_t *edge_key = NULL;
  unsigned char *prop = NULL;
  if (!st) st = rp_number_edges(m, &tet_p2, &edge_key, &pn->ne);
  pn->nnode = pn->nv + pn->ne;
  if (!st) {
    prop = util_calloc((size_t)pn->nnode + 1, 1);
    pn->node_fields = util_malloc((size_t)pn->nnode + 1, 1);
    if (!prop || !pn->node_fields) st = UTIL_ERR_MEMORY;
  }
  if (!st) st = rp_node_props(m, pn, tet_p2, edge_key, prop);
  if (!st) rp_node_fields(pn, prop);
  free(edge_key), free(prop);
  if (!st) st = rp_node_tets(pn, tet_p2);
  free(tet_p2);
  if (st) {
    partition_nodes_free(pn);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}

/* ============================== one partition ============================== */

/* Growable list of (owner, halo part) pairs, packed as owner << 32 | part with owner < part swapped
 * in so that a pair and its mirror share one key. */
typedef struct {
  uint64_t *key;
  size_t n, cap;
} rp_pairs;

static int rp_pairs_add(rp_pairs *l, int a, int b) {
  if (l->n == l->cap) {
    size_t cap = l->cap ? 2 * l->cap : 4096;
    uint64_t *k = util_realloc(l->key, cap, sizeof *k);
    if (!k) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    l->key = k, l->cap = cap;
  }
  l->key[l->n++] = a < b ? (uint64_t)a << 32 | (uint64_t)b : (uint64_t)b << 32 | (uint64_t)a;
  return UTIL_OK;
}

static int rp_cmp_u64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

/* Add node n's DoFs of every field it carries to part q's owned (halo = 0) or halo (halo = 1) counts. */
static void rp_count_node(partition_part *q, unsigned char fields, int halo) {
  for (int f = 0; f < PARTITION_NFIELDS; f++)
    if ((fields >> f) & 1) {
      if (halo) q->halo[f] += report_field_ncomp[f];
      else q->owned[f] += report_field_ncomp[f];
    }
  if (halo) q->halo_nodes++;
  else q->owned_nodes++;
}

/* The pass over the nodes: the distinct parts touching each node (stamp[p] = last node that saw p),
 * the owner (partition_node_owner of the smallest and largest), owned and halo counts, and the owner-halo pairs. */
static int rp_count_nodes(const partition_nodes *pn, const int *tet_part, int nparts, partition_part *part,
                          rp_pairs *pairs) {
  int64_t *stamp = util_malloc((size_t)nparts, sizeof *stamp);
  int *buf = util_malloc((size_t)pn->max_node_tets + 1, sizeof *buf);
  int st = stamp && buf ? UTIL_OK : util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int p = 0; p < nparts && !st; p++) stamp[p] = -1;
  for (int64_t n = 0; n < pn->nnode && !st; n++) {
    int np = 0, owner = INT_MAX, pmax = -1;
    for (int64_t k = pn->node_start[n]; k < pn->node_start[n + 1]; k++) {
      int p = tet_part[pn->node_tet[k]];
      if (stamp[p] == n) continue;
      stamp[p] = n, buf[np++] = p;
      if (p < owner) owner = p;
      if (p > pmax) pmax = p;
    }
    if (np == 0) continue; /* a vertex in no tet is in no field (dof: never local) */
    owner = partition_node_owner(n, owner, pmax);
    rp_count_node(&part[owner], pn->node_fields[n], 0);
    for (int i = 0; i < np && !st; i++)
      if (buf[i] != owner) {
        rp_count_node(&part[buf[i]], pn->node_fields[n], 1);
        st = rp_pairs_add(pairs, owner, buf[i]);
      }
  }
  free(stamp), free(buf);
  return st;
}

/* Neighbour counts from the owner-halo pairs (sorted, each distinct pair counted once per end). */
static void rp_neighbours(rp_pairs *pairs, partition_part *part) {
  if (pairs->n > 1) qsort(pairs->key, pairs->n, sizeof *pairs->key, rp_cmp_u64);
  for (size_t i = 0; i < pairs->n; i++) {
    if (i > 0 && pairs->key[i] == pairs->key[i - 1]) continue;
    part[pairs->key[i] >> 32].nneighbours++;
    part[pairs->key[i] & 0xffffffffu].nneighbours++;
  }
}

/* max / mean of v[0 .. nparts-1] (1 when they sum to zero). */
static double rp_imbalance(const int64_t *v, int nparts) {
  int64_t tot = 0, mx = 0;
  for (int p = 0; p < nparts; p++) tot += v[p], mx = v[p] > mx ? v[p] : mx;
  return tot > 0 ? (double)mx * nparts / (double)tot : 1.0;
}

/* Imbalance of one per-part quantity: metric 0/1 = fluid/solid tets, 2 + f = owned DoFs of field f,
 * 2 + PARTITION_NFIELDS = owned DoFs of all fields. scratch has nparts entries. */
static double rp_metric_imbalance(const partition_report *r, int metric, int64_t *scratch) {
  for (int p = 0; p < r->nparts; p++) {
    const partition_part *q = &r->part[p];
    scratch[p] = metric < 2 ? q->ntet[metric] : metric < 2 + PARTITION_NFIELDS ? q->owned[metric - 2] : q->owned_total;
  }
  return rp_imbalance(scratch, r->nparts);
}

/* Per-part sums and the totals: imbalances, halo volume and fraction, largest/smallest, neighbours. */
static int rp_totals(const partition_nodes *pn, partition_report *r) {
  int64_t *scratch;
  UTIL_ALLOC(scratch, r->nparts);
  memset(r->halo, 0, sizeof r->halo);
  r->halo_total = 0, r->largest = r->smallest = 0, r->max_neighbours = 0;
  int64_t nb = 0;
  for (int p = 0; p < r->nparts; p++) {
    partition_part *q = &r->part[p];
    q->owned_total = q->halo_total = 0;
    for (int f = 0; f < PARTITION_NFIELDS; f++) {
      q->owned_total += q->owned[f], q->halo_total += q->halo[f];
      r->halo[f] += q->halo[f];
    }
    r->halo_total += q->halo_total;
    if (q->owned_total > r->part[r->largest].owned_total) r->largest = p;
    if (q->owned_total < r->part[r->smallest].owned_total) r->smallest = p;
    if (q->nneighbours > r->max_neighbours) r->max_neighbours = q->nneighbours;
    nb += q->nneighbours;
  }
  for (int k = 0; k < 2; k++) r->imb_tets[k] = rp_metric_imbalance(r, k, scratch);
  for (int f = 0; f < PARTITION_NFIELDS; f++) r->imb_field[f] = rp_metric_imbalance(r, 2 + f, scratch);
  r->imb_total = rp_metric_imbalance(r, 2 + PARTITION_NFIELDS, scratch);
  r->halo_fraction = pn->ndof > 0 ? (double)r->halo_total / (double)pn->ndof : 0.0;
  r->mean_neighbours = (double)nb / r->nparts;
  free(scratch);
  return UTIL_OK;
}

void partition_report_free(partition_report *r) {
  if (!r) return;
  free(r->part);
  memset(r, 0, sizeof *r);
}

static int rp_check_partition(const mesh *m, const partition_nodes *pn, const int *tet_part, int nparts) {
  if (!m || !pn || !tet_part) return UTIL_ERROR(UTIL_ERR_INPUT, "NULL mesh, node data or partition");
  if (pn->ntet != m->ntet || pn->nv != m->nv)
    return UTIL_ERROR(UTIL_ERR_INPUT, "node data of a mesh with %lld tets used for a mesh with %lld tets",
                      (long long)pn->ntet, (long long)m->ntet);
  if (nparts < 1) return UTIL_ERROR(UTIL_ERR_INPUT, "nparts = %d, must be >= 1", nparts);
  for (int64_t t = 0; t < m->ntet; t++)
    if (tet_part[t] < 0 || tet_part[t] >= nparts)
      return UTIL_ERROR(UTIL_ERR_INPUT, "tet %lld has part %d, outside [0, %d)", (long long)t, tet_part[t], nparts);
  return UTIL_OK;
}

int partition_report_compute(const mesh *m, const partition_nodes *pn, const int *tet_part, int nparts,
                             partition_report *r) {
  memset(r, 0, sizeof *r);
  UTIL_CHECK(rp_check_partition(m, pn, tet_part, nparts));
  UTIL_CALLOC(r->part, nparts);
  r->nparts = nparts;
  for (int64_t t = 0; t < m->ntet; t++) r->part[tet_part[t]].ntet[pn->tet_kind[t]]++;
  rp_pairs pairs = {NULL, 0, 0};
  int st = rp_count_nodes(pn, tet_part, nparts, r->part, &pairs);
  if (!st) rp_neighbours(&pairs, r->part);
  free(pairs.key);
  if (!st) st = partition_edge_cut(m, tet_part, nparts, &r->edge_cut);
  if (!st) st = rp_totals(pn, r);
  if (st) {
    partition_report_free(r);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}
