/* lamina partition: the partition report of a case for any number of parts without that many ranks
 * (docs/hpc.md "Partition report"). Rank 0 builds the global mesh exactly as a run does ([mesh]),
 * partitions it as dof_mesh_build does for N ranks ([partition]: METIS with the two constraints fluid
 * and solid tets, or the block split) and counts, per part, the tets, the owned and halo DoFs of the
 * five fields and the neighbours (core/partition/report.h), then prints a table and writes
 *   <output.directory>/partition_<N>.csv     one row per part
 *   <output.directory>/partition_summary.csv one row per N of this invocation (totals)
 * scripts/plot_partition.py draws the imbalance per field and the halo fraction against N from the
 * summary. Other ranks, if any, only wait. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apps/lamina_cmd.h"
#include "io/csv.h"
#include "io/mesh_config.h"
#include "mesh/mesh.h"
#include "partition/partition.h"
#include "partition/report.h"
#include "util/util.h"

/* Per-part rows are printed on screen up to this many parts (always written to the CSV). */
enum { PR_TABLE_MAX_ROWS = 64 };
enum { PR_PART_COLS = 3 + 2 * (PARTITION_NFIELDS + 1) + 3, PR_SUMMARY_COLS = 28 };

void lamina_cmd_partition_usage(FILE *f) {
  fprintf(f,
          "usage: lamina partition CASE.ini --parts N[,N2,...] [-s section.key=value ...]\n"
          "\n"
          "Partition report for N parts without N ranks (serial; on more ranks, rank 0 does the work).\n"
          "Builds the case's global mesh as `lamina run` does ([mesh]), partitions it as a run on N ranks\n"
          "would ([partition]: METIS with the fluid and solid tets as two balance constraints, or block)\n"
          "and reports per part the fluid and wall tets, the owned and halo (ghost) DoFs of u, p, d_s,\n"
          "lambda and d_f (ownership = smallest part touching a node, as in core/dof) and the neighbours;\n"
          "in total the imbalance (max/mean) per constraint and per field, the edge cut (METIS objval),\n"
          "the halo DoFs of one block matvec and the largest and smallest part. Per-part rows are shown\n"
          "for N <= %d. Written to <output.directory>/: partition_<N>.csv (one row per part) and\n"
          "partition_summary.csv (one row per N). Plot: python3 scripts/plot_partition.py\n"
          "<output.directory>/partition_summary.csv (imbalance per field and halo fraction against N).\n"
          "\n"
          "options:\n"
          "  --parts N[,N2,...]     part counts to report (each >= 1), e.g. --parts 64,256,1024,4096\n"
          "  -s section.key=value   override a data-file key (repeatable), e.g. -s mesh.refinement=2\n"
          "  -h, --help             this text\n",
          PR_TABLE_MAX_ROWS);
}

/* ============================== command line ============================== */

/* Parse "N[,N2,...]" into a new array of part counts (each in [1, INT_MAX]). */
static int pr_parse_parts(const char *s, int **parts, int *nparts) {
  int cap = 1;
  for (const char *c = s; *c; c++) cap += *c == ',';
  UTIL_ALLOC(*parts, cap);
  *nparts = 0;
  const char *c = s;
  for (;;) {
    char *end = NULL;
    long v = strtol(c, &end, 10);
    if (end == c || v < 1 || v > INT_MAX || (*end && *end != ','))
      return UTIL_ERROR(UTIL_ERR_INPUT, "--parts '%s': expected a comma-separated list of integers >= 1", s);
    (*parts)[(*nparts)++] = (int)v;
    if (!*end) break;
    c = end + 1;
  }
  return UTIL_OK;
}

/* Take --parts LIST / --parts=LIST out of argv; the other arguments go to rest (for
 * lamina_cmd_load_config). */
static int pr_split_args(int argc, char **argv, char **rest, int *nrest, int **parts, int *nparts) {
  const char *list = NULL;
  *nrest = 0;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--parts")) {
      if (i + 1 >= argc) return UTIL_ERROR(UTIL_ERR_INPUT, "option --parts needs an argument N[,N2,...]");
      list = argv[++i];
    } else if (!strncmp(argv[i], "--parts=", 8)) {
      list = argv[i] + 8;
    } else {
      rest[(*nrest)++] = argv[i];
    }
  }
  if (!list) return UTIL_ERROR(UTIL_ERR_INPUT, "option --parts N[,N2,...] is required");
  UTIL_CHECK(pr_parse_parts(list, parts, nparts));
  return UTIL_OK;
}

