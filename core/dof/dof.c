/* dof: distributed mesh, P2 numbering, ownership, field and monolithic maps (docs/parallel.md).
 *
 * Rank 0 preprocessing is O(n log n): edges and faces are found by sorting vertex tuples, tets,
 * faces and interface triangles are grouped by part with counting sorts. Every other rank receives
 * its part with point-to-point messages (header, ack, arrays), so a failure on either side is
 * announced before any large message is posted and no rank is left waiting. */
#include "dof/dof.h"

#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "partition/partition.h"
#include "util/util.h"

/* Tet-local P2 edges: node 4+e is the midpoint of (dof_tet_edge[e][0], dof_tet_edge[e][1]).
 * Replicates fe_tet_edge of core/fe (fe.h); the two tables must stay identical. */
static const int dof_tet_edge[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
/* Face f is opposite vertex f, vertices in the outward right-hand order of a positively oriented
 * tet. Replicates fe_tet_face of core/fe. */
static const int dof_tet_face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

/* node_flags keeps face-tag bits below bit 8 (DOF_NODE_FLUID) */
_Static_assert(MESH_FACE_NTAGS <= 8, "face tag bits overlap the DOF_NODE_* kind bits");

static MPI_Comm dof_comm(void) { return *(MPI_Comm *)util_comm(); }

/* Tet-local P2 node of the edge (a, b) of a tet (either orientation). */
static int tet_edge_node(int a, int b) {
  for (int e = 0; e < 6; e++)
    if ((dof_tet_edge[e][0] == a && dof_tet_edge[e][1] == b) || (dof_tet_edge[e][0] == b && dof_tet_edge[e][1] == a))
      return 4 + e;
  return -1;
}

/* The 6 tet-local P2 nodes of local face f in triangle P2 order: vertices t0 t1 t2 (dof_tet_face[f]),
 * then the midpoints of (t0,t1), (t1,t2), (t0,t2). */
static void face_local_nodes(int f, int out[6]) {
  const int *t = dof_tet_face[f];
  out[0] = t[0], out[1] = t[1], out[2] = t[2];
  out[3] = tet_edge_node(t[0], t[1]), out[4] = tet_edge_node(t[1], t[2]), out[5] = tet_edge_node(t[0], t[2]);
}

static void face_p2(const int64_t *tet_p2, int f, int64_t out[6]) {
  int ln[6];
  face_local_nodes(f, ln);
  for (int i = 0; i < 6; i++) out[i] = tet_p2[ln[i]];
}

/* ============================== rank-0 global preprocessing ============================== */

/* key of the vertex pair a < b (vertex ids < 2^31) */
static uint64_t pair_key(int64_t a, int64_t b) {
  return a < b ? (uint64_t)a << 32 | (uint64_t)b : (uint64_t)b << 32 | (uint64_t)a;
}

typedef struct {
  int64_t nv, ne, ntet;
  int nparts;
  const int *part;
  int *kind;                /* ntet */
  int64_t *tet_p2;          /* 10*ntet global P2 ids */
  int64_t *edge_v;          /* 2*ne */
  uint64_t *edge_key;       /* ne sorted pair keys (edge id = position) */
  int *owner, *flags;       /* nv+ne */
  int *stamp;               /* nv+ne scratch: last part that collected the node */
  int64_t nface;            /* accepted tagged faces */
  int64_t *face_src, *face_tet;
  int *face_lf, *face_tag;
  int64_t niface;
  int64_t *if_ftet, *if_stet;
  int *if_flf, *if_slf;
  int64_t nk[2];
  int64_t *nft_start;       /* nv+ne+1: sorted distinct face tags of node n in nft_tag[nft_start[n] ..) */
  int *nft_tag;
  /* grouping by part (counting sort; increasing index inside a part) */
  int64_t *tet_by_part, *tet_start, *face_by_part, *face_start, *if_by_part, *if_start;
} dof_glob;

static void glob_free(dof_glob *g) {
  free(g->kind), free(g->tet_p2), free(g->edge_v), free(g->edge_key), free(g->owner), free(g->flags), free(g->stamp);
  free(g->face_src), free(g->face_tet), free(g->face_lf), free(g->face_tag);
  free(g->if_ftet), free(g->if_stet), free(g->if_flf), free(g->if_slf);
  free(g->tet_by_part), free(g->tet_start), free(g->face_by_part), free(g->face_start);
  free(g->if_by_part), free(g->if_start);
  free(g->nft_start), free(g->nft_tag);
  memset(g, 0, sizeof *g);
}

/* Number the edges (sorted unique vertex pairs) and fill tet_p2. */
static int glob_edges(const mesh *m, dof_glob *g) {
  int64_t n = 6 * m->ntet;
  uint64_t *key;
  int64_t *slot;
  UTIL_ALLOC(key, n + 1);
  UTIL_ALLOC(slot, n + 1);
  UTIL_ALLOC(g->tet_p2, 10 * m->ntet + 1);
  for (int64_t t = 0; t < m->ntet; t++) {
    const int64_t *v = m->tet + 4 * t;
    for (int i = 0; i < 4; i++) g->tet_p2[10 * t + i] = v[i];
    for (int k = 0; k < 6; k++)
      key[6 * t + k] = pair_key(v[dof_tet_edge[k][0]], v[dof_tet_edge[k][1]]), slot[6 * t + k] = 10 * t + 4 + k;
  }
  int st = util_sort_kv_uint64(key, slot, (size_t)n);
  int64_t ne = 0;
  for (int64_t i = 0; i < n && !st; i++) ne += (i == 0 || key[i] != key[i - 1]);
  g->ne = ne;
  if (!st && (!(g->edge_v = util_malloc((size_t)ne * 2 + 1, sizeof *g->edge_v)) ||
              !(g->edge_key = util_malloc((size_t)ne + 1, sizeof *g->edge_key))))
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int64_t i = 0, id = -1; i < n && !st; i++) {
    if (i == 0 || key[i] != key[i - 1]) {
      id++;
      g->edge_key[id] = key[i];
      g->edge_v[2 * id] = (int64_t)(key[i] >> 32), g->edge_v[2 * id + 1] = (int64_t)(key[i] & 0xffffffffu);
    }
    g->tet_p2[slot[i]] = g->nv + id;
  }
  free(key), free(slot);
  return st;
}

/* Edge id of the vertex pair (a, b), -1 if it is not an edge of any tet. */
static int64_t glob_edge_id(const dof_glob *g, int64_t a, int64_t b) {
  uint64_t k = pair_key(a, b);
  int64_t lo = 0, hi = g->ne;
  while (lo < hi) {
    int64_t mid = lo + (hi - lo) / 2;
    if (g->edge_key[mid] < k) lo = mid + 1;
    else hi = mid;
  }
  return lo < g->ne && g->edge_key[lo] == k ? lo : -1;
}

/* Key of a triangle: (smallest vertex) << 32 | edge id of the other two (unique per triangle since
 * the edge determines the two vertices); -1 if that pair is not an edge. */
