/* fsi case set-up from the data file: the global mesh (rank 0) from [mesh], or each rank's part of an
 * offline-partitioned mesh (docs/parallel.md "Offline partitioning"); materials and boundary conditions
 * come from the registry (fsi/registry.h, docs/registry.md). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dof/dof_part.h"
#include "fsi.h"
#include "io/mesh_config.h"
#include "memcheck.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

int fsi_case_build_mesh(const config *c, mesh *m) {
  memset(m, 0, sizeof *m);
  if (c->mesh.type == CONFIG_MESH_PARTITIONED)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] type = partitioned: '%s' holds one part per rank and no global mesh "
                      "(build the global mesh from the case that was partitioned)", c->mesh.file);
  if (c->mesh.type == CONFIG_MESH_GMSH) {
    if (c->mesh.refinement != 1) /* never silently ignored (docs/mesh.md "Gmsh reader") */
      return UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] refinement = %d: refinement applies to the generated tube, not to the "
                        "Gmsh mesh '%s'; allowed: 1 (the default); re-mesh finer with Gmsh (e.g. gmsh -3 -format msh41 "
                        "-clscale 0.5 CASE.geo, or Mesh.CharacteristicLengthMax in the .geo)", c->mesh.refinement,
                        c->mesh.file);
    UTIL_CHECK(io_mesh_check_keys(c)); /* no tube or plaque key is silently ignored (docs/mesh.md) */
    UTIL_CHECK(mesh_read_msh_checked(c->mesh.file, fsi_mem_check_msh, (void *)c, m)); /* memcheck.h */
    return UTIL_OK;
  }
  UTIL_CHECK(io_mesh_check_keys(c)); /* type = tube: no plaque key (docs/mesh.md "Keys of each mesh type") */
  UTIL_CHECK(fsi_mem_check_tube(c)); /* before generating: docs/running.md "Memory check" */
  /* mesh.type = stenosis / stented: the tube keys plus the plaque keys (docs/mesh.md "Stenosis and stented
   * generators"); plaque_center < 0 means length / 2 (io/mesh_config.h). */
  if (c->mesh.type == CONFIG_MESH_STENOSIS || c->mesh.type == CONFIG_MESH_STENTED) {
    mesh_stenosis_params sp;
    io_mesh_stenosis_params(c, &sp);
    UTIL_CHECK(mesh_stenosis_create(&sp, m, NULL));
    return UTIL_OK;
  }
  mesh_tube_params p;
  io_mesh_tube_params(c, &p);
  UTIL_CHECK(mesh_tube_create(&p, m));
  return UTIL_OK;
}


/* ============================== distributed mesh (docs/parallel.md) ============================== */

/* Bytes of the arrays and tables of a dof_mesh (the start-up memory line). */
static double case_part_bytes(dof_mesh *dm) {
  dof_mesh_array a[DOF_MESH_MAX_ARRAYS];
  int n = dof_mesh_arrays(dm, a);
  double b = (double)dm->nregion * sizeof *dm->region + (double)dm->nboundary * sizeof *dm->boundary;
  for (int i = 0; i < n; i++) b += (double)a[i].n * (double)dof_mesh_type_size(a[i].type);
  return b;
}

/* In memory: rank 0 builds, checks and hashes the global mesh, which dof_mesh_build partitions for util_size()
 * ranks and distributes (docs/parallel.md sections 1-2). */
