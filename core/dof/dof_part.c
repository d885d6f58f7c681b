/* dof_part: the offline-partitioned mesh directory, one HDF5 file per part plus a manifest (dof_part.h;
 * the format and the checks are documented in docs/parallel.md "Offline partitioning").
 *
 * Everything here is serial HDF5 (default file access, no MPI-IO): the writer is one process
 * (`lamina partition --write`), and each rank of a run opens only the manifest and its own part. */
#define _POSIX_C_SOURCE 200809L
#include "dof/dof_part.h"

#include <errno.h>
#include <hdf5.h>
#include <inttypes.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/util.h"

#define DP_PATH_MAX 4608

/* ============================== HDF5 helpers ============================== */

/* HDF5's automatic error printing off for the duration of one public call (restored after). */
typedef struct {
  H5E_auto2_t func;
  void *data;
} dp_quiet;
static void dp_quiet_begin(dp_quiet *q) {
  H5Eget_auto2(H5E_DEFAULT, &q->func, &q->data);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}
static void dp_quiet_end(const dp_quiet *q) { H5Eset_auto2(H5E_DEFAULT, q->func, q->data); }

static hid_t dp_file_type(int type) {
  return type == DOF_MESH_I64 ? H5T_STD_I64LE : type == DOF_MESH_INT ? H5T_STD_I32LE : H5T_IEEE_F64LE;
}
static hid_t dp_mem_type(int type) {
  return type == DOF_MESH_I64 ? H5T_NATIVE_INT64 : type == DOF_MESH_INT ? H5T_NATIVE_INT : H5T_NATIVE_DOUBLE;
}

static int dp_attr_write(hid_t loc, const char *name, hid_t ftype, hid_t mtype, const void *v, const char *path) {
  hid_t sp = H5Screate(H5S_SCALAR), a = sp >= 0 ? H5Acreate2(loc, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT) : -1;
  int ok = a >= 0 && H5Awrite(a, mtype, v) >= 0;
  if (a >= 0) H5Aclose(a);
  if (sp >= 0) H5Sclose(sp);
  return ok ? UTIL_OK : UTIL_ERROR(UTIL_ERR_IO, "cannot write attribute '%s' of '%s'", name, path);
}
static int dp_put_i64(hid_t loc, const char *name, int64_t v, const char *path) {
  return dp_attr_write(loc, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, path);
}
static int dp_put_u64(hid_t loc, const char *name, uint64_t v, const char *path) {
  return dp_attr_write(loc, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &v, path);
}
static int dp_put_f64(hid_t loc, const char *name, double v, const char *path) {
  return dp_attr_write(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, path);
}
static int dp_put_str(hid_t loc, const char *name, const char *s, const char *path) {
  hid_t t = H5Tcopy(H5T_C_S1);
  int st = t >= 0 && H5Tset_size(t, strlen(s) + 1) >= 0 && H5Tset_strpad(t, H5T_STR_NULLTERM) >= 0
               ? dp_attr_write(loc, name, t, t, s, path)
               : UTIL_ERROR(UTIL_ERR_IO, "cannot write attribute '%s' of '%s'", name, path);
  if (t >= 0) H5Tclose(t);
  return st;
}

/* A scalar numeric attribute; a missing one is a foreign or damaged file (UTIL_ERR_INPUT). */
static int dp_get_num(hid_t loc, const char *name, hid_t mtype, void *v, const char *path) {
  hid_t a = H5Aexists(loc, name) > 0 ? H5Aopen(loc, name, H5P_DEFAULT) : -1;
  int ok = a >= 0 && H5Aread(a, mtype, v) >= 0;
  if (a >= 0) H5Aclose(a);
  return ok ? UTIL_OK
            : UTIL_ERROR(UTIL_ERR_INPUT, "'%s' has no readable attribute '%s' (not written by lamina partition "
                         "--write, or damaged)", path, name);
}
static int dp_get_i64(hid_t loc, const char *name, int64_t *v, const char *path) {
  return dp_get_num(loc, name, H5T_NATIVE_INT64, v, path);
}

