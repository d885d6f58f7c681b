/* lamina partition: the partition report of a case for any number of parts without that many ranks
 * (docs/hpc.md "Partition report"), and with --write DIR the offline partitioning: the parts a run on N
 * ranks would hold, one HDF5 file per part plus a manifest, read by a run with mesh.type = partitioned
 * (core/dof/dof_part.h; docs/parallel.md "Offline partitioning"). Rank 0 builds the global mesh exactly as a run does ([mesh]),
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
#include "dof/dof.h"
#include "dof/dof_part.h"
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
          "       lamina partition CASE.ini --parts N --write DIR [-s section.key=value ...]\n"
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
          "Offline partitioning (--write DIR, one N): instead of the report, write to DIR exactly what each\n"
          "rank of a run on N ranks would hold after the in-memory distribution (its tets, P2 nodes with\n"
          "global ids, coordinates, owners, flags, face tags, interface triangles, the region and boundary\n"
          "tables and the global counts): DIR/part_<r>.h5 for r = 0..N-1 and DIR/manifest.h5 (format,\n"
          "version, N, mesh fingerprint, global counts, per-part sizes and checksums; written last).\n"
          "Then run on exactly N ranks with -s mesh.type=partitioned -s mesh.file=DIR: each rank reads\n"
          "only its own part, so no rank builds or holds the whole mesh (docs/parallel.md \"Offline\n"
          "partitioning\"). A run on another number of ranks is refused (exit status 2).\n"
          "\n"
          "options:\n"
          "  --parts N[,N2,...]     part counts to report (each >= 1), e.g. --parts 64,256,1024,4096\n"
          "  --write DIR            write the N parts of the (single) --parts N to the directory DIR\n"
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

/* Take --parts LIST / --parts=LIST and --write DIR / --write=DIR out of argv; the other arguments go to
 * rest (for lamina_cmd_load_config). */
static int pr_split_args(int argc, char **argv, char **rest, int *nrest, int **parts, int *nparts,
                         const char **write) {
  const char *list = NULL;
  *nrest = 0;
  *write = NULL;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--parts")) {
      if (i + 1 >= argc) return UTIL_ERROR(UTIL_ERR_INPUT, "option --parts needs an argument N[,N2,...]");
      list = argv[++i];
    } else if (!strncmp(argv[i], "--parts=", 8)) {
      list = argv[i] + 8;
    } else if (!strcmp(argv[i], "--write")) {
      if (i + 1 >= argc || !argv[i + 1][0]) return UTIL_ERROR(UTIL_ERR_INPUT, "option --write needs a directory DIR");
      *write = argv[++i];
    } else if (!strncmp(argv[i], "--write=", 8)) {
      if (!argv[i][8]) return UTIL_ERROR(UTIL_ERR_INPUT, "option --write needs a directory DIR");
      *write = argv[i] + 8;
    } else {
      rest[(*nrest)++] = argv[i];
    }
  }
  if (!list) return UTIL_ERROR(UTIL_ERR_INPUT, "option --parts N[,N2,...] is required");
  UTIL_CHECK(pr_parse_parts(list, parts, nparts));
  if (*write && *nparts != 1)
    return UTIL_ERROR(UTIL_ERR_INPUT, "--write DIR takes one part count (--parts '%s' has %d)", list, *nparts);
  return UTIL_OK;
}

/* ============================== mesh and partition (rank 0) ============================== */

/* The global mesh of the case, as a run builds it: [mesh] type = gmsh reads mesh.file, type = tube
 * calls the generator with the [mesh] keys (stenosis / stented: also the plaque keys; io/mesh_config.h, shared with
 * fsi/case.c, as this file is also linked without lamina_fsi); then mesh_check. */
