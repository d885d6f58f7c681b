#define _POSIX_C_SOURCE 200809L
/* io: XDMF/HDF5 writer on Tet10 / Tet4 / Tri6 meshes partitioned by cells (cells reference nodes
 * owned by the other rank), restart + interrupted step, error paths (unwritable directory,
 * bad connectivity, bad fields, ranks disagreeing), CSV round trip / append / partial-row trim.
 * Usage: test_io <outdir>. The written files are checked by check_xdmf.py (h5py + meshio),
 * which also compares the 1-rank and 2-rank outputs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/csv.h"
#include "io/xdmf.h"
#include "util/util.h"
#include "test_must.h"

static int fails = 0;
#define EXPECT(c)                                                                           \
  do {                                                                                      \
    if (!(c)) {                                                                             \
      fprintf(stderr, "FAIL rank %d %s:%d: %s [%s]\n", util_rank(), __FILE__, __LINE__, #c, \
              util_error_message());                                                        \
      fails++;                                                                              \
    }                                                                                       \
  } while (0)

/* ---- a structured test mesh -----------------------------------------------------------------
 * Tets: Kuhn split of an nx*ny*nz grid of hexes on [0,1]^3 (6 tets/hex). Triangles: a grid of
 * nx*ny squares on [0,1]^2 (2 per square) lifted to z = 0.25 x + 0.5 y^2. Order 2 adds mid-edge
 * nodes in lamina order: tets (0,1)(1,2)(0,2)(0,3)(1,3)(2,3), triangles (0,1)(1,2)(0,2).
 * Nodes are found on the doubled lattice, so shared edges share their mid node. */
typedef struct {
  int dim, order, npc;
  int64_t nnodes, ncells;
  double *xyz;   /* 3 * nnodes, original numbering */
  int64_t *conn; /* npc * ncells, original numbering */
} test_mesh;

typedef struct {
  int nx, ny, nz;
  int64_t *id; /* doubled-lattice point -> node id or -1 */
  test_mesh *m;
} lattice;

static double surf_z(double x, double y) { return 0.25 * x + 0.5 * y * y; }

static int64_t lattice_node(lattice *L, const int p[3]) {
  int64_t key = ((int64_t)p[2] * (2 * L->ny + 1) + p[1]) * (2 * L->nx + 1) + p[0];
  if (L->id[key] < 0) {
    test_mesh *m = L->m;
    double *x = &m->xyz[3 * m->nnodes];
    x[0] = 0.5 * p[0] / L->nx;
    x[1] = 0.5 * p[1] / L->ny;
    x[2] = m->dim == 3 ? 0.5 * p[2] / L->nz : surf_z(x[0], x[1]);
    L->id[key] = m->nnodes++;
  }
  return L->id[key];
}