/* ============================== mesh and partition (rank 0) ============================== */

/* The global mesh of the case, as a run builds it: [mesh] type = gmsh reads mesh.file, type = tube
 * calls the generator with the [mesh] keys (stenosis / stented: also the plaque keys; io/mesh_config.h, shared with
 * fsi/case.c, as this file is also linked without lamina_fsi); then mesh_check. */
static int pr_build_mesh(const config *c, mesh *m) {
  memset(m, 0, sizeof *m);
  if (c->mesh.type == CONFIG_MESH_GMSH) {
    UTIL_CHECK(mesh_read_msh(c->mesh.file, m));
  } else if (c->mesh.type == CONFIG_MESH_STENOSIS || c->mesh.type == CONFIG_MESH_STENTED) {
    mesh_stenosis_params p;
    io_mesh_stenosis_params(c, &p); /* the same [mesh] mapping as fsi/case.c */
    UTIL_CHECK(mesh_stenosis_create(&p, m, NULL));
  } else {
    mesh_tube_params p;
    io_mesh_tube_params(c, &p);
    UTIL_CHECK(mesh_tube_create(&p, m));
  }
  UTIL_CHECK(mesh_check(m));
  return UTIL_OK;
}

/* The partition dof_mesh_build computes for nparts ranks ([partition] method and imbalance). */
static int pr_partition(const config *c, const mesh *m, int nparts, int *part) {
  if (c->partition.method == CONFIG_PARTITION_BLOCK) UTIL_CHECK(partition_block(m, nparts, part));
  else UTIL_CHECK(partition_metis(m, nparts, c->partition.imbalance, part));
  return UTIL_OK;
}