/* A string attribute (fixed length) into a new buffer. */
static int dp_get_str(hid_t loc, const char *name, char **s, const char *path) {
  *s = NULL;
  hid_t a = H5Aexists(loc, name) > 0 ? H5Aopen(loc, name, H5P_DEFAULT) : -1;
  hid_t t = a >= 0 ? H5Aget_type(a) : -1;
  size_t sz = t >= 0 && H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) == 0 ? H5Tget_size(t) : 0;
  int st = UTIL_OK;
  if (!sz) st = UTIL_ERROR(UTIL_ERR_INPUT, "'%s' has no string attribute '%s' (not written by lamina partition --write)",
                           path, name);
  else if (!(*s = util_malloc(sz + 1, 1))) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  else if (H5Aread(a, t, *s) < 0) st = UTIL_ERROR(UTIL_ERR_INPUT, "cannot read attribute '%s' of '%s'", name, path);
  else (*s)[sz] = 0;
  if (t >= 0) H5Tclose(t);
  if (a >= 0) H5Aclose(a);
  if (st) free(*s), *s = NULL;
  return st;
}
static int dp_get_str_buf(hid_t loc, const char *name, char *buf, size_t n, const char *path) {
  char *s = NULL;
  UTIL_CHECK(dp_get_str(loc, name, &s, path));
  snprintf(buf, n, "%s", s);
  free(s);
  return UTIL_OK;
}