static int64_t glob_face_key(const dof_glob *g, const int64_t *v3) {
  int64_t v[3] = {v3[0], v3[1], v3[2]};
  util_sort3_int64(v);
  int64_t e = glob_edge_id(g, v[1], v[2]);
  return e < 0 ? -1 : (int64_t)((uint64_t)v[0] << 32 | (uint64_t)e);
}

/* Owner = partition_node_owner of the smallest and largest part among the tets containing the node
 * (stamp holds the largest meanwhile); kind flags from all tets. */
static int glob_owner_kind(dof_glob *g) {
  int64_t nn = g->nv + g->ne;
  UTIL_ALLOC(g->owner, nn);
  UTIL_ALLOC(g->stamp, nn);
  UTIL_CALLOC(g->flags, nn);
  for (int64_t i = 0; i < nn; i++) g->owner[i] = INT_MAX, g->stamp[i] = -1;
  for (int64_t i = 0; i < g->nv; i++) g->flags[i] |= DOF_NODE_VERTEX;
  for (int64_t t = 0; t < g->ntet; t++)
    for (int i = 0; i < 10; i++) {
      int64_t n = g->tet_p2[10 * t + i];
      if (g->part[t] < g->owner[n]) g->owner[n] = g->part[t];
      if (g->part[t] > g->stamp[n]) g->stamp[n] = g->part[t];
      g->flags[n] |= g->kind[t] == MESH_KIND_FLUID ? DOF_NODE_FLUID : DOF_NODE_SOLID;
    }
  for (int64_t i = 0; i < nn; i++) {
    if (g->owner[i] == INT_MAX) g->owner[i] = 0; /* isolated vertex: in no tet, never local anywhere */
    else g->owner[i] = partition_node_owner(i, g->owner[i], (int)g->stamp[i]);
    g->stamp[i] = -1;
  }
  return 0;
}

static void mark_face(dof_glob *g, int64_t tet, int lf, int bit) {
  int64_t nodes[6];
  face_p2(g->tet_p2 + 10 * tet, lf, nodes);
  for (int i = 0; i < 6; i++) g->flags[nodes[i]] |= bit;
}

/* Sorted table of all tet faces (radix sort of face keys); derive Gamma (faces shared by a fluid and
 * a solid tet) and match the tagged boundary faces of the mesh to their tet and local face. */
