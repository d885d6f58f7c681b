/* dof + partition tests (1 and 2 ranks) on two meshes: a hand-built two-region box (Kuhn split of a
 * 4x4xnz hex grid, fluid core 2x2, wall around it) and a small two-layer tube (mesh_tube_create).
 * Every expected count is computed independently of dof: edges with a hash set (checked by Euler's
 * formula), Gamma from the mesh module's own interface (mesh_derive_interface), ring nodes by
 * coordinates (z = 0 or z = L). Each mesh is distributed three ways (everything on rank 0, METIS,
 * block) and the global counts and graph sizes must agree between them. */
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dof/dof.h"
#include "fe/fe.h"
#include "la/la.h"
#include "mesh/mesh.h"
#include "partition/partition.h"
#include "util/util.h"
#include "test_must.h"

static int fails = 0;
#define EXPECT(c)                                                                            \
  do {                                                                                       \
    if (!(c)) {                                                                              \
      fprintf(stderr, "[rank %d] FAIL %s:%d: %s\n", util_rank(), __FILE__, __LINE__, #c);    \
      fails++;                                                                               \
    }                                                                                        \
  } while (0)
#define OK(call)                                                                             \
  do {                                                                                       \
    int st_ = (call);                                                                        \
    if (st_) {                                                                               \
      fprintf(stderr, "[rank %d] FAIL %s:%d: %s -> %s\n", util_rank(), __FILE__, __LINE__, #call, \
              util_error_message());                                                         \
      MPI_Abort(MPI_COMM_WORLD, 2);                                                          \
    }                                                                                        \
  } while (0)

/* ---------------- independent counting helpers (rank 0, global mesh) ---------------- */

/* open-addressing hash set of vertex pairs */
typedef struct {
  uint64_t *key;
  size_t cap, n;
} pairset;
static void ps_init(pairset *s, size_t hint) {
  s->cap = 16;
  while (s->cap < 2 * hint) s->cap *= 2;
  s->key = calloc(s->cap, sizeof *s->key);
  s->n = 0;
}
static void ps_add(pairset *s, int64_t a, int64_t b) {
  if (a > b) { int64_t t = a; a = b; b = t; }
  uint64_t k = ((uint64_t)a << 32 | (uint64_t)b) + 1;
  size_t h = (size_t)((k * 0x9E3779B97F4A7C15ull) >> 17) & (s->cap - 1);
  while (s->key[h] && s->key[h] != k) h = (h + 1) & (s->cap - 1);
  if (!s->key[h]) s->key[h] = k, s->n++;
}
static int ps_has(const pairset *s, int64_t a, int64_t b) {
  if (a > b) { int64_t t = a; a = b; b = t; }
  uint64_t k = ((uint64_t)a << 32 | (uint64_t)b) + 1;
  size_t h = (size_t)((k * 0x9E3779B97F4A7C15ull) >> 17) & (s->cap - 1);
  while (s->key[h] && s->key[h] != k) h = (h + 1) & (s->cap - 1);
  return s->key[h] == k;
}

static const int tet_e[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};

/* distinct P2 nodes (vertices + edges) of the tets of one kind (kind -1: all) */
static int64_t count_p2(const mesh *m, int kind, int64_t *ne_out) {
  char *mark = calloc((size_t)m->nv, 1);
  pairset s;
  ps_init(&s, 7 * (size_t)m->ntet);
  int64_t nvk = 0;
  for (int64_t t = 0; t < m->ntet; t++) {
    if (kind >= 0 && mesh_region_kind(m, m->tet_region[t]) != kind) continue;
    const int64_t *v = m->tet + 4 * t;
    for (int i = 0; i < 4; i++) nvk += !mark[v[i]], mark[v[i]] = 1;
    for (int e = 0; e < 6; e++) ps_add(&s, v[tet_e[e][0]], v[tet_e[e][1]]);
  }
  if (ne_out) *ne_out = (int64_t)s.n;
  int64_t r = nvk + (int64_t)s.n;
  free(mark), free(s.key);
  return r;
}

typedef struct {
  int64_t nv, ne, ntet, nface, niface, p2_fluid, p2_solid, p1_fluid, gamma_p2, ring_p2;
} expect_counts;

/* Gamma P2 nodes from the mesh module's interface triangles; ring nodes: those at z = 0 or z = L. */
static void count_gamma(const mesh *m, double L, int64_t *ngamma, int64_t *nring) {
  char *mark = calloc((size_t)m->nv, 1);
  pairset s;
  ps_init(&s, 3 * (size_t)m->niface + 1);
  *ngamma = *nring = 0;
  for (int64_t f = 0; f < m->niface; f++) {
    const int64_t *v = m->iface + 3 * f;
    for (int i = 0; i < 3; i++) {
      if (!mark[v[i]]) {
        double z = m->xyz[3 * v[i] + 2];
        (*ngamma)++, *nring += fabs(z) < 1e-12 || fabs(z - L) < 1e-12;
      }
      mark[v[i]] = 1;
      int64_t a = v[i], b = v[(i + 1) % 3];
      if (!ps_has(&s, a, b)) {
        double z = 0.5 * (m->xyz[3 * a + 2] + m->xyz[3 * b + 2]);
        (*ngamma)++, *nring += fabs(z) < 1e-12 || fabs(z - L) < 1e-12;
        ps_add(&s, a, b);
      }
    }
  }
  free(mark), free(s.key);
}

static void compute_expect(const mesh *m, double L, expect_counts *e) {
  memset(e, 0, sizeof *e);
  e->nv = m->nv, e->ntet = m->ntet, e->niface = m->niface;
  for (int64_t f = 0; f < m->nface; f++) e->nface += m->face_tag[f] != MESH_FACE_INTERFACE;
  int64_t nvall = count_p2(m, -1, &e->ne) - e->ne;
  /* Euler for a ball: V - E + F - T = 1, F = (4T + boundary faces)/2 (every exterior face is tagged) */
  int64_t F = (4 * m->ntet + e->nface) / 2;
  EXPECT(nvall == m->nv);
  EXPECT(m->nv - e->ne + F - m->ntet == 1);
  e->p2_fluid = count_p2(m, MESH_KIND_FLUID, NULL);
  e->p2_solid = count_p2(m, MESH_KIND_SOLID, NULL);
  int64_t nef;
  e->p1_fluid = e->p2_fluid - (count_p2(m, MESH_KIND_FLUID, &nef), nef);
  count_gamma(m, L, &e->gamma_p2, &e->ring_p2);
}

/* ---------------- the hand-built box mesh ---------------- */

/* [0,1]^2 x [0,L], n x n x nz hexes split into 6 Kuhn tets each; fluid where 1 <= i,j <= n-2. */
static void box_mesh(int n, int nz, double L, mesh *m) {
  memset(m, 0, sizeof *m);
  OK(mesh_add_region(m, MESH_REGION_FLUID, MESH_KIND_FLUID, "fluid"));
  OK(mesh_add_region(m, MESH_REGION_WALL, MESH_KIND_SOLID, "wall0"));
  int64_t nx = n + 1, nzv = nz + 1;
  m->nv = nx * nx * nzv;
  m->xyz = malloc(3 * (size_t)m->nv * sizeof(double));
#define VID(i, j, k) ((int64_t)(i) + nx * ((int64_t)(j) + nx * (int64_t)(k)))
  for (int k = 0; k <= nz; k++)
    for (int j = 0; j <= n; j++)
      for (int i = 0; i <= n; i++) {
        double *x = m->xyz + 3 * VID(i, j, k);
        x[0] = (double)i / n, x[1] = (double)j / n, x[2] = L * k / nz;
      }
  m->ntet = 6 * (int64_t)n * n * nz;
  m->tet = malloc(4 * (size_t)m->ntet * sizeof(int64_t));
  m->tet_region = malloc((size_t)m->ntet * sizeof(int));
  static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  int64_t t = 0;
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++)
        for (int p = 0; p < 6; p++, t++) {
          int c[3] = {i, j, k};
          int64_t *v = m->tet + 4 * t;
          v[0] = VID(c[0], c[1], c[2]);
          for (int s = 0; s < 3; s++) {
            c[perm[p][s]]++;
            v[s + 1] = VID(c[0], c[1], c[2]);
          }
          m->tet_region[t] = (i >= 1 && i <= n - 2 && j >= 1 && j <= n - 2) ? MESH_REGION_FLUID : MESH_REGION_WALL;
          if (mesh_tet_volume(m, t) < 0) { int64_t s = v[2]; v[2] = v[3]; v[3] = s; }
        }
  /* tag exterior faces: tet faces with all three vertices on one box plane */
  static const int fv[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  m->face = malloc(3 * (size_t)m->ntet * sizeof(int64_t));
  m->face_tag = malloc((size_t)m->ntet * sizeof(int));
  for (t = 0; t < m->ntet; t++)
    for (int f = 0; f < 4; f++) {
      const int64_t *v = m->tet + 4 * t;
      int plane = -1;
      for (int d = 0; d < 3 && plane < 0; d++)
        for (int side = 0; side < 2; side++) {
          double want = side ? (d == 2 ? L : 1.0) : 0.0;
          int on = 1;
          for (int q = 0; q < 3; q++) on &= fabs(m->xyz[3 * v[fv[f][q]] + d] - want) < 1e-12;
          if (on) plane = 2 * d + side;
        }
      if (plane < 0) continue;
      int fluid = m->tet_region[t] == MESH_REGION_FLUID;
      int tag = plane == 4 ? (fluid ? MESH_FACE_INLET : MESH_FACE_WALL_INLET)
              : plane == 5 ? (fluid ? MESH_FACE_OUTLET : MESH_FACE_WALL_OUTLET) : MESH_FACE_OUTER;
      for (int q = 0; q < 3; q++) m->face[3 * m->nface + q] = v[fv[f][q]];
      m->face_tag[m->nface++] = tag;
    }
#undef VID
  OK(mesh_derive_interface(m));
}

/* ---------------- checks on a distributed mesh ---------------- */

typedef struct {
  int64_t nnode, nowned_sum, ntet, nface, niface, fluid_p2, fluid_p1, solid_p2, lambda, gamma_out, mono, nnz_uu,
      nnz_ul, ring;
} global_counts;

static int64_t sum64(int64_t v) {
  TEST_MUST(util_allreduce_sum_int64(&v, 1));
  return v;
}

static double fxyz(const double *x, int c) {
  return c == 0 ? x[0] + 2 * x[1] + 3 * x[2] : c == 1 ? x[0] * x[1] - x[2] : x[2] * x[2] + 0.5;
}

/* owned value = f(coordinates), import to the overlap, every overlap value = f at its node */
static void check_import(const dof_mesh *dm, const dof_field *f) {
  la_vec own, ov;
  OK(la_vec_create(f->owned, &own));
  OK(la_vec_create(f->overlap, &ov));
  EXPECT(la_vec_local_size(own) == f->nowned && la_vec_local_size(ov) == f->noverlap);
  double *o = la_vec_data(own);
  for (int i = 0; i < f->nowned_nodes; i++)
    for (int c = 0; c < f->ncomp; c++) o[f->ncomp * i + c] = fxyz(dof_field_owned_xyz(f) + 3 * i, c);
  OK(la_vec_import(ov, own, f->import));
  const double *w = la_vec_data(ov);
  int bad = 0;
  for (int l = 0; l < dm->nnode; l++)
    for (int c = 0; c < f->ncomp; c++) {
      int lid = dof_field_lid(f, l, c);
      if (lid < 0) continue;
      bad += fabs(w[lid] - fxyz(dm->node_xyz + 3 * l, c)) > 1e-13;
      bad += la_map_gid(f->overlap, lid) != dof_field_gid(f, l, c);
    }
  EXPECT(bad == 0);
  la_vec_destroy(&own), la_vec_destroy(&ov);
}

static void cross(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1], c[1] = a[2] * b[0] - a[0] * b[2], c[2] = a[0] * b[1] - a[1] * b[0];
}