static int case_mesh_in_memory(const config *c, dof_mesh *dm, fsi_mesh_info *info) {
  mesh m;
  memset(&m, 0, sizeof m);
  int st = util_rank() == 0 ? fsi_case_build_mesh(c, &m) : UTIL_OK;
  if (!st && util_rank() == 0) st = mesh_check(&m);
  st = util_agree(st);
  int64_t v[6] = {0, 0, 0, 0, 0, 0}; /* the hash in two 32-bit halves (exact in the int64 sum), the counts */
  if (!st && util_rank() == 0) {
    uint64_t h = mesh_fingerprint(&m);
    v[0] = (int64_t)(h >> 32), v[1] = (int64_t)(h & 0xffffffffu);
    v[2] = m.nv, v[3] = m.ntet, v[4] = m.nface, v[5] = m.niface;
  }
  if (!st) st = util_allreduce_sum_int64(v, 6);
  info->fingerprint = ((uint64_t)v[0] << 32) | (uint64_t)v[1];
  info->nv = v[2], info->ntet = v[3], info->nface = v[4], info->niface = v[5];
  const char *method = c->partition.method == CONFIG_PARTITION_BLOCK ? "block" : "metis";
  if (!st) st = dof_mesh_build(util_rank() == 0 ? &m : NULL, method, c->partition.imbalance, dm);
  mesh_free(&m);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* [collective] "mesh start-up: ..." (docs/parallel.md "Offline partitioning"): rank 0's resident peak, its
 * growth over the resident size before the mesh (rss0) and its part's bytes; the largest and the mean rank's
 * peak. */
static int case_log_startup(const fsi_mesh_info *info, int64_t rss0, double t0) {
  int64_t rss, peak;
  util_rss(&rss, &peak);
  int64_t mine[3] = {peak, peak - rss0, (int64_t)info->part_bytes}, mx[3], sm[3];
  memcpy(mx, mine, sizeof mx), memcpy(sm, mine, sizeof sm);
  UTIL_CHECK(util_allreduce_max_int64(mx, 3));
  UTIL_CHECK(util_allreduce_sum_int64(sm, 3));
  const double mb = 1048576.0;
  util_log(UTIL_LOG_INFO, "mesh start-up (%s, %.2f s): rank 0 peak resident %.1f MB (+%.1f MB during the mesh set-up, "
           "its part %.2f MB); largest rank %.1f MB, mean rank %.1f MB (parts up to %.2f MB, mean %.2f MB)",
           info->partitioned ? "partitioned" : "in memory", util_wtime() - t0, (double)mine[0] / mb,
           (double)mine[1] / mb, (double)mine[2] / mb, (double)mx[0] / mb, (double)sm[0] / util_size() / mb,
           (double)mx[2] / mb, (double)sm[2] / util_size() / mb);
  return UTIL_OK;
}

int fsi_case_dof_mesh(const config *c, dof_mesh *dm, fsi_mesh_info *info) {
  memset(info, 0, sizeof *info);
  int64_t rss0, peak0;
  util_rss(&rss0, &peak0);
  double t0 = util_wtime();
  if (c->mesh.type == CONFIG_MESH_PARTITIONED) UTIL_CHECK(fsi_case_read_parts(c, dm, info));
  else UTIL_CHECK(case_mesh_in_memory(c, dm, info));
  info->part_bytes = case_part_bytes(dm);
  int st = case_log_startup(info, rss0, t0);
  if (st) dof_mesh_free(dm);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* A [mesh] key a generator reads (docs/mesh.md "Keys of each mesh type"). */
static int case_generator_key(const char *key) {
  static const char *const gen[] = {"mesh.radius", "mesh.length", "mesh.wall_thickness", "mesh.n_circ", "mesh.n_axial",
                                    "mesh.n_radial_lumen", "mesh.n_radial_layer", "mesh.refinement",
                                    "mesh.n_radial_plaque"};
  for (size_t i = 0; i < sizeof gen / sizeof *gen; i++)
    if (!strcmp(key, gen[i])) return 1;
  return !strncmp(key, "mesh.plaque_", 12);
}

/* Rank 0: a generator key of this case that differs from the case that was partitioned (the manifest's
 * source_keys) is an input error: it would be ignored (docs/mesh.md "Keys of each mesh type"); every other
 * [mesh] / [partition] key that differs is warned about: they do not apply to a partitioned mesh. */
static int case_warn_keys(const config *c, const dof_part_info *pi) {
  static const char *const skip[] = {"mesh.type", "mesh.file", "mesh.memory_check", "mesh.stats"};
  int nwarn = 0;
  char line[CONFIG_PATH_MAX + 256], cur[CONFIG_PATH_MAX + 64];
  for (const char *s = pi->keys ? pi->keys : ""; *s;) {
    const char *e = strchr(s, '\n');
    size_t n = e ? (size_t)(e - s) : strlen(s);
    if (n >= sizeof line) n = sizeof line - 1;
    memcpy(line, s, n), line[n] = 0;
    s = e ? e + 1 : s + strlen(s);
    char *eq = strchr(line, '=');
    if (!eq) continue;
    *eq = 0;
    int skipped = 0;
    for (size_t i = 0; i < sizeof skip / sizeof *skip; i++) skipped |= !strcmp(line, skip[i]);
    if (skipped) continue;
    if (config_get(c, line, cur, sizeof cur)) {
      util_error_clear();
      continue;
    }
    if (strcmp(cur, eq + 1) && case_generator_key(line))
      return UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] %s = %s: the partitioned mesh '%s' was built with %s = %s (%s), and %s "
                        "would be ignored (mesh.type = partitioned); allowed: %s = %s or leave it out of the -s "
                        "overrides; for another mesh partition again: lamina partition %s -s %s=%s --parts %d",
                        line + 5, cur, c->mesh.file, line + 5, eq + 1,
                        pi->source[0] ? pi->source : "no data file", line + 5, line + 5, eq + 1,
                        pi->command[0] ? pi->command : "CASE --write DIR", line, cur, util_size());
    if (strcmp(cur, eq + 1)) {
      util_log(UTIL_LOG_WARN, "partitioned mesh: %s = %s here, %s in the partitioned case", line, cur, eq + 1);
      nwarn++;
    }
  }
  if (nwarn)
    util_log(UTIL_LOG_WARN, "partitioned mesh: %d [mesh]/[partition] key(s) differ from the case that was partitioned "
             "(%s); they do not apply: the mesh and the partition are those of '%s'", nwarn,
             pi->source[0] ? pi->source : "no data file", c->mesh.file);
  return UTIL_OK;
}