static int glob_faces(const mesh *m, dof_glob *g) {
  int64_t n = 4 * m->ntet, nf = m->nface;
  uint64_t *key;
  int64_t *tf; /* 4*tet + local face */
  UTIL_ALLOC(key, n + 1);
  UTIL_ALLOC(tf, n + 1);
  for (int64_t t = 0; t < m->ntet; t++)
    for (int i = 0; i < 4; i++) {
      int64_t v[3];
      for (int j = 0; j < 3; j++) v[j] = m->tet[4 * t + dof_tet_face[i][j]];
      key[4 * t + i] = (uint64_t)glob_face_key(g, v), tf[4 * t + i] = 4 * t + i;
    }
  int st = util_sort_kv_uint64(key, tf, (size_t)n);
  int64_t ni = 0;
  for (int64_t i = 0; i + 1 < n && !st; i++)
    ni += key[i] == key[i + 1] && g->kind[tf[i] / 4] != g->kind[tf[i + 1] / 4];
  if (!st) {
    g->if_ftet = util_malloc((size_t)ni + 1, sizeof(int64_t));
    g->if_stet = util_malloc((size_t)ni + 1, sizeof(int64_t));
    g->if_flf = util_malloc((size_t)ni + 1, sizeof(int));
    g->if_slf = util_malloc((size_t)ni + 1, sizeof(int));
    g->face_src = util_malloc((size_t)nf + 1, sizeof(int64_t));
    g->face_tet = util_malloc((size_t)nf + 1, sizeof(int64_t));
    g->face_lf = util_malloc((size_t)nf + 1, sizeof(int));
    g->face_tag = util_malloc((size_t)nf + 1, sizeof(int));
    if (!g->if_ftet || !g->if_stet || !g->if_flf || !g->if_slf || !g->face_src || !g->face_tet || !g->face_lf ||
        !g->face_tag)
      st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  if (st) goto done;
  /* interface: consecutive equal keys with different kinds (interface order = key order) */
  g->niface = 0;
  for (int64_t i = 0; i + 1 < n; i++) {
    if (key[i] != key[i + 1]) continue;
    if (i + 2 < n && key[i] == key[i + 2]) {
      int64_t t = tf[i] / 4;
      st = UTIL_ERROR(UTIL_ERR_MESH, "face %d of tet %lld is shared by more than two tets", (int)(tf[i] % 4),
                      (long long)t);
      goto done;
    }
    int64_t a = tf[i], b = tf[i + 1];
    if (g->kind[a / 4] == g->kind[b / 4]) continue;
    int64_t fl = g->kind[a / 4] == MESH_KIND_FLUID ? a : b, so = fl == a ? b : a;
    int64_t k = g->niface++;
    g->if_ftet[k] = fl / 4, g->if_flf[k] = (int)(fl % 4), g->if_stet[k] = so / 4, g->if_slf[k] = (int)(so % 4);
    mark_face(g, fl / 4, (int)(fl % 4), DOF_NODE_FACE(MESH_FACE_INTERFACE));
  }
  /* tagged faces: binary search of the face key */
  g->nface = 0;
  for (int64_t k = 0; k < nf; k++) {
    int tag = m->face_tag[k];
    if (tag == MESH_FACE_NONE || tag == MESH_FACE_INTERFACE) continue; /* Gamma is derived above */
    const int64_t *v = m->face + 3 * k;
    if (tag < 0 || (tag >= MESH_FACE_NTAGS && mesh_boundary_index(m->boundary, m->nboundary, tag) < 0)) {
      st = UTIL_ERROR(UTIL_ERR_MESH, "boundary face %lld has tag %d, neither a legacy tag in [0, %d) nor in the "
                      "boundary table (%d groups)", (long long)k, tag, MESH_FACE_NTAGS, m->nboundary);
      goto done;
    }
    int ok = 1;
    for (int i = 0; i < 3; i++) ok &= v[i] >= 0 && v[i] < g->nv;
    int64_t fk = ok ? glob_face_key(g, v) : -1;
    int64_t lo = 0, hi = n;
    while (fk >= 0 && lo < hi) {
      int64_t mid = lo + (hi - lo) / 2;
      if (key[mid] < (uint64_t)fk) lo = mid + 1;
      else hi = mid;
    }
    int cnt = 0;
    while (fk >= 0 && lo + cnt < n && key[lo + cnt] == (uint64_t)fk) cnt++;
    if (cnt != 1) {
      st = UTIL_ERROR(UTIL_ERR_MESH, "boundary face %lld (vertices %lld %lld %lld, tag %d) belongs to %d tets, expected 1",
                      (long long)k, (long long)v[0], (long long)v[1], (long long)v[2], tag, cnt);
      goto done;
    }
    int64_t j = g->nface++;
    g->face_src[j] = k, g->face_tet[j] = tf[lo] / 4, g->face_lf[j] = (int)(tf[lo] % 4), g->face_tag[j] = tag;
    if (tag < MESH_FACE_NTAGS) mark_face(g, tf[lo] / 4, (int)(tf[lo] % 4), DOF_NODE_FACE(tag));
  }
done:
  free(key), free(tf);
  return st;
}

/* Insertion sort of a short int list, then drop duplicates; returns the new length. */
static int64_t sort_unique_int(int *a, int64_t n) {
  for (int64_t i = 1; i < n; i++) {
    int x = a[i];
    int64_t j = i - 1;
    while (j >= 0 && a[j] > x) a[j + 1] = a[j], j--;
    a[j + 1] = x;
  }
  int64_t k = 0;
  for (int64_t i = 0; i < n; i++)
    if (k == 0 || a[i] != a[k - 1]) a[k++] = a[i];
  return k;
}

/* Per node: the sorted distinct tags of the accepted tagged faces containing it (CSR nft_*). */
static int glob_node_faces(dof_glob *g) {
  int64_t nn = g->nv + g->ne;
  UTIL_CALLOC(g->nft_start, nn + 1);
  int64_t *fill, nodes[6];
  for (int64_t j = 0; j < g->nface; j++) {
    face_p2(g->tet_p2 + 10 * g->face_tet[j], g->face_lf[j], nodes);
    for (int i = 0; i < 6; i++) g->nft_start[nodes[i] + 1]++;
  }
  for (int64_t n = 0; n < nn; n++) g->nft_start[n + 1] += g->nft_start[n];
  UTIL_ALLOC(g->nft_tag, g->nft_start[nn] + 1);
  UTIL_ALLOC(fill, nn + 1);
  memcpy(fill, g->nft_start, (size_t)nn * sizeof *fill);
  for (int64_t j = 0; j < g->nface; j++) {
    face_p2(g->tet_p2 + 10 * g->face_tet[j], g->face_lf[j], nodes);
    for (int i = 0; i < 6; i++) g->nft_tag[fill[nodes[i]]++] = g->face_tag[j];
  }
  free(fill);
  int64_t out = 0; /* compact each node's list in place (lists only shrink) */
  for (int64_t n = 0; n < nn; n++) {
    int64_t b = g->nft_start[n], len = g->nft_start[n + 1] - b;
    g->nft_start[n] = out;
    len = sort_unique_int(g->nft_tag + b, len);
    memmove(g->nft_tag + out, g->nft_tag + b, (size_t)len * sizeof(int));
    out += len;
  }
  g->nft_start[nn] = out;
  return 0;
}

/* ring = Gamma node on an inlet/outlet/wall-end face or on a named group (mesh.h); coupled = Gamma
 * and not ring. */
static void glob_ring(dof_glob *g) {
  const int ends = DOF_NODE_FACE(MESH_FACE_INLET) | DOF_NODE_FACE(MESH_FACE_OUTLET) |
                   DOF_NODE_FACE(MESH_FACE_WALL_INLET) | DOF_NODE_FACE(MESH_FACE_WALL_OUTLET);
  for (int64_t i = 0; i < g->nv + g->ne; i++) {
    if (!(g->flags[i] & DOF_NODE_FACE(MESH_FACE_INTERFACE))) continue;
    int named = g->nft_start[i + 1] > g->nft_start[i] && g->nft_tag[g->nft_start[i + 1] - 1] >= MESH_FACE_NAMED;
    g->flags[i] |= (g->flags[i] & ends) || named ? DOF_NODE_RING : DOF_NODE_COUPLED;
  }
}

/* Counting sort of n items by part(item): by_part lists items part by part, start has nparts+1. */
static int group_by_part(int64_t n, int nparts, const dof_glob *g, int which, int64_t **by_part, int64_t **start) {
  UTIL_CALLOC(*start, (size_t)nparts + 1);
  *by_part = util_malloc((size_t)n + 1, sizeof **by_part);
  if (!*by_part) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  int64_t *s = *start;
  for (int pass = 0; pass < 2; pass++) {
    for (int64_t i = 0; i < n; i++) {
      int64_t t = which == 0 ? i : which == 1 ? g->face_tet[i] : g->if_stet[i];
      int p = g->part[t];
      if (pass == 0) s[p + 1]++;
      else (*by_part)[s[p]++] = i;
    }
    if (pass == 0)
      for (int p = 0; p < nparts; p++) s[p + 1] += s[p];
    else /* s[p] now holds the end of part p: shift back */
      for (int p = nparts; p > 0; p--) s[p] = s[p - 1];
  }
  s[0] = 0;
  return 0;
}

static int glob_build(const mesh *m, const int *part, int nparts, dof_glob *g) {
  memset(g, 0, sizeof *g);
  if (!m || !part) return UTIL_ERROR(UTIL_ERR_INPUT, "rank 0 needs the global mesh and the partition (got NULL)");
  g->nv = m->nv, g->ntet = m->ntet, g->nparts = nparts, g->part = part;
  if (m->ntet > INT_MAX / 10 || m->nv + 8 * m->ntet > INT32_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "mesh too large for 32-bit Epetra ids (%lld tets)", (long long)m->ntet);
  for (int64_t t = 0; t < m->ntet; t++) {
    if (part[t] < 0 || part[t] >= nparts)
      return UTIL_ERROR(UTIL_ERR_INPUT, "tet %lld has part %d, outside [0, %d)", (long long)t, part[t], nparts);
    for (int i = 0; i < 4; i++)
      if (m->tet[4 * t + i] < 0 || m->tet[4 * t + i] >= m->nv)
        return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld has vertex %lld outside [0, %lld)", (long long)t,
                          (long long)m->tet[4 * t + i], (long long)m->nv);
  }
  UTIL_ALLOC(g->kind, m->ntet);
  UTIL_CHECK(partition_tet_kinds(m, g->kind));
  for (int64_t t = 0; t < m->ntet; t++) g->nk[g->kind[t]]++;
  UTIL_CHECK(glob_edges(m, g));
  UTIL_CHECK(glob_owner_kind(g));
  UTIL_CHECK(glob_faces(m, g));
  UTIL_CHECK(glob_node_faces(g));
  glob_ring(g);
  UTIL_CHECK(group_by_part(g->ntet, nparts, g, 0, &g->tet_by_part, &g->tet_start));
  UTIL_CHECK(group_by_part(g->nface, nparts, g, 1, &g->face_by_part, &g->face_start));
  UTIL_CHECK(group_by_part(g->niface, nparts, g, 2, &g->if_by_part, &g->if_start));
  return 0;
}

/* ============================== dof_mesh arrays ============================== */

enum { DM_I64 = DOF_MESH_I64, DM_INT = DOF_MESH_INT, DM_DBL = DOF_MESH_DBL };
typedef dof_mesh_array dm_array; /* .stored: transported from rank 0 (else derived locally) */

/* Table of every array of a dof_mesh with its length; returns the count. The names are those of the
 * part files (dof_part.c, docs/parallel.md "Offline partitioning"). */