/* normal of P2 triangle nodes (vertices 0..2) dotted with (target - face centroid) */
static double face_side(const dof_mesh *dm, const int *ln, const double *target) {
  const double *x0 = dm->node_xyz + 3 * ln[0], *x1 = dm->node_xyz + 3 * ln[1], *x2 = dm->node_xyz + 3 * ln[2];
  double a[3], b[3], n[3], d = 0;
  for (int c = 0; c < 3; c++) a[c] = x1[c] - x0[c], b[c] = x2[c] - x0[c];
  cross(a, b, n);
  for (int c = 0; c < 3; c++) d += n[c] * (target[c] - (x0[c] + x1[c] + x2[c]) / 3);
  return d;
}

static void tet_centroid(const dof_mesh *dm, int t, double *c) {
  for (int k = 0; k < 3; k++) {
    c[k] = 0;
    for (int i = 0; i < 4; i++) c[k] += 0.25 * dm->node_xyz[3 * dm->tet_lnode[10 * t + i] + k];
  }
}

static void check_geometry(const dof_mesh *dm) {
  int bad = 0;
  /* edge nodes at midpoints, in the fe_tet_edge order */
  for (int t = 0; t < dm->ntet; t++) {
    const int *ln = dm->tet_lnode + 10 * t;
    for (int e = 0; e < 6; e++)
      for (int c = 0; c < 3; c++)
        bad += fabs(dm->node_xyz[3 * ln[4 + e] + c] -
                    0.5 * (dm->node_xyz[3 * ln[fe_tet_edge[e][0]] + c] + dm->node_xyz[3 * ln[fe_tet_edge[e][1]] + c])) > 1e-14;
    for (int i = 0; i < 10; i++) bad += dm->node_gid[ln[i]] != dm->tet_node[10 * t + i];
    int kb = dm->tet_kind[t] == MESH_KIND_FLUID ? DOF_NODE_FLUID : DOF_NODE_SOLID;
    for (int i = 0; i < 10; i++) bad += !(dm->node_flags[ln[i]] & kb);
    for (int i = 0; i < 10; i++) bad += !(dm->node_flags[ln[i]] & DOF_NODE_VERTEX) != (i >= 4);
  }
  EXPECT(bad == 0);
  /* boundary faces: outward, on local tets, flagged with their tag; face edge nodes at midpoints */
  for (int f = 0; f < dm->nface; f++) {
    double c[3];
    tet_centroid(dm, dm->face_tet[f], c);
    const int *ln = dm->face_lnode + 6 * f;
    bad += face_side(dm, ln, c) >= 0;
    for (int i = 0; i < 6; i++) bad += !(dm->node_flags[ln[i]] & DOF_NODE_FACE(dm->face_tag[f]));
    static const int te[3][2] = {{0, 1}, {1, 2}, {0, 2}};
    for (int e = 0; e < 3; e++)
      for (int k = 0; k < 3; k++)
        bad += fabs(dm->node_xyz[3 * ln[3 + e] + k] -
                    0.5 * (dm->node_xyz[3 * ln[te[e][0]] + k] + dm->node_xyz[3 * ln[te[e][1]] + k])) > 1e-14;
    /* dof's replicated tables agree with core/fe: face nodes = fe_tet_face_nodes of the local face */
    for (int i = 0; i < 6; i++)
      bad += dm->face_node[6 * f + i] != dm->tet_node[10 * dm->face_tet[f] + fe_tet_face_nodes[dm->face_local[f]][i]];
    /* the face's vertices are the tet's vertices other than face_local */
    int opp = dm->tet_lnode[10 * dm->face_tet[f] + dm->face_local[f]];
    for (int i = 0; i < 3; i++) bad += ln[i] == opp;
  }
  EXPECT(bad == 0);
  /* interface: solid tet local and solid, normal from fluid into solid, nodes flagged Gamma */
  for (int k = 0; k < dm->niface; k++) {
    int t = dm->iface_solid_tet[k];
    double c[3];
    tet_centroid(dm, t, c);
    bad += dm->tet_kind[t] != MESH_KIND_SOLID;
    bad += face_side(dm, dm->iface_lnode + 6 * k, c) <= 0;
    /* same 6 nodes as fe_tet_face_nodes of the solid tet's local face (opposite orientation) */
    int64_t a[6], b[6];
    for (int i = 0; i < 6; i++)
      a[i] = dm->iface_node[6 * k + i], b[i] = dm->tet_node[10 * t + fe_tet_face_nodes[dm->iface_solid_face[k]][i]];
    util_sort_int64(a, 6), util_sort_int64(b, 6);
    bad += memcmp(a, b, sizeof a) != 0;
    for (int i = 0; i < 6; i++) bad += !(dm->node_flags[dm->iface_lnode[6 * k + i]] & DOF_NODE_FACE(MESH_FACE_INTERFACE));
    int tf = dm->iface_fluid_tet[k];
    if (tf >= 0) {
      bad += dm->tet_kind[tf] != MESH_KIND_FLUID || dm->tet_gid[tf] != dm->iface_fluid_tet_gid[k];
      tet_centroid(dm, tf, c);
      bad += face_side(dm, dm->iface_lnode + 6 * k, c) >= 0;
    }
  }
  EXPECT(bad == 0);
}

