/* lamina partition (apps/cmd_partition.c, core/partition/report.c) against core/dof.
 *
 *   test_partition_report serial DIR [-s ...]       (1 rank) report for N = 1,2,5,16 of the refinement-2
 *       tube: per-part owned DoFs of every field sum to the global counts of the fields that core/dof
 *       builds on one rank; the tets sum to the mesh's; N = 1 has zero halo, zero cut, no neighbours;
 *       N > 1 has a halo and neighbours on every part; every imbalance is >= 1; the summary's halo totals
 *       are the sums of the per-part rows; the edge cut equals METIS objval (logged by partition_metis
 *       at log_level = debug, captured from stdout).
 *   test_partition_report distributed DIR [-s ...]  (P ranks) the report for N = P, computed serially on
 *       rank 0, row by row equal to what dof_mesh_build + dof_field_create give on the P ranks: fluid and
 *       wall tets, owned and halo DoFs of u, p, d_s, lambda, d_f, owned and halo nodes, neighbours.
 *   test_partition_report run CASE.ini --parts N[,...] [-s ...]  just the command (no checks), for
 *       measurements before `lamina partition` is dispatched by apps/lamina.c. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apps/lamina_cmd.h"
#include "dof/dof.h"
#include "lamina_test.h"
#include "mesh/mesh.h"
#include "partition/report.h"
#include "test_must.h"

/* ---------------- CSV reading ---------------- */

enum { TCSV_MAXCOL = 64 };
typedef struct {
  int ncol, nrow;
  char name[TCSV_MAXCOL][48];
  double *v; /* nrow * ncol */
} tcsv;

static int tcsv_read(const char *path, tcsv *t) {
  memset(t, 0, sizeof *t);
  FILE *f = fopen(path, "r");
  if (!f) return 1;
  char line[8192];
  if (!fgets(line, sizeof line, f)) { fclose(f); return 1; }
  for (char *tok = strtok(line, ",\n"); tok && t->ncol < TCSV_MAXCOL; tok = strtok(NULL, ",\n"))
    snprintf(t->name[t->ncol++], sizeof t->name[0], "%s", tok);
  int cap = 0;
  while (fgets(line, sizeof line, f)) {
    if (t->nrow == cap) {
      cap = cap ? 2 * cap : 64;
      t->v = realloc(t->v, (size_t)cap * t->ncol * sizeof *t->v);
    }
    char *s = line;
    for (int c = 0; c < t->ncol; c++) {
      t->v[(size_t)t->nrow * t->ncol + c] = strtod(s, &s);
      if (*s == ',') s++;
    }
    t->nrow++;
  }
  fclose(f);
  return 0;
}

static int tcsv_col(const tcsv *t, const char *name) {
  for (int c = 0; c < t->ncol; c++)
    if (!strcmp(t->name[c], name)) return c;
  return -1;
}

/* value of column name in row r (NaN if the column is missing, which fails every comparison) */
static double tcsv_get(const tcsv *t, int r, const char *name) {
  int c = tcsv_col(t, name);
  EXPECT(c >= 0, "column %s missing", name);
  return c >= 0 && r < t->nrow ? t->v[(size_t)r * t->ncol + c] : NAN;
}

static double tcsv_sum(const tcsv *t, const char *name) {
  double s = 0;
  for (int r = 0; r < t->nrow; r++) s += tcsv_get(t, r, name);
  return s;
}

/* ---------------- the command and the reference ---------------- */

/* argv for lamina_cmd_partition: CASE.ini -s output.directory=DIR [extra...] --parts LIST */
static int run_partition(const char *dir, const char *parts, int nextra, char **extra, const char *log_path) {
  static char ini[4096], out[4200], plist[256];
  const char *src = getenv("LAMINA_SOURCE_DIR");
  snprintf(ini, sizeof ini, "%s/data/tube.ini", src ? src : ".");
  snprintf(out, sizeof out, "output.directory=%s", dir);
  snprintf(plist, sizeof plist, "%s", parts);
  char *argv[64];
  int argc = 0;
  argv[argc++] = ini, argv[argc++] = "-s", argv[argc++] = out;
  for (int i = 0; i < nextra && argc < 60; i++) argv[argc++] = extra[i];
  argv[argc++] = "--parts", argv[argc++] = plist;
  int saved = -1;
  if (log_path) { /* capture stdout (rank 0 logging) in log_path */
    fflush(stdout);
    saved = dup(1);
    FILE *f = freopen(log_path, "w", stdout);
    if (!f) return UTIL_ERROR(UTIL_ERR_IO, "cannot capture stdout in %s", log_path);
  }
  int st = lamina_cmd_partition(argc, argv);
  if (log_path) {
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
  }
  return st;
}