static int dm_arrays(dof_mesh *d, dm_array a[DOF_MESH_MAX_ARRAYS]) {
  size_t nt = (size_t)d->ntet, nn = (size_t)d->nnode, nf = (size_t)d->nface, ni = (size_t)d->niface;
  int k = 0;
#define DM_ADD(p, len, ty, s) a[k++] = (dm_array){#p, (void **)&d->p, (len), (ty), (s)}
  DM_ADD(tet_gid, nt, DM_I64, 1);
  DM_ADD(tet_region, nt, DM_INT, 1);
  DM_ADD(tet_kind, nt, DM_INT, 1);
  DM_ADD(tet_node, 10 * nt, DM_I64, 1);
  DM_ADD(tet_lnode, 10 * nt, DM_INT, 0);
  DM_ADD(node_gid, nn, DM_I64, 1);
  DM_ADD(node_xyz, 3 * nn, DM_DBL, 1);
  DM_ADD(node_owner, nn, DM_INT, 1);
  DM_ADD(node_flags, nn, DM_INT, 1);
  DM_ADD(node_face_start, nn + 1, DM_INT, 1);
  DM_ADD(node_face_tag, (size_t)d->nnode_face, DM_INT, 1);
  DM_ADD(face_gid, nf, DM_I64, 1);
  DM_ADD(face_tet, nf, DM_INT, 1);
  DM_ADD(face_local, nf, DM_INT, 1);
  DM_ADD(face_tag, nf, DM_INT, 1);
  DM_ADD(face_node, 6 * nf, DM_I64, 1);
  DM_ADD(face_lnode, 6 * nf, DM_INT, 0);
  DM_ADD(iface_gid, ni, DM_I64, 1);
  DM_ADD(iface_solid_tet, ni, DM_INT, 1);
  DM_ADD(iface_solid_face, ni, DM_INT, 1);
  DM_ADD(iface_fluid_tet_gid, ni, DM_I64, 1);
  DM_ADD(iface_fluid_tet, ni, DM_INT, 0);
  DM_ADD(iface_node, 6 * ni, DM_I64, 1);
  DM_ADD(iface_lnode, 6 * ni, DM_INT, 0);
#undef DM_ADD
  return k;
}

static size_t dm_type_size(int type) {
  return type == DM_I64 ? sizeof(int64_t) : type == DM_INT ? sizeof(int) : sizeof(double);
}

static MPI_Datatype dm_mpi_type(int type) {
  return type == DM_I64 ? MPI_INT64_T : type == DM_INT ? MPI_INT : MPI_DOUBLE;
}