static void check_mono(const dof_field *const *fs, int nf, const dof_mono *mm, global_counts *g) {
  int64_t n = 0;
  for (int f = 0; f < nf; f++) n += fs[f]->nglobal;
  EXPECT(mm->nglobal == n);
  EXPECT(la_map_num_global(mm->map) == n && la_map_num_local(mm->map) == mm->nlocal);
  g->mono = mm->nglobal;
  /* consistency with the map for owned DoFs; each block contiguous at offset[f] */
  int bad = 0;
  int64_t *mine = malloc(((size_t)mm->nlocal + 1) * sizeof *mine);
  for (int f = 0; f < nf; f++) {
    EXPECT(mm->offset[f + 1] - mm->offset[f] == fs[f]->nowned);
    for (int k = 0; k < fs[f]->nowned; k++) {
      int64_t mg = dof_mono_gid(mm, f, la_map_gid(fs[f]->owned, k));
      bad += mg != la_map_gid(mm->map, mm->offset[f] + k);
      mine[mm->offset[f] + k] = mg;
    }
  }
  EXPECT(bad == 0);
  /* unique and covering [0, N): gather on rank 0 */
  int size = util_size(), nl = mm->nlocal, *cnt = malloc(size * sizeof *cnt), *dis = malloc(size * sizeof *dis);
  MPI_Gather(&nl, 1, MPI_INT, cnt, 1, MPI_INT, 0, MPI_COMM_WORLD);
  int64_t *all = NULL;
  if (util_rank() == 0) {
    for (int r = 0; r < size; r++) dis[r] = r ? dis[r - 1] + cnt[r - 1] : 0;
    all = malloc(((size_t)n + 1) * sizeof *all);
  }
  MPI_Gatherv(mine, nl, MPI_INT64_T, all, cnt, dis, MPI_INT64_T, 0, MPI_COMM_WORLD);
  if (util_rank() == 0) {
    util_sort_int64(all, (size_t)n);
    for (int64_t i = 0; i < n; i++) bad += all[i] != i;
    EXPECT(bad == 0);
  }
  free(all), free(cnt), free(dis), free(mine);
  /* off-rank gids: owners store the monolithic gid of every owned u DoF, import to the overlap and
   * compare with dof_mono_gid evaluated locally on the ghost DoFs */
  const dof_field *u = fs[0];
  la_vec own, ov;
  OK(la_vec_create(u->owned, &own));
  OK(la_vec_create(u->overlap, &ov));
  for (int k = 0; k < u->nowned; k++) la_vec_data(own)[k] = (double)dof_mono_gid(mm, 0, la_map_gid(u->owned, k));
  OK(la_vec_import(ov, own, u->import));
  int ghosts = 0;
  for (int k = 0; k < u->noverlap; k++) {
    int64_t gid = la_map_gid(u->overlap, k);
    bad += (double)dof_mono_gid(mm, 0, gid) != la_vec_data(ov)[k];
    ghosts += la_map_lid(u->owned, gid) < 0;
  }
  EXPECT(bad == 0);
  EXPECT(dof_mono_gid(mm, 0, -1) == -1 && dof_mono_gid(mm, 0, u->nglobal) == -1);
  if (sum64(u->nowned > 0) > 1) EXPECT(sum64(ghosts) > 0); /* the off-rank path was exercised */
  la_vec_destroy(&own), la_vec_destroy(&ov);
}