/* 1-D dataset of n elements (n may be 0). */
static int dp_dset_write(hid_t loc, const char *name, hid_t ftype, hid_t mtype, size_t n, const void *v,
                         const char *path) {
  hsize_t dim = (hsize_t)n;
  hid_t sp = H5Screate_simple(1, &dim, NULL);
  hid_t d = sp >= 0 ? H5Dcreate2(loc, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1;
  int ok = d >= 0 && (n == 0 || H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0);
  if (d >= 0) H5Dclose(d);
  if (sp >= 0) H5Sclose(sp);
  return ok ? UTIL_OK : UTIL_ERROR(UTIL_ERR_IO, "cannot write dataset '%s' of '%s'", name, path);
}

/* 1-D dataset of exactly n elements (else the file does not match its counts: UTIL_ERR_INPUT). */
static int dp_dset_read(hid_t loc, const char *name, hid_t mtype, size_t n, void *v, const char *path) {
  hid_t d = H5Lexists(loc, name, H5P_DEFAULT) > 0 ? H5Dopen2(loc, name, H5P_DEFAULT) : -1;
  if (d < 0) return UTIL_ERROR(UTIL_ERR_INPUT, "'%s' has no dataset '%s' (not a complete lamina mesh part)", path, name);
  hid_t sp = H5Dget_space(d);
  hssize_t np = sp >= 0 && H5Sget_simple_extent_ndims(sp) == 1 ? H5Sget_simple_extent_npoints(sp) : -1;
  int st = UTIL_OK;
  if (np != (hssize_t)n)
    st = UTIL_ERROR(UTIL_ERR_INPUT, "'%s': dataset '%s' has %lld entries, the counts of the file say %zu", path, name,
                    (long long)np, n);
  else if (n > 0 && H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0)
    st = UTIL_ERROR(UTIL_ERR_INPUT, "'%s': cannot read dataset '%s' (truncated or damaged file)", path, name);
  if (sp >= 0) H5Sclose(sp);
  H5Dclose(d);
  return st;
}

/* ============================== names, counts, checksum ============================== */

int dof_part_path(char *buf, size_t n, const char *dir, int r) {
  int k = r < 0 ? snprintf(buf, n, "%s/%s", dir, DOF_PART_MANIFEST) : snprintf(buf, n, "%s/part_%06d.h5", dir, r);
  if (k < 0 || (size_t)k >= n) return UTIL_ERROR(UTIL_ERR_INPUT, "partitioned mesh directory name too long: '%s'", dir);
  return UTIL_OK;
}

static uint64_t dp_fnv(uint64_t h, const void *data, size_t n) {
  const unsigned char *p = data;
  for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

uint64_t dof_part_checksum(dof_mesh *dm) {
  dof_mesh_array a[DOF_MESH_MAX_ARRAYS];
  int na = dof_mesh_arrays(dm, a);
  uint64_t h = 14695981039346656037ULL;
  for (int i = 0; i < na; i++)
    if (a[i].stored) h = dp_fnv(h, *a[i].ptr, a[i].n * dof_mesh_type_size(a[i].type));
  for (int i = 0; i < dm->nregion; i++) {
    h = dp_fnv(h, &dm->region[i].tag, sizeof(int)), h = dp_fnv(h, &dm->region[i].kind, sizeof(int));
    h = dp_fnv(h, dm->region[i].name, strnlen(dm->region[i].name, MESH_NAME_MAX));
  }
  for (int i = 0; i < dm->nboundary; i++) {
    h = dp_fnv(h, &dm->boundary[i].tag, sizeof(int)), h = dp_fnv(h, &dm->boundary[i].kind, sizeof(int));
    h = dp_fnv(h, &dm->boundary[i].nface, sizeof(int64_t));
    h = dp_fnv(h, dm->boundary[i].name, strnlen(dm->boundary[i].name, MESH_NAME_MAX));
  }
  return h;
}

void dof_part_counts(const dof_mesh *dm, int64_t out[DOF_PART_NCOUNT]) {
  out[0] = dm->ntet, out[1] = dm->nnode, out[2] = dm->nface, out[3] = dm->niface, out[4] = dm->nnode_face;
}

static const char *const DP_COUNT_NAMES[DOF_PART_NCOUNT] = {"ntet", "nnode", "nface", "niface", "nnode_face"};

/* The global-count attributes of a part file (dof_mesh members). */
#define DP_NGLOBAL 7
static void dp_globals(dof_mesh *dm, const char *names[DP_NGLOBAL], int64_t *vals[DP_NGLOBAL]) {
  static const char *const n[DP_NGLOBAL] = {"nv", "ne", "ntet_global", "ntet_fluid_global", "ntet_solid_global",
                                            "nface_global", "niface_global"};
  int64_t *v[DP_NGLOBAL] = {&dm->nv, &dm->ne, &dm->ntet_global, &dm->ntet_kind_global[0], &dm->ntet_kind_global[1],
                            &dm->nface_global, &dm->niface_global};
  for (int i = 0; i < DP_NGLOBAL; i++) names[i] = n[i], vals[i] = v[i];
}

/* ============================== writing ============================== */

int dof_part_begin(const char *dir) {
  UTIL_CHECK(util_mkdir_p(dir));
  char path[DP_PATH_MAX];
  UTIL_CHECK(dof_part_path(path, sizeof path, dir, -1));
  if (unlink(path) && errno != ENOENT)
    return UTIL_ERROR(UTIL_ERR_IO, "cannot remove the old manifest '%s': %s", path, strerror(errno));
  return UTIL_OK;
}

/* The region and boundary tables as datasets (tag, kind, [nface,] name bytes of MESH_NAME_MAX each). */
static int dp_write_tables(hid_t f, const dof_mesh *dm, const char *path) {
  size_t nr = (size_t)dm->nregion, nb = (size_t)dm->nboundary;
  int *ri = util_malloc(2 * nr + 1, sizeof(int)), *bi = util_malloc(2 * nb + 1, sizeof(int));
  int64_t *bn = util_malloc(nb + 1, sizeof(int64_t));
  char *rn = util_calloc(nr * MESH_NAME_MAX + 1, 1), *bnm = util_calloc(nb * MESH_NAME_MAX + 1, 1);
  int st = ri && bi && bn && rn && bnm ? UTIL_OK : util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (size_t i = 0; !st && i < nr; i++) {
    ri[i] = dm->region[i].tag, ri[nr + i] = dm->region[i].kind;
    memcpy(rn + i * MESH_NAME_MAX, dm->region[i].name, MESH_NAME_MAX);
  }
  for (size_t i = 0; !st && i < nb; i++) {
    bi[i] = dm->boundary[i].tag, bi[nb + i] = dm->boundary[i].kind, bn[i] = dm->boundary[i].nface;
    memcpy(bnm + i * MESH_NAME_MAX, dm->boundary[i].name, MESH_NAME_MAX);
  }
  if (!st) st = dp_dset_write(f, "region_tag_kind", H5T_STD_I32LE, H5T_NATIVE_INT, 2 * nr, ri, path);
  if (!st) st = dp_dset_write(f, "region_name", H5T_STD_U8LE, H5T_NATIVE_UCHAR, nr * MESH_NAME_MAX, rn, path);
  if (!st) st = dp_dset_write(f, "boundary_tag_kind", H5T_STD_I32LE, H5T_NATIVE_INT, 2 * nb, bi, path);
  if (!st) st = dp_dset_write(f, "boundary_nface", H5T_STD_I64LE, H5T_NATIVE_INT64, nb, bn, path);
  if (!st) st = dp_dset_write(f, "boundary_name", H5T_STD_U8LE, H5T_NATIVE_UCHAR, nb * MESH_NAME_MAX, bnm, path);
  free(ri), free(bi), free(bn), free(rn), free(bnm);
  return st;
}

static int dp_write_part(hid_t f, dof_mesh *dm, uint64_t fingerprint, uint64_t checksum, const char *path) {
  UTIL_CHECK(dp_put_str(f, "format", DOF_PART_FILE_FORMAT, path));
  UTIL_CHECK(dp_put_i64(f, "format_version", DOF_PART_VERSION, path));
  UTIL_CHECK(dp_put_i64(f, "part", dm->rank, path));
  UTIL_CHECK(dp_put_i64(f, "nparts", dm->nparts, path));
  UTIL_CHECK(dp_put_u64(f, "mesh_fingerprint", fingerprint, path));
  UTIL_CHECK(dp_put_u64(f, "checksum", checksum, path));
  int64_t cnt[DOF_PART_NCOUNT];
  dof_part_counts(dm, cnt);
  for (int i = 0; i < DOF_PART_NCOUNT; i++) UTIL_CHECK(dp_put_i64(f, DP_COUNT_NAMES[i], cnt[i], path));
  const char *gn[DP_NGLOBAL];
  int64_t *gv[DP_NGLOBAL];
  dp_globals(dm, gn, gv);
  for (int i = 0; i < DP_NGLOBAL; i++) UTIL_CHECK(dp_put_i64(f, gn[i], *gv[i], path));
  UTIL_CHECK(dp_put_i64(f, "nregion", dm->nregion, path));
  UTIL_CHECK(dp_put_i64(f, "nboundary", dm->nboundary, path));
  dof_mesh_array a[DOF_MESH_MAX_ARRAYS];
  int na = dof_mesh_arrays(dm, a);
  for (int i = 0; i < na; i++)
    if (a[i].stored)
      UTIL_CHECK(dp_dset_write(f, a[i].name, dp_file_type(a[i].type), dp_mem_type(a[i].type), a[i].n, *a[i].ptr, path));
  UTIL_CHECK(dp_write_tables(f, dm, path));
  return UTIL_OK;
}

/* Close f, then rename tmp to path and return its size. */
static int dp_finish_file(hid_t f, int st, const char *tmp, const char *path, int64_t *bytes) {
  if (f >= 0 && H5Fclose(f) < 0 && !st) st = UTIL_ERROR(UTIL_ERR_IO, "cannot close '%s' (disk full?)", tmp);
  struct stat sb;
  if (!st && stat(tmp, &sb)) st = UTIL_ERROR(UTIL_ERR_IO, "cannot stat '%s': %s", tmp, strerror(errno));
  if (!st && rename(tmp, path)) st = UTIL_ERROR(UTIL_ERR_IO, "cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
  if (st) unlink(tmp);
  else if (bytes) *bytes = (int64_t)sb.st_size;
  return st;
}

int dof_part_write(const char *dir, const dof_mesh *dm_in, uint64_t fingerprint, uint64_t *checksum, int64_t *bytes) {
  dof_mesh *dm = (dof_mesh *)dm_in; /* dof_mesh_arrays takes addresses; nothing is modified */
  char path[DP_PATH_MAX], tmp[DP_PATH_MAX + 8];
  UTIL_CHECK(dof_part_path(path, sizeof path, dir, dm->rank));
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  *checksum = dof_part_checksum(dm);
  dp_quiet q;
  dp_quiet_begin(&q);
  hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  int st = f >= 0 ? dp_write_part(f, dm, fingerprint, *checksum, tmp)
                  : UTIL_ERROR(UTIL_ERR_IO, "cannot create '%s' (directory not writable?)", tmp);
  st = dp_finish_file(f, st, tmp, path, bytes);
  dp_quiet_end(&q);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

static int dp_write_manifest(hid_t f, const dof_part_info *in, const char *path) {
  UTIL_CHECK(dp_put_str(f, "format", DOF_PART_FORMAT, path));
  UTIL_CHECK(dp_put_i64(f, "format_version", DOF_PART_VERSION, path));
  UTIL_CHECK(dp_put_i64(f, "nparts", in->nparts, path));
  UTIL_CHECK(dp_put_u64(f, "mesh_fingerprint", in->fingerprint, path));
  const char *names[] = {"mesh_vertices", "mesh_tets", "mesh_boundary_faces", "mesh_interface_faces", "nnode_global",
                         "ntet_fluid", "ntet_solid", "nface_global", "niface_global"};
  const int64_t vals[] = {in->mesh_nv, in->mesh_ntet, in->mesh_nface, in->mesh_niface, in->nnode_global,
                          in->ntet_kind[0], in->ntet_kind[1], in->nface_global, in->niface_global};
  for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) UTIL_CHECK(dp_put_i64(f, names[i], vals[i], path));
  UTIL_CHECK(dp_put_str(f, "partition_method", in->method, path));
  UTIL_CHECK(dp_put_f64(f, "partition_imbalance", in->imbalance, path));
  UTIL_CHECK(dp_put_str(f, "source_case", in->source, path));
  UTIL_CHECK(dp_put_str(f, "source_command", in->command, path));
  UTIL_CHECK(dp_put_str(f, "source_keys", in->keys ? in->keys : "", path));
  size_t n = (size_t)in->nparts;
  UTIL_CHECK(dp_dset_write(f, "part_counts", H5T_STD_I64LE, H5T_NATIVE_INT64, DOF_PART_NCOUNT * n, in->part_counts, path));
  UTIL_CHECK(dp_dset_write(f, "part_bytes", H5T_STD_I64LE, H5T_NATIVE_INT64, n, in->part_bytes, path));
  UTIL_CHECK(dp_dset_write(f, "part_checksum", H5T_STD_U64LE, H5T_NATIVE_UINT64, n, in->part_checksum, path));
  UTIL_CHECK(dp_put_i64(f, "complete", 1, path)); /* last: a manifest without it is an interrupted write */
  return UTIL_OK;
}

int dof_part_write_manifest(const char *dir, const dof_part_info *info) {
  char path[DP_PATH_MAX], tmp[DP_PATH_MAX + 8];
  UTIL_CHECK(dof_part_path(path, sizeof path, dir, -1));
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  dp_quiet q;
  dp_quiet_begin(&q);
  hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  int st = f >= 0 ? dp_write_manifest(f, info, tmp)
                  : UTIL_ERROR(UTIL_ERR_IO, "cannot create '%s' (directory not writable?)", tmp);
  st = dp_finish_file(f, st, tmp, path, NULL);
  dp_quiet_end(&q);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ============================== reading ============================== */

void dof_part_info_free(dof_part_info *info) {
  if (!info) return;
  free(info->keys), free(info->part_counts), free(info->part_bytes), free(info->part_checksum);
  memset(info, 0, sizeof *info);
}

/* Open an existing HDF5 file of a partitioned mesh read-only (missing, not a regular file, not HDF5 or
 * truncated: UTIL_ERR_INPUT naming it and what to do). */
static int dp_open(const char *path, const char *what, hid_t *f) {
  *f = -1;
  struct stat sb;
  if (stat(path, &sb))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s '%s' cannot be read: %s (write the directory with `lamina partition CASE "
                      "--parts N --write DIR`)", what, path, strerror(errno));
  if (!S_ISREG(sb.st_mode)) return UTIL_ERROR(UTIL_ERR_INPUT, "%s '%s' is not a regular file", what, path);
  if (H5Fis_hdf5(path) <= 0 || (*f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT)) < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s '%s' is not a readable HDF5 file (truncated or damaged?): re-run `lamina "
                      "partition CASE --parts N --write DIR`", what, path);
  return UTIL_OK;
}

/* format / format_version of a file. */
static int dp_check_format(hid_t f, const char *format, const char *path) {
  char fmt[64];
  int64_t ver = 0;
  UTIL_CHECK(dp_get_str_buf(f, "format", fmt, sizeof fmt, path));
  if (strcmp(fmt, format))
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s' has format '%s', expected '%s' (not a lamina partitioned mesh file)", path,
                      fmt, format);
  UTIL_CHECK(dp_get_i64(f, "format_version", &ver, path));
  if (ver != DOF_PART_VERSION)
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s' has format version %lld, this lamina reads version %d: re-run `lamina "
                      "partition CASE --parts N --write DIR` with this version", path, (long long)ver, DOF_PART_VERSION);
  return UTIL_OK;
}

static int dp_read_manifest(hid_t f, dof_part_info *in, const char *path) {
  UTIL_CHECK(dp_check_format(f, DOF_PART_FORMAT, path));
  int64_t complete = 0, np = 0;
  if (H5Aexists(f, "complete") <= 0 || dp_get_i64(f, "complete", &complete, path) || complete != 1) {
    util_error_clear();
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s' is incomplete (the write was interrupted): re-run `lamina partition CASE "
                      "--parts N --write DIR`", path);
  }
  in->version = DOF_PART_VERSION;
  UTIL_CHECK(dp_get_i64(f, "nparts", &np, path));
  if (np < 1 || np > INT_MAX) return UTIL_ERROR(UTIL_ERR_INPUT, "'%s': part count %lld out of range", path, (long long)np);
  in->nparts = (int)np;
  UTIL_CHECK(dp_get_num(f, "mesh_fingerprint", H5T_NATIVE_UINT64, &in->fingerprint, path));
  const char *names[] = {"mesh_vertices", "mesh_tets", "mesh_boundary_faces", "mesh_interface_faces", "nnode_global",
                         "ntet_fluid", "ntet_solid", "nface_global", "niface_global"};
  int64_t *vals[] = {&in->mesh_nv, &in->mesh_ntet, &in->mesh_nface, &in->mesh_niface, &in->nnode_global,
                     &in->ntet_kind[0], &in->ntet_kind[1], &in->nface_global, &in->niface_global};
  for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) UTIL_CHECK(dp_get_i64(f, names[i], vals[i], path));
  UTIL_CHECK(dp_get_str_buf(f, "partition_method", in->method, sizeof in->method, path));
  UTIL_CHECK(dp_get_num(f, "partition_imbalance", H5T_NATIVE_DOUBLE, &in->imbalance, path));
  UTIL_CHECK(dp_get_str_buf(f, "source_case", in->source, sizeof in->source, path));
  UTIL_CHECK(dp_get_str_buf(f, "source_command", in->command, sizeof in->command, path));
  UTIL_CHECK(dp_get_str(f, "source_keys", &in->keys, path));
  size_t n = (size_t)in->nparts;
  UTIL_ALLOC(in->part_counts, DOF_PART_NCOUNT * n);
  UTIL_ALLOC(in->part_bytes, n);
  UTIL_ALLOC(in->part_checksum, n);
  UTIL_CHECK(dp_dset_read(f, "part_counts", H5T_NATIVE_INT64, DOF_PART_NCOUNT * n, in->part_counts, path));
  UTIL_CHECK(dp_dset_read(f, "part_bytes", H5T_NATIVE_INT64, n, in->part_bytes, path));
  UTIL_CHECK(dp_dset_read(f, "part_checksum", H5T_NATIVE_UINT64, n, in->part_checksum, path));
  return UTIL_OK;
}