static const int tet_edges[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
static const int tri_edges[3][2] = {{0, 1}, {1, 2}, {0, 2}};

/* vertices given on the doubled lattice (even coordinates) */
static void add_cell(lattice *L, int nv, int v[][3]) {
  test_mesh *m = L->m;
  int64_t *c = &m->conn[m->ncells * m->npc];
  for (int i = 0; i < nv; i++) c[i] = lattice_node(L, v[i]);
  if (m->order == 2) {
    int ne = nv == 4 ? 6 : 3;
    for (int e = 0; e < ne; e++) {
      const int *ed = nv == 4 ? tet_edges[e] : tri_edges[e];
      int p[3];
      for (int d = 0; d < 3; d++) p[d] = (v[ed[0]][d] + v[ed[1]][d]) / 2;
      c[nv + e] = lattice_node(L, p);
    }
  }
  m->ncells++;
}

static double tet_det(int v[4][3]) {
  double a[3][3];
  for (int i = 0; i < 3; i++)
    for (int d = 0; d < 3; d++) a[i][d] = v[i + 1][d] - v[0][d];
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
         a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

static void add_hex(lattice *L, int i, int j, int k) {
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int t = 0; t < 6; t++) {
    int v[4][3] = {{2 * i, 2 * j, 2 * k}};
    for (int s = 1; s < 4; s++) {
      memcpy(v[s], v[s - 1], sizeof v[s]);
      v[s][perms[t][s - 1]] += 2;
    }
    if (tet_det(v) < 0) { /* positive orientation */
      int tmp[3];
      memcpy(tmp, v[0], sizeof tmp);
      memcpy(v[0], v[1], sizeof tmp);
      memcpy(v[1], tmp, sizeof tmp);
    }
    add_cell(L, 4, v);
  }
}

static void build_mesh(test_mesh *m, int dim, int order, int nx, int ny, int nz) {
  memset(m, 0, sizeof *m);
  m->dim = dim;
  m->order = order;
  m->npc = dim == 3 ? (order == 2 ? 10 : 4) : (order == 2 ? 6 : 3);
  if (dim == 2) nz = 0;
  int64_t npts = (int64_t)(2 * nx + 1) * (2 * ny + 1) * (2 * nz + 1);
  int64_t ncells = dim == 3 ? 6 * nx * ny * nz : 2 * nx * ny;
  lattice L = {nx, ny, nz, malloc(sizeof(int64_t) * npts), m};
  for (int64_t p = 0; p < npts; p++) L.id[p] = -1;
  m->xyz = malloc(sizeof(double) * 3 * npts);
  m->conn = malloc(sizeof(int64_t) * m->npc * ncells);
  for (int k = 0; k < (dim == 3 ? nz : 1); k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        if (dim == 3) {
          add_hex(&L, i, j, k);
        } else { /* two triangles, counter-clockwise */
          int a[3][3] = {{2 * i, 2 * j, 0}, {2 * i + 2, 2 * j, 0}, {2 * i + 2, 2 * j + 2, 0}};
          int b[3][3] = {{2 * i, 2 * j, 0}, {2 * i + 2, 2 * j + 2, 0}, {2 * i, 2 * j + 2, 0}};
          add_cell(&L, 3, a);
          add_cell(&L, 3, b);
        }
      }
  free(L.id);
}

static void free_mesh(test_mesh *m) {
  free(m->xyz);
  free(m->conn);
}

/* ---- partition by cells and renumber nodes rank-contiguously -------------------------------
 * Rank r gets cells [r C / P, (r+1) C / P); a node belongs to the lowest rank touching it, so the
 * higher rank's cells reference nodes owned by the lower one. Output node numbering: by owner,
 * then original index. */
typedef struct {
  int64_t c0, nc, nown;
  double *xyz_own; /* 3 * nown */
  int64_t *conn;   /* npc * nc, output numbering */
  double *x_cell;  /* per local cell: the centroid of its vertices */
  const double **x_own;
} test_part;

static int root_only = 0; /* all cells on rank 0: the other ranks are empty */

static void partition(const test_mesh *m, test_part *p) {
  int P = root_only ? 1 : util_size(), r = util_rank();
  int *owner = malloc(sizeof(int) * m->nnodes);
  int64_t *newid = malloc(sizeof(int64_t) * m->nnodes);
  for (int64_t n = 0; n < m->nnodes; n++) owner[n] = P;
  for (int q = P - 1; q >= 0; q--)
    for (int64_t c = q * m->ncells / P; c < (q + 1) * m->ncells / P; c++)
      for (int j = 0; j < m->npc; j++) owner[m->conn[c * m->npc + j]] = q;
  int64_t next = 0;
  p->nown = 0;
  for (int q = 0; q < P; q++)
    for (int64_t n = 0; n < m->nnodes; n++)
      if (owner[n] == q) {
        if (q == r) p->nown++;
        newid[n] = next++;
      }
  p->xyz_own = malloc(sizeof(double) * 3 * (p->nown + 1));
  int64_t k = 0;
  for (int64_t n = 0; n < m->nnodes; n++)
    if (owner[n] == r) memcpy(&p->xyz_own[3 * k++], &m->xyz[3 * n], 3 * sizeof(double));
  p->c0 = r < P ? r * m->ncells / P : m->ncells;
  p->nc = r < P ? (r + 1) * m->ncells / P - p->c0 : 0;
  p->conn = malloc(sizeof(int64_t) * m->npc * (p->nc + 1));
  p->x_cell = malloc(sizeof(double) * 3 * (p->nc + 1));
  int nv = m->dim == 3 ? 4 : 3;
  for (int64_t c = 0; c < p->nc; c++) {
    const int64_t *cc = &m->conn[(p->c0 + c) * m->npc];
    for (int j = 0; j < m->npc; j++) p->conn[c * m->npc + j] = newid[cc[j]];
    for (int d = 0; d < 3; d++) {
      double s = 0;
      for (int j = 0; j < nv; j++) s += m->xyz[3 * cc[j] + d];
      p->x_cell[3 * c + d] = s / nv;
    }
  }
  free(owner);
  free(newid);
}

static void free_part(test_part *p) {
  free(p->xyz_own);
  free(p->conn);
  free(p->x_cell);
}

/* ---- analytic fields (check_xdmf.py evaluates the same formulas) ---------------------------- */
static double f_pressure(const double *x, double t) {
  return t * (1.0 + x[0] + 2.0 * x[1] * x[1] + 3.0 * x[2] * x[2] * x[2]);
}
static void f_velocity(const double *x, double t, double *v) {
  v[0] = t * x[0];
  v[1] = x[1] * x[2] + t;
  v[2] = x[0] - 2.0 * x[2] * t;
}
static void f_stress(const double *x, double t, double *s) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) s[3 * i + j] = (i + 1) * x[0] + (j + 1) * x[1] * x[2] + (i == j ? t : 0.0);
}
static int f_tag(const double *x) {
  return (int)lround(4 * x[0]) + 5 * (int)lround(4 * x[1]) + 25 * (int)lround(4 * x[2]);
}

