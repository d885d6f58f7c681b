/* mesh: region table, tet volume, face matching (interface derivation, face orientation, checks) and
 * statistics. See mesh.h and docs/mesh.md.
 *
 * Face matching: every tet contributes its 4 faces as sorted vertex triples (a < b < c). The faces are
 * bucketed by their smallest vertex a (counting sort, O(n)) and each bucket is sorted by (b, c) (the
 * buckets hold a few dozen faces), so equal faces are adjacent: O(n log n) worst case, O(n) in
 * practice, no hashing. */
#include "mesh/mesh.h"

#include "util/util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Local faces of a positively oriented tet (v0..v3), face f opposite vertex f, ordered so that the
 * right-hand-rule normal points out of the tet (checked on the unit tet, e.g. (1,2,3) -> (1,1,1)). */
static const int mesh_face_out[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

/* Relative tolerance of the orientation check: a tet is valid if 6V > tol * lmax^3. */
#define MESH_VOLUME_RTOL 1e-10

/* ---- basic helpers ------------------------------------------------------------------------- */
void mesh_free(mesh *m) {
  if (!m) return;
  free(m->xyz);
  free(m->tet);
  free(m->tet_region);
  free(m->face);
  free(m->face_tag);
  free(m->iface);
  free(m->iface_tet);
  free(m->ring);
  free(m->region);
  free(m->boundary);
  memset(m, 0, sizeof *m);
}

/* ---- name tables ----------------------------------------------------------------------------- */
static const char *const mesh_legacy_face_names[] = {NULL, "inlet", "outlet", "wall_inlet", "wall_outlet",
                                                     "outer_wall"};

const char *mesh_face_legacy_name(int tag) {
  return tag >= MESH_FACE_INLET && tag <= MESH_FACE_OUTER ? mesh_legacy_face_names[tag] : NULL;
}

int mesh_face_legacy_tag(const char *name) {
  for (int t = MESH_FACE_INLET; t <= MESH_FACE_OUTER; t++)
    if (!strcmp(name, mesh_legacy_face_names[t])) return t;
  return -1;
}

int mesh_region_index(const mesh_region *r, int n, int tag) {
  for (int i = 0; i < n; i++)
    if (r[i].tag == tag) return i;
  return -1;
}

int mesh_region_find(const mesh_region *r, int n, const char *name) {
  const char *want = strcmp(name, "wall") ? name : "wall0"; /* legacy alias of layer 0 */
  for (int i = 0; i < n; i++)
    if (!strcmp(r[i].name, want)) return i;
  return -1;
}

int mesh_boundary_index(const mesh_boundary *b, int n, int tag) {
  for (int i = 0; i < n; i++)
    if (b[i].tag == tag) return i;
  return -1;
}

int mesh_boundary_find(const mesh_boundary *b, int n, const char *name) {
  for (int i = 0; i < n; i++)
    if (!strcmp(b[i].name, name)) return i;
  return -1;
}

int mesh_region_kind(const mesh *m, int tag) {
  int i = mesh_region_index(m->region, m->nregion, tag);
  return i < 0 ? -1 : m->region[i].kind;
}

const char *mesh_region_name(const mesh *m, int tag) {
  int i = mesh_region_index(m->region, m->nregion, tag);
  return i < 0 ? "unknown" : m->region[i].name;
}

int mesh_boundary_kind(const mesh *m, int tag) {
  int i = mesh_boundary_index(m->boundary, m->nboundary, tag);
  return i < 0 ? -2 : m->boundary[i].kind;
}

const char *mesh_boundary_name(const mesh *m, int tag) {
  int i = mesh_boundary_index(m->boundary, m->nboundary, tag);
  return i < 0 ? "unknown" : m->boundary[i].name;
}

/* Room for entry n of a table of `size`-byte entries filled by this function only: the capacity is
 * the smallest power of two >= n, so it doubles whenever n reaches a power of two. */
static int mesh_table_grow(void **table, int n, size_t size) {
  if (n > 0 && (n & (n - 1))) return UTIL_OK; /* n is not a power of two: capacity left */
  void *p = util_realloc(*table, (size_t)(n > 0 ? 2 * n : 1), size);
  if (!p) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  *table = p;
  return UTIL_OK;
}

static int mesh_name_ok(const char *what, const char *name, int tag) {
  if (!name || !*name) return UTIL_ERROR(UTIL_ERR_INPUT, "%s tag %d: empty name", what, tag);
  if (strlen(name) >= MESH_NAME_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s name '%s' longer than %d characters", what, name, MESH_NAME_MAX - 1);
  return UTIL_OK;
}

int mesh_add_region(mesh *m, int tag, int kind, const char *name) {
  if (kind != MESH_KIND_FLUID && kind != MESH_KIND_SOLID)
    return UTIL_ERROR(UTIL_ERR_INPUT, "region '%s' (tag %d): bad kind %d", name, tag, kind);
  UTIL_CHECK(mesh_name_ok("region", name, tag));
  int i = mesh_region_index(m->region, m->nregion, tag);
  if (i >= 0) {
    if (m->region[i].kind != kind || strcmp(m->region[i].name, name) != 0)
      return UTIL_ERROR(UTIL_ERR_INPUT, "region tag %d already registered as '%s', cannot add '%s'", tag,
                        m->region[i].name, name);
    return UTIL_OK;
  }
  i = mesh_region_find(m->region, m->nregion, name);
  if (i >= 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "region name '%s' already registered with tag %d, cannot add tag %d", name,
                      m->region[i].tag, tag);
  UTIL_CHECK(mesh_table_grow((void **)&m->region, m->nregion, sizeof *m->region));
  mesh_region *r = &m->region[m->nregion++];
  memset(r, 0, sizeof *r);
  r->tag = tag;
  r->kind = kind;
  snprintf(r->name, sizeof r->name, "%s", name);
  return UTIL_OK;
}

int mesh_add_boundary(mesh *m, int tag, int kind, const char *name) {
  if (kind != MESH_KIND_NONE && kind != MESH_KIND_FLUID && kind != MESH_KIND_SOLID)
    return UTIL_ERROR(UTIL_ERR_INPUT, "boundary '%s' (tag %d): bad kind %d", name, tag, kind);
  if (tag <= MESH_FACE_NONE || tag == MESH_FACE_INTERFACE)
    return UTIL_ERROR(UTIL_ERR_INPUT, "boundary '%s': tag %d is reserved (%d = none, %d = the derived interface)",
                      name, tag, MESH_FACE_NONE, MESH_FACE_INTERFACE);
  UTIL_CHECK(mesh_name_ok("boundary", name, tag));
  int i = mesh_boundary_index(m->boundary, m->nboundary, tag);
  if (i >= 0) {
    mesh_boundary *b = &m->boundary[i];
    if (strcmp(b->name, name) != 0 || (kind != MESH_KIND_NONE && b->kind != MESH_KIND_NONE && b->kind != kind))
      return UTIL_ERROR(UTIL_ERR_INPUT, "boundary tag %d already registered as '%s', cannot add '%s'", tag, b->name,
                        name);
    if (kind != MESH_KIND_NONE) b->kind = kind;
    return UTIL_OK;
  }
  i = mesh_boundary_find(m->boundary, m->nboundary, name);
  if (i >= 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "boundary name '%s' already registered with tag %d, cannot add tag %d", name,
                      m->boundary[i].tag, tag);
  UTIL_CHECK(mesh_table_grow((void **)&m->boundary, m->nboundary, sizeof *m->boundary));
  mesh_boundary *b = &m->boundary[m->nboundary++];
  memset(b, 0, sizeof *b);
  b->tag = tag;
  b->kind = kind;
  snprintf(b->name, sizeof b->name, "%s", name);
  return UTIL_OK;
}

static const double *mesh_x(const mesh *m, int64_t v) { return m->xyz + 3 * v; }

/* 6 V = det[x1-x0, x2-x0, x3-x0] of 4 points. */
static double mesh_det4(const double *x0, const double *x1, const double *x2, const double *x3) {
  double a[3], b[3], c[3];
  for (int k = 0; k < 3; k++) {
    a[k] = x1[k] - x0[k];
    b[k] = x2[k] - x0[k];
    c[k] = x3[k] - x0[k];
  }
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

double mesh_tet_volume(const mesh *m, int64_t t) {
  const int64_t *v = m->tet + 4 * t;
  return mesh_det4(mesh_x(m, v[0]), mesh_x(m, v[1]), mesh_x(m, v[2]), mesh_x(m, v[3])) / 6.0;
}

/* Area vector n = (x1-x0) x (x2-x0) / 2 of a triangle; returns |n|. */
static double mesh_tri_normal(const double *x0, const double *x1, const double *x2, double n[3]) {
  double a[3], b[3];
  for (int k = 0; k < 3; k++) {
    a[k] = x1[k] - x0[k];
    b[k] = x2[k] - x0[k];
  }
  n[0] = 0.5 * (a[1] * b[2] - a[2] * b[1]);
  n[1] = 0.5 * (a[2] * b[0] - a[0] * b[2]);
  n[2] = 0.5 * (a[0] * b[1] - a[1] * b[0]);
  return sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

/* Squared lengths of the 6 edges of tet t; returns the largest. */
static double mesh_tet_edges2(const mesh *m, int64_t t, double l2[6]) {
  static const int e[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  const int64_t *v = m->tet + 4 * t;
  double lmax = 0;
  for (int i = 0; i < 6; i++) {
    const double *p = mesh_x(m, v[e[i][0]]), *q = mesh_x(m, v[e[i][1]]);
    double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    l2[i] = dx * dx + dy * dy + dz * dz;
    if (l2[i] > lmax) lmax = l2[i];
  }
  return lmax;
}

/* ---- face table ---------------------------------------------------------------------------- */
typedef struct {
  int64_t b, c; /* the two larger vertices of the sorted triple */
  int64_t tf;   /* 4 * tet + local face */
} mesh_fent;

typedef struct {
  int64_t nv;
  int64_t *start; /* nv+1: faces with smallest vertex a are e[start[a] .. start[a+1]) */
  mesh_fent *e;
} mesh_ftab;

static void mesh_sort3(int64_t v[3]) {
  int64_t t;
  if (v[0] > v[1]) { t = v[0]; v[0] = v[1]; v[1] = t; }
  if (v[1] > v[2]) { t = v[1]; v[1] = v[2]; v[2] = t; }
  if (v[0] > v[1]) { t = v[0]; v[0] = v[1]; v[1] = t; }
}

static void mesh_tet_face(const mesh *m, int64_t t, int f, int64_t v[3]) {
  for (int k = 0; k < 3; k++) v[k] = m->tet[4 * t + mesh_face_out[f][k]];
}

static int mesh_fent_cmp(const mesh_fent *x, const mesh_fent *y) {
  if (x->b != y->b) return x->b < y->b ? -1 : 1;
  if (x->c != y->c) return x->c < y->c ? -1 : 1;
  return (x->tf > y->tf) - (x->tf < y->tf);
}
static int mesh_fent_qcmp(const void *x, const void *y) { return mesh_fent_cmp(x, y); }

static void mesh_bucket_sort(mesh_fent *e, int64_t n) {
  if (n > 32) {
    qsort(e, (size_t)n, sizeof *e, mesh_fent_qcmp);
    return;
  }
  for (int64_t i = 1; i < n; i++) { /* insertion sort: buckets are small */
    mesh_fent x = e[i];
    int64_t j = i - 1;
    while (j >= 0 && mesh_fent_cmp(&e[j], &x) > 0) {
      e[j + 1] = e[j];
      j--;
    }
    e[j + 1] = x;
  }
}

static void mesh_ftab_free(mesh_ftab *ft) {
  free(ft->start);
  free(ft->e);
  ft->start = NULL;
  ft->e = NULL;
}

/* Vertex indices of tets and tagged faces in [0, nv). */
static int mesh_check_indices(const mesh *m) {
  for (int64_t t = 0; t < m->ntet; t++)
    for (int k = 0; k < 4; k++)
      if (m->tet[4 * t + k] < 0 || m->tet[4 * t + k] >= m->nv)
        return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld: vertex index %lld out of range [0, %lld)", (long long)t,
                          (long long)m->tet[4 * t + k], (long long)m->nv);
  for (int64_t i = 0; i < m->nface; i++)
    for (int k = 0; k < 3; k++)
      if (m->face[3 * i + k] < 0 || m->face[3 * i + k] >= m->nv)
        return UTIL_ERROR(UTIL_ERR_MESH, "face %lld: vertex index %lld out of range [0, %lld)", (long long)i,
                          (long long)m->face[3 * i + k], (long long)m->nv);
  return UTIL_OK;
}

static int mesh_ftab_build(const mesh *m, mesh_ftab *ft) {
  UTIL_CHECK(mesh_check_indices(m));
  ft->nv = m->nv;
  UTIL_CALLOC(ft->start, m->nv + 1);
  ft->e = util_malloc((size_t)(4 * m->ntet), sizeof *ft->e);
  if (!ft->e && m->ntet > 0) {
    mesh_ftab_free(ft);
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  int64_t v[3];
  for (int64_t t = 0; t < m->ntet; t++)
    for (int f = 0; f < 4; f++) {
      mesh_tet_face(m, t, f, v);
      mesh_sort3(v);
      ft->start[v[0] + 1]++;
    }
  for (int64_t a = 0; a < m->nv; a++) ft->start[a + 1] += ft->start[a];
  int64_t *fill = util_malloc((size_t)m->nv, sizeof *fill);
  if (!fill && m->nv > 0) {
    mesh_ftab_free(ft);
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  memcpy(fill, ft->start, (size_t)m->nv * sizeof *fill);
  for (int64_t t = 0; t < m->ntet; t++)
    for (int f = 0; f < 4; f++) {
      mesh_tet_face(m, t, f, v);
      mesh_sort3(v);
      ft->e[fill[v[0]]++] = (mesh_fent){v[1], v[2], 4 * t + f};
    }
  free(fill);
  for (int64_t a = 0; a < m->nv; a++) mesh_bucket_sort(ft->e + ft->start[a], ft->start[a + 1] - ft->start[a]);
  return UTIL_OK;
}

/* Entries matching the triangle v (any order): first index in *first, returns the count. */
static int64_t mesh_ftab_find(const mesh_ftab *ft, const int64_t v[3], int64_t *first) {
  int64_t s[3] = {v[0], v[1], v[2]};
  mesh_sort3(s);
  int64_t lo = ft->start[s[0]], hi = ft->start[s[0] + 1];
  while (lo < hi && (ft->e[lo].b != s[1] || ft->e[lo].c != s[2])) lo++;
  int64_t n = 0;
  while (lo + n < hi && ft->e[lo + n].b == s[1] && ft->e[lo + n].c == s[2]) n++;
  *first = lo;
  return n;
}

/* Length of the run of equal faces starting at entry i. */
static int64_t mesh_ftab_run(const mesh_ftab *ft, int64_t i, int64_t end) {
  int64_t n = 1;
  while (i + n < end && ft->e[i + n].b == ft->e[i].b && ft->e[i + n].c == ft->e[i].c) n++;
  return n;
}

/* 1 if (p0,p1,p2) is a cyclic rotation of (q0,q1,q2) (same vertex set assumed). */
static int mesh_same_orientation(const int64_t *p, const int64_t *q) {
  for (int r = 0; r < 3; r++)
    if (p[0] == q[r] && p[1] == q[(r + 1) % 3] && p[2] == q[(r + 2) % 3]) return 1;
  return 0;
}

static int mesh_is_interface_pair(const mesh *m, int64_t t0, int64_t t1, int64_t *tf_fluid, int64_t *tf_solid,
                                  int *is_iface) {
  int k0 = mesh_region_kind(m, m->tet_region[t0]), k1 = mesh_region_kind(m, m->tet_region[t1]);
  if (k0 < 0 || k1 < 0) {
    int64_t t = k0 < 0 ? t0 : t1;
    return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld: region tag %d is not in the region table", (long long)t,
                      m->tet_region[t]);
  }
  *is_iface = k0 != k1;
  *tf_fluid = k0 == MESH_KIND_FLUID ? t0 : t1;
  *tf_solid = k0 == MESH_KIND_FLUID ? t1 : t0;
  return UTIL_OK;
}

/* ---- interface ----------------------------------------------------------------------------- */
/* A face with this tag turns the Gamma vertices on it into ring vertices: the legacy end sections and
 * every named group (a group touching Gamma is an end section; the outer wall never touches Gamma). */
static int mesh_tag_makes_ring(int tag) {
  return (tag >= MESH_FACE_INLET && tag <= MESH_FACE_WALL_OUTLET) || tag >= MESH_FACE_NAMED;
}

static int mesh_ring_flags(mesh *m) {
  UTIL_CALLOC(m->ring, m->nv > 0 ? m->nv : 1);
  char *gamma = util_calloc((size_t)(m->nv > 0 ? m->nv : 1), 1);
  if (!gamma) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int64_t i = 0; i < 3 * m->niface; i++) gamma[m->iface[i]] = 1;
  for (int64_t i = 0; i < m->nface; i++) {
    if (!mesh_tag_makes_ring(m->face_tag[i])) continue;
    for (int k = 0; k < 3; k++)
      if (gamma[m->face[3 * i + k]]) m->ring[m->face[3 * i + k]] = 1;
  }
  free(gamma);
  return UTIL_OK;
}

/* ---- boundary classification ------------------------------------------------------------------ */
static long long mesh_face_label(const int64_t *labels, int64_t i) { return (long long)(labels ? labels[i] : i); }

/* Register the legacy tags used by faces but missing from the table, in increasing tag order. */
static int mesh_register_legacy_faces(mesh *m) {
  int used[MESH_FACE_OUTER + 1] = {0};
  for (int64_t i = 0; i < m->nface; i++)
    if (m->face_tag[i] >= MESH_FACE_INLET && m->face_tag[i] <= MESH_FACE_OUTER) used[m->face_tag[i]] = 1;
  for (int t = MESH_FACE_INLET; t <= MESH_FACE_OUTER; t++)
    if (used[t] && mesh_boundary_index(m->boundary, m->nboundary, t) < 0)
      UTIL_CHECK(mesh_add_boundary(m, t, MESH_KIND_NONE, mesh_face_legacy_name(t)));
  return UTIL_OK;
}

/* Sorted (tag, table index) pairs for binary search. */
static int mesh_pair_cmp(const void *a, const void *b) {
  const int *x = a, *y = b;
  return (x[0] > y[0]) - (x[0] < y[0]);
}

static int mesh_tag_lookup(const int *pairs, int n, int tag) {
  int lo = 0, hi = n - 1;
  while (lo <= hi) {
    int mid = lo + (hi - lo) / 2;
    if (pairs[2 * mid] == tag) return pairs[2 * mid + 1];
    if (pairs[2 * mid] < tag) lo = mid + 1;
    else hi = mid - 1;
  }
  return -1;
}

/* Kind of the only tet owning tagged face i; MESH_KIND_NONE if it is not a face of exactly one tet
 * (mesh_orient_faces and mesh_check report that) or the tet's region is unknown. */
static int mesh_face_owner_kind(const mesh *m, const mesh_ftab *ft, int64_t i, int64_t *tet) {
  int64_t e;
  if (mesh_ftab_find(ft, m->face + 3 * i, &e) != 1) return MESH_KIND_NONE;
  *tet = ft->e[e].tf / 4;
  int k = mesh_region_kind(m, m->tet_region[*tet]);
  return k < 0 ? MESH_KIND_NONE : k;
}

static const char *mesh_kind_word(int kind) { return kind == MESH_KIND_FLUID ? "fluid" : "solid"; }

/* The error for group b whose face i (on tet t) contradicts the kind set by face `first` (on tet t0). */
static int mesh_mixed_group(const mesh *m, const mesh_boundary *b, const int64_t *labels, int64_t i, int64_t t,
                            int64_t first, int64_t t0) {
  const char *word = labels ? "element" : "face";
  int k = mesh_region_kind(m, m->tet_region[t]);
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "boundary group '%s' (face tag %d): %s %lld: triangle on a %s tet (region '%s'), but %s %lld of "
                    "the same group lies on a %s tet (region '%s'); allowed: a group of fluid faces only or of "
                    "solid faces only (split the group)",
                    b->name, b->tag, word, mesh_face_label(labels, i), mesh_kind_word(k),
                    mesh_region_name(m, m->tet_region[t]), word, mesh_face_label(labels, first),
                    mesh_kind_word(1 - k), mesh_region_name(m, m->tet_region[t0]));
}

/* Per table entry: count, first classified face (its tet) and kind; checks as in mesh.h. */
static int mesh_classify_faces(mesh *m, const mesh_ftab *ft, const int64_t *labels, const int *pairs,
                               int64_t *first) {
  int *kind = util_malloc((size_t)m->nboundary + 1, sizeof *kind);
  if (!kind) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int b = 0; b < m->nboundary; b++) kind[b] = MESH_KIND_NONE, first[2 * b] = -1, m->boundary[b].nface = 0;
  int st = UTIL_OK;
  for (int64_t i = 0; i < m->nface && !st; i++) {
    int b = mesh_tag_lookup(pairs, m->nboundary, m->face_tag[i]);
    if (b < 0) {
      st = UTIL_ERROR(UTIL_ERR_MESH, "face %lld: tag %d is neither a legacy face tag (%d..%d) nor in the boundary "
                      "table (%d groups)", mesh_face_label(labels, i), m->face_tag[i], MESH_FACE_INLET,
                      MESH_FACE_OUTER, m->nboundary);
      break;
    }
    m->boundary[b].nface++;
    int64_t t = -1;
    int k = mesh_face_owner_kind(m, ft, i, &t);
    if (k == MESH_KIND_NONE) continue;
    if (kind[b] == MESH_KIND_NONE) kind[b] = k, first[2 * b] = i, first[2 * b + 1] = t;
    else if (k != kind[b]) st = mesh_mixed_group(m, &m->boundary[b], labels, i, t, first[2 * b], first[2 * b + 1]);
  }
  for (int b = 0; b < m->nboundary && !st; b++) {
    mesh_boundary *e = &m->boundary[b];
    if (kind[b] != MESH_KIND_NONE && e->kind != MESH_KIND_NONE && e->kind != kind[b])
      st = UTIL_ERROR(UTIL_ERR_INPUT, "boundary group '%s' (face tag %d) is registered as %s faces but its "
                      "triangles lie on %s tets (%s %lld)", e->name, e->tag, mesh_kind_word(e->kind),
                      mesh_kind_word(kind[b]), labels ? "element" : "face", mesh_face_label(labels, first[2 * b]));
    else if (kind[b] != MESH_KIND_NONE)
      e->kind = kind[b];
  }
  free(kind);
  return st;
}

static int mesh_classify_with(mesh *m, const mesh_ftab *ft, const int64_t *labels) {
  UTIL_CHECK(mesh_register_legacy_faces(m));
  int *pairs = util_malloc((size_t)(2 * m->nboundary + 2), sizeof *pairs);
  int64_t *first = util_malloc((size_t)(2 * m->nboundary + 2), sizeof *first);
  int st = pairs && first ? UTIL_OK : util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int b = 0; b < m->nboundary && !st; b++) pairs[2 * b] = m->boundary[b].tag, pairs[2 * b + 1] = b;
  if (!st) qsort(pairs, (size_t)m->nboundary, 2 * sizeof *pairs, mesh_pair_cmp);
  if (!st) st = mesh_classify_faces(m, ft, labels, pairs, first);
  free(pairs);
  free(first);
  return st;
}

int mesh_classify_boundaries(mesh *m, const int64_t *labels) {
  mesh_ftab ft = {0};
  UTIL_CHECK(mesh_ftab_build(m, &ft));
  int st = mesh_classify_with(m, &ft, labels);
  mesh_ftab_free(&ft);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Scan the face table; on pass 1 count the interface faces, on pass 2 (m->iface allocated) fill them. */
static int mesh_scan_interface(mesh *m, const mesh_ftab *ft, int64_t *count) {
  int64_t n = 0;
  for (int64_t a = 0; a < m->nv; a++) {
    int64_t end = ft->start[a + 1];
    for (int64_t i = ft->start[a]; i < end;) {
      int64_t run = mesh_ftab_run(ft, i, end);
      if (run > 2)
        return UTIL_ERROR(UTIL_ERR_MESH, "face (%lld %lld %lld) is shared by %lld tets (tets %lld, %lld, %lld)",
                          (long long)a, (long long)ft->e[i].b, (long long)ft->e[i].c, (long long)run,
                          (long long)(ft->e[i].tf / 4), (long long)(ft->e[i + 1].tf / 4),
                          (long long)(ft->e[i + 2].tf / 4));
      if (run == 2) {
        int64_t tfl, tso;
        int is_iface;
        int64_t tf0 = ft->e[i].tf, tf1 = ft->e[i + 1].tf;
        UTIL_CHECK(mesh_is_interface_pair(m, tf0 / 4, tf1 / 4, &tfl, &tso, &is_iface));
        if (is_iface && m->iface) {
          int64_t tff = tfl == tf0 / 4 ? tf0 : tf1; /* the fluid tet's face: its outward normal */
          mesh_tet_face(m, tff / 4, (int)(tff % 4), m->iface + 3 * n);
          m->iface_tet[2 * n] = tfl;
          m->iface_tet[2 * n + 1] = tso;
        }
        n += is_iface;
      }
      i += run;
    }
  }
  *count = n;
  return UTIL_OK;
}

int mesh_derive_interface(mesh *m) {
  free(m->iface);
  free(m->iface_tet);
  free(m->ring);
  m->iface = NULL;
  m->iface_tet = NULL;
  m->ring = NULL;
  m->niface = 0;
  mesh_ftab ft = {0};
  UTIL_CHECK(mesh_ftab_build(m, &ft));
  int64_t n = 0;
  int st;
  UTIL_CHECK_GOTO(st, mesh_scan_interface(m, &ft, &n), done);
  m->iface = util_malloc((size_t)(3 * (n > 0 ? n : 1)), sizeof *m->iface);
  m->iface_tet = util_malloc((size_t)(2 * (n > 0 ? n : 1)), sizeof *m->iface_tet);
  if (!m->iface || !m->iface_tet) {
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    goto done;
  }
  UTIL_CHECK_GOTO(st, mesh_scan_interface(m, &ft, &n), done);
  m->niface = n;
  UTIL_CHECK_GOTO(st, mesh_ring_flags(m), done);
  UTIL_CHECK_GOTO(st, mesh_classify_with(m, &ft, NULL), done);
done:
  mesh_ftab_free(&ft);
  return st;
}

/* ---- face orientation ---------------------------------------------------------------------- */

/* Owning entry of tagged face i: must be a face of exactly one tet. */
static int mesh_face_owner(const mesh *m, const mesh_ftab *ft, int64_t i, const int64_t *labels, int64_t *entry) {
  const int64_t *v = m->face + 3 * i;
  int64_t n = mesh_ftab_find(ft, v, entry);
  if (n == 0)
    return UTIL_ERROR(UTIL_ERR_MESH, "face %lld (vertices %lld %lld %lld, tag %d) is not a face of any tet",
                      mesh_face_label(labels, i), (long long)v[0], (long long)v[1], (long long)v[2], m->face_tag[i]);
  if (n > 1)
    return UTIL_ERROR(UTIL_ERR_MESH,
                      "face %lld (vertices %lld %lld %lld, tag %d) is interior (shared by tets %lld and %lld), "
                      "not a boundary face",
                      mesh_face_label(labels, i), (long long)v[0], (long long)v[1], (long long)v[2], m->face_tag[i],
                      (long long)(ft->e[*entry].tf / 4), (long long)(ft->e[*entry + 1].tf / 4));
  return UTIL_OK;
}

int mesh_orient_faces(mesh *m, const int64_t *labels) {
  mesh_ftab ft = {0};
  UTIL_CHECK(mesh_ftab_build(m, &ft));
  int st = UTIL_OK;
  for (int64_t i = 0; i < m->nface; i++) {
    int64_t e, out[3], *v = m->face + 3 * i;
    UTIL_CHECK_GOTO(st, mesh_face_owner(m, &ft, i, labels, &e), done);
    mesh_tet_face(m, ft.e[e].tf / 4, (int)(ft.e[e].tf % 4), out);
    if (!mesh_same_orientation(v, out)) {
      int64_t tmp = v[1];
      v[1] = v[2];
      v[2] = tmp;
    }
  }
done:
  mesh_ftab_free(&ft);
  return st;
}

/* ---- check ---------------------------------------------------------------------------------- */
/* Face tags: in the boundary table if there is one, else the legacy tags 1..5. */
static int mesh_check_face_tags(const mesh *m) {
  if (m->nboundary == 0) {
    for (int64_t i = 0; i < m->nface; i++)
      if (m->face_tag[i] < MESH_FACE_INLET || m->face_tag[i] > MESH_FACE_OUTER)
        return UTIL_ERROR(UTIL_ERR_MESH, "face %lld: bad tag %d (boundary tags are %d..%d)", (long long)i,
                          m->face_tag[i], MESH_FACE_INLET, MESH_FACE_OUTER);
    return UTIL_OK;
  }
  int *pairs;
  UTIL_ALLOC(pairs, 2 * m->nboundary);
  for (int b = 0; b < m->nboundary; b++) pairs[2 * b] = m->boundary[b].tag, pairs[2 * b + 1] = b;
  qsort(pairs, (size_t)m->nboundary, 2 * sizeof *pairs, mesh_pair_cmp);
  int st = UTIL_OK;
  for (int64_t i = 0; i < m->nface && !st; i++)
    if (mesh_tag_lookup(pairs, m->nboundary, m->face_tag[i]) < 0)
      st = UTIL_ERROR(UTIL_ERR_MESH, "face %lld: tag %d is not in the boundary table (%d groups)", (long long)i,
                      m->face_tag[i], m->nboundary);
  free(pairs);
  return st;
}

static int mesh_check_arrays(const mesh *m) {
  if (m->nv <= 0 || m->ntet <= 0 || !m->xyz || !m->tet || !m->tet_region)
    return UTIL_ERROR(UTIL_ERR_MESH, "empty mesh (%lld vertices, %lld tets)", (long long)m->nv, (long long)m->ntet);
  if (m->nface < 0 || (m->nface > 0 && (!m->face || !m->face_tag)))
    return UTIL_ERROR(UTIL_ERR_MESH, "mesh has %lld faces but no face arrays", (long long)m->nface);
  for (int64_t t = 0; t < m->ntet; t++)
    if (mesh_region_kind(m, m->tet_region[t]) < 0)
      return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld: region tag %d is not in the region table", (long long)t,
                        m->tet_region[t]);
  UTIL_CHECK(mesh_check_face_tags(m));
  return mesh_check_indices(m);
}

/* Positive orientation: 6V > MESH_VOLUME_RTOL * lmax^3 (relative to the tet's own size). */
static int mesh_check_volumes(const mesh *m) {
  for (int64_t t = 0; t < m->ntet; t++) {
    double l2[6], lmax = sqrt(mesh_tet_edges2(m, t, l2));
    double vol = mesh_tet_volume(m, t);
    if (!(6.0 * vol > MESH_VOLUME_RTOL * lmax * lmax * lmax)) {
      const int64_t *v = m->tet + 4 * t;
      return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld (vertices %lld %lld %lld %lld): %s volume %.3e (longest edge %.3e)",
                        (long long)t, (long long)v[0], (long long)v[1], (long long)v[2], (long long)v[3],
                        vol < 0 ? "negative" : "zero", vol, lmax);
    }
  }
  return UTIL_OK;
}