int dof_part_read_manifest(const char *dir, dof_part_info *info) {
  memset(info, 0, sizeof *info);
  char path[DP_PATH_MAX];
  UTIL_CHECK(dof_part_path(path, sizeof path, dir, -1));
  struct stat sb;
  if (stat(dir, &sb) || !S_ISDIR(sb.st_mode))
    return UTIL_ERROR(UTIL_ERR_INPUT, "[mesh] file = '%s' is not a directory written by `lamina partition CASE --parts N "
                      "--write DIR` (%s)", dir, stat(dir, &sb) ? strerror(errno) : "not a directory");
  dp_quiet q;
  dp_quiet_begin(&q);
  hid_t f;
  int st = dp_open(path, "partitioned-mesh manifest", &f);
  if (!st) st = dp_read_manifest(f, info, path);
  if (f >= 0) H5Fclose(f);
  dp_quiet_end(&q);
  if (st) dof_part_info_free(info);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Attributes of part file f against the manifest: part index, count, fingerprint, counts; sets the counts
 * and global counts of dm. */
static int dp_read_header(hid_t f, const dof_part_info *in, int r, dof_mesh *dm, uint64_t *checksum, const char *path) {
  UTIL_CHECK(dp_check_format(f, DOF_PART_FILE_FORMAT, path));
  int64_t part = -1, np = 0;
  uint64_t fp = 0;
  UTIL_CHECK(dp_get_i64(f, "part", &part, path));
  UTIL_CHECK(dp_get_i64(f, "nparts", &np, path));
  UTIL_CHECK(dp_get_num(f, "mesh_fingerprint", H5T_NATIVE_UINT64, &fp, path));
  UTIL_CHECK(dp_get_num(f, "checksum", H5T_NATIVE_UINT64, checksum, path));
  if (part != r || np != in->nparts || fp != in->fingerprint)
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s' is part %lld of %lld of the mesh with fingerprint %016" PRIx64 ", the manifest "
                      "expects part %d of %d of fingerprint %016" PRIx64 " (a file of another partition: re-run `lamina "
                      "partition CASE --parts %d --write DIR`)", path, (long long)part, (long long)np, fp, r, in->nparts,
                      in->fingerprint, in->nparts);
  int64_t cnt[DOF_PART_NCOUNT];
  for (int i = 0; i < DOF_PART_NCOUNT; i++) {
    UTIL_CHECK(dp_get_i64(f, DP_COUNT_NAMES[i], &cnt[i], path));
    if (cnt[i] != in->part_counts[(size_t)DOF_PART_NCOUNT * r + i] || cnt[i] < 0 || cnt[i] > INT_MAX / 10)
      return UTIL_ERROR(UTIL_ERR_INPUT, "'%s': %s = %lld, the manifest says %lld (a file of another partition)", path,
                        DP_COUNT_NAMES[i], (long long)cnt[i], (long long)in->part_counts[(size_t)DOF_PART_NCOUNT * r + i]);
  }
  dm->ntet = (int)cnt[0], dm->nnode = (int)cnt[1], dm->nface = (int)cnt[2], dm->niface = (int)cnt[3];
  dm->nnode_face = (int)cnt[4];
  const char *gn[DP_NGLOBAL];
  int64_t *gv[DP_NGLOBAL];
  dp_globals(dm, gn, gv);
  for (int i = 0; i < DP_NGLOBAL; i++) UTIL_CHECK(dp_get_i64(f, gn[i], gv[i], path));
  dm->nnode_global = dm->nv + dm->ne;
  if (dm->nnode_global != in->nnode_global || dm->ntet_global != in->mesh_ntet)
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s': %lld P2 nodes and %lld tets, the manifest says %lld and %lld", path,
                      (long long)dm->nnode_global, (long long)dm->ntet_global, (long long)in->nnode_global,
                      (long long)in->mesh_ntet);
  return UTIL_OK;
}