/* Write one block: fields at each time; returns the writer status. */
static int write_block(const char *dir, const char *name, int cell_type, const test_mesh *m,
                       int nt, const double *times) {
  test_part p;
  partition(m, &p);
  io_xdmf *w = NULL;
  UTIL_CHECK(io_xdmf_create(dir, name, cell_type, p.nown, p.xyz_own, p.nc, p.conn, &w));
  double *nv = malloc(sizeof(double) * 9 * (p.nown + 1));
  double *cv = malloc(sizeof(double) * 3 * (p.nc + 1));
  int *ni = malloc(sizeof(int) * (p.nown + 1)), *ci = malloc(sizeof(int) * (p.nc + 1));
  int st = 0;
  for (int s = 0; s < nt && !st; s++) {
    double t = times[s];
    UTIL_CHECK_GOTO(st, io_xdmf_begin_step(w, t), done);
    for (int64_t n = 0; n < p.nown; n++) nv[n] = f_pressure(&p.xyz_own[3 * n], t);
    UTIL_CHECK_GOTO(st, io_xdmf_node_field(w, "pressure", 1, nv), done);
    for (int64_t n = 0; n < p.nown; n++) f_velocity(&p.xyz_own[3 * n], t, &nv[3 * n]);
    UTIL_CHECK_GOTO(st, io_xdmf_node_field(w, "velocity", 3, nv), done);
    for (int64_t n = 0; n < p.nown; n++) f_stress(&p.xyz_own[3 * n], t, &nv[9 * n]);
    UTIL_CHECK_GOTO(st, io_xdmf_node_field(w, "stress", 9, nv), done);
    for (int64_t n = 0; n < p.nown; n++) ni[n] = f_tag(&p.xyz_own[3 * n]);
    UTIL_CHECK_GOTO(st, io_xdmf_node_field_int(w, "tag", ni), done);
    for (int64_t c = 0; c < p.nc; c++) ci[c] = (int)((p.c0 + c) % 2);
    UTIL_CHECK_GOTO(st, io_xdmf_cell_field_int(w, "parity", ci), done);
    for (int64_t c = 0; c < p.nc; c++) ci[c] = util_rank();
    UTIL_CHECK_GOTO(st, io_xdmf_cell_field_int(w, "partition", ci), done);
    for (int64_t c = 0; c < 3 * p.nc; c++) cv[c] = p.x_cell[c] + t;
    UTIL_CHECK_GOTO(st, io_xdmf_cell_field(w, "centroid_plus_t", 3, cv), done);
    UTIL_CHECK_GOTO(st, io_xdmf_end_step(w), done);
  }
  EXPECT(io_xdmf_num_steps(w) == nt);
  EXPECT(io_xdmf_num_nodes(w) == m->nnodes);
  EXPECT(io_xdmf_num_cells(w) == m->ncells);
done:
  if (!st) st = io_xdmf_close(&w);
  else TEST_MUST(io_xdmf_close(&w));
  free(nv);
  free(cv);
  free(ni);
  free(ci);
  free_part(&p);
  return st;
}