static int pr_build_mesh(const config *c, mesh *m) {
  memset(m, 0, sizeof *m);
  if (c->mesh.type == CONFIG_MESH_PARTITIONED)
    return UTIL_ERROR(UTIL_ERR_INPUT, "lamina partition needs the case's global mesh ([mesh] type = tube, stenosis, "
                      "stented or gmsh); type = partitioned ('%s') is already partitioned", c->mesh.file);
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

/* ============================== offline partitioning (--write) ============================== */

typedef struct {
  const char *dir;
  dof_part_info *info;
  int64_t min_tet, max_tet, max_node, bytes;
} pw_ctx;

/* dof_mesh_parts callback: write part r and record its counts, checksum and size for the manifest. */
static int pw_emit(void *user, int r, const dof_mesh *dm) {
  pw_ctx *w = user;
  dof_part_info *in = w->info;
  dof_part_counts(dm, in->part_counts + (size_t)DOF_PART_NCOUNT * r);
  UTIL_CHECK(dof_part_write(w->dir, dm, in->fingerprint, &in->part_checksum[r], &in->part_bytes[r]));
  if (r == 0) {
    in->nnode_global = dm->nnode_global, in->ntet_kind[0] = dm->ntet_kind_global[0];
    in->ntet_kind[1] = dm->ntet_kind_global[1], in->nface_global = dm->nface_global;
    in->niface_global = dm->niface_global;
    w->min_tet = dm->ntet;
  }
  if (dm->ntet < w->min_tet) w->min_tet = dm->ntet;
  if (dm->ntet > w->max_tet) w->max_tet = dm->ntet;
  if (dm->nnode > w->max_node) w->max_node = dm->nnode;
  w->bytes += in->part_bytes[r];
  return UTIL_OK;
}

/* The "section.key=value\n" lines of the [mesh] and [partition] keys of c (the manifest's source_keys). */
static int pw_keys(const config *c, char **out) {
  size_t cap = 256, len = 0;
  UTIL_ALLOC(*out, cap);
  (*out)[0] = 0;
  char name[160], val[CONFIG_PATH_MAX + 64];
  for (int i = 0; i < config_key_count(); i++) {
    const char *sec, *key;
    UTIL_CHECK(config_key_at(i, &sec, &key));
    if (strcmp(sec, "mesh") && strcmp(sec, "partition")) continue;
    snprintf(name, sizeof name, "%s.%s", sec, key);
    UTIL_CHECK(config_get(c, name, val, sizeof val));
    size_t need = strlen(name) + strlen(val) + 3;
    if (len + need > cap) {
      char *p = util_realloc(*out, cap = 2 * (len + need), 1);
      if (!p) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
      *out = p;
    }
    len += (size_t)snprintf(*out + len, cap - len, "%s=%s\n", name, val);
  }
  return UTIL_OK;
}

/* The arguments of this invocation without --parts (a refused run appends --parts <its ranks>). */
static void pw_command(int argc, char **argv, char *buf, size_t n) {
  size_t k = 0;
  buf[0] = 0;
  for (int i = 0; i < argc && k + 1 < n; i++) {
    if (!strcmp(argv[i], "--parts")) { i++; continue; }
    if (!strncmp(argv[i], "--parts=", 8)) continue;
    int w = snprintf(buf + k, n - k, "%s%s", k ? " " : "", argv[i]);
    if (w < 0 || (size_t)w >= n - k) break;
    k += (size_t)w;
  }
}

/* Rank 0: build the global mesh once, partition it for nparts ranks as dof_mesh_build does, write every
 * part and then the manifest (core/dof/dof_part.h). */
static int pw_write(const config *c, int nparts, const char *dir, int argc, char **argv) {
  double t0 = util_wtime();
  mesh m;
  dof_part_info in;
  memset(&in, 0, sizeof in);
  int *part = NULL;
  int st = pr_build_mesh(c, &m);
  double t1 = util_wtime(), t2 = t1, t3 = t1;
  const char *method = c->partition.method == CONFIG_PARTITION_BLOCK ? "block" : "metis";
  if (!st && !(part = util_malloc((size_t)m.ntet + 1, sizeof *part)))
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  if (!st) st = dof_mesh_partition(&m, method, nparts, c->partition.imbalance, part);
  t2 = util_wtime();
  in.version = DOF_PART_VERSION, in.nparts = nparts;
  in.part_counts = util_calloc((size_t)DOF_PART_NCOUNT * nparts + 1, sizeof *in.part_counts);
  in.part_bytes = util_calloc((size_t)nparts + 1, sizeof *in.part_bytes);
  in.part_checksum = util_calloc((size_t)nparts + 1, sizeof *in.part_checksum);
  if (!st && (!in.part_counts || !in.part_bytes || !in.part_checksum))
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  pw_ctx w = {.dir = dir, .info = &in};
  if (!st) {
    in.fingerprint = mesh_fingerprint(&m);
    in.mesh_nv = m.nv, in.mesh_ntet = m.ntet, in.mesh_nface = m.nface, in.mesh_niface = m.niface;
    snprintf(in.method, sizeof in.method, "%s", method);
    in.imbalance = c->partition.imbalance;
    snprintf(in.source, sizeof in.source, "%s", c->source_file);
    pw_command(argc, argv, in.command, sizeof in.command);
    st = pw_keys(c, &in.keys);
  }
  if (!st) st = dof_part_begin(dir);
  if (!st) st = dof_mesh_parts(&m, part, nparts, pw_emit, &w);
  t3 = util_wtime();
  if (!st) st = dof_part_write_manifest(dir, &in);
  if (!st) {
    int64_t rss, peak;
    util_rss(&rss, &peak);
    util_log(UTIL_LOG_INFO, "partitioned mesh: %lld vertices, %lld tets, %lld P2 nodes, fingerprint %016llx",
             (long long)m.nv, (long long)m.ntet, (long long)in.nnode_global, (unsigned long long)in.fingerprint);
    util_log(UTIL_LOG_INFO, "wrote %s: %d part(s) (%s, imbalance %.3g), tets per part %lld-%lld, up to %lld P2 nodes, "
             "%.1f MB in all; mesh %.2f s, partition %.2f s, parts %.2f s; peak resident %.0f MB", dir, nparts, method,
             c->partition.imbalance, (long long)w.min_tet, (long long)w.max_tet, (long long)w.max_node,
             (double)w.bytes / 1048576.0, t1 - t0, t2 - t1, t3 - t2, (double)peak / 1048576.0);
    util_log(UTIL_LOG_INFO, "run it on %d rank(s): mpiexec -n %d lamina run CASE -s mesh.type=partitioned -s "
             "mesh.file=%s", nparts, nparts, dir);
  }
  free(part);
  dof_part_info_free(&in);
  mesh_free(&m);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int lamina_cmd_partition(int argc, char **argv) {
  char **rest = util_malloc((size_t)argc + 1, sizeof *rest);
  if (!rest) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  int nrest = 0, nparts = 0, *parts = NULL;
  const char *write = NULL;
  int st = pr_split_args(argc, argv, rest, &nrest, &parts, &nparts, &write);
  if (st) lamina_usage_error = 1;
  config c;
  if (!st) st = lamina_cmd_load_config(nrest, rest, &c);
  if (!st && write) {
    st = util_agree(util_rank() == 0 ? pw_write(&c, parts[0], write, argc, argv) : UTIL_OK);
    if (st == UTIL_ERR_INPUT) lamina_usage_error = 1;
  } else if (!st) {
    st = pr_run(&c, parts, nparts);
  }
  free(rest), free(parts);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