/* The config of the test (tube.ini and the extra -s overrides) and, on rank 0, its mesh. */
static int load_case(int nextra, char **extra, config *c, mesh *m) {
  const char *src = getenv("LAMINA_SOURCE_DIR");
  char ini[4096];
  snprintf(ini, sizeof ini, "%s/data/tube.ini", src ? src : ".");
  const char *sets[64];
  int n = 0;
  for (int i = 0; i + 1 < nextra && n < 64; i += 2) sets[n++] = extra[i + 1]; /* pairs "-s" "k=v" */
  UTIL_CHECK(config_init(ini, n, sets, c));
  memset(m, 0, sizeof *m);
  if (util_rank() != 0) return 0;
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.radius = c->mesh.radius, p.length = c->mesh.length, p.nlayers = c->mesh.n_wall_layers;
  for (int k = 0; k < p.nlayers; k++) p.thickness[k] = c->mesh.wall_thickness[k];
  p.n_circ = c->mesh.n_circ, p.n_axial = c->mesh.n_axial, p.n_radial_lumen = c->mesh.n_radial_lumen;
  p.n_radial_layer = c->mesh.n_radial_layer, p.refinement = c->mesh.refinement;
  UTIL_CHECK(mesh_tube_create(&p, m));
  return 0;
}

/* The five fields of the FSI problem, as fsi/problem.c creates them. */
static int make_fields(const dof_mesh *dm, dof_field f[PARTITION_NFIELDS]) {
  UTIL_CHECK(dof_field_create(dm, "u", 2, 3, DOF_KIND_FLUID, &f[0]));
  UTIL_CHECK(dof_field_create(dm, "p", 1, 1, DOF_KIND_FLUID, &f[1]));
  UTIL_CHECK(dof_field_create(dm, "d_s", 2, 3, DOF_KIND_SOLID, &f[2]));
  char *in = calloc((size_t)dm->nnode + 1, 1);
  for (int l = 0; l < dm->nnode; l++) in[l] = (dm->node_flags[l] & DOF_NODE_COUPLED) != 0;
  int st = dof_field_create_nodeset(dm, "lambda", 3, in, &f[3]);
  free(in);
  UTIL_CHECK(st);
  UTIL_CHECK(dof_field_create(dm, "d_f", 2, 3, DOF_KIND_FLUID, &f[4]));
  return 0;
}

static int build_dof(const config *c, const mesh *m, dof_mesh *dm, dof_field f[PARTITION_NFIELDS]) {
  const char *method = c->partition.method == CONFIG_PARTITION_BLOCK ? "block" : "metis";
  UTIL_CHECK(dof_mesh_build(util_rank() == 0 ? m : NULL, method, c->partition.imbalance, dm));
  UTIL_CHECK(make_fields(dm, f));
  return 0;
}

/* ---------------- serial mode ---------------- */

/* edge cut of each N > 1 from the "partition_metis: N parts, K constraints, edge cut X" debug lines */
static long long logged_cut(const char *log_path, int nparts) {
  FILE *f = fopen(log_path, "r");
  char line[1024];
  long long cut = -1;
  while (f && fgets(line, sizeof line, f)) {
    int np, nc;
    long long x;
    if (sscanf(line, "partition_metis: %d parts, %d constraints, edge cut %lld", &np, &nc, &x) == 3 && np == nparts)
      cut = x;
  }
  if (f) fclose(f);
  return cut;
}