/* Restart: steps t = 0, 1, 2; restart keeping 2 steps, write t = 1.5 (fields f and g), begin a
 * 4th step and "crash" (close without end_step). The index must list t = 0, 1, 1.5. */
static int restart_field(io_xdmf *w, const test_part *p, double t, int with_g) {
  double *v = malloc(sizeof(double) * (p->nown + 1));
  for (int64_t n = 0; n < p->nown; n++) v[n] = t + p->xyz_own[3 * n];
  int st = io_xdmf_node_field(w, "f", 1, v);
  for (int64_t n = 0; n < p->nown && !st && with_g; n++) v[n] = 2 * t;
  if (!st && with_g) st = io_xdmf_node_field(w, "g", 1, v);
  free(v);
  return st;
}

static void test_restart(const char *dir, const test_mesh *m) {
  test_part p;
  partition(m, &p);
  io_xdmf *w = NULL;
  int st = io_xdmf_create(dir, "restart", IO_CELL_TRI6, p.nown, p.xyz_own, p.nc, p.conn, &w);
  EXPECT(st == 0);
  for (int s = 0; s < 3 && !st; s++) {
    st = io_xdmf_begin_step(w, (double)s);
    if (!st) st = restart_field(w, &p, (double)s, 0);
    if (!st) st = io_xdmf_end_step(w);
  }
  EXPECT(st == 0);
  EXPECT(io_xdmf_close(&w) == 0 && w == NULL);
  st = io_xdmf_create_restart(dir, "restart", IO_CELL_TRI6, p.nown, p.xyz_own, p.nc, p.conn, 2, &w);
  EXPECT(st == 0);
  if (!st) {
    EXPECT(io_xdmf_num_steps(w) == 2);
    st = io_xdmf_begin_step(w, 1.5);
    if (!st) st = restart_field(w, &p, 1.5, 1);
    if (!st) st = io_xdmf_end_step(w);
    EXPECT(st == 0);
    EXPECT(io_xdmf_num_steps(w) == 3);
    st = io_xdmf_begin_step(w, 99.0); /* interrupted step: never listed */
    if (!st) st = restart_field(w, &p, 99.0, 0);
    EXPECT(st == 0);
    EXPECT(io_xdmf_close(&w) == 0);
  }
  /* restart past the existing steps: the missing step file is an I/O error naming it; the first
   * missing one is the interrupted step's, which io_xdmf_close removed (docs/running.md "I/O errors") */
  st = io_xdmf_create_restart(dir, "restart", IO_CELL_TRI6, p.nown, p.xyz_own, p.nc, p.conn, 7, &w);
  EXPECT(st == UTIL_ERR_IO && w == NULL);
  EXPECT(strstr(util_error_message(), "restart_000003.h5") != NULL);
  free_part(&p);
}