/* Allocate every array from the counts ntet, nnode, nface, niface. */
static int dm_alloc(dof_mesh *d) {
  dm_array a[DOF_MESH_MAX_ARRAYS];
  int n = dm_arrays(d, a);
  for (int i = 0; i < n; i++) {
    *a[i].ptr = util_malloc(a[i].n + 1, dm_type_size(a[i].type)); /* +1: never a zero-size request */
    if (!*a[i].ptr) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  return 0;
}

void dof_mesh_free(dof_mesh *dm) {
  if (!dm) return;
  dm_array a[DOF_MESH_MAX_ARRAYS];
  int n = dm_arrays(dm, a);
  for (int i = 0; i < n; i++) free(*a[i].ptr);
  free(dm->region);
  free(dm->boundary);
  memset(dm, 0, sizeof *dm);
}

int dof_mesh_lnode(const dof_mesh *dm, int64_t gid) {
  ptrdiff_t i = util_search_int64(dm->node_gid, (size_t)dm->nnode, gid);
  return (int)i;
}

int dof_mesh_node_faces(const dof_mesh *dm, int l, const int **tags) {
  *tags = dm->node_face_tag + dm->node_face_start[l];
  return dm->node_face_start[l + 1] - dm->node_face_start[l];
}

int dof_mesh_node_on_face(const dof_mesh *dm, int l, int tag) {
  const int *t;
  int n = dof_mesh_node_faces(dm, l, &t);
  for (int i = 0; i < n; i++)
    if (t[i] == tag) return 1;
  return 0;
}

static int dm_tet_local(const dof_mesh *dm, int64_t gid) {
  return (int)util_search_int64(dm->tet_gid, (size_t)dm->ntet, gid);
}

/* Rank 0: the part of rank r (transported arrays only). */
static int glob_build_part(const mesh *m, dof_glob *g, int r, dof_mesh *s) {
  int64_t t0 = g->tet_start[r], nt = g->tet_start[r + 1] - t0;
  int64_t f0 = g->face_start[r], i0 = g->if_start[r];
  s->ntet = (int)nt;
  s->nface = (int)(g->face_start[r + 1] - f0);
  s->niface = (int)(g->if_start[r + 1] - i0);
  /* nodes: sorted unique P2 ids of the part's tets */
  int64_t *nodes;
  UTIL_ALLOC(nodes, 10 * nt + 1);
  int64_t nn = 0;
  for (int64_t k = 0; k < nt; k++)
    for (int i = 0; i < 10; i++) {
      int64_t n = g->tet_p2[10 * g->tet_by_part[t0 + k] + i];
      if (g->stamp[n] != r) g->stamp[n] = r, nodes[nn++] = n;
    }
  util_sort_int64(nodes, (size_t)nn);
  s->nnode = (int)nn;
  int64_t nft = 0;
  for (int64_t k = 0; k < nn; k++) nft += g->nft_start[nodes[k] + 1] - g->nft_start[nodes[k]];
  s->nnode_face = (int)nft;
  int st = dm_alloc(s);
  if (st) { free(nodes); return util_error_trace(st, __func__, __FILE__, __LINE__); }
  for (int64_t k = 0; k < nt; k++) {
    int64_t t = g->tet_by_part[t0 + k];
    s->tet_gid[k] = t, s->tet_region[k] = m->tet_region[t], s->tet_kind[k] = g->kind[t];
    memcpy(s->tet_node + 10 * k, g->tet_p2 + 10 * t, 10 * sizeof(int64_t));
  }
  s->node_face_start[0] = 0;
  for (int64_t k = 0; k < nn; k++) {
    int64_t n = nodes[k], b = g->nft_start[n], len = g->nft_start[n + 1] - b;
    memcpy(s->node_face_tag + s->node_face_start[k], g->nft_tag + b, (size_t)len * sizeof(int));
    s->node_face_start[k + 1] = s->node_face_start[k] + (int)len;
  }
  for (int64_t k = 0; k < nn; k++) {
    int64_t n = nodes[k];
    s->node_gid[k] = n, s->node_owner[k] = g->owner[n], s->node_flags[k] = g->flags[n];
    for (int c = 0; c < 3; c++)
      s->node_xyz[3 * k + c] = n < g->nv ? m->xyz[3 * n + c]
                                         : 0.5 * (m->xyz[3 * g->edge_v[2 * (n - g->nv)] + c] +
                                                  m->xyz[3 * g->edge_v[2 * (n - g->nv) + 1] + c]);
  }
  free(nodes);
  for (int k = 0; k < s->nface; k++) {
    int64_t j = g->face_by_part[f0 + k];
    s->face_gid[k] = g->face_src[j], s->face_tet[k] = dm_tet_local(s, g->face_tet[j]);
    s->face_local[k] = g->face_lf[j], s->face_tag[k] = g->face_tag[j];
    face_p2(g->tet_p2 + 10 * g->face_tet[j], g->face_lf[j], s->face_node + 6 * k);
  }
  for (int k = 0; k < s->niface; k++) {
    int64_t j = g->if_by_part[i0 + k];
    s->iface_gid[k] = j, s->iface_solid_tet[k] = dm_tet_local(s, g->if_stet[j]);
    s->iface_solid_face[k] = g->if_slf[j], s->iface_fluid_tet_gid[k] = g->if_ftet[j];
    /* orientation of the fluid tet's outward face: normal from fluid into solid */
    face_p2(g->tet_p2 + 10 * g->if_ftet[j], g->if_flf[j], s->iface_node + 6 * k);
  }
  return 0;
}

/* Local derivations on every rank: local node indices, local fluid tet of interface triangles. */
static int dm_finish_local(dof_mesh *dm) {
  dm->nowned_node = 0;
  for (int i = 0; i < dm->nnode; i++) dm->nowned_node += dm->node_owner[i] == dm->rank;
  struct { const int64_t *g; int *l; int64_t n; } lists[3] = {
      {dm->tet_node, dm->tet_lnode, 10 * (int64_t)dm->ntet},
      {dm->face_node, dm->face_lnode, 6 * (int64_t)dm->nface},
      {dm->iface_node, dm->iface_lnode, 6 * (int64_t)dm->niface}};
  for (int k = 0; k < 3; k++)
    for (int64_t i = 0; i < lists[k].n; i++) {
      lists[k].l[i] = dof_mesh_lnode(dm, lists[k].g[i]);
      if (lists[k].l[i] < 0)
        return UTIL_ERROR(UTIL_ERR_INTERNAL, "rank %d: P2 node %lld of a local element is not local", dm->rank,
                          (long long)lists[k].g[i]);
    }
  for (int k = 0; k < dm->niface; k++) dm->iface_fluid_tet[k] = dm_tet_local(dm, dm->iface_fluid_tet_gid[k]);
  return 0;
}

enum { DOF_TAG_HDR = 7301, DOF_TAG_ACK = 7302, DOF_TAG_DATA = 7303 };

static void dm_send(dof_mesh *s, int r) {
  dm_array a[DOF_MESH_MAX_ARRAYS];
  int n = dm_arrays(s, a);
  for (int i = 0; i < n; i++)
    if (a[i].stored) MPI_Send(*a[i].ptr, (int)a[i].n, dm_mpi_type(a[i].type), r, DOF_TAG_DATA + i, dof_comm());
}

static void dm_recv(dof_mesh *d) {
  dm_array a[DOF_MESH_MAX_ARRAYS];
  int n = dm_arrays(d, a);
  for (int i = 0; i < n; i++)
    if (a[i].stored)
      MPI_Recv(*a[i].ptr, (int)a[i].n, dm_mpi_type(a[i].type), 0, DOF_TAG_DATA + i, dof_comm(), MPI_STATUS_IGNORE);
}

/* Rank 0 side of the per-rank transfer: header {status, counts}, ack, arrays. */
static int distribute_root(const mesh *m, dof_glob *g, int size, int st) {
  for (int r = 1; r < size; r++) {
    dof_mesh s;
    memset(&s, 0, sizeof s);
    int sr = st;
    if (!sr && (sr = glob_build_part(m, g, r, &s))) util_error_trace(sr, __func__, __FILE__, __LINE__);
    int64_t hdr[6] = {sr != 0, s.ntet, s.nnode, s.nface, s.niface, s.nnode_face};
    MPI_Send(hdr, 6, MPI_INT64_T, r, DOF_TAG_HDR, dof_comm());
    if (!sr) {
      int ack = 0;
      MPI_Recv(&ack, 1, MPI_INT, r, DOF_TAG_ACK, dof_comm(), MPI_STATUS_IGNORE);
      if (!ack) dm_send(&s, r);
    }
    dof_mesh_free(&s);
    if (sr) st = sr;
  }
  return st;
}

static int distribute_leaf(dof_mesh *dm) {
  int64_t hdr[6];
  MPI_Recv(hdr, 6, MPI_INT64_T, 0, DOF_TAG_HDR, dof_comm(), MPI_STATUS_IGNORE);
  if (hdr[0]) return UTIL_ERROR(UTIL_ERR_MPI, "rank 0 failed while building the part of rank %d", dm->rank);
  dm->ntet = (int)hdr[1], dm->nnode = (int)hdr[2], dm->nface = (int)hdr[3], dm->niface = (int)hdr[4];
  dm->nnode_face = (int)hdr[5];
  int st = dm_alloc(dm);
  int ack = st != 0;
  MPI_Send(&ack, 1, MPI_INT, 0, DOF_TAG_ACK, dof_comm());
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  dm_recv(dm);
  return 0;
}

/* Copy of rank 0's region and boundary tables on every rank (nregion, nboundary broadcast before). */
static int dm_tables(const mesh *m, int rank, int nregion, int nboundary, dof_mesh *dm) {
  dm->region = util_calloc((size_t)nregion + 1, sizeof *dm->region);
  dm->boundary = util_calloc((size_t)nboundary + 1, sizeof *dm->boundary);
  int st = dm->region && dm->boundary ? 0 : util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  st = util_agree(st);
  if (st) return st;
  if (rank == 0) {
    memcpy(dm->region, m->region, (size_t)nregion * sizeof *dm->region);
    memcpy(dm->boundary, m->boundary, (size_t)nboundary * sizeof *dm->boundary);
  }
  MPI_Bcast(dm->region, (int)((size_t)nregion * sizeof *dm->region), MPI_BYTE, 0, dof_comm());
  MPI_Bcast(dm->boundary, (int)((size_t)nboundary * sizeof *dm->boundary), MPI_BYTE, 0, dof_comm());
  dm->nregion = nregion, dm->nboundary = nboundary;
  return 0;
}

int dof_mesh_distribute(const mesh *m, const int *tet_part, dof_mesh *dm) {
  memset(dm, 0, sizeof *dm);
  int rank = util_rank(), size = util_size();
  dm->rank = rank, dm->nparts = size;
  dof_glob g;
  memset(&g, 0, sizeof g);
  int st = rank == 0 ? glob_build(m, tet_part, size, &g) : 0;
  if (st) util_error_trace(st, __func__, __FILE__, __LINE__);
  st = util_agree(st);
  if (st) { glob_free(&g); return st; }
  /* global counts and the region and boundary tables */
  int64_t gh[9] = {g.nv, g.ne, g.ntet, g.nk[0], g.nk[1], g.nface, g.niface, rank == 0 ? m->nregion : 0,
                   rank == 0 ? m->nboundary : 0};
  MPI_Bcast(gh, 9, MPI_INT64_T, 0, dof_comm());
  dm->nv = gh[0], dm->ne = gh[1], dm->nnode_global = gh[0] + gh[1], dm->ntet_global = gh[2];
  dm->ntet_kind_global[0] = gh[3], dm->ntet_kind_global[1] = gh[4];
  dm->nface_global = gh[5], dm->niface_global = gh[6];
  st = util_agree(dm_tables(m, rank, (int)gh[7], (int)gh[8], dm));
  if (st) { glob_free(&g); dof_mesh_free(dm); return util_error_trace(st, __func__, __FILE__, __LINE__); }
  if (rank == 0) {
    st = glob_build_part(m, &g, 0, dm);
    if (st) util_error_trace(st, __func__, __FILE__, __LINE__);
    st = distribute_root(m, &g, size, st);
  } else {
    st = distribute_leaf(dm);
  }
  glob_free(&g);
  if (!st) st = dm_finish_local(dm);
  st = util_agree(st);
  if (st) {
    dof_mesh_free(dm);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return 0;
}

int dof_mesh_build(const mesh *m_rank0, const char *method, double imbalance, dof_mesh *dm) {
  memset(dm, 0, sizeof *dm);
  const char *meth = method ? method : "metis";
  if (strcmp(meth, "metis") && strcmp(meth, "block"))
    return UTIL_ERROR(UTIL_ERR_INPUT, "partition method \"%s\" unknown (allowed: metis, block)", meth);
  int *part = NULL, st = 0;
  if (util_rank() == 0) {
    if (!m_rank0) st = UTIL_ERROR(UTIL_ERR_INPUT, "rank 0 needs the global mesh (got NULL)");
    else if (!(part = util_malloc((size_t)m_rank0->ntet + 1, sizeof *part)))
      st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    else
      st = dof_mesh_partition(m_rank0, meth, util_size(), imbalance, part);
    if (st) util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  st = util_agree(st);
  if (!st) st = dof_mesh_distribute(m_rank0, part, dm);
  free(part);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  return 0;
}

/* ============================== offline partitioning ============================== */

/* The partition of a run on nparts ranks (dof.h; docs/parallel.md "Offline partitioning"): dof_mesh_build
 * calls this on rank 0 with nparts = util_size(), `lamina partition --write` with --parts. */
int dof_mesh_partition(const mesh *m, const char *method, int nparts, double imbalance, int *tet_part) {
  const char *meth = method ? method : "metis";
  if (!m || !tet_part || nparts < 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, "dof_mesh_partition: needs a mesh, a part array and nparts >= 1 (got %d)", nparts);
  if (!strcmp(meth, "metis")) UTIL_CHECK(partition_metis(m, nparts, imbalance, tet_part));
  else if (!strcmp(meth, "block")) UTIL_CHECK(partition_block(m, nparts, tet_part));
  else return UTIL_ERROR(UTIL_ERR_INPUT, "partition method \"%s\" unknown (allowed: metis, block)", meth);
  return UTIL_OK;
}

/* Rank r's dof_mesh as dof_mesh_distribute builds it (docs/parallel.md section 2): the global counts and
 * tables it broadcasts, glob_build_part's arrays, then dm_finish_local. */
static int parts_one(const mesh *m, dof_glob *g, int r, int nparts, dof_mesh *s) {
  memset(s, 0, sizeof *s);
  s->rank = r, s->nparts = nparts;
  s->nv = g->nv, s->ne = g->ne, s->nnode_global = g->nv + g->ne, s->ntet_global = g->ntet;
  s->ntet_kind_global[0] = g->nk[0], s->ntet_kind_global[1] = g->nk[1];
  s->nface_global = g->nface, s->niface_global = g->niface;
  s->region = util_calloc((size_t)m->nregion + 1, sizeof *s->region);
  s->boundary = util_calloc((size_t)m->nboundary + 1, sizeof *s->boundary);
  if (!s->region || !s->boundary) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  memcpy(s->region, m->region, (size_t)m->nregion * sizeof *s->region);
  memcpy(s->boundary, m->boundary, (size_t)m->nboundary * sizeof *s->boundary);
  s->nregion = m->nregion, s->nboundary = m->nboundary;
  UTIL_CHECK(glob_build_part(m, g, r, s));
  UTIL_CHECK(dm_finish_local(s));
  return UTIL_OK;
}

int dof_mesh_parts(const mesh *m, const int *tet_part, int nparts, dof_mesh_part_fn emit, void *user) {
  if (nparts < 1 || !emit) return UTIL_ERROR(UTIL_ERR_INPUT, "dof_mesh_parts: nparts %d (>= 1) and a callback needed", nparts);
  dof_glob g;
  int st = glob_build(m, tet_part, nparts, &g);
  for (int r = 0; r < nparts && !st; r++) {
    dof_mesh s;
    st = parts_one(m, &g, r, nparts, &s);
    if (!st) st = emit(user, r, &s);
    dof_mesh_free(&s);
  }
  glob_free(&g);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int dof_mesh_arrays(dof_mesh *dm, dof_mesh_array a[DOF_MESH_MAX_ARRAYS]) { return dm_arrays(dm, a); }

size_t dof_mesh_type_size(int type) { return dm_type_size(type); }

int dof_mesh_alloc(dof_mesh *dm) {
  UTIL_CHECK(dm_alloc(dm));
  return UTIL_OK;
}

int dof_mesh_finish(dof_mesh *dm) {
  UTIL_CHECK(dm_finish_local(dm));
  return UTIL_OK;
}

/* ============================== fields ============================== */

/* [collective] For every local node l with want[l] (owned elsewhere), replace val[l] by the owner's
 * val of that node (an Alltoallv request/answer round). Owners answer -2 for a node they do not
 * have (an internal error reported by the caller). */
static int fetch_from_owners(const dof_mesh *dm, const char *want, int64_t *val) {
  int size = dm->nparts;
  MPI_Comm comm = dof_comm();
  int *cnt = util_calloc(4 * (size_t)size, sizeof *cnt), st = 0;
  if (!cnt) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  int64_t *sreq = NULL, *rreq = NULL, *rans = NULL;
  int *pos = NULL;
  int nsend = 0, nrecv = 0;
  if (!st) {
    for (int l = 0; l < dm->nnode; l++)
      if (want[l]) cnt[dm->node_owner[l]]++, nsend++;
    sreq = util_malloc((size_t)nsend + 1, sizeof *sreq);
    rans = util_malloc((size_t)nsend + 1, sizeof *rans);
    pos = util_malloc((size_t)size + 1, sizeof *pos);
    if (!sreq || !rans || !pos) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  st = util_agree(st);
  if (st) goto done;
  int *scnt = cnt, *rcnt = cnt + size, *sdis = cnt + 2 * size, *rdis = cnt + 3 * size;
  MPI_Alltoall(scnt, 1, MPI_INT, rcnt, 1, MPI_INT, comm);
  for (int p = 0; p < size; p++) {
    sdis[p] = p ? sdis[p - 1] + scnt[p - 1] : 0;
    rdis[p] = p ? rdis[p - 1] + rcnt[p - 1] : 0;
    pos[p] = sdis[p];
  }
  nrecv = rdis[size - 1] + rcnt[size - 1];
  for (int l = 0; l < dm->nnode; l++)
    if (want[l]) sreq[pos[dm->node_owner[l]]++] = dm->node_gid[l];
  rreq = util_malloc((size_t)nrecv + 1, sizeof *rreq);
  st = util_agree(rreq ? 0 : util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__));
  if (st) goto done;
  MPI_Alltoallv(sreq, scnt, sdis, MPI_INT64_T, rreq, rcnt, rdis, MPI_INT64_T, comm);
  for (int i = 0; i < nrecv; i++) {
    int l = dof_mesh_lnode(dm, rreq[i]);
    rreq[i] = l >= 0 ? val[l] : -2;
  }
  MPI_Alltoallv(rreq, rcnt, rdis, MPI_INT64_T, rans, scnt, sdis, MPI_INT64_T, comm);
  for (int p = 0; p < size; p++) pos[p] = sdis[p];
  for (int l = 0; l < dm->nnode; l++)
    if (want[l]) val[l] = rans[pos[dm->node_owner[l]]++];
done:
  free(cnt), free(sreq), free(rreq), free(rans), free(pos);
  return st;
}

void dof_field_free(dof_field *f) {
  if (!f) return;
  free(f->node_fid), free(f->node_olid), free(f->owned_lnode), free(f->overlap_lnode), free(f->owned_xyz);
  if (f->import) la_import_destroy(&f->import);
  if (f->overlap) la_map_destroy(&f->overlap);
  if (f->owned) la_map_destroy(&f->owned);
  memset(f, 0, sizeof *f);
}

/* Local part of the numbering: owned nodes get first_node + rank-local position. */
static int field_number_local(const dof_mesh *dm, const char *in_set, dof_field *f) {
  UTIL_ALLOC(f->node_fid, dm->nnode + 1);
  UTIL_ALLOC(f->node_olid, dm->nnode + 1);
  int64_t nown = 0;
  for (int l = 0; l < dm->nnode; l++) nown += in_set[l] && dm->node_owner[l] == dm->rank;
  f->nowned_nodes = (int)nown;
  if ((int64_t)f->ncomp * nown > INT_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "field %s: %lld owned DoFs on rank %d exceed int", f->name,
                      (long long)(f->ncomp * nown), dm->rank);
  UTIL_ALLOC(f->owned_lnode, nown + 1);
  UTIL_ALLOC(f->owned_xyz, 3 * nown + 1);
  return 0;
}

static int field_create(const dof_mesh *dm, const char *name, int order, int ncomp, int kind_mask,
                        const char *in_set, dof_field *f) {
  memset(f, 0, sizeof *f);
  snprintf(f->name, sizeof f->name, "%s", name ? name : "");
  f->order = order, f->ncomp = ncomp, f->kind_mask = kind_mask;
  int st = field_number_local(dm, in_set, f);
  if (st) util_error_trace(st, __func__, __FILE__, __LINE__);
  st = util_agree(st);
  if (st) { dof_field_free(f); return st; }
  /* contiguous per rank: first = exclusive prefix sum of owned node counts */
  int64_t nown = f->nowned_nodes, first = 0, total = 0;
  MPI_Exscan(&nown, &first, 1, MPI_INT64_T, MPI_SUM, dof_comm());
  if (dm->rank == 0) first = 0; /* MPI_Exscan leaves rank 0's result undefined */
  MPI_Allreduce(&nown, &total, 1, MPI_INT64_T, MPI_SUM, dof_comm());
  f->first_node = first, f->nglobal_nodes = total;
  f->nglobal = total * ncomp, f->nowned = (int)(nown * ncomp);
  char *want = util_calloc((size_t)dm->nnode + 1, 1);
  if (!want) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  int64_t next = first;
  int k = 0;
  for (int l = 0; l < dm->nnode && !st; l++) {
    int own = dm->node_owner[l] == dm->rank;
    f->node_fid[l] = in_set[l] && own ? next++ : -1;
    if (in_set[l] && own) {
      f->owned_lnode[k] = l;
      memcpy(f->owned_xyz + 3 * k, dm->node_xyz + 3 * l, 3 * sizeof(double));
      k++;
    }
    want[l] = in_set[l] && !own;
  }
  st = util_agree(st);
  if (!st) st = fetch_from_owners(dm, want, f->node_fid);
  for (int l = 0; l < dm->nnode && !st; l++)
    if (want[l] && f->node_fid[l] < 0)
      st = UTIL_ERROR(f->node_fid[l] == -2 ? UTIL_ERR_INTERNAL : UTIL_ERR_INPUT,
                      "field %s: node %lld is in the field on rank %d but not on its owner rank %d", f->name,
                      (long long)dm->node_gid[l], dm->rank, dm->node_owner[l]);
  free(want);
  /* overlap nodes: every local node with a field id, increasing gid */
  int64_t *ogid = NULL;
  if (!st) {
    int no = 0;
    for (int l = 0; l < dm->nnode; l++) no += f->node_fid[l] >= 0;
    f->noverlap_nodes = no, f->noverlap = no * ncomp;
    f->overlap_lnode = util_malloc((size_t)no + 1, sizeof(int));
    ogid = util_malloc((size_t)f->noverlap + 1, sizeof *ogid);
    if (!f->overlap_lnode || !ogid) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  if (!st) {
    int o = 0;
    for (int l = 0; l < dm->nnode; l++) {
      f->node_olid[l] = f->node_fid[l] >= 0 ? o : -1;
      if (f->node_fid[l] < 0) continue;
      f->overlap_lnode[o] = l;
      for (int c = 0; c < ncomp; c++) ogid[(int64_t)ncomp * o + c] = ncomp * f->node_fid[l] + c;
      o++;
    }
  }
  st = util_agree(st);
  if (!st) st = util_agree(la_map_create_contiguous(f->nowned, &f->owned));
  if (!st) st = util_agree(la_map_create(f->noverlap, ogid, &f->overlap));
  if (!st) st = util_agree(la_import_create(f->overlap, f->owned, &f->import));
  free(ogid);
  if (st) {
    dof_field_free(f);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return 0;
}

static int field_check(const dof_mesh *dm, const char *name, int order, int ncomp, dof_field *f) {
  if (!dm || !f) return UTIL_ERROR(UTIL_ERR_INPUT, "field %s: NULL mesh or field", name ? name : "?");
  if (order != 1 && order != 2) return UTIL_ERROR(UTIL_ERR_INPUT, "field %s: order %d, must be 1 or 2", name, order);
  if (ncomp < 1 || ncomp > 16) return UTIL_ERROR(UTIL_ERR_INPUT, "field %s: ncomp %d, must be in 1..16", name, ncomp);
  return 0;
}

int dof_field_create(const dof_mesh *dm, const char *name, int order, int ncomp, int kind_mask, dof_field *f) {
  int st = field_check(dm, name, order, ncomp, f);
  if (!st && (kind_mask & ~DOF_KIND_BOTH || !kind_mask))
    st = UTIL_ERROR(UTIL_ERR_INPUT, "field %s: kind mask %d, must be a non-empty subset of fluid|solid = %d", name,
                    kind_mask, DOF_KIND_BOTH);
  char *in = NULL;
  if (!st && !(in = util_malloc((size_t)dm->nnode + 1, 1)))
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  st = util_agree(st);
  if (st) { free(in); return st; }
  int bits = (kind_mask & DOF_KIND_FLUID ? DOF_NODE_FLUID : 0) | (kind_mask & DOF_KIND_SOLID ? DOF_NODE_SOLID : 0);
  for (int l = 0; l < dm->nnode; l++)
    in[l] = (dm->node_flags[l] & bits) && (order == 2 || (dm->node_flags[l] & DOF_NODE_VERTEX));
  st = field_create(dm, name, order, ncomp, kind_mask, in, f);
  free(in);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  return 0;
}

int dof_field_create_nodeset(const dof_mesh *dm, const char *name, int ncomp, const char *in_set, dof_field *f) {
  int st = field_check(dm, name, 2, ncomp, f);
  if (!st && !in_set && dm->nnode > 0) st = UTIL_ERROR(UTIL_ERR_INPUT, "field %s: NULL node set", name);
  st = util_agree(st);
  if (st) return st;
  static const char none = 0;
  UTIL_CHECK(field_create(dm, name, 2, ncomp, 0, in_set ? in_set : &none, f));
  return 0;
}

int64_t dof_field_gid(const dof_field *f, int lnode, int comp) {
  int64_t fid = f->node_fid[lnode];
  return fid < 0 ? -1 : (int64_t)f->ncomp * fid + comp;
}

int dof_field_lid(const dof_field *f, int lnode, int comp) {
  int o = f->node_olid[lnode];
  return o < 0 ? -1 : f->ncomp * o + comp;
}

int dof_field_tet_gids(const dof_field *f, const dof_mesh *dm, int tet, int64_t *gids) {
  int nn = f->order == 1 ? 4 : 10;
  const int *ln = dm->tet_lnode + 10 * (size_t)tet;
  for (int i = 0; i < nn; i++)
    for (int c = 0; c < f->ncomp; c++) gids[f->ncomp * i + c] = dof_field_gid(f, ln[i], c);
  return nn * f->ncomp;
}

const double *dof_field_owned_xyz(const dof_field *f) { return f->owned_xyz; }

/* ============================== monolithic map ============================== */

void dof_mono_free(dof_mono *mm) {
  if (!mm) return;
  if (mm->map) la_map_destroy(&mm->map);
  free(mm->offset), free(mm->field_first), free(mm->block_first);
  memset(mm, 0, sizeof *mm);
}

int dof_mono_create(const dof_field *const *fields, int nfields, dof_mono *mm) {
  memset(mm, 0, sizeof *mm);
  int size = util_size(), rank = util_rank(), st = 0;
  if (nfields < 1 || !fields) st = UTIL_ERROR(UTIL_ERR_INPUT, "dof_mono_create: %d fields", nfields);
  int64_t *own = NULL, *all = NULL;
  if (!st) {
    mm->nfields = nfields, mm->nranks = size;
    mm->offset = util_calloc((size_t)nfields + 1, sizeof *mm->offset);
    mm->field_first = util_malloc((size_t)nfields * (size + 1), sizeof *mm->field_first);
    mm->block_first = util_malloc((size_t)nfields * size, sizeof *mm->block_first);
    own = util_malloc(2 * (size_t)nfields, sizeof *own);
    all = util_malloc(2 * (size_t)nfields * size, sizeof *all);
    if (!mm->offset || !mm->field_first || !mm->block_first || !own || !all)
      st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  st = util_agree(st);
  if (st) { free(own), free(all), dof_mono_free(mm); return st; }
  /* per field: owned DoF count and first owned field gid (contiguous field maps) */
  for (int f = 0; f < nfields; f++) {
    own[2 * f] = fields[f]->nowned;
    own[2 * f + 1] = (int64_t)fields[f]->ncomp * fields[f]->first_node;
    mm->offset[f + 1] = mm->offset[f] + fields[f]->nowned;
  }
  MPI_Allgather(own, 2 * nfields, MPI_INT64_T, all, 2 * nfields, MPI_INT64_T, dof_comm());
  /* rank r's monolithic block: all fields of r after all fields of ranks < r */
  int64_t mono = 0;
  for (int r = 0; r < size; r++)
    for (int f = 0; f < nfields; f++) {
      int64_t n = all[2 * (nfields * r + f)], first = all[2 * (nfields * r + f) + 1];
      int64_t *ff = mm->field_first + f * (size + 1);
      if (r > 0 ? ff[r] != first : first != 0) /* rank r must start where rank r-1 ended */
        st = UTIL_ERROR(UTIL_ERR_INPUT, "field %s does not have a contiguous owned map (rank %d starts at %lld)",
                        fields[f]->name, r, (long long)first);
      ff[r] = first, ff[r + 1] = first + n;
      mm->block_first[f * size + r] = mono;
      if (r == rank && f == 0) mm->first = mono;
      mono += n;
    }
  mm->nglobal = mono, mm->nlocal = mm->offset[nfields];
  free(own), free(all);
  if (!st) st = la_map_create_contiguous(mm->nlocal, &mm->map);
  st = util_agree(st);
  if (st) { dof_mono_free(mm); return util_error_trace(st, __func__, __FILE__, __LINE__); }
  return 0;
}

int64_t dof_mono_gid(const dof_mono *mm, int field, int64_t field_gid) {
  if (field < 0 || field >= mm->nfields) return -1;
  const int64_t *ff = mm->field_first + (size_t)field * (mm->nranks + 1);
  if (field_gid < ff[0] || field_gid >= ff[mm->nranks]) return -1;
  /* largest r with ff[r] <= gid; then ff[r] <= gid < ff[r+1] (rank r owns it, skipping empty ranks) */
  int lo = 0, hi = mm->nranks - 1;
  while (lo < hi) {
    int mid = (lo + hi + 1) / 2;
    if (ff[mid] <= field_gid) lo = mid;
    else hi = mid - 1;
  }
  return mm->block_first[(size_t)field * mm->nranks + lo] + (field_gid - ff[lo]);
}

/* ============================== graphs ============================== */

static int compact_gids(int n, int64_t *g) {
  int k = 0;
  for (int i = 0; i < n; i++)
    if (g[i] >= 0) g[k++] = g[i];
  return k;
}

int dof_graph_tets(const dof_mesh *dm, const dof_field *rows, const dof_field *cols, int kind_mask, la_graph *g) {
  *g = NULL;
  int hint = cols->ncomp * (cols->order == 1 ? 32 : 96);
  int st = util_agree(la_graph_create(rows->owned, hint, g));
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  int64_t rg[10 * 16], cg[10 * 16];
  for (int t = 0; t < dm->ntet && !st; t++) {
    if (!(kind_mask & (1 << dm->tet_kind[t]))) continue;
    int nr = compact_gids(dof_field_tet_gids(rows, dm, t, rg), rg);
    int nc = compact_gids(dof_field_tet_gids(cols, dm, t, cg), cg);
    if (nr && nc) st = la_graph_insert(*g, nr, rg, nc, cg);
  }
  st = util_agree(st);
  if (!st) st = util_agree(la_graph_finalize(*g, cols->owned, rows->owned));
  if (st) {
    if (*g) la_graph_destroy(g);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return 0;
}