static int64_t graph_nnz(const dof_mesh *dm, const dof_field *r, const dof_field *c, int mask) {
  la_graph g;
  la_mat a;
  OK(dof_graph_tets(dm, r, c, mask, &g));
  OK(la_mat_create(g, &a));
  int64_t nnz = la_mat_num_global_nonzeros(a);
  la_mat_destroy(&a), la_graph_destroy(&g);
  return nnz;
}

static void check_distribution(const mesh *m, const int *part, const expect_counts *ex, global_counts *g) {
  dof_mesh dm;
  OK(dof_mesh_distribute(m, part, &dm));
  memset(g, 0, sizeof *g);
  /* every tet assigned exactly once: count and sum of gids */
  int64_t s1 = 0;
  for (int t = 0; t < dm.ntet; t++) s1 += dm.tet_gid[t];
  EXPECT(sum64(dm.ntet) == ex->ntet && sum64(s1) == ex->ntet * (ex->ntet - 1) / 2);
  EXPECT(dm.nv == ex->nv && dm.ne == ex->ne && dm.nnode_global == ex->nv + ex->ne);
  g->nnode = dm.nnode_global, g->ntet = dm.ntet_global;
  /* owned nodes: one owner per node */
  g->nowned_sum = sum64(dm.nowned_node);
  EXPECT(g->nowned_sum == ex->nv + ex->ne);
  g->nface = sum64(dm.nface), g->niface = sum64(dm.niface);
  EXPECT(g->nface == ex->nface && dm.nface_global == ex->nface);
  EXPECT(g->niface == ex->niface && dm.niface_global == ex->niface);
  /* flags: Gamma and ring nodes against the independent counts */
  int64_t ngam = 0, nring = 0, ncoup = 0;
  for (int l = 0; l < dm.nnode; l++) {
    if (dm.node_owner[l] != dm.rank) continue;
    int fl = dm.node_flags[l];
    ngam += !!(fl & DOF_NODE_FACE(MESH_FACE_INTERFACE)), nring += !!(fl & DOF_NODE_RING), ncoup += !!(fl & DOF_NODE_COUPLED);
  }
  /* ownership rule owner = partition_node_owner(node, smallest part, largest part of its tets): a rank
   * in range; on 2 ranks a local node owned by the other rank is shared by parts 0 and 1, so its owner is
   * partition_node_owner(gid, 0, 1) (every node is owned exactly once, checked above) */
  int bad_owner = 0;
  for (int l = 0; l < dm.nnode; l++) {
    int o = dm.node_owner[l];
    if (o < 0 || o >= dm.nparts) bad_owner++;
    else if (dm.nparts == 2 && o != dm.rank && partition_node_owner(dm.node_gid[l], 0, 1) != o) bad_owner++;
  }
  EXPECT(bad_owner == 0);
  g->ring = sum64(nring);
  EXPECT(sum64(ngam) == ex->gamma_p2 && g->ring == ex->ring_p2 && sum64(ncoup) == ex->gamma_p2 - ex->ring_p2);
  check_geometry(&dm);

  dof_field u, p, ds, lam, df, all, gam;
  OK(dof_field_create(&dm, "u", 2, 3, DOF_KIND_FLUID, &u));
  OK(dof_field_create(&dm, "p", 1, 1, DOF_KIND_FLUID, &p));
  OK(dof_field_create(&dm, "d_s", 2, 3, DOF_KIND_SOLID, &ds));
  OK(dof_field_create(&dm, "d_f", 2, 3, DOF_KIND_FLUID, &df));
  OK(dof_field_create(&dm, "all", 2, 3, DOF_KIND_BOTH, &all));
  char *in = malloc((size_t)dm.nnode + 1), *ing = malloc((size_t)dm.nnode + 1);
  for (int l = 0; l < dm.nnode; l++)
    in[l] = !!(dm.node_flags[l] & DOF_NODE_COUPLED), ing[l] = !!(dm.node_flags[l] & DOF_NODE_FACE(MESH_FACE_INTERFACE));
  OK(dof_field_create_nodeset(&dm, "lambda", 3, in, &lam));
  OK(dof_field_create_nodeset(&dm, "gamma", 1, ing, &gam));
  /* a node set that a non-owner marks but the owner does not is an error on every rank */
  int ghost = -1;
  for (int l = 0; l < dm.nnode && ghost < 0; l++)
    if (dm.node_owner[l] != dm.rank) ghost = l;
  if (sum64(ghost >= 0) > 0) {
    char *bad_set = calloc((size_t)dm.nnode + 1, 1);
    if (ghost >= 0) bad_set[ghost] = 1;
    dof_field bf;
    EXPECT(dof_field_create_nodeset(&dm, "bad", 1, bad_set, &bf) == UTIL_ERR_INPUT);
    EXPECT(strstr(util_error_message(), "but not on its owner rank") != NULL);
    util_error_clear();
    free(bad_set);
  }
  g->fluid_p2 = u.nglobal_nodes, g->fluid_p1 = p.nglobal_nodes, g->solid_p2 = ds.nglobal_nodes;
  g->lambda = lam.nglobal_nodes, g->gamma_out = gam.nglobal_nodes;
  EXPECT(u.nglobal_nodes == ex->p2_fluid && u.nglobal == 3 * ex->p2_fluid);
  EXPECT(p.nglobal_nodes == ex->p1_fluid && ds.nglobal_nodes == ex->p2_solid);
  EXPECT(all.nglobal_nodes == ex->nv + ex->ne);
  EXPECT(lam.nglobal_nodes == ex->gamma_p2 - ex->ring_p2 && gam.nglobal_nodes == ex->gamma_p2);
  EXPECT(la_map_num_global(u.owned) == u.nglobal && la_map_min_gid(u.owned) == 3 * u.first_node);
  /* coupling never crosses ranks: at every coupled node owned here, u, d_s, d_f, lambda are owned here */
  int bad = 0, ncoupled_local = 0;
  for (int l = 0; l < dm.nnode; l++) {
    if (!(dm.node_flags[l] & DOF_NODE_COUPLED)) continue;
    bad += dof_field_gid(&u, l, 0) < 0 || dof_field_gid(&ds, l, 0) < 0 || dof_field_gid(&lam, l, 0) < 0;
    if (dm.node_owner[l] != dm.rank) continue;
    ncoupled_local++;
    for (int c = 0; c < 3; c++) {
      bad += la_map_lid(u.owned, dof_field_gid(&u, l, c)) < 0;
      bad += la_map_lid(ds.owned, dof_field_gid(&ds, l, c)) < 0;
      bad += la_map_lid(df.owned, dof_field_gid(&df, l, c)) < 0;
      bad += la_map_lid(lam.owned, dof_field_gid(&lam, l, c)) < 0;
    }
  }
  for (int l = 0; l < dm.nnode; l++) bad += (dm.node_flags[l] & DOF_NODE_RING) && dof_field_gid(&lam, l, 0) >= 0;
  EXPECT(bad == 0);
  EXPECT(ncoupled_local == lam.nowned_nodes);
  /* tet gids: P2 10*ncomp, P1 4*ncomp, interleaved */
  if (dm.ntet > 0) {
    int64_t gg[30];
    EXPECT(dof_field_tet_gids(&all, &dm, 0, gg) == 30 && gg[4] == dof_field_gid(&all, dm.tet_lnode[1], 1));
    EXPECT(dof_field_tet_gids(&p, &dm, 0, gg) == 4);
  }
  check_import(&dm, &all);
  check_import(&dm, &p);
  check_import(&dm, &lam);

  const dof_field *fs[5] = {&u, &p, &ds, &lam, &df};
  dof_mono mm;
  OK(dof_mono_create(fs, 5, &mm));
  check_mono(fs, 5, &mm, g);
  dof_mono_free(&mm);
  g->nnz_uu = graph_nnz(&dm, &u, &u, DOF_KIND_FLUID);
  g->nnz_ul = graph_nnz(&dm, &lam, &u, DOF_KIND_FLUID);
  free(in), free(ing);
  dof_field_free(&u), dof_field_free(&p), dof_field_free(&ds), dof_field_free(&lam), dof_field_free(&df);
  dof_field_free(&all), dof_field_free(&gam);
  dof_mesh_free(&dm);
}