/* The memory check (docs/running.md "Memory check") of a partitioned mesh, from the manifest: DoFs from
 * the global counts as for a generated mesh, but no global mesh on rank 0: each rank of a node holds its
 * part, 1.5 x the largest part file (the derived local indices). */
static int case_mem_check_parts(const config *c, const dof_part_info *pi) {
  if (!c->mesh.memory_check) return UTIL_OK;
  double ntet = (double)pi->mesh_ntet, ff = ntet > 0 ? (double)pi->ntet_kind[MESH_KIND_FLUID] / ntet : 0.5;
  double maxb = 0;
  for (int r = 0; r < pi->nparts; r++) maxb = pi->part_bytes[r] > maxb ? (double)pi->part_bytes[r] : maxb;
  fsi_mem_estimate e;
  fsi_mem_estimate_mesh((double)pi->mesh_nv, ntet, ff, util_size(), util_node_ranks(),
                        fsi_mem_bytes_per_dof(c, util_size()), &e);
  e.node_bytes -= e.mesh_bytes;
  e.mesh_bytes = 1.5 * maxb * util_node_ranks();
  e.node_bytes += e.mesh_bytes;
  fsi_mem_add_rank0(c, util_size(), &e);
  char source[CONFIG_PATH_MAX + 160];
  snprintf(source, sizeof source, "memory check: partitioned mesh '%s' (%d parts, %lld vertices, %lld tets)",
           c->mesh.file, pi->nparts, (long long)pi->mesh_nv, (long long)pi->mesh_ntet);
  UTIL_CHECK(fsi_mem_check(&e, (double)util_phys_memory(), source,
                           "more nodes (fewer ranks per node), or a coarser case partitioned again"));
  return UTIL_OK;
}

int fsi_case_read_parts(const config *c, dof_mesh *dm, fsi_mesh_info *info) {
  memset(dm, 0, sizeof *dm);
  memset(info, 0, sizeof *info);
  const char *dir = c->mesh.file;
  dof_part_info pi;
  int st = util_agree(dof_part_read_manifest(dir, &pi)); /* every rank: a few hundred bytes per part */
  if (!st && pi.nparts != util_size())
    st = UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] file = '%s' was partitioned into %d part(s) but this run has %d rank(s): "
                    "the rank count must equal the part count; run on %d ranks (mpiexec -n %d) or partition again for "
                    "%d ranks: lamina partition %s --parts %d", dir, pi.nparts, util_size(), pi.nparts, pi.nparts,
                    util_size(), pi.command[0] ? pi.command : "CASE --write DIR", util_size());
  if (!st && util_rank() == 0) st = case_warn_keys(c, &pi);
  st = util_agree(st);
  if (!st) st = case_mem_check_parts(c, &pi);
  st = util_agree(st);
  if (!st) st = util_agree(dof_part_read(dir, &pi, util_rank(), dm)); /* this rank's part only */
  if (!st) {
    info->fingerprint = pi.fingerprint, info->partitioned = 1;
    info->nv = pi.mesh_nv, info->ntet = pi.mesh_ntet, info->nface = pi.mesh_nface, info->niface = pi.mesh_niface;
    util_log(UTIL_LOG_INFO, "mesh: partitioned '%s': %d parts of %lld vertices, %lld tets (%s, imbalance %.3g; "
             "partitioned from %s)", dir, pi.nparts, (long long)pi.mesh_nv, (long long)pi.mesh_ntet, pi.method,
             pi.imbalance, pi.source[0] ? pi.source : "no data file");
  } else {
    dof_mesh_free(dm);
  }
  dof_part_info_free(&pi);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}