/* Tagged faces: boundary faces of exactly one tet, oriented outward, not duplicated; mark[] the entries. */
static int mesh_check_tagged(const mesh *m, const mesh_ftab *ft, char *mark) {
  for (int64_t i = 0; i < m->nface; i++) {
    int64_t e, out[3];
    const int64_t *v = m->face + 3 * i;
    UTIL_CHECK(mesh_face_owner(m, ft, i, NULL, &e));
    if (mark[e])
      return UTIL_ERROR(UTIL_ERR_MESH, "face %lld (vertices %lld %lld %lld) is tagged twice", (long long)i,
                        (long long)v[0], (long long)v[1], (long long)v[2]);
    mark[e] = 1;
    mesh_tet_face(m, ft->e[e].tf / 4, (int)(ft->e[e].tf % 4), out);
    if (!mesh_same_orientation(v, out))
      return UTIL_ERROR(UTIL_ERR_MESH, "face %lld (vertices %lld %lld %lld, tag %d) points into tet %lld", (long long)i,
                        (long long)v[0], (long long)v[1], (long long)v[2], m->face_tag[i],
                        (long long)(ft->e[e].tf / 4));
  }
  return UTIL_OK;
}

/* Conformity: faces shared by <= 2 tets; faces of one tet are tagged; count fluid-solid faces. */
static int mesh_check_conformity(const mesh *m, const mesh_ftab *ft, const char *mark, int64_t *niface) {
  int64_t n = 0;
  for (int64_t a = 0; a < m->nv; a++) {
    int64_t end = ft->start[a + 1];
    for (int64_t i = ft->start[a]; i < end;) {
      int64_t run = mesh_ftab_run(ft, i, end);
      int64_t t0 = ft->e[i].tf / 4;
      if (run > 2)
        return UTIL_ERROR(UTIL_ERR_MESH, "face (%lld %lld %lld) of tet %lld is shared by %lld tets", (long long)a,
                          (long long)ft->e[i].b, (long long)ft->e[i].c, (long long)t0, (long long)run);
      if (run == 1 && !mark[i]) { /* an input error: the file lacks a face group (docs/mesh.md "Gmsh reader") */
        int64_t fv[3] = {a, ft->e[i].b, ft->e[i].c};
        double x[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++)
          for (int d = 0; d < 3; d++) x[d] += m->xyz[3 * fv[k] + d] / 3.0;
        return UTIL_ERROR(UTIL_ERR_INPUT,
                          "tet %lld: the boundary triangle at (%.6g, %.6g, %.6g) cm (vertices %lld %lld %lld, 0-based) "
                          "belongs to no face group; likely cause: a surface without a physical group in the .geo "
                          "(Gmsh writes only the triangles of surfaces in a Physical Surface), else a hole or a "
                          "non-conforming mesh; allowed: every boundary triangle in one physical surface",
                          (long long)t0, x[0], x[1], x[2], (long long)fv[0], (long long)fv[1], (long long)fv[2]);
      }
      if (run == 2) {
        int64_t tf, ts;
        int is_iface;
        UTIL_CHECK(mesh_is_interface_pair(m, t0, ft->e[i + 1].tf / 4, &tf, &ts, &is_iface));
        n += is_iface;
      }
      i += run;
    }
  }
  *niface = n;
  return UTIL_OK;
}