static int dp_read_tables(hid_t f, dof_mesh *dm, const char *path) {
  int64_t nr = 0, nb = 0;
  UTIL_CHECK(dp_get_i64(f, "nregion", &nr, path));
  UTIL_CHECK(dp_get_i64(f, "nboundary", &nb, path));
  if (nr < 0 || nb < 0 || nr > 1 << 20 || nb > 1 << 20)
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s': %lld regions, %lld boundaries: out of range", path, (long long)nr, (long long)nb);
  UTIL_CALLOC(dm->region, nr + 1);
  UTIL_CALLOC(dm->boundary, nb + 1);
  dm->nregion = (int)nr, dm->nboundary = (int)nb;
  int *ri = util_malloc(2 * (size_t)nr + 1, sizeof(int)), *bi = util_malloc(2 * (size_t)nb + 1, sizeof(int));
  int64_t *bn = util_malloc((size_t)nb + 1, sizeof(int64_t));
  char *rn = util_malloc((size_t)nr * MESH_NAME_MAX + 1, 1), *bnm = util_malloc((size_t)nb * MESH_NAME_MAX + 1, 1);
  int st = ri && bi && bn && rn && bnm ? UTIL_OK : util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  if (!st) st = dp_dset_read(f, "region_tag_kind", H5T_NATIVE_INT, 2 * (size_t)nr, ri, path);
  if (!st) st = dp_dset_read(f, "region_name", H5T_NATIVE_UCHAR, (size_t)nr * MESH_NAME_MAX, rn, path);
  if (!st) st = dp_dset_read(f, "boundary_tag_kind", H5T_NATIVE_INT, 2 * (size_t)nb, bi, path);
  if (!st) st = dp_dset_read(f, "boundary_nface", H5T_NATIVE_INT64, (size_t)nb, bn, path);
  if (!st) st = dp_dset_read(f, "boundary_name", H5T_NATIVE_UCHAR, (size_t)nb * MESH_NAME_MAX, bnm, path);
  for (int64_t i = 0; !st && i < nr; i++) {
    dm->region[i].tag = ri[i], dm->region[i].kind = ri[nr + i];
    memcpy(dm->region[i].name, rn + i * MESH_NAME_MAX, MESH_NAME_MAX);
    dm->region[i].name[MESH_NAME_MAX - 1] = 0;
  }
  for (int64_t i = 0; !st && i < nb; i++) {
    dm->boundary[i].tag = bi[i], dm->boundary[i].kind = bi[nb + i], dm->boundary[i].nface = bn[i];
    memcpy(dm->boundary[i].name, bnm + i * MESH_NAME_MAX, MESH_NAME_MAX);
    dm->boundary[i].name[MESH_NAME_MAX - 1] = 0;
  }
  free(ri), free(bi), free(bn), free(rn), free(bnm);
  return st;
}

