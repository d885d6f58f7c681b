/* lamina mesh: build (tube, stenosis or stented generator) or read (Gmsh MSH 4.1) the mesh of a case on rank 0,
 * partition it with METIS (two balance constraints), distribute it (or, with mesh.type = partitioned, read each
 * rank's part of an offline-partitioned directory, docs/parallel.md "Offline partitioning"), and write to
 * <output.directory>/ the blocks
 *   mesh.xdmf      all tets as Tetrahedron_10 with cell fields region, kind, partition and the node
 *                  field flags (DOF_NODE_* bits: boundary tags, Gamma, rings)
 *   boundary.xdmf  the tagged boundary faces and the interface Gamma as Triangle_6 with the cell
 *                  field tag (MESH_FACE_*) and partition
 *   run.ini        the effective configuration, run.json the provenance (io/provenance.h).
 * Also lamina_cmd_load_config, the command-line and data-file parsing shared by the commands. */
#include <stdlib.h>
#include <string.h>

#include "apps/lamina_cmd.h"
#include "dof/dof.h"
#include "fsi/fsi.h"
#include "io/outlock.h"
#include "io/provenance.h"
#include "io/xdmf.h"
#include "mesh/mesh.h"
#include "partition/partition.h"
#include "util/util.h"

int lamina_usage_error = 0;

void lamina_cmd_mesh_usage(FILE *f) {
  fprintf(f,
          "usage: lamina mesh CASE.ini [--force] [-s section.key=value ...]\n"
          "\n"
          "Build the mesh of the case ([mesh] type = tube: the structured straight-tube generator with\n"
          "the lumen and the wall layers; type = stenosis / stented: the same with the plaque of the\n"
          "plaque_* keys (region atheroma), printing the achieved stenosis and the atheroma volume;\n"
          "type = gmsh: read mesh.file, a Gmsh MSH 4.1 ASCII file), check\n"
          "it, partition it over the MPI ranks with METIS ([partition]; two balance constraints, fluid\n"
          "and solid tets) and write to <output.directory>/ (type = partitioned: each rank reads its part\n"
          "of the directory mesh.file written by lamina partition --write; as many ranks as parts):\n"
          "  mesh.xdmf      the P2 tets (Tetrahedron_10) with cell fields region, kind, partition and\n"
          "                 the node field flags (boundary tags, interface, rings)\n"
          "  boundary.xdmf  the tagged boundary faces and the interface (Triangle_6), fields tag, partition\n"
          "  run.ini        the effective configuration (every key; a valid data file)\n"
          "  run.json       provenance: version, git commit, command line, ranks, hosts, times, status\n"
          "Open the .xdmf files in ParaView. With mesh.stats = true, print counts, volumes per region,\n"
          "areas per face tag and element quality. No simulation is run (see lamina run).\n"
          "\n"
          "options:\n"
          "  --force                take over a stale lock of output.directory (its run was killed or\n"
          "                         crashed); never the lock of a running process\n"
          "  -s section.key=value   override a data-file key (repeatable), e.g. -s mesh.refinement=2\n"
          "  -h, --help             this text\n"
          "\n"
          "Like lamina run, lamina mesh holds <output.directory>/lamina.lock while it writes there: a run or\n"
          "mesh in the same directory is refused (exit status 2) naming it (docs/running.md,\n"
          "\"Output-directory lock\").\n"
          "\n"
          "exit status: 0 success, 1 failure (e.g. unreadable or inverted mesh), 2 usage or input error\n"
          "(command line, data file, -s override, output directory locked). Data-file keys: docs/data-file.md.\n");
}