static int mesh_check_interface(const mesh *m, int64_t count) {
  if (m->niface != count)
    return UTIL_ERROR(UTIL_ERR_MESH, "mesh has %lld fluid-solid faces but %lld interface faces "
                      "(call mesh_derive_interface)", (long long)count, (long long)m->niface);
  for (int64_t i = 0; i < m->niface; i++) {
    int64_t tf = m->iface_tet[2 * i], ts = m->iface_tet[2 * i + 1];
    if (tf < 0 || tf >= m->ntet || ts < 0 || ts >= m->ntet ||
        mesh_region_kind(m, m->tet_region[tf]) != MESH_KIND_FLUID ||
        mesh_region_kind(m, m->tet_region[ts]) != MESH_KIND_SOLID)
      return UTIL_ERROR(UTIL_ERR_MESH, "interface face %lld: bad (fluid, solid) tets (%lld, %lld)", (long long)i,
                        (long long)tf, (long long)ts);
  }
  return UTIL_OK;
}

/* FNV-1a 64 of n bytes continuing the hash h (mesh_fingerprint). */
static uint64_t mesh_fnv1a(uint64_t h, const void *data, size_t n) {
  const unsigned char *p = data;
  for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

/* The restart fingerprint (mesh.h; docs/checkpoint-format.md): the byte sequence fsi/problem.c hashed with
 * io_ckpt_hash before it moved here, so fingerprints of existing checkpoints stay valid. */
uint64_t mesh_fingerprint(const mesh *m) {
  uint64_t h = mesh_fnv1a(14695981039346656037ULL, &m->nv, sizeof m->nv);
  h = mesh_fnv1a(h, m->xyz, sizeof(double) * 3 * (size_t)m->nv);
  h = mesh_fnv1a(h, &m->ntet, sizeof m->ntet);
  h = mesh_fnv1a(h, m->tet, sizeof(int64_t) * 4 * (size_t)m->ntet);
  h = mesh_fnv1a(h, m->tet_region, sizeof(int) * (size_t)m->ntet);
  h = mesh_fnv1a(h, &m->nface, sizeof m->nface);
  h = mesh_fnv1a(h, m->face, sizeof(int64_t) * 3 * (size_t)m->nface);
  return mesh_fnv1a(h, m->face_tag, sizeof(int) * (size_t)m->nface);
}

int mesh_check(const mesh *m) {
  UTIL_CHECK(mesh_check_arrays(m));
  UTIL_CHECK(mesh_check_volumes(m));
  mesh_ftab ft = {0};
  UTIL_CHECK(mesh_ftab_build(m, &ft));
  int st;
  int64_t count = 0;
  char *mark = util_calloc((size_t)(4 * m->ntet), 1);
  if (!mark) {
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    goto done;
  }
  UTIL_CHECK_GOTO(st, mesh_check_tagged(m, &ft, mark), done);
  UTIL_CHECK_GOTO(st, mesh_check_conformity(m, &ft, mark, &count), done);
  UTIL_CHECK_GOTO(st, mesh_check_interface(m, count), done);
done:
  free(mark);
  mesh_ftab_free(&ft);
  return st;
}

/* ---- statistics ---------------------------------------------------------------------------- */
/* Shape quality q = 6 sqrt(2) V / l_rms^3, l_rms^2 = mean of the 6 squared edge lengths; q = 1 for
 * the regular tet (V = a^3 / (6 sqrt 2)), q -> 0 for degenerate tets. */
static double mesh_tet_quality(const mesh *m, int64_t t, double *lmin2, double *lmax2) {
  double l2[6], s = 0;
  *lmax2 = mesh_tet_edges2(m, t, l2);
  *lmin2 = l2[0];
  for (int i = 0; i < 6; i++) {
    s += l2[i];
    if (l2[i] < *lmin2) *lmin2 = l2[i];
  }
  double lrms = sqrt(s / 6.0);
  return 6.0 * sqrt(2.0) * mesh_tet_volume(m, t) / (lrms * lrms * lrms);
}

int mesh_compute_stats(const mesh *m, mesh_stats *s) {
  memset(s, 0, sizeof *s);
  s->nv = m->nv;
  s->ntet = m->ntet;
  s->niface = m->niface;
  s->quality_min = m->ntet > 0 ? INFINITY : 0;
  s->hmin = m->ntet > 0 ? INFINITY : 0;
  for (int64_t t = 0; t < m->ntet; t++) {
    int ri = mesh_region_index(m->region, m->nregion, m->tet_region[t]);
    if (ri < 0)
      return UTIL_ERROR(UTIL_ERR_MESH, "tet %lld: region tag %d is not in the region table", (long long)t,
                        m->tet_region[t]);
    if (m->region[ri].kind == MESH_KIND_FLUID) s->ntet_fluid++;
    else s->ntet_solid++;
    if (ri < MESH_STATS_NREGION) s->volume_region[ri] += mesh_tet_volume(m, t);
    double lmin2, lmax2, q = mesh_tet_quality(m, t, &lmin2, &lmax2);
    s->quality_min = fmin(s->quality_min, q);
    s->quality_max = fmax(s->quality_max, q);
    s->hmin = fmin(s->hmin, sqrt(lmin2));
    s->hmax = fmax(s->hmax, sqrt(lmax2));
  }
  double n[3];
  for (int64_t i = 0; i < m->nface; i++) {
    int tag = m->face_tag[i];
    if (tag < 0) return UTIL_ERROR(UTIL_ERR_MESH, "face %lld: bad tag %d", (long long)i, tag);
    if (tag >= MESH_FACE_NTAGS) continue; /* named group: mesh_boundary_area */
    const int64_t *v = m->face + 3 * i;
    s->nface_tag[tag]++;
    s->area_tag[tag] += mesh_tri_normal(mesh_x(m, v[0]), mesh_x(m, v[1]), mesh_x(m, v[2]), n);
  }
  for (int64_t i = 0; i < m->niface; i++) {
    const int64_t *v = m->iface + 3 * i;
    s->nface_tag[MESH_FACE_INTERFACE]++;
    s->area_tag[MESH_FACE_INTERFACE] += mesh_tri_normal(mesh_x(m, v[0]), mesh_x(m, v[1]), mesh_x(m, v[2]), n);
  }
  for (int64_t v = 0; m->ring && v < m->nv; v++) s->nring += m->ring[v] != 0;
  return UTIL_OK;
}

double mesh_region_volume(const mesh *m, int tag) {
  double v = 0;
  for (int64_t t = 0; t < m->ntet; t++)
    if (m->tet_region[t] == tag) v += mesh_tet_volume(m, t);
  return v;
}

double mesh_boundary_area(const mesh *m, int tag) {
  double a = 0, n[3];
  for (int64_t i = 0; i < m->nface; i++)
    if (m->face_tag[i] == tag) {
      const int64_t *v = m->face + 3 * i;
      a += mesh_tri_normal(mesh_x(m, v[0]), mesh_x(m, v[1]), mesh_x(m, v[2]), n);
    }
  return a;
}

/* One line per boundary group (the table; the legacy tags when the mesh has no table). */
static void mesh_print_boundaries(const mesh *m, const mesh_stats *s) {
  for (int i = 0; i < m->nboundary; i++) {
    const mesh_boundary *b = &m->boundary[i];
    util_log(UTIL_LOG_INFO, "  faces  %-11s (tag %2d, %s): %8lld triangles, area %.6e", b->name, b->tag,
             b->kind == MESH_KIND_FLUID ? "fluid" : b->kind == MESH_KIND_SOLID ? "solid" : "?", (long long)b->nface,
             mesh_boundary_area(m, b->tag));
  }
  for (int t = MESH_FACE_INLET; m->nboundary == 0 && t <= MESH_FACE_OUTER; t++)
    util_log(UTIL_LOG_INFO, "  faces  %-11s: %8lld triangles, area %.6e", mesh_face_legacy_name(t),
             (long long)s->nface_tag[t], s->area_tag[t]);
  util_log(UTIL_LOG_INFO, "  faces  %-11s: %8lld triangles, area %.6e", "interface",
           (long long)s->nface_tag[MESH_FACE_INTERFACE], s->area_tag[MESH_FACE_INTERFACE]);
}

void mesh_print_stats(const mesh *m, const mesh_stats *s) {
  util_log(UTIL_LOG_INFO, "mesh: %lld vertices, %lld tets (%lld fluid, %lld solid), %lld interface faces, %lld ring vertices",
           (long long)s->nv, (long long)s->ntet, (long long)s->ntet_fluid, (long long)s->ntet_solid,
           (long long)s->niface, (long long)s->nring);
  for (int i = 0; i < m->nregion; i++)
    util_log(UTIL_LOG_INFO, "  region %-10s (tag %2d, %s): volume %.6e", m->region[i].name, m->region[i].tag,
             m->region[i].kind == MESH_KIND_FLUID ? "fluid" : "solid",
             i < MESH_STATS_NREGION ? s->volume_region[i] : mesh_region_volume(m, m->region[i].tag));
  mesh_print_boundaries(m, s);
  util_log(UTIL_LOG_INFO, "  quality (6 sqrt2 V / l_rms^3) min %.4f max %.4f; edge length min %.4e max %.4e",
           s->quality_min, s->quality_max, s->hmin, s->hmax);
}