/* Index ranges dof_mesh_finish and the assembly rely on (a damaged file is refused, not followed). */
static int dp_check_ranges(const dof_mesh *dm, const char *path) {
  const char *bad = NULL;
  for (int i = 1; !bad && i < dm->nnode; i++)
    if (dm->node_gid[i] <= dm->node_gid[i - 1]) bad = "node_gid is not strictly increasing";
  for (int i = 0; !bad && i < dm->nnode; i++)
    if (dm->node_owner[i] < 0 || dm->node_owner[i] >= dm->nparts) bad = "node_owner outside [0, nparts)";
  for (int i = 0; !bad && i < dm->nnode; i++)
    if (dm->node_face_start[i + 1] < dm->node_face_start[i]) bad = "node_face_start decreases";
  if (!bad && (dm->node_face_start[0] != 0 || dm->node_face_start[dm->nnode] != dm->nnode_face))
    bad = "node_face_start does not span node_face_tag";
  for (int t = 0; !bad && t < dm->ntet; t++)
    if (dm->tet_kind[t] != MESH_KIND_FLUID && dm->tet_kind[t] != MESH_KIND_SOLID) bad = "tet_kind not fluid or solid";
  for (int k = 0; !bad && k < dm->nface; k++)
    if (dm->face_tet[k] < 0 || dm->face_tet[k] >= dm->ntet || dm->face_local[k] < 0 || dm->face_local[k] > 3)
      bad = "face_tet or face_local out of range";
  for (int k = 0; !bad && k < dm->niface; k++)
    if (dm->iface_solid_tet[k] < 0 || dm->iface_solid_tet[k] >= dm->ntet || dm->iface_solid_face[k] < 0 ||
        dm->iface_solid_face[k] > 3)
      bad = "iface_solid_tet or iface_solid_face out of range";
  return bad ? UTIL_ERROR(UTIL_ERR_INPUT, "'%s': %s (damaged file)", path, bad) : UTIL_OK;
}