static void print_counts(const char *label, const global_counts *g) {
  if (util_rank() == 0)
    printf("%s: P2 nodes %lld (owned sum %lld), tets %lld, faces %lld, Gamma tris %lld, fluid P2 %lld, fluid P1 %lld, "
           "solid P2 %lld, lambda nodes %lld, Gamma nodes %lld, ring nodes %lld, monolithic %lld, nnz(F) %lld, "
           "nnz(C1) %lld\n",
           label, (long long)g->nnode, (long long)g->nowned_sum, (long long)g->ntet, (long long)g->nface,
           (long long)g->niface, (long long)g->fluid_p2, (long long)g->fluid_p1, (long long)g->solid_p2,
           (long long)g->lambda, (long long)g->gamma_out, (long long)g->ring, (long long)g->mono,
           (long long)g->nnz_uu, (long long)g->nnz_ul);
}

/* ---------------- partition tests (rank 0, not collective) ---------------- */

static void check_partition(const mesh *m) {
  int *part = malloc((size_t)m->ntet * sizeof *part);
  double imb[2];
  OK(partition_metis(m, 1, 1.05, part));
  int nz = 0;
  for (int64_t t = 0; t < m->ntet; t++) nz += part[t] != 0;
  EXPECT(nz == 0);
  for (int np = 2; np <= 3; np++) {
    OK(partition_metis(m, np, 1.05, part));
    int bad = 0, used[3] = {0, 0, 0};
    for (int64_t t = 0; t < m->ntet; t++) bad += part[t] < 0 || part[t] >= np, used[part[t]] = 1;
    EXPECT(bad == 0 && used[0] && used[1]);
    OK(partition_balance(m, part, np, imb));
    printf("metis %d parts: balance fluid %.4f solid %.4f\n", np, imb[0], imb[1]);
    if (np == 2) EXPECT(imb[0] <= 1.05 + 0.03 && imb[1] <= 1.05 + 0.03);
    OK(partition_block(m, np, part));
    OK(partition_balance(m, part, np, imb));
    /* chunks differ by at most one tet per kind */
    int64_t nk[2] = {0, 0};
    for (int64_t t = 0; t < m->ntet; t++) nk[mesh_region_kind(m, m->tet_region[t])]++;
    EXPECT(imb[0] <= (double)((nk[0] + np - 1) / np) * np / nk[0] + 1e-12);
    EXPECT(imb[1] <= (double)((nk[1] + np - 1) / np) * np / nk[1] + 1e-12);
  }
  EXPECT(partition_metis(m, 2, 0.5, part) == UTIL_ERR_INPUT);
  part[0] = 7;
  EXPECT(partition_balance(m, part, 2, imb) == UTIL_ERR_INPUT);
  util_error_clear();
  free(part);
}