/* Rank 0: partition into nparts and compute the report; seconds spent in each phase. */
static int pr_compute(const config *c, const mesh *m, const partition_nodes *pn, int nparts, partition_report *r,
                      double sec[2]) {
  int *part;
  UTIL_ALLOC(part, m->ntet + 1);
  double t0 = util_wtime();
  int st = pr_partition(c, m, nparts, part);
  double t1 = util_wtime();
  if (!st) st = partition_report_compute(m, pn, part, nparts, r);
  sec[0] = t1 - t0, sec[1] = util_wtime() - t1;
  free(part);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ============================== screen ============================== */

static void pr_log_part_row(int p, const partition_part *q) {
  char own[96];
  int k = 0;
  for (int f = 0; f < PARTITION_NFIELDS; f++)
    k += snprintf(own + k, sizeof own - (size_t)k, " %9lld", (long long)q->owned[f]);
  util_log(UTIL_LOG_INFO, "  %5d %8lld %8lld%s %10lld %9lld %9lld %5d", p, (long long)q->ntet[0], (long long)q->ntet[1],
           own, (long long)q->owned_total, (long long)q->halo_total, (long long)q->halo_nodes, q->nneighbours);
}

static void pr_log_table(const partition_report *r) {
  util_log(UTIL_LOG_INFO, "  %5s %8s %8s %9s %9s %9s %9s %9s %10s %9s %9s %5s", "part", "tets_f", "tets_w", "own_u",
           "own_p", "own_d_s", "own_lam", "own_d_f", "own_all", "halo_dof", "halo_nd", "nbrs");
  for (int p = 0; p < r->nparts; p++) pr_log_part_row(p, &r->part[p]);
}

/* The totals of one report (and the per-part table for small N). */
static void pr_log_report(const config *c, const partition_nodes *pn, const partition_report *r, const double sec[2]) {
  const char *method = c->partition.method == CONFIG_PARTITION_BLOCK ? "block" : "metis";
  util_log(UTIL_LOG_INFO, "partition report: %d part(s), %s, imbalance tolerance %.3g (partition %.2f s, count %.2f s)",
           r->nparts, method, c->partition.imbalance, sec[0], sec[1]);
  if (r->nparts <= PR_TABLE_MAX_ROWS) pr_log_table(r);
  util_log(UTIL_LOG_INFO, "  imbalance (max/mean): tets fluid %.3f, wall %.3f; DoFs u %.3f, p %.3f, d_s %.3f, "
           "lambda %.3f, d_f %.3f, all %.3f", r->imb_tets[0], r->imb_tets[1], r->imb_field[0], r->imb_field[1],
           r->imb_field[2], r->imb_field[3], r->imb_field[4], r->imb_total);
  util_log(UTIL_LOG_INFO, "  edge cut %lld faces; halo DoFs per block matvec %lld (u %lld, p %lld, d_s %lld, "
           "lambda %lld, d_f %lld) = %.2f%% of %lld DoFs", (long long)r->edge_cut, (long long)r->halo_total,
           (long long)r->halo[0], (long long)r->halo[1], (long long)r->halo[2], (long long)r->halo[3], (long long)r->halo[4],
           100.0 * r->halo_fraction, (long long)pn->ndof);
  util_log(UTIL_LOG_INFO, "  largest part %d (%lld DoFs), smallest part %d (%lld DoFs); neighbours max %d, mean %.2f",
           r->largest, (long long)r->part[r->largest].owned_total, r->smallest,
           (long long)r->part[r->smallest].owned_total, r->max_neighbours, r->mean_neighbours);
}

static void pr_log_mesh(const mesh *m, const partition_nodes *pn, double sec) {
  util_log(UTIL_LOG_INFO, "mesh: %lld vertices, %lld tets (%lld fluid, %lld wall), %lld P2 nodes (%.2f s)",
           (long long)m->nv, (long long)m->ntet, (long long)pn->ntet_kind[0], (long long)pn->ntet_kind[1],
           (long long)pn->nnode, sec);
  util_log(UTIL_LOG_INFO, "DoFs: u %lld, p %lld, d_s %lld, lambda %lld, d_f %lld, total %lld",
           (long long)pn->field_dofs[0], (long long)pn->field_dofs[1], (long long)pn->field_dofs[2],
           (long long)pn->field_dofs[3], (long long)pn->field_dofs[4], (long long)pn->ndof);
}

/* ============================== CSV ============================== */

/* Header "prefix_u,prefix_p,...,prefix_total" appended to h at position *k. */
static void pr_field_columns(char *h, size_t cap, size_t *k, const char *prefix) {
  for (int f = 0; f < PARTITION_NFIELDS; f++)
    *k += (size_t)snprintf(h + *k, cap - *k, ",%s_%s", prefix, partition_field_name(f));
  *k += (size_t)snprintf(h + *k, cap - *k, ",%s_total", prefix);
}

/* [collective] partition_<N>.csv: one row per part (rank 0 writes). */
static int pr_write_parts(const config *c, int nparts, const partition_report *r) {
  char path[CONFIG_PATH_MAX + 64], h[1024];
  snprintf(path, sizeof path, "%s/partition_%d.csv", c->output.directory, nparts);
  size_t k = (size_t)snprintf(h, sizeof h, "part,tets_fluid,tets_wall");
  pr_field_columns(h, sizeof h, &k, "owned");
  pr_field_columns(h, sizeof h, &k, "halo");
  snprintf(h + k, sizeof h - k, ",owned_nodes,halo_nodes,neighbours");
  io_csv *f = NULL;
  UTIL_CHECK(io_csv_open(path, h, 0, &f));
  int st = UTIL_OK;
  for (int p = 0; util_rank() == 0 && p < nparts && !st; p++) {
    const partition_part *q = &r->part[p];
    double v[PR_PART_COLS];
    int j = 0;
    v[j++] = p, v[j++] = (double)q->ntet[0], v[j++] = (double)q->ntet[1];
    for (int fl = 0; fl < PARTITION_NFIELDS; fl++) v[j++] = (double)q->owned[fl];
    v[j++] = (double)q->owned_total;
    for (int fl = 0; fl < PARTITION_NFIELDS; fl++) v[j++] = (double)q->halo[fl];
    v[j++] = (double)q->halo_total;
    v[j++] = (double)q->owned_nodes, v[j++] = (double)q->halo_nodes, v[j++] = q->nneighbours;
    st = io_csv_row(f, j, v);
  }
  int sc = io_csv_close(&f);
  st = util_agree(st ? st : sc);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static const char *pr_summary_header(void) {
  static char h[1024];
  size_t k = (size_t)snprintf(h, sizeof h,
                              "nparts,dofs_total,tets_fluid,tets_wall,imbalance_tets_fluid,imbalance_tets_wall");
  for (int f = 0; f < PARTITION_NFIELDS; f++)
    k += (size_t)snprintf(h + k, sizeof h - k, ",imbalance_%s", partition_field_name(f));
  k += (size_t)snprintf(h + k, sizeof h - k, ",imbalance_total,edge_cut");
  pr_field_columns(h, sizeof h, &k, "halo");
  snprintf(h + k, sizeof h - k, ",halo_fraction,neighbours_max,neighbours_mean,largest_part,largest_dofs,"
           "smallest_part,smallest_dofs,seconds_partition,seconds_report");
  return h;
}

/* One summary row (rank 0). */
static int pr_summary_row(io_csv *f, const partition_nodes *pn, const partition_report *r, const double sec[2]) {
  double v[PR_SUMMARY_COLS];
  int j = 0;
  v[j++] = r->nparts, v[j++] = (double)pn->ndof, v[j++] = (double)pn->ntet_kind[0], v[j++] = (double)pn->ntet_kind[1];
  v[j++] = r->imb_tets[0], v[j++] = r->imb_tets[1];
  for (int fl = 0; fl < PARTITION_NFIELDS; fl++) v[j++] = r->imb_field[fl];
  v[j++] = r->imb_total, v[j++] = (double)r->edge_cut;
  for (int fl = 0; fl < PARTITION_NFIELDS; fl++) v[j++] = (double)r->halo[fl];
  v[j++] = (double)r->halo_total, v[j++] = r->halo_fraction, v[j++] = r->max_neighbours, v[j++] = r->mean_neighbours;
  v[j++] = r->largest, v[j++] = (double)r->part[r->largest].owned_total;
  v[j++] = r->smallest, v[j++] = (double)r->part[r->smallest].owned_total;
  v[j++] = sec[0], v[j++] = sec[1];
  UTIL_CHECK(io_csv_row(f, j, v));
  return UTIL_OK;
}

/* ============================== the command ============================== */

/* [collective] For every part count: compute on rank 0, print, write partition_<N>.csv and a summary row. */
static int pr_run_counts(const config *c, const mesh *m, const partition_nodes *pn, const int *parts, int nparts) {
  char path[CONFIG_PATH_MAX + 64];
  snprintf(path, sizeof path, "%s/partition_summary.csv", c->output.directory);
  io_csv *sum = NULL;
  UTIL_CHECK(io_csv_open(path, pr_summary_header(), 0, &sum));
  int st = UTIL_OK;
  for (int i = 0; i < nparts && !st; i++) {
    partition_report r;
    memset(&r, 0, sizeof r);
    double sec[2] = {0, 0};
    st = util_rank() == 0 ? pr_compute(c, m, pn, parts[i], &r, sec) : UTIL_OK;
    st = util_agree(st);
    if (!st && util_rank() == 0) pr_log_report(c, pn, &r, sec);
    if (!st) st = pr_write_parts(c, parts[i], &r);
    if (!st && util_rank() == 0) st = pr_summary_row(sum, pn, &r, sec);
    st = util_agree(st);
    partition_report_free(&r);
  }
  int sc = io_csv_close(&sum);
  st = util_agree(st ? st : sc);
  if (!st) util_log(UTIL_LOG_INFO, "wrote %s/partition_<N>.csv and %s; plot: python3 scripts/plot_partition.py %s",
                    c->output.directory, path, path);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* [collective] Mesh and node data on rank 0, then the reports. */
static int pr_run(const config *c, const int *parts, int nparts) {
  mesh m;
  partition_nodes pn;
  memset(&m, 0, sizeof m), memset(&pn, 0, sizeof pn);
  double t0 = util_wtime();
  int st = UTIL_OK;
  if (util_rank() == 0) {
    st = pr_build_mesh(c, &m);
    if (!st) st = partition_nodes_build(&m, &pn);
    if (!st) pr_log_mesh(&m, &pn, util_wtime() - t0);
  }
  st = util_agree(st);
  if (!st) st = pr_run_counts(c, &m, &pn, parts, nparts);
  partition_nodes_free(&pn);
  mesh_free(&m);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int lamina_cmd_partition(int argc, char **argv) {
  char **rest = util_malloc((size_t)argc + 1, sizeof *rest);
  if (!rest) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  int nrest = 0, nparts = 0, *parts = NULL;
  int st = pr_split_args(argc, argv, rest, &nrest, &parts, &nparts);
  if (st) lamina_usage_error = 1;
  config c;
  if (!st) st = lamina_cmd_load_config(nrest, rest, &c);
  if (!st) st = pr_run(&c, parts, nparts);
  free(rest), free(parts);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