/* ---- error paths ------------------------------------------------------------------------ */
static void test_errors(const char *dir, const test_mesh *m) {
  char file[1024], bad[1100];
  snprintf(file, sizeof file, "%s/not_a_directory", dir);
  snprintf(bad, sizeof bad, "%s/sub", file);
  if (util_rank() == 0) {
    FILE *fp = fopen(file, "w");
    EXPECT(fp != NULL);
    if (fp) fclose(fp);
  }
  TEST_MUST(util_barrier());
  test_part p;
  partition(m, &p);
  io_xdmf *w = NULL;
  /* a directory below a regular file cannot be created (even as root) */
  int st = io_xdmf_create(bad, "fluid", IO_CELL_TET10, p.nown, p.xyz_own, p.nc, p.conn, &w);
  EXPECT(st == UTIL_ERR_INPUT && w == NULL); /* a file in the way: an input error (util_mkdir_p) */
  EXPECT(strstr(util_error_message(), file) != NULL);
  /* /proc refuses new directories */
  st = io_xdmf_create("/proc/lamina_io_test", "fluid", IO_CELL_TET10, p.nown, p.xyz_own, p.nc,
                      p.conn, &w);
  EXPECT(st == UTIL_ERR_IO && w == NULL);
  EXPECT(strstr(util_error_message(), "/proc/lamina_io_test") != NULL);
  /* an existing read-only directory (root may write anyway: only checked for other users) */
  if (geteuid() != 0) {
    char ro[1100];
    snprintf(ro, sizeof ro, "%s/read_only", dir);
    if (util_rank() == 0) EXPECT(mkdir(ro, 0500) == 0 || chmod(ro, 0500) == 0);
    TEST_MUST(util_barrier());
    st = io_xdmf_create(ro, "fluid", IO_CELL_TET10, p.nown, p.xyz_own, p.nc, p.conn, &w);
    EXPECT(st == UTIL_ERR_IO && w == NULL);
    EXPECT(strstr(util_error_message(), ro) != NULL);
  }
  /* bad block name, cell type */
  EXPECT(io_xdmf_create(dir, "a/b", IO_CELL_TET10, p.nown, p.xyz_own, p.nc, p.conn, &w) ==
         UTIL_ERR_INPUT);
  EXPECT(io_xdmf_create(dir, "x", 42, p.nown, p.xyz_own, p.nc, p.conn, &w) == UTIL_ERR_INPUT);
  /* out-of-range connectivity on the last rank only: every rank fails with its message */
  int last = util_size() - 1;
  int64_t saved = p.nc > 0 ? p.conn[0] : 0;
  if (util_rank() == last && p.nc > 0) p.conn[0] = m->nnodes;
  st = io_xdmf_create(dir, "badconn", IO_CELL_TET10, p.nown, p.xyz_own, p.nc, p.conn, &w);
  EXPECT(st == UTIL_ERR_INPUT && w == NULL);
  EXPECT(strstr(util_error_message(), "outside [0,") != NULL);
  if (p.nc > 0) p.conn[0] = saved;
  /* field errors */
  st = io_xdmf_create(dir, "errs", IO_CELL_TET10, p.nown, p.xyz_own, p.nc, p.conn, &w);
  EXPECT(st == 0);
  double *v = calloc(9 * (size_t)(p.nown + p.nc + 1), sizeof(double));
  EXPECT(io_xdmf_node_field(w, "p", 1, v) == UTIL_ERR_INPUT); /* outside a step */
  EXPECT(io_xdmf_begin_step(w, 0.0) == 0);
  EXPECT(io_xdmf_node_field(w, "p", 2, v) == UTIL_ERR_INPUT);
  EXPECT(strstr(util_error_message(), "ncomp 2") != NULL);
  EXPECT(io_xdmf_node_field(w, "a b", 1, v) == UTIL_ERR_INPUT);
  EXPECT(io_xdmf_node_field(w, "p", 1, v) == 0);
  EXPECT(io_xdmf_node_field(w, "p", 1, v) == UTIL_ERR_INPUT); /* twice */
  EXPECT(strstr(util_error_message(), "twice") != NULL);
  if (util_size() > 1) {
    st = io_xdmf_cell_field(w, util_rank() ? "q1" : "q0", 1, v);
    EXPECT(st == UTIL_ERR_INPUT);
    EXPECT(strstr(util_error_message(), "disagree") != NULL);
  }
  EXPECT(io_xdmf_end_step(w) == 0);
  EXPECT(io_xdmf_end_step(w) == UTIL_ERR_INPUT);
  EXPECT(io_xdmf_close(&w) == 0);
  free(v);
  free_part(&p);
  util_error_clear();
}

/* ---- CSV ------------------------------------------------------------------------------------ */
static int count_lines(const char *path) {
  FILE *fp = fopen(path, "r");
  if (!fp) return -1;
  char line[1024];
  int n = 0;
  while (fgets(line, sizeof line, fp)) {
    n++;
  }
  fclose(fp);
  return n;
}

static void csv_row_vals(int i, double *v) {
  v[0] = i;                       /* step: integer column */
  v[1] = 0.1 * i + 1e-3;          /* time: not representable in decimal */
  v[2] = 3 + i % 2;               /* Newton iterations */
  v[3] = 1.2345678901234567e-9 / (i + 1) * 3.141592653589793; /* residual */
  v[4] = -1e300 * (i + 1);        /* huge integer-valued: printed with %.17g */
}