static void run_mesh(const char *label, mesh *m, double L, int64_t ring_expect) {
  int rank = util_rank(), size = util_size();
  expect_counts ex;
  memset(&ex, 0, sizeof ex);
  if (rank == 0) {
    compute_expect(m, L, &ex);
    check_partition(m);
  }
  MPI_Bcast(&ex, sizeof ex / sizeof(int64_t), MPI_INT64_T, 0, MPI_COMM_WORLD);
  EXPECT(ex.ring_p2 == ring_expect); /* analytic: the P2 nodes of the two end circles/squares of Gamma */
  int *part = NULL;
  global_counts g[3];
  const char *names[3] = {"all on rank 0", "metis", "block"};
  for (int k = 0; k < 3; k++) {
    if (rank == 0) {
      part = malloc((size_t)m->ntet * sizeof *part);
      if (k == 0) memset(part, 0, (size_t)m->ntet * sizeof *part);
      else if (k == 1) OK(partition_metis(m, size, 1.05, part));
      else OK(partition_block(m, size, part));
    }
    check_distribution(rank == 0 ? m : NULL, part, &ex, &g[k]);
    char buf[96];
    snprintf(buf, sizeof buf, "%s, %d ranks, %s", label, size, names[k]);
    print_counts(buf, &g[k]);
    free(part);
    part = NULL;
  }
  /* global counts do not depend on the partition */
  EXPECT(!memcmp(&g[0], &g[1], sizeof g[0]) && !memcmp(&g[0], &g[2], sizeof g[0]));
}