static int dp_read_part(hid_t f, const dof_part_info *in, int r, dof_mesh *dm, const char *path) {
  uint64_t stored_sum = 0;
  UTIL_CHECK(dp_read_header(f, in, r, dm, &stored_sum, path));
  UTIL_CHECK(dof_mesh_alloc(dm));
  dof_mesh_array a[DOF_MESH_MAX_ARRAYS];
  int na = dof_mesh_arrays(dm, a);
  for (int i = 0; i < na; i++)
    if (a[i].stored) UTIL_CHECK(dp_dset_read(f, a[i].name, dp_mem_type(a[i].type), a[i].n, *a[i].ptr, path));
  UTIL_CHECK(dp_read_tables(f, dm, path));
  uint64_t sum = dof_part_checksum(dm);
  if (sum != stored_sum || sum != in->part_checksum[r])
    return UTIL_ERROR(UTIL_ERR_INPUT, "'%s': checksum %016" PRIx64 " of the arrays read, the file says %016" PRIx64
                      " and the manifest %016" PRIx64 " (damaged or replaced file): re-run `lamina partition CASE --parts "
                      "%d --write DIR`", path, sum, stored_sum, in->part_checksum[r], in->nparts);
  UTIL_CHECK(dp_check_ranges(dm, path));
  UTIL_CHECK(dof_mesh_finish(dm));
  return UTIL_OK;
}