static void check_parts_csv(const char *dir, int np, const dof_mesh *dm, const dof_field *f) {
  char path[4200];
  snprintf(path, sizeof path, "%s/partition_%d.csv", dir, np);
  tcsv t;
  EXPECT(!tcsv_read(path, &t), "cannot read %s", path);
  EXPECT(t.nrow == np, "%s: %d rows, expected %d", path, t.nrow, np);
  EXPECT(tcsv_sum(&t, "tets_fluid") == dm->ntet_kind_global[0], "N=%d fluid tets %g", np, tcsv_sum(&t, "tets_fluid"));
  EXPECT(tcsv_sum(&t, "tets_wall") == dm->ntet_kind_global[1], "N=%d wall tets %g", np, tcsv_sum(&t, "tets_wall"));
  EXPECT(tcsv_sum(&t, "owned_nodes") == dm->nnode_global, "N=%d owned nodes %g, P2 nodes %lld", np,
         tcsv_sum(&t, "owned_nodes"), (long long)dm->nnode_global);
  double all = 0;
  for (int k = 0; k < PARTITION_NFIELDS; k++) {
    char col[64];
    snprintf(col, sizeof col, "owned_%s", partition_field_name(k));
    EXPECT(tcsv_sum(&t, col) == f[k].nglobal, "N=%d: sum %s = %g, dof nglobal %lld", np, col, tcsv_sum(&t, col),
           (long long)f[k].nglobal);
    all += (double)f[k].nglobal;
  }
  EXPECT(tcsv_sum(&t, "owned_total") == all, "N=%d owned_total %g, expected %g", np, tcsv_sum(&t, "owned_total"), all);
  for (int r = 0; r < t.nrow; r++) {
    double halo = tcsv_get(&t, r, "halo_total"), nb = tcsv_get(&t, r, "neighbours");
    /* partition_node_owner splits the nodes of a part boundary between its two sides: every part that
     * has a neighbour imports some of them (with owner = smallest part, part 0 imported nothing) */
    if (np == 1) EXPECT(halo == 0 && nb == 0, "N=1: halo %g, neighbours %g", halo, nb);
    else EXPECT(nb >= 1 && nb < np, "N=%d part %d: neighbours %g", np, r, nb);
    if (np > 1) EXPECT(halo > 0, "N=%d part %d: halo %g", np, r, halo);
  }
  free(t.v);
}

static void check_summary(const char *dir, const int *np, int nn, const char *log_path, double ndof) {
  char path[4200];
  snprintf(path, sizeof path, "%s/partition_summary.csv", dir);
  tcsv s;
  EXPECT(!tcsv_read(path, &s), "cannot read %s", path);
  EXPECT(s.nrow == nn, "summary rows %d, expected %d", s.nrow, nn);
  for (int i = 0; i < s.nrow && i < nn; i++) {
    EXPECT(tcsv_get(&s, i, "nparts") == np[i], "row %d nparts %g", i, tcsv_get(&s, i, "nparts"));
    EXPECT(tcsv_get(&s, i, "dofs_total") == ndof, "dofs_total %g, dof %g", tcsv_get(&s, i, "dofs_total"), ndof);
    for (int c = 0; c < s.ncol; c++)
      if (!strncmp(s.name[c], "imbalance_", 10))
        EXPECT(s.v[(size_t)i * s.ncol + c] >= 1.0, "N=%d %s = %g < 1", np[i], s.name[c], s.v[(size_t)i * s.ncol + c]);
    double cut = tcsv_get(&s, i, "edge_cut"), halo = tcsv_get(&s, i, "halo_total");
    EXPECT(fabs(tcsv_get(&s, i, "halo_fraction") - halo / ndof) < 1e-15, "halo fraction");
    char pp[4200];
    snprintf(pp, sizeof pp, "%s/partition_%d.csv", dir, np[i]);
    tcsv t;
    if (!tcsv_read(pp, &t)) {
      EXPECT(tcsv_sum(&t, "halo_total") == halo, "N=%d summary halo %g, parts sum %g", np[i], halo,
             tcsv_sum(&t, "halo_total"));
      EXPECT(tcsv_sum(&t, "halo_u") == tcsv_get(&s, i, "halo_u"), "N=%d halo_u", np[i]);
      free(t.v);
    }
    if (np[i] == 1) {
      EXPECT(cut == 0 && halo == 0 && tcsv_get(&s, i, "neighbours_max") == 0, "N=1: cut %g halo %g", cut, halo);
    } else {
      long long lc = logged_cut(log_path, np[i]);
      EXPECT(lc > 0 && cut == (double)lc, "N=%d: edge cut %g, METIS objval %lld", np[i], cut, lc);
      EXPECT(halo > 0, "N=%d: halo %g", np[i], halo);
    }
    printf("N=%d: edge cut %g, halo %g DoFs (%.4f), imbalance u %.4f d_s %.4f lambda %.4f\n", np[i], cut, halo,
           tcsv_get(&s, i, "halo_fraction"), tcsv_get(&s, i, "imbalance_u"), tcsv_get(&s, i, "imbalance_d_s"),
           tcsv_get(&s, i, "imbalance_lambda"));
  }
  free(s.v);
}