int main(int argc, char **argv) {
  OK(util_init(&argc, &argv));
  mesh box, tube;
  memset(&box, 0, sizeof box), memset(&tube, 0, sizeof tube);
  if (util_rank() == 0) box_mesh(4, 3, 1.5, &box);
  run_mesh("box", &box, 1.5, 2 * 16); /* Gamma ends: squares of 8 segments, 8 vertices + 8 midpoints */
  mesh_tube_params tp;
  mesh_tube_params_default(&tp);
  tp.length = 2.0, tp.n_circ = 8, tp.n_axial = 4, tp.n_radial_lumen = 2, tp.n_radial_layer = 1;
  tp.nlayers = 2, tp.thickness[0] = tp.thickness[1] = 0.05;
  if (util_rank() == 0) OK(mesh_tube_create(&tp, &tube));
  run_mesh("tube", &tube, tp.length, 2 * 2 * (int64_t)tp.n_circ * tp.refinement);
  /* an error on rank 0 (bad part id) reaches every rank, nobody hangs */
  dof_mesh dm;
  int *bad = NULL;
  if (util_rank() == 0) bad = calloc((size_t)box.ntet, sizeof *bad), bad[3] = 99;
  EXPECT(dof_mesh_distribute(util_rank() == 0 ? &box : NULL, bad, &dm) == UTIL_ERR_INPUT);
  EXPECT(strstr(util_error_message(), "tet 3 has part 99") != NULL);
  free(bad);
  util_error_clear();
  /* dof_mesh_build in one call */
  OK(dof_mesh_build(util_rank() == 0 ? &tube : NULL, "metis", 1.05, &dm));
  EXPECT(sum64(dm.ntet) == dm.ntet_global && dm.ntet_kind_global[0] + dm.ntet_kind_global[1] == dm.ntet_global);
  dof_mesh_free(&dm);
  EXPECT(dof_mesh_build(util_rank() == 0 ? &tube : NULL, "scotch", 1.05, &dm) == UTIL_ERR_INPUT);
  mesh_free(&box), mesh_free(&tube);
  int total = fails;
  MPI_Allreduce(&fails, &total, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  if (util_rank() == 0) printf(total ? "dof: %d FAILURES\n" : "dof: all checks passed\n", total);
  util_finalize();
  return total != 0;
}