int dof_part_read(const char *dir, const dof_part_info *info, int r, dof_mesh *dm) {
  memset(dm, 0, sizeof *dm);
  if (r < 0 || r >= info->nparts)
    return UTIL_ERROR(UTIL_ERR_INPUT, "part %d requested from a directory of %d parts ('%s')", r, info->nparts, dir);
  dm->rank = r, dm->nparts = info->nparts;
  char path[DP_PATH_MAX];
  UTIL_CHECK(dof_part_path(path, sizeof path, dir, r));
  struct stat sb;
  if (!stat(path, &sb) && (int64_t)sb.st_size != info->part_bytes[r])
    return UTIL_ERROR(UTIL_ERR_INPUT, "part file '%s' has %lld bytes, the manifest says %lld (truncated or replaced): "
                      "re-run `lamina partition CASE --parts %d --write DIR`", path, (long long)sb.st_size,
                      (long long)info->part_bytes[r], info->nparts);
  dp_quiet q;
  dp_quiet_begin(&q);
  hid_t f;
  int st = dp_open(path, "part file", &f);
  if (!st) st = dp_read_part(f, info, r, dm, path);
  if (f >= 0) H5Fclose(f);
  dp_quiet_end(&q);
  if (st) {
    dof_mesh_free(dm);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}