static void csv_check(const char *path, int nrows) {
  FILE *fp = fopen(path, "r");
  EXPECT(fp != NULL);
  if (!fp) return;
  char line[1024];
  EXPECT(fgets(line, sizeof line, fp) && strcmp(line, "step,time,newton,residual,big\n") == 0);
  int i = 0;
  while (fgets(line, sizeof line, fp)) {
    double want[5], got[5];
    csv_row_vals(i % 5, want);
    char *s = line, *end;
    for (int c = 0; c < 5; c++) {
      got[c] = strtod(s, &end);
      EXPECT(end != s && (*end == ',' || *end == '\n'));
      s = end + 1;
    }
    for (int c = 0; c < 5; c++) EXPECT(memcmp(&got[c], &want[c], sizeof(double)) == 0);
    EXPECT(line[0] != '\0' && strchr(strtok(line, ","), '.') == NULL); /* step printed as int */
    i++;
  }
  EXPECT(i == nrows);
  fclose(fp);
}

static void test_csv(const char *dir) {
  char path[1024];
  snprintf(path, sizeof path, "%s/logs/steps.csv", dir);
  const char *hdr = "step,time,newton,residual,big";
  io_csv *f = NULL;
  double v[5];
  EXPECT(io_csv_open(path, hdr, 0, &f) == 0);
  EXPECT(io_csv_ncols(f) == 5);
  for (int i = 0; i < 5; i++) {
    csv_row_vals(i, v);
    EXPECT(io_csv_row(f, 5, v) == 0);
  }
  EXPECT(io_csv_row(f, 4, v) == UTIL_ERR_INPUT);
  if (util_rank() == 0) csv_check(path, 5); /* flushed: readable before close */
  EXPECT(io_csv_close(&f) == 0 && f == NULL);
  /* an interrupted row is cut off on append */
  if (util_rank() == 0) {
    FILE *fp = fopen(path, "a");
    fputs("5,0.50", fp);
    fclose(fp);
  }
  TEST_MUST(util_barrier());
  EXPECT(io_csv_open(path, hdr, 1, &f) == 0);
  for (int i = 0; i < 5; i++) {
    csv_row_vals(i, v);
    EXPECT(io_csv_row(f, 5, v) == 0);
  }
  EXPECT(io_csv_close(&f) == 0);
  if (util_rank() == 0) {
    EXPECT(count_lines(path) == 11);
    csv_check(path, 10);
  }
  /* append with a different header refuses; a bad path is an I/O error naming it */
  EXPECT(io_csv_open(path, "step,time", 1, &f) == UTIL_ERR_INPUT && f == NULL);
  EXPECT(io_csv_open("/proc/lamina_io_test/x.csv", hdr, 0, &f) == UTIL_ERR_IO);
  EXPECT(strstr(util_error_message(), "/proc/lamina_io_test") != NULL);
  util_error_clear();
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  const char *dir = argc > 1 ? argv[1] : "io_out";
  test_mesh tet10, tet4, tri6;
  build_mesh(&tet10, 3, 2, 2, 2, 1);
  build_mesh(&tet4, 3, 1, 2, 2, 2);
  build_mesh(&tri6, 2, 2, 3, 2, 0);
  EXPECT(tet10.ncells == 24 && tet10.nnodes == 5 * 5 * 3);
  EXPECT(tet4.nnodes == 27 && tri6.nnodes == 7 * 5);
  const double times[2] = {0.5, 1.25}, t0[1] = {0.0};
  EXPECT(write_block(dir, "fluid", IO_CELL_TET10, &tet10, 2, times) == 0);
  EXPECT(write_block(dir, "interface", IO_CELL_TRI6, &tri6, 2, times) == 0);
  EXPECT(write_block(dir, "mesh", IO_CELL_TET4, &tet4, 1, t0) == 0); /* static output */
  test_mesh tri3;
  build_mesh(&tri3, 2, 1, 1, 1, 0);
  root_only = 1; /* empty ranks still take part in every collective write */
  EXPECT(write_block(dir, "tiny", IO_CELL_TRI3, &tri3, 2, times) == 0);
  root_only = 0;
  free_mesh(&tri3);
  test_restart(dir, &tri6);
  test_errors(dir, &tet10);
  test_csv(dir);
  free_mesh(&tet10);
  free_mesh(&tet4);
  free_mesh(&tri6);
  int total = fails;
  printf("%s: %d failure(s) on rank %d\n", fails ? "FAILED" : "passed", total, util_rank());
  util_finalize();
  return fails ? 1 : 0;
}