static void test_serial(const char *dir, int nextra, char **extra) {
  char log_path[4200], **ex = malloc(((size_t)nextra + 2) * sizeof *ex);
  snprintf(log_path, sizeof log_path, "%s_log.txt", dir);
  for (int i = 0; i < nextra; i++) ex[i] = extra[i];
  ex[nextra] = "-s", ex[nextra + 1] = "output.log_level=debug";
  const int np[] = {1, 2, 5, 16};
  CHECK(run_partition(dir, "1,2,5,16", nextra + 2, ex, log_path));
  free(ex);
  config c;
  mesh m;
  CHECK(load_case(nextra, extra, &c, &m));
  dof_mesh dm;
  dof_field f[PARTITION_NFIELDS];
  CHECK(build_dof(&c, &m, &dm, f));
  double ndof = 0;
  for (int k = 0; k < PARTITION_NFIELDS; k++) ndof += (double)f[k].nglobal;
  printf("dof: %lld P2 nodes, %.0f DoFs (lambda %lld)\n", (long long)dm.nnode_global, ndof, (long long)f[3].nglobal);
  EXPECT(f[3].nglobal > 0 && f[2].nglobal > 0, "the case has a wall and a multiplier");
  for (int i = 0; i < 4; i++) check_parts_csv(dir, np[i], &dm, f);
  check_summary(dir, np, 4, log_path, ndof);
  for (int k = 0; k < PARTITION_NFIELDS; k++) dof_field_free(&f[k]);
  dof_mesh_free(&dm);
  mesh_free(&m);
}

/* ---------------- distributed mode ---------------- */

enum { DV_TF, DV_TW, DV_OWN, DV_HALO = DV_OWN + PARTITION_NFIELDS, DV_ONODE = DV_HALO + PARTITION_NFIELDS, DV_HNODE,
       DV_NB, DV_N };

/* This rank's neighbours: ranks it imports from (owners of its halo nodes) or exports to. */
static int64_t dof_neighbours(const dof_mesh *dm) {
  int size = util_size(), *imp = calloc((size_t)size, sizeof *imp), *all = calloc((size_t)size * size, sizeof *all);
  for (int l = 0; l < dm->nnode; l++)
    if (dm->node_owner[l] != dm->rank) imp[dm->node_owner[l]] = 1;
  MPI_Allgather(imp, size, MPI_INT, all, size, MPI_INT, MPI_COMM_WORLD);
  int64_t n = 0;
  for (int s = 0; s < size; s++) n += s != dm->rank && (all[dm->rank * size + s] || all[s * size + dm->rank]);
  free(imp), free(all);
  return n;
}

static void dof_values(const dof_mesh *dm, const dof_field *f, double *v) {
  v[DV_TF] = v[DV_TW] = 0;
  for (int t = 0; t < dm->ntet; t++) v[dm->tet_kind[t] == MESH_KIND_FLUID ? DV_TF : DV_TW]++;
  for (int k = 0; k < PARTITION_NFIELDS; k++) v[DV_OWN + k] = f[k].nowned, v[DV_HALO + k] = f[k].noverlap - f[k].nowned;
  v[DV_ONODE] = dm->nowned_node, v[DV_HNODE] = dm->nnode - dm->nowned_node;
  v[DV_NB] = (double)dof_neighbours(dm);
}

/* row r of column name of the report equals the dof value */
static void expect_col(const tcsv *t, int r, const char *name, double dof) {
  double rep = tcsv_get(t, r, name);
  EXPECT(rep == dof, "part %d %s: report %g, dof %g", r, name, rep, dof);
}