int lamina_cmd_load_config(int argc, char **argv, config *c) {
  const char *path = NULL;
  const char **sets = util_malloc((size_t)(argc > 0 ? argc : 1), sizeof *sets);
  if (!sets) return UTIL_ERROR(UTIL_ERR_MEMORY, "cannot allocate the argument list");
  int nset = 0, st = UTIL_OK;
  for (int i = 0; i < argc && !st; i++) {
    if (!strcmp(argv[i], "-s")) {
      if (i + 1 >= argc) st = UTIL_ERROR(UTIL_ERR_INPUT, "option -s needs an argument section.key=value");
      else sets[nset++] = argv[++i];
    } else if (!strncmp(argv[i], "-s", 2) && argv[i][2]) {
      sets[nset++] = argv[i] + 2;
    } else if (argv[i][0] == '-') {
      st = UTIL_ERROR(UTIL_ERR_INPUT, "unknown option '%s'", argv[i]);
    } else if (path) {
      st = UTIL_ERROR(UTIL_ERR_INPUT, "more than one data file: '%s' and '%s'", path, argv[i]);
    } else {
      path = argv[i];
    }
  }
  if (!st && !path) st = UTIL_ERROR(UTIL_ERR_INPUT, "no data file given (usage: lamina <command> CASE.ini)");
  if (!st) st = config_init(path, nset, sets, c);
  free(sets);
  /* a bad command line, a missing or unreadable data file, a bad key or value: exit status 2 */
  if (st == UTIL_ERR_INPUT || st == UTIL_ERR_IO) lamina_usage_error = 1;
  if (!st) util_log_set_level(c->output.log_level);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* The volume block: every local tet as Tetrahedron_10 over a P2 scalar numbering of all nodes. */
static int lamina_write_volume(const config *c, const dof_mesh *dm) {
  dof_field all;
  UTIL_CHECK(dof_field_create(dm, "all", 2, 1, DOF_KIND_BOTH, &all));
  int st = UTIL_OK;
  int64_t *conn = util_malloc((size_t)dm->ntet * 10 + 1, sizeof *conn);
  int *region = util_malloc((size_t)dm->ntet + 1, sizeof *region);
  int *kind = util_malloc((size_t)dm->ntet + 1, sizeof *kind);
  int *part = util_malloc((size_t)dm->ntet + 1, sizeof *part);
  int *flags = util_malloc((size_t)all.nowned_nodes + 1, sizeof *flags);
  io_xdmf *w = NULL;
  if (!conn || !region || !kind || !part || !flags) st = UTIL_ERR_MEMORY;
  for (int t = 0; !st && t < dm->ntet; t++) {
    for (int a = 0; a < 10; a++) conn[10 * t + a] = all.node_fid[dm->tet_lnode[10 * t + a]];
    region[t] = dm->tet_region[t];
    kind[t] = dm->tet_kind[t];
    part[t] = dm->rank;
  }
  for (int i = 0; !st && i < all.nowned_nodes; i++) flags[i] = dm->node_flags[all.owned_lnode[i]];
  st = util_agree(st);
  if (!st) st = io_xdmf_create(c->output.directory, "mesh", IO_CELL_TET10, all.nowned_nodes,
                               dof_field_owned_xyz(&all), dm->ntet, conn, &w);
  if (!st) st = io_xdmf_begin_step(w, 0.0);
  if (!st) st = io_xdmf_cell_field_int(w, "region", region);
  if (!st) st = io_xdmf_cell_field_int(w, "kind", kind);
  if (!st) st = io_xdmf_cell_field_int(w, "partition", part);
  if (!st) st = io_xdmf_node_field_int(w, "flags", flags);
  if (!st) st = io_xdmf_end_step(w);
  if (w) {
    int cst = io_xdmf_close(&w);
    if (!st) st = cst;
  }
  free(conn), free(region), free(kind), free(part), free(flags);
  dof_field_free(&all);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* The surface block: tagged boundary faces and the interface triangles as Triangle_6. */
static int lamina_write_surface(const config *c, const dof_mesh *dm) {
  char *in_set = util_calloc((size_t)dm->nnode + 1, 1);
  if (!in_set) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (int l = 0; l < dm->nnode; l++) {
    const int *tags = NULL; /* any boundary face group (named ones have no node bit) or Gamma */
    in_set[l] = dof_mesh_node_faces(dm, l, &tags) > 0 || (dm->node_flags[l] & DOF_NODE_FACE(MESH_FACE_INTERFACE));
  }
  dof_field surf;
  int st = dof_field_create_nodeset(dm, "surface", 1, in_set, &surf);
  free(in_set);
  if (st) return util_error_trace(st, __func__, __FILE__, __LINE__);
  int nc = dm->nface + dm->niface;
  int64_t *conn = util_malloc((size_t)nc * 6 + 1, sizeof *conn);
  int *tag = util_malloc((size_t)nc + 1, sizeof *tag);
  int *part = util_malloc((size_t)nc + 1, sizeof *part);
  io_xdmf *w = NULL;
  if (!conn || !tag || !part) st = UTIL_ERR_MEMORY;
  for (int f = 0; !st && f < dm->nface; f++) {
    for (int a = 0; a < 6; a++) conn[6 * f + a] = surf.node_fid[dm->face_lnode[6 * f + a]];
    tag[f] = dm->face_tag[f];
    part[f] = dm->rank;
  }
  for (int f = 0; !st && f < dm->niface; f++) {
    int k = dm->nface + f;
    for (int a = 0; a < 6; a++) conn[6 * k + a] = surf.node_fid[dm->iface_lnode[6 * f + a]];
    tag[k] = MESH_FACE_INTERFACE;
    part[k] = dm->rank;
  }
  st = util_agree(st);
  if (!st) st = io_xdmf_create(c->output.directory, "boundary", IO_CELL_TRI6, surf.nowned_nodes,
                               dof_field_owned_xyz(&surf), nc, conn, &w);
  if (!st) st = io_xdmf_begin_step(w, 0.0);
  if (!st) st = io_xdmf_cell_field_int(w, "tag", tag);
  if (!st) st = io_xdmf_cell_field_int(w, "partition", part);
  if (!st) st = io_xdmf_end_step(w);
  if (w) {
    int cst = io_xdmf_close(&w);
    if (!st) st = cst;
  }
  free(conn), free(tag), free(part);
  dof_field_free(&surf);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static void lamina_log_partition(const dof_mesh *dm) {
  int64_t counts[4] = {dm->ntet, dm->nowned_node, 0, 0};
  for (int t = 0; t < dm->ntet; t++) counts[2 + dm->tet_kind[t]]++;
  int64_t maxc[4] = {counts[0], counts[1], counts[2], counts[3]};
  if (util_allreduce_max_int64(maxc, 4)) return; /* a log line only: nothing to report when the reduction fails */
  double avg_f = (double)dm->ntet_kind_global[MESH_KIND_FLUID] / dm->nparts;
  double avg_s = (double)dm->ntet_kind_global[MESH_KIND_SOLID] / dm->nparts;
  util_log(UTIL_LOG_INFO, "partition: %d part(s); max tets per rank %lld (fluid %lld, solid %lld); "
           "imbalance fluid %.3f, solid %.3f; max owned P2 nodes %lld",
           dm->nparts, (long long)maxc[0], (long long)maxc[2], (long long)maxc[3],
           avg_f > 0 ? (double)maxc[2] / avg_f : 1.0, avg_s > 0 ? (double)maxc[3] / avg_s : 1.0,
           (long long)maxc[1]);
}

/* mesh.stats: rank 0 builds the global mesh once more and prints its statistics (a diagnostic; there is no
 * global mesh with mesh.type = partitioned: a warning names the way to get them). */
static int lamina_mesh_stats(const config *c) {
  if (!c->mesh.stats) return UTIL_OK;
  if (c->mesh.type == CONFIG_MESH_PARTITIONED) {
    util_log(UTIL_LOG_WARN, "mesh.stats needs the global mesh, which a partitioned mesh does not have: run lamina "
             "mesh on the case that was partitioned");
    return UTIL_OK;
  }
  mesh m;
  memset(&m, 0, sizeof m);
  int st = UTIL_OK;
  if (util_rank() == 0) {
    mesh_stats s;
    st = fsi_case_build_mesh(c, &m);
    if (!st) st = mesh_compute_stats(&m, &s);
    if (!st) mesh_print_stats(&m, &s);
  }
  mesh_free(&m);
  st = util_agree(st);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* This rank's part of the mesh as a run gets it (fsi_case_dof_mesh: built on rank 0 and distributed, or read
 * from an offline-partitioned directory), the counts in the log and the provenance, the partition log, then
 * mesh.xdmf/boundary.xdmf. */
static int lamina_mesh_distribute_write(const config *c, io_prov *prov) {
  double t0 = util_wtime();
  dof_mesh dm;
  fsi_mesh_info info;
  memset(&dm, 0, sizeof dm);
  int st = fsi_case_dof_mesh(c, &dm, &info);
  if (!st) {
    util_log(UTIL_LOG_INFO, "mesh: %lld vertices, %lld tets, %lld boundary faces, %lld interface faces (%.2f s)",
             (long long)info.nv, (long long)info.ntet, (long long)info.nface, (long long)info.niface, util_wtime() - t0);
    st = io_prov_set_int(prov, "mesh.vertices", info.nv);
    if (!st) st = io_prov_set_int(prov, "mesh.tets", info.ntet);
    if (!st) st = io_prov_set_int(prov, "mesh.boundary_faces", info.nface);
    if (!st) st = io_prov_set_int(prov, "mesh.interface_faces", info.niface);
    if (!st) st = io_prov_set_int(prov, "mesh.p2_nodes", dm.nnode_global);
    if (!st) st = io_prov_set_int(prov, "mesh.parts", dm.nparts);
    st = util_agree(st);
  }
  if (!st) {
    lamina_log_partition(&dm);
    util_log(UTIL_LOG_INFO, "P2 nodes: %lld (vertices %lld, edges %lld)", (long long)dm.nnode_global,
             (long long)dm.nv, (long long)dm.ne);
  }
  if (!st) st = lamina_write_volume(c, &dm);
  if (!st) st = lamina_write_surface(c, &dm);
  if (!st) util_log(UTIL_LOG_INFO, "wrote %s/mesh.xdmf and %s/boundary.xdmf (%.2f s)", c->output.directory,
                    c->output.directory, util_wtime() - t0);
  dof_mesh_free(&dm);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Collective: write <output.directory>/run.ini and start run.json (status "running"). */
static int lamina_mesh_prov_start(const config *c, io_prov **prov) {
  char path[CONFIG_PATH_MAX + 16];
  UTIL_CHECK(io_prov_path(path, sizeof path, c->output.directory, IO_PROV_INI_NAME));
  UTIL_CHECK(io_prov_write_ini(c, path));
  UTIL_CHECK(io_prov_path(path, sizeof path, c->output.directory, IO_PROV_JSON_NAME));
  UTIL_CHECK(io_prov_create(path, 0, NULL, prov));
  int st = io_prov_set_string(*prov, "data_file", c->source_file);
  if (!st) st = io_prov_set_string(*prov, "effective_config", IO_PROV_INI_NAME);
  st = util_agree(st);
  if (!st) st = io_prov_write(*prov);
  if (st) io_prov_free(prov);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Remove --force from argv (in place; *argc shrinks); *force = 1 if it was there. */
static void lamina_mesh_split_force(int *argc, char **argv, int *force) {
  int n = 0;
  *force = 0;
  for (int i = 0; i < *argc; i++) {
    if (!strcmp(argv[i], "--force")) *force = 1;
    else argv[n++] = argv[i];
  }
  *argc = n;
}

/* Provenance, the mesh statistics and the mesh files, with output.directory locked. */
static int lamina_mesh_locked(const config *c) {
  io_prov *prov = NULL;
  UTIL_CHECK(lamina_mesh_prov_start(c, &prov));
  int st = lamina_mesh_stats(c);
  if (!st) st = lamina_mesh_distribute_write(c, prov);
  st = util_agree(st);
  int wst = io_prov_finish(prov, st ? (st == UTIL_ERR_INPUT ? UTIL_EXIT_USAGE : UTIL_EXIT_FAILURE) : UTIL_EXIT_OK,
                           NULL);
  io_prov_free(&prov);
  if (!st) st = wst;
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int lamina_cmd_mesh(int argc, char **argv) {
  int force = 0;
  lamina_mesh_split_force(&argc, argv, &force);
  config c;
  UTIL_CHECK(lamina_cmd_load_config(argc, argv, &c));
  io_lock *lock = NULL; /* one run or mesh per output directory (docs/running.md "Output-directory lock") */
  int st = io_lock_acquire(c.output.directory, force, &lock);
  if (!st) st = lamina_mesh_locked(&c);
  io_lock_release(&lock);
  if (st == UTIL_ERR_INPUT) lamina_usage_error = 1; /* a bad mesh file, the memory check, a refused lock: exit 2 */
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