static void compare_rows(const char *dir, int size, const double *all) {
  char path[4200];
  snprintf(path, sizeof path, "%s/partition_%d.csv", dir, size);
  tcsv t;
  EXPECT(!tcsv_read(path, &t), "cannot read %s", path);
  EXPECT(t.nrow == size, "%d rows, expected %d", t.nrow, size);
  const char *fixed[] = {"tets_fluid", "tets_wall"};
  for (int r = 0; r < size && r < t.nrow; r++) {
    const double *v = all + (size_t)r * DV_N;
    for (int k = 0; k < 2; k++) expect_col(&t, r, fixed[k], v[k]);
    for (int k = 0; k < PARTITION_NFIELDS; k++) {
      char oc[64], hc[64];
      snprintf(oc, sizeof oc, "owned_%s", partition_field_name(k));
      snprintf(hc, sizeof hc, "halo_%s", partition_field_name(k));
      expect_col(&t, r, oc, v[DV_OWN + k]);
      expect_col(&t, r, hc, v[DV_HALO + k]);
    }
    expect_col(&t, r, "owned_nodes", v[DV_ONODE]);
    expect_col(&t, r, "halo_nodes", v[DV_HNODE]);
    expect_col(&t, r, "neighbours", v[DV_NB]);
    EXPECT(v[DV_OWN] > 0 && (size == 1 ? v[DV_HALO] == 0 : v[DV_HALO] > 0),
           "part %d: owned u %g, halo u %g", r, v[DV_OWN], v[DV_HALO]);
    printf("part %d: tets %g+%g, owned u %g p %g d_s %g lambda %g, halo u %g p %g d_s %g lambda %g, neighbours %g\n", r,
           v[DV_TF], v[DV_TW], v[DV_OWN], v[DV_OWN + 1], v[DV_OWN + 2], v[DV_OWN + 3], v[DV_HALO], v[DV_HALO + 1],
           v[DV_HALO + 2], v[DV_HALO + 3], v[DV_NB]);
  }
  free(t.v);
}

static void test_distributed(const char *dir, int nextra, char **extra) {
  char parts[32];
  snprintf(parts, sizeof parts, "%d", util_size());
  CHECK(run_partition(dir, parts, nextra, extra, NULL));
  config c;
  mesh m;
  CHECK(load_case(nextra, extra, &c, &m));
  dof_mesh dm;
  dof_field f[PARTITION_NFIELDS];
  CHECK(build_dof(&c, &m, &dm, f));
  double v[DV_N], *all = util_rank() == 0 ? malloc((size_t)util_size() * DV_N * sizeof *all) : NULL;
  dof_values(&dm, f, v);
  MPI_Gather(v, DV_N, MPI_DOUBLE, all, DV_N, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (util_rank() == 0) compare_rows(dir, util_size(), all);
  free(all);
  for (int k = 0; k < PARTITION_NFIELDS; k++) dof_field_free(&f[k]);
  dof_mesh_free(&dm);
  mesh_free(&m);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  if (argc >= 2 && !strcmp(argv[1], "run")) { /* plain `lamina partition ARGS` (no checks) */
    int st = util_agree(lamina_cmd_partition(argc - 2, argv + 2));
    int code = util_report_failure(st);
    util_finalize();
    return code;
  }
  if (argc < 3 || (strcmp(argv[1], "serial") && strcmp(argv[1], "distributed"))) {
    fprintf(stderr, "usage: %s serial|distributed DIR [-s section.key=value ...]\n"
                    "       %s run CASE.ini --parts N[,N2...] [-s ...]   (= lamina partition)\n", argv[0], argv[0]);
    util_finalize();
    return 2;
  }
  if (!strcmp(argv[1], "serial")) test_serial(argv[2], argc - 3, argv + 3);
  else test_distributed(argv[2], argc - 3, argv + 3);
  int64_t nf = fails;
  TEST_MUST(util_allreduce_sum_int64(&nf, 1));
  if (util_rank() == 0) printf("%s: %lld failure(s)\n", argv[1], (long long)nf);
  util_finalize();
  return nf ? 1 : 0;
}
