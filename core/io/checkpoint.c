/* io/checkpoint: restart checkpoints, one HDF5 file per checkpoint (see checkpoint.h and
 * docs/checkpoint-format.md).
 *
 * Writing goes to "<path>.tmp" through HDF5's MPI-IO driver; io_ckpt_commit writes the
 * complete=1 marker last, flushes, closes, fsyncs and only then renames the file to its final
 * name, so a final name always holds a complete checkpoint. Distributed arrays are stored by
 * global key: rows are first sent to the rank owning their block of keys (MPI_Alltoallv), then
 * every rank writes its contiguous block with one collective hyperslab write; reading is the
 * mirror image, so the reader's rank count is independent of the writer's. */
#define _POSIX_C_SOURCE 200809L
#include "io/checkpoint.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/util.h"

#define CK_PATH_MAX 4096
#define CK_NCOMP_MAX 65536
#define CK_NAN_BITS 0x7ff8000000000000ULL /* the quiet NaN written for rows nobody supplied */

struct io_ckpt {
  int writing; /* 1: being written to tmp, 0: opened for reading */
  hid_t fid;
  char path[CK_PATH_MAX];     /* final name */
  char tmp[CK_PATH_MAX + 8];  /* "<path>.tmp" */
};

static const char *const ck_reserved[] = {"format", "format_version", "complete", "writer_ranks"};

/* ---- small helpers ------------------------------------------------------------------------ */

static MPI_Comm ck_comm(void) { return *(MPI_Comm *)util_comm(); }

/* 64-bit FNV-1a over n bytes, continuing from h. */
uint64_t io_ckpt_hash(uint64_t h, const void *data, size_t n) {
  const unsigned char *p = data;
  for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

const char *io_ckpt_file(const io_ckpt *c) { return c ? c->path : ""; }

/* The splitmix64 finaliser: the word mixer of the row checksum (docs/checkpoint-format.md). */
static uint64_t ck_mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/* Checksum term of one row: mix(key), then mix(h ^ bits(value)) per component. */
static uint64_t ck_row_hash(int64_t key, const double *row, int ncomp) {
  uint64_t h = ck_mix((uint64_t)key), bits;
  for (int k = 0; k < ncomp; k++) {
    memcpy(&bits, &row[k], sizeof bits);
    h = ck_mix(h ^ bits);
  }
  return h;
}

static double ck_nan(void) {
  uint64_t bits = CK_NAN_BITS;
  double d;
  memcpy(&d, &bits, sizeof d);
  return d;
}

/* Attribute and dataset names: a safe alphabet (they are HDF5 link names), no leading '.'. */
static int ck_name_ok(const char *s) {
  if (!s || !*s || *s == '.' || strlen(s) >= IO_CKPT_NAME_MAX) return 0;
  for (const char *p = s; *p; p++) {
    char ch = *p;
    int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
             ch == '_' || ch == '-' || ch == '.';
    if (!ok) return 0;
  }
  return 1;
}

static int ck_reserved_name(const char *s) {
  for (size_t i = 0; i < sizeof ck_reserved / sizeof *ck_reserved; i++)
    if (strcmp(s, ck_reserved[i]) == 0) return 1;
  return 0;
}

static int ck_bad_name(const char *path, const char *name) {
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "checkpoint '%s': name '%s' must be 1..%d characters from [A-Za-z0-9_.-], "
                    "not starting with '.'",
                    path, name ? name : "(null)", IO_CKPT_NAME_MAX - 1);
}

/* Innermost HDF5 error description on the default stack (then cleared). */
static herr_t ck_h5_walk(unsigned n, const H5E_error2_t *e, void *data) {
  if (n == 0 && e->desc) snprintf((char *)data, 512, "%s", e->desc);
  return 0;
}

static const char *ck_h5_cause(void) {
  static char buf[512];
  buf[0] = 0;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, ck_h5_walk, buf);
  H5Eclear2(H5E_DEFAULT);
  return buf[0] ? buf : "no HDF5 detail";
}

/* Run an HDF5 call; on a negative result record UTIL_ERR_IO naming the file and jump. */
#define CK_H5(st, call, path, what, label)                                                    \
  do {                                                                                        \
    if ((call) < 0) {                                                                         \
      (st) = UTIL_ERROR(UTIL_ERR_IO, "HDF5 %s failed for checkpoint '%s': %s", (what), (path), \
                        ck_h5_cause());                                                       \
      goto label;                                                                             \
    }                                                                                         \
  } while (0)

#define CK_MPI(call)                                                              \
  do {                                                                            \
    if ((call) != MPI_SUCCESS) return UTIL_ERROR(UTIL_ERR_MPI, "%s failed", #call); \
  } while (0)

/* 1 if obj has an attribute or a link called name. */
static int ck_exists(hid_t obj, const char *name) {
  return H5Aexists(obj, name) > 0 || H5Lexists(obj, name, H5P_DEFAULT) > 0;
}

/* Collective: UTIL_ERR_INPUT on every rank unless every rank passed the same h
 * (max(h) == ~max(~h) iff min(h) == max(h)). */
static int ck_same(uint64_t h, const char *path, const char *what, const char *name) {
  uint64_t v[2] = {h, ~h}, m[2];
  CK_MPI(MPI_Allreduce(v, m, 2, MPI_UINT64_T, MPI_MAX, ck_comm()));
  if (m[0] != ~m[1])
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': ranks disagree on %s '%s'", path, what,
                      name);
  return UTIL_OK;
}

/* fsync a directory so a rename in it is durable (best effort: not every file system can). */
static void ck_sync_dir(const char *dir) {
  int fd = open(dir, O_RDONLY);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

/* The directory part of path ("." if none) into buf. */
static void ck_dirname(const char *path, char *buf, size_t n) {
  const char *slash = strrchr(path, '/');
  if (!slash)
    snprintf(buf, n, ".");
  else if (slash == path)
    snprintf(buf, n, "/");
  else
    snprintf(buf, n, "%.*s", (int)(slash - path), path);
}

/* ---- attributes (primitives) -------------------------------------------------------------- */

/* Attribute name on obj with file type ftype over dataspace space, written from buf. */
static int ck_attr_write(hid_t obj, const char *name, hid_t ftype, hid_t mtype, hid_t space,
                         const void *buf, const char *path) {
  int st = UTIL_OK;
  hid_t attr = -1;
  CK_H5(st, attr = H5Acreate2(obj, name, ftype, space, H5P_DEFAULT, H5P_DEFAULT), path,
        "H5Acreate2", done);
  CK_H5(st, H5Awrite(attr, mtype, buf), path, "H5Awrite", done);
done:
  if (attr >= 0) H5Aclose(attr);
  return st;
}

static int ck_attr_scalar(hid_t obj, const char *name, hid_t ftype, hid_t mtype, const void *buf,
                          const char *path) {
  int st = UTIL_OK;
  hid_t space = -1;
  CK_H5(st, space = H5Screate(H5S_SCALAR), path, "H5Screate", done);
  st = ck_attr_write(obj, name, ftype, mtype, space, buf, path);
done:
  if (space >= 0) H5Sclose(space);
  return st;
}

/* Fixed-length, NUL-terminated string attribute of any length (large ones go to dense
 * attribute storage, which the 1.8 file format allows). */
static int ck_attr_string(hid_t obj, const char *name, const char *s, const char *path) {
  int st = UTIL_OK;
  hid_t type = -1;
  CK_H5(st, type = H5Tcopy(H5T_C_S1), path, "H5Tcopy", done);
  CK_H5(st, H5Tset_size(type, strlen(s) + 1), path, "H5Tset_size", done);
  CK_H5(st, H5Tset_strpad(type, H5T_STR_NULLTERM), path, "H5Tset_strpad", done);
  st = ck_attr_scalar(obj, name, type, type, s, path);
done:
  if (type >= 0) H5Tclose(type);
  return st;
}

/* 1-D float64 attribute of n values (a null dataspace for n == 0). */
static int ck_attr_doubles(hid_t obj, const char *name, int n, const double *v, const char *path) {
  static const double none[1] = {0};
  int st = UTIL_OK;
  hsize_t dim = (hsize_t)n;
  hid_t space = -1;
  CK_H5(st, space = n > 0 ? H5Screate_simple(1, &dim, NULL) : H5Screate(H5S_NULL), path,
        "H5Screate", done);
  st = ck_attr_write(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space, n > 0 ? v : none, path);
done:
  if (space >= 0) H5Sclose(space);
  return st;
}

/* ---- creating, committing, discarding ----------------------------------------------------- */

static int ck_alloc(const char *path, int writing, io_ckpt **out) {
  *out = NULL;
  if (!path || !*path) return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: empty path");
  if (strlen(path) >= CK_PATH_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint path too long: '%s'", path);
  io_ckpt *c;
  UTIL_CALLOC(c, 1);
  c->writing = writing;
  c->fid = -1;
  snprintf(c->path, sizeof c->path, "%s", path);
  snprintf(c->tmp, sizeof c->tmp, "%s.tmp", path);
  *out = c;
  return UTIL_OK;
}

/* Rank 0: create the parent directory of path (like mkdir -p) and check it is a writable
 * directory, so the common failures get a plain message rather than an MPI-IO one. */
static int ck_prepare_dir(const char *path) {
  char dir[CK_PATH_MAX];
  struct stat sb;
  ck_dirname(path, dir, sizeof dir);
  UTIL_CHECK(util_mkdir_p(dir));
  if (stat(dir, &sb) || !S_ISDIR(sb.st_mode))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot create checkpoint '%s': '%s' is not a directory", path,
                      dir);
  if (access(dir, W_OK))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot create checkpoint '%s': directory '%s': %s", path, dir,
                      strerror(errno));
  return UTIL_OK;
}

/* Collective: create (truncate) "<path>.tmp" through the MPI-IO driver, 1.8 file format. */
static int ck_h5_create(io_ckpt *c) {
  int st = UTIL_OK;
  hid_t fapl = -1;
  CK_H5(st, fapl = H5Pcreate(H5P_FILE_ACCESS), c->tmp, "H5Pcreate", done);
  CK_H5(st, H5Pset_fapl_mpio(fapl, ck_comm(), MPI_INFO_NULL), c->tmp, "H5Pset_fapl_mpio", done);
  CK_H5(st, H5Pset_coll_metadata_write(fapl, 1), c->tmp, "H5Pset_coll_metadata_write", done);
  CK_H5(st, H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18), c->tmp,
        "H5Pset_libver_bounds", done);
  c->fid = H5Fcreate(c->tmp, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (c->fid < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot create checkpoint file '%s': %s", c->tmp, ck_h5_cause());
done:
  if (fapl >= 0) H5Pclose(fapl);
  return st;
}

/* The identification attributes written when the file is created. */
static int ck_write_header(io_ckpt *c) {
  int64_t version = IO_CKPT_FORMAT_VERSION, ranks = util_size();
  UTIL_CHECK(ck_attr_string(c->fid, "format", IO_CKPT_FORMAT, c->tmp));
  UTIL_CHECK(ck_attr_scalar(c->fid, "format_version", H5T_STD_I64LE, H5T_NATIVE_INT64, &version,
                            c->tmp));
  UTIL_CHECK(ck_attr_scalar(c->fid, "writer_ranks", H5T_STD_I64LE, H5T_NATIVE_INT64, &ranks,
                            c->tmp));
  return UTIL_OK;
}

/* Collective: close the HDF5 file of a checkpoint being given up after a failed write (docs/running.md
 * "I/O errors"). The content is discarded, so rank 0 first truncates the temporary file to nothing: on a
 * full disk that frees its blocks, and the metadata HDF5 still writes while closing (at its old offsets,
 * a sparse file now) then succeeds on every rank. Closing without the free space fails the close's own
 * flush on the rank that writes, which then skips collective steps the others wait in (the 2-rank hang
 * of issue 21) or leaves a half-closed file that HDF5 tries to close again in MPI_Finalize (the 1-rank
 * crash). Every rank waits for the truncation before it closes. */
static void ck_close_discarded(io_ckpt *c) {
  if (c->fid < 0) return;
  if (c->writing && util_rank() == 0 && truncate(c->tmp, 0) && errno != ENOENT)
    util_log(UTIL_LOG_WARN, "cannot truncate the abandoned checkpoint '%s': %s", c->tmp, strerror(errno));
  MPI_Barrier(ck_comm());
  if (H5Fclose(c->fid) < 0)
    util_log_all(UTIL_LOG_WARN, "closing the abandoned checkpoint '%s' failed: %s", c->tmp, ck_h5_cause());
  c->fid = -1;
}

/* Collective: close the file if open (ck_close_discarded), remove the temporary file of a checkpoint
 * being written (rank 0, then a barrier so nobody races a later create of the same path), free c. */
static void ck_abandon(io_ckpt *c) {
  if (!c) return;
  ck_close_discarded(c);
  H5Eclear2(H5E_DEFAULT);
  if (c->writing) {
    if (util_rank() == 0) unlink(c->tmp);
    MPI_Barrier(ck_comm());
  }
  free(c);
}

int io_ckpt_create(const char *path, io_ckpt **out) {
  io_ckpt *c = NULL;
  int st = out ? UTIL_OK : UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: NULL output handle");
  if (out) *out = NULL;
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors are reported through util */
  if (!st) st = ck_alloc(path, 1, &c);
  if (!st && util_rank() == 0) st = ck_prepare_dir(path);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  st = ck_h5_create(c);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  st = ck_write_header(c);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  *out = c;
  return UTIL_OK;
fail:
  ck_abandon(c);
  return st;
}

/* Collective: complete=1 (the last object written), flush (MPI_File_sync), close. */
/* A failure leaves the file open for ck_abandon, which closes it on the path every rank shares. */
static int ck_finish_file(io_ckpt *c) {
  int64_t one = 1;
  UTIL_CHECK(util_agree(
      ck_attr_scalar(c->fid, "complete", H5T_STD_I64LE, H5T_NATIVE_INT64, &one, c->tmp)));
  errno = 0;
  int st = UTIL_OK;
  if (H5Fflush(c->fid, H5F_SCOPE_GLOBAL) < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot flush checkpoint '%s': %s (%s)", c->tmp,
                    strerror(util_io_errno(c->tmp, errno, 0)), ck_h5_cause());
  UTIL_CHECK(util_agree(st));
  errno = 0;
  herr_t e = H5Fclose(c->fid);
  c->fid = -1; /* closed or not, HDF5 owns what is left of it */
  if (e < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot close checkpoint '%s': %s (%s)", c->tmp,
                    strerror(util_io_errno(c->tmp, errno, 0)), ck_h5_cause());
  return util_agree(st);
}

/* Rank 0: fsync the closed temporary file, rename it to the final name, fsync the directory. */
static int ck_publish(const io_ckpt *c) {
  int fd = open(c->tmp, O_RDWR);
  if (fd < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "cannot open '%s' to fsync it: %s", c->tmp, strerror(errno));
  int bad = fsync(fd), err = errno;
  close(fd);
  if (bad) return UTIL_ERROR(UTIL_ERR_IO, "cannot fsync '%s': %s", c->tmp, strerror(err));
  int fe = util_fault_io("ckpt_rename"); /* docs/running.md "I/O errors" */
  if (fe || rename(c->tmp, c->path))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot rename '%s' to '%s': %s", c->tmp, c->path,
                      strerror(fe ? fe : errno));
  char dir[CK_PATH_MAX];
  ck_dirname(c->path, dir, sizeof dir);
  ck_sync_dir(dir);
  return UTIL_OK;
}

int io_ckpt_commit(io_ckpt **pc) {
  io_ckpt *c = pc ? *pc : NULL;
  int st = !c            ? UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint commit: NULL handle")
           : !c->writing ? UTIL_ERROR(UTIL_ERR_INPUT,
                                      "checkpoint '%s' was opened for reading: cannot commit",
                                      c->path)
                         : UTIL_OK;
  UTIL_CHECK(util_agree(st));
  *pc = NULL;
  st = ck_finish_file(c);
  if (!st && util_rank() == 0) st = ck_publish(c);
  st = util_agree(st);
  if (st) {
    util_error_trace(st, __func__, __FILE__, __LINE__);
    ck_abandon(c); /* removes the temporary file; the final name is untouched */
    return st;
  }
  free(c);
  return UTIL_OK;
}

void io_ckpt_discard(io_ckpt **pc) {
  if (!pc || !*pc) return;
  ck_abandon(*pc);
  *pc = NULL;
}

void io_ckpt_close(io_ckpt **pc) { io_ckpt_discard(pc); }

/* ---- root attributes (writing) ------------------------------------------------------------ */

/* Local checks of a write of name into c. */
static int ck_check_put(const io_ckpt *c, const char *name) {
  if (!c) return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: NULL handle");
  if (!c->writing)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' is open for reading: cannot write '%s'",
                      c->path, name ? name : "(null)");
  if (!ck_name_ok(name)) return ck_bad_name(c->path, name);
  if (ck_reserved_name(name))
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': name '%s' is reserved", c->path, name);
  if (ck_exists(c->fid, name))
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': '%s' is written twice", c->path, name);
  return UTIL_OK;
}

/* Collective prologue of every put of a root attribute: local checks agreed, then the name and
 * the value bytes must hash the same on every rank. */
static int ck_put_begin(const io_ckpt *c, const char *name, const void *val, size_t n) {
  UTIL_CHECK(util_agree(ck_check_put(c, name)));
  uint64_t h = io_ckpt_hash(IO_CKPT_HASH_SEED, name, strlen(name) + 1);
  h = io_ckpt_hash(h, &n, sizeof n);
  h = io_ckpt_hash(h, val, n);
  UTIL_CHECK(ck_same(h, c->path, "the name or value of attribute", name));
  return UTIL_OK;
}

int io_ckpt_put_int(io_ckpt *c, const char *name, int64_t v) {
  UTIL_CHECK(ck_put_begin(c, name, &v, sizeof v));
  UTIL_CHECK(util_agree(
      ck_attr_scalar(c->fid, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, c->tmp)));
  return UTIL_OK;
}

int io_ckpt_put_double(io_ckpt *c, const char *name, double v) {
  UTIL_CHECK(ck_put_begin(c, name, &v, sizeof v));
  UTIL_CHECK(util_agree(
      ck_attr_scalar(c->fid, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, c->tmp)));
  return UTIL_OK;
}

int io_ckpt_put_string(io_ckpt *c, const char *name, const char *s) {
  int st = s ? UTIL_OK : UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: NULL string for '%s'",
                                    name ? name : "(null)");
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(ck_put_begin(c, name, s, strlen(s)));
  UTIL_CHECK(util_agree(ck_attr_string(c->fid, name, s, c->tmp)));
  return UTIL_OK;
}

int io_ckpt_put_doubles(io_ckpt *c, const char *name, int n, const double *v) {
  int st = (n < 0 || (n > 0 && !v))
               ? UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: bad array for '%s' (n = %d, values %s)",
                            name ? name : "(null)", n, v ? "given" : "NULL")
               : UTIL_OK;
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(ck_put_begin(c, name, v, (size_t)n * sizeof *v));
  UTIL_CHECK(util_agree(ck_attr_doubles(c->fid, name, n, v, c->tmp)));
  return UTIL_OK;
}

/* ---- distributed arrays: the block layout and the exchange plan --------------------------- */

/* Keys [r*b, (r+1)*b) ∩ [0, n) belong to rank r; this rank's block is [lo, lo + cnt). */
typedef struct {
  int64_t n, b, lo, cnt;
  int ncomp;
} ck_blocks;

static void ck_blocks_init(ck_blocks *p, int64_t n, int ncomp) {
  int size = util_size(), rank = util_rank();
  p->n = n;
  p->ncomp = ncomp;
  p->b = n > 0 ? (n - 1) / size + 1 : 1;
  p->lo = (int64_t)rank * p->b < n ? (int64_t)rank * p->b : n;
  p->cnt = (n - p->lo < p->b) ? n - p->lo : p->b;
}

static int ck_owner(const ck_blocks *p, int64_t key) { return (int)(key / p->b); }

/* Row counts per rank pair: this rank sends sc[q] rows to q at sd[q], receives rc[q] at rd[q]. */
typedef struct {
  int *sc, *sd, *rc, *rd;
  int nrecv;
} ck_plan;

static void ck_plan_free(ck_plan *pl) {
  free(pl->sc);
  free(pl->sd);
  free(pl->rc);
  free(pl->rd);
  memset(pl, 0, sizeof *pl);
}

/* Local half of the plan: counts of keys per owner and send displacements. */
static int ck_plan_local(ck_plan *pl, const ck_blocks *p, int nlocal, const int64_t *keys) {
  int size = util_size();
  UTIL_CALLOC(pl->sc, size);
  UTIL_CALLOC(pl->sd, size);
  UTIL_CALLOC(pl->rc, size);
  UTIL_CALLOC(pl->rd, size);
  for (int i = 0; i < nlocal; i++) pl->sc[ck_owner(p, keys[i])]++;
  for (int q = 1; q < size; q++) pl->sd[q] = pl->sd[q - 1] + pl->sc[q - 1];
  return UTIL_OK;
}

/* Receive displacements; the total must fit an MPI count. */
static int ck_plan_recv(ck_plan *pl, const char *path, const char *name) {
  int64_t total = 0;
  for (int q = 0; q < util_size(); q++) {
    pl->rd[q] = (int)total;
    total += pl->rc[q];
    if (total > INT_MAX)
      return UTIL_ERROR(UTIL_ERR_INPUT,
                        "checkpoint '%s': dataset '%s': more than %d rows for one rank", path,
                        name, INT_MAX);
  }
  pl->nrecv = (int)total;
  return UTIL_OK;
}

/* Collective: the exchange plan of nlocal keys sent to their owners. */
static int ck_plan_build(ck_plan *pl, const ck_blocks *p, int nlocal, const int64_t *keys,
                         const char *path, const char *name) {
  memset(pl, 0, sizeof *pl);
  UTIL_CHECK(util_agree(ck_plan_local(pl, p, nlocal, keys)));
  CK_MPI(MPI_Alltoall(pl->sc, 1, MPI_INT, pl->rc, 1, MPI_INT, ck_comm()));
  UTIL_CHECK(util_agree(ck_plan_recv(pl, path, name)));
  return UTIL_OK;
}

/* Local position of each key in the owner-sorted send order (counting sort by owner). */
static int ck_send_order(const ck_plan *pl, const ck_blocks *p, int nlocal, const int64_t *keys,
                         int **pos) {
  int *next;
  UTIL_ALLOC(next, util_size());
  memcpy(next, pl->sd, (size_t)util_size() * sizeof *next);
  *pos = util_malloc((size_t)nlocal, sizeof **pos);
  if (!*pos && nlocal > 0) {
    free(next);
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  for (int i = 0; i < nlocal; i++) (*pos)[i] = next[ck_owner(p, keys[i])]++;
  free(next);
  return UTIL_OK;
}

/* Collective MPI_Alltoallv of rows of `words` 8-byte words; back = 1 swaps the directions. */
static int ck_exchange(const ck_plan *pl, int back, int words, const void *sbuf, void *rbuf) {
  static uint64_t dummy[1];
  MPI_Datatype row;
  CK_MPI(MPI_Type_contiguous(words, MPI_UINT64_T, &row));
  CK_MPI(MPI_Type_commit(&row));
  const int *sc = back ? pl->rc : pl->sc, *sd = back ? pl->rd : pl->sd;
  const int *rc = back ? pl->sc : pl->rc, *rd = back ? pl->sd : pl->rd;
  int e = MPI_Alltoallv(sbuf ? sbuf : dummy, sc, sd, row, rbuf ? rbuf : dummy, rc, rd, row,
                        ck_comm());
  MPI_Type_free(&row);
  if (e != MPI_SUCCESS) return UTIL_ERROR(UTIL_ERR_MPI, "MPI_Alltoallv of checkpoint rows failed");
  return UTIL_OK;
}

/* ---- distributed arrays: argument checks -------------------------------------------------- */

typedef struct {
  const char *name;
  int64_t n;
  int ncomp, nlocal;
  const int64_t *keys;
  const void *vals;
} ck_rows;

static int ck_check_keys(const io_ckpt *c, const ck_rows *r) {
  for (int i = 0; i < r->nlocal; i++)
    if (r->keys[i] < 0 || r->keys[i] >= r->n)
      return UTIL_ERROR(UTIL_ERR_INPUT,
                        "checkpoint '%s': dataset '%s': key %lld (row %d of rank %d) is outside "
                        "[0, %lld)",
                        c->path, r->name, (long long)r->keys[i], i, util_rank(),
                        (long long)r->n);
  return UTIL_OK;
}

/* Local checks of a put_rows / get_rows call. */
static int ck_check_rows(const io_ckpt *c, const ck_rows *r, int writing) {
  if (!c) return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: NULL handle");
  if (writing) UTIL_CHECK(ck_check_put(c, r->name));
  if (!writing && !ck_name_ok(r->name)) return ck_bad_name(c->path, r->name);
  if (r->n < 0 || r->ncomp < 1 || r->ncomp > CK_NCOMP_MAX ||
      r->n > INT64_MAX / 8 / r->ncomp)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s': dataset '%s': bad size %lld rows x %d comps", c->path,
                      r->name, (long long)r->n, r->ncomp);
  if (r->nlocal < 0 || (r->nlocal > 0 && (!r->keys || !r->vals)))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s': dataset '%s': bad local rows (nlocal %d, keys %s, "
                      "values %s)",
                      c->path, r->name, r->nlocal, r->keys ? "given" : "NULL",
                      r->vals ? "given" : "NULL");
  UTIL_CHECK(ck_check_keys(c, r));
  return UTIL_OK;
}

/* Collective prologue of put_rows / get_rows: local checks agreed, same name and sizes. */
static int ck_rows_begin(const io_ckpt *c, const ck_rows *r, int writing) {
  UTIL_CHECK(util_agree(ck_check_rows(c, r, writing)));
  int64_t sz[2] = {r->n, r->ncomp};
  uint64_t h = io_ckpt_hash(IO_CKPT_HASH_SEED, r->name, strlen(r->name) + 1);
  h = io_ckpt_hash(h, sz, sizeof sz);
  UTIL_CHECK(ck_same(h, c->path, "the name, row count or ncomp of dataset", r->name));
  return UTIL_OK;
}

/* ---- distributed arrays: writing ---------------------------------------------------------- */

/* Pack this rank's rows as [key, v_0 .. v_{ncomp-1}] words in owner order. */
static int ck_pack_rows(const ck_plan *pl, const ck_blocks *p, const ck_rows *r, uint64_t **sbuf) {
  int *pos = NULL, w = 1 + r->ncomp;
  UTIL_CHECK(ck_send_order(pl, p, r->nlocal, r->keys, &pos));
  *sbuf = util_malloc((size_t)r->nlocal * (size_t)w, sizeof **sbuf);
  if (!*sbuf && r->nlocal > 0) {
    free(pos);
    return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  }
  const double *vals = r->vals;
  for (int i = 0; i < r->nlocal; i++) {
    uint64_t *dst = *sbuf + (size_t)pos[i] * (size_t)w;
    dst[0] = (uint64_t)r->keys[i];
    memcpy(dst + 1, vals + (size_t)i * (size_t)r->ncomp, (size_t)r->ncomp * sizeof *vals);
  }
  free(pos);
  return UTIL_OK;
}

/* Owner: the block pre-filled with NaN, received rows placed by key; a key seen twice is an
 * error (two ranks, or one rank twice, supplied it). */
static int ck_place_rows(const io_ckpt *c, const ck_rows *r, const ck_blocks *p,
                         const uint64_t *rbuf, int nrecv, double *block) {
  int w = 1 + p->ncomp, st = UTIL_OK;
  double nan = ck_nan();
  unsigned char *seen;
  UTIL_CALLOC(seen, p->cnt);
  for (int64_t j = 0; j < p->cnt * p->ncomp; j++) block[j] = nan;
  for (int i = 0; i < nrecv && !st; i++) {
    const uint64_t *src = rbuf + (size_t)i * (size_t)w;
    int64_t j = (int64_t)src[0] - p->lo;
    if (seen[j])
      st = UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s': dataset '%s': key %lld is supplied more than once", c->path,
                      r->name, (long long)src[0]);
    seen[j] = 1;
    memcpy(block + j * p->ncomp, src + 1, (size_t)p->ncomp * sizeof *block);
  }
  free(seen);
  return st;
}

/* Collective: this rank's block [lo, lo + cnt) of the array, assembled from every rank's rows. */
static int ck_gather_block(const io_ckpt *c, const ck_rows *r, const ck_blocks *p,
                           double **block) {
  ck_plan pl;
  uint64_t *sbuf = NULL, *rbuf = NULL;
  int st;
  UTIL_CHECK_GOTO(st, ck_plan_build(&pl, p, r->nlocal, r->keys, c->path, r->name), done);
  st = ck_pack_rows(&pl, p, r, &sbuf);
  if (!st && !(rbuf = util_malloc((size_t)pl.nrecv * (size_t)(1 + p->ncomp), 8)) && pl.nrecv > 0)
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  if (!st && !(*block = util_malloc((size_t)(p->cnt * p->ncomp), sizeof **block)) && p->cnt > 0)
    st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  UTIL_CHECK_GOTO(st, util_agree(st), done);
  UTIL_CHECK_GOTO(st, ck_exchange(&pl, 0, 1 + p->ncomp, sbuf, rbuf), done);
  st = ck_place_rows(c, r, p, rbuf, pl.nrecv, *block);
done:
  ck_plan_free(&pl);
  free(sbuf);
  free(rbuf);
  return st;
}

/* Collective (HDF5 H5Dwrite / H5Dread): the block of this rank as a hyperslab of rows. */
static int ck_block_io(hid_t dset, const ck_blocks *p, double *block, int write,
                       const char *path, const char *name) {
  static double dummy[1];
  int st = UTIL_OK;
  hsize_t start[2] = {(hsize_t)p->lo, 0}, count[2] = {(hsize_t)p->cnt, (hsize_t)p->ncomp};
  hid_t fspace = -1, mspace = -1, dxpl = -1;
  CK_H5(st, fspace = H5Dget_space(dset), path, "H5Dget_space", done);
  CK_H5(st, mspace = H5Screate_simple(2, count, NULL), path, "H5Screate_simple", done);
  if (p->cnt > 0) {
    CK_H5(st, H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, count, NULL), path,
          "H5Sselect_hyperslab", done);
  } else { /* empty block: still takes part in the collective transfer */
    CK_H5(st, H5Sselect_none(fspace), path, "H5Sselect_none", done);
    CK_H5(st, H5Sselect_none(mspace), path, "H5Sselect_none", done);
  }
  CK_H5(st, dxpl = H5Pcreate(H5P_DATASET_XFER), path, "H5Pcreate", done);
  CK_H5(st, H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE), path, "H5Pset_dxpl_mpio", done);
  void *buf = p->cnt > 0 ? (void *)block : (void *)dummy;
  errno = 0;
  herr_t e = write ? H5Dwrite(dset, H5T_NATIVE_DOUBLE, mspace, fspace, dxpl, buf)
                   : H5Dread(dset, H5T_NATIVE_DOUBLE, mspace, fspace, dxpl, buf);
  int64_t bytes = 8 * p->cnt * p->ncomp;
  int err = e >= 0 ? (write ? util_fault_io("ckpt_data") : 0) /* docs/running.md "I/O errors" */
                   : write ? util_io_errno(path, errno, bytes) : errno;
  if (e < 0 || err)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot %s dataset '%s' of checkpoint '%s': %s (%s)",
                    write ? "write" : "read", name, path, err ? strerror(err) : "I/O error",
                    e < 0 ? ck_h5_cause() : "LAMINA_FAULT_IO");
done:
  if (dxpl >= 0) H5Pclose(dxpl);
  if (mspace >= 0) H5Sclose(mspace);
  if (fspace >= 0) H5Sclose(fspace);
  return st;
}

/* Collective: sum over all rows of the row checksum terms (partition independent). */
static int ck_checksum(const ck_blocks *p, const double *block, uint64_t *sum) {
  uint64_t s = 0;
  for (int64_t j = 0; j < p->cnt; j++)
    s += ck_row_hash(p->lo + j, block + j * p->ncomp, p->ncomp);
  CK_MPI(MPI_Allreduce(&s, sum, 1, MPI_UINT64_T, MPI_SUM, ck_comm()));
  return UTIL_OK;
}

/* Collective: dataset [n, ncomp] float64 (fill value NaN; every row is written, so HDF5 need
 * not write fill values), its block, and attributes checksum and rows_written. */
static int ck_write_dataset(io_ckpt *c, const ck_rows *r, const ck_blocks *p, double *block,
                            uint64_t sum, int64_t written) {
  int st = UTIL_OK;
  double nan = ck_nan();
  hsize_t dims[2] = {(hsize_t)p->n, (hsize_t)p->ncomp};
  hid_t space = -1, dcpl = -1, dset = -1;
  CK_H5(st, space = H5Screate_simple(2, dims, NULL), c->tmp, "H5Screate_simple", done);
  CK_H5(st, dcpl = H5Pcreate(H5P_DATASET_CREATE), c->tmp, "H5Pcreate", done);
  CK_H5(st, H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &nan), c->tmp, "H5Pset_fill_value", done);
  CK_H5(st, H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER), c->tmp, "H5Pset_fill_time", done);
  dset = H5Dcreate2(c->fid, r->name, H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (dset < 0) {
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot create dataset '%s' in checkpoint '%s': %s", r->name,
                    c->tmp, ck_h5_cause());
    goto done;
  }
  if (p->n > 0) st = util_agree(ck_block_io(dset, p, block, 1, c->tmp, r->name));
  if (!st) st = ck_attr_scalar(dset, "checksum", H5T_STD_U64LE, H5T_NATIVE_UINT64, &sum, c->tmp);
  if (!st)
    st = ck_attr_scalar(dset, "rows_written", H5T_STD_I64LE, H5T_NATIVE_INT64, &written, c->tmp);
  st = util_agree(st);
done:
  if (dset >= 0) H5Dclose(dset);
  if (dcpl >= 0) H5Pclose(dcpl);
  if (space >= 0) H5Sclose(space);
  return st;
}

int io_ckpt_put_rows(io_ckpt *c, const char *name, int64_t n_global, int ncomp, int nlocal,
                     const int64_t *keys, const double *vals) {
  ck_rows r = {name, n_global, ncomp, nlocal, keys, vals};
  UTIL_CHECK(ck_rows_begin(c, &r, 1));
  ck_blocks p;
  ck_blocks_init(&p, n_global, ncomp);
  double *block = NULL;
  uint64_t sum = 0;
  int64_t written = nlocal;
  int st = ck_gather_block(c, &r, &p, &block);
  UTIL_CHECK_GOTO(st, util_agree(st), done);
  UTIL_CHECK_GOTO(st, ck_checksum(&p, block, &sum), done);
  UTIL_CHECK_GOTO(st, util_allreduce_sum_int64(&written, 1), done);
  st = util_agree(ck_write_dataset(c, &r, &p, block, sum, written));
  if (st) util_error_trace(st, __func__, __FILE__, __LINE__);
done:
  free(block);
  return st;
}

/* ---- verifying and opening ---------------------------------------------------------------- */

/* Read a scalar integer attribute of obj; 0 if it exists and is read, -1 otherwise. */
static int ck_peek_int(hid_t obj, const char *name, int64_t *v) {
  if (H5Aexists(obj, name) <= 0) return -1;
  hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
  if (attr < 0) return -1;
  hid_t type = H5Aget_type(attr);
  int ok = type >= 0 && H5Tget_class(type) == H5T_INTEGER &&
           H5Aread(attr, H5T_NATIVE_INT64, v) >= 0;
  if (type >= 0) H5Tclose(type);
  H5Aclose(attr);
  return ok ? 0 : -1;
}

/* Read a short fixed-length string attribute; 0 if it exists and fits, -1 otherwise. */
static int ck_peek_string(hid_t obj, const char *name, char *buf, size_t n) {
  if (H5Aexists(obj, name) <= 0) return -1;
  hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
  if (attr < 0) return -1;
  hid_t type = H5Aget_type(attr);
  size_t sz = type >= 0 ? H5Tget_size(type) : 0;
  int ok = type >= 0 && H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) == 0 &&
           sz > 0 && sz < n && H5Aread(attr, type, buf) >= 0;
  if (ok) buf[sz] = 0;
  if (type >= 0) H5Tclose(type);
  H5Aclose(attr);
  return ok ? 0 : -1;
}

/* The identification and completeness attributes of an open file. */
static int ck_check_header(hid_t fid, const char *path) {
  char fmt[64];
  int64_t version = 0, complete = 0;
  if (ck_peek_string(fid, "format", fmt, sizeof fmt) || strcmp(fmt, IO_CKPT_FORMAT) != 0)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "'%s' is not a lamina checkpoint (no attribute format=\"%s\")", path,
                      IO_CKPT_FORMAT);
  if (ck_peek_int(fid, "format_version", &version) || version != IO_CKPT_FORMAT_VERSION)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' has format_version %lld; this lamina reads version %d",
                      path, (long long)version, IO_CKPT_FORMAT_VERSION);
  if (ck_peek_int(fid, "complete", &complete) || complete != 1)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' is incomplete or truncated (no 'complete' marker)", path);
  return UTIL_OK;
}

/* Serial HDF5 open (sec2 driver, read-only, file locking ignored where unsupported); on
 * failure the HDF5 cause goes to cause[n]. */
static hid_t ck_open_serial(const char *path, char *cause, size_t n) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl >= 0) H5Pset_file_locking(fapl, 1, 1);
  hid_t fid = H5Fopen(path, H5F_ACC_RDONLY, fapl >= 0 ? fapl : H5P_DEFAULT);
  if (fid < 0) snprintf(cause, n, "%s", ck_h5_cause());
  if (fapl >= 0) H5Pclose(fapl);
  return fid;
}

int io_ckpt_verify(const char *path) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  if (!path || !*path) return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: empty path");
  struct stat sb;
  if (stat(path, &sb))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot open checkpoint '%s': %s", path, strerror(errno));
  if (!S_ISREG(sb.st_mode))
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' is not a regular file", path);
  if (access(path, R_OK))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot read checkpoint '%s': %s", path, strerror(errno));
  if (H5Fis_hdf5(path) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' (%lld bytes) is not an HDF5 file, or is incomplete or "
                      "truncated",
                      path, (long long)sb.st_size);
  }
  char cause[512];
  hid_t fid = ck_open_serial(path, cause, sizeof cause);
  if (fid < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s' (%lld bytes) is incomplete or truncated (HDF5: %s)", path,
                      (long long)sb.st_size, cause);
  int st = ck_check_header(fid, path);
  H5Fclose(fid);
  H5Eclear2(H5E_DEFAULT);
  return st;
}

/* Collective: open path read-only through the MPI-IO driver. */
static int ck_h5_open(io_ckpt *c) {
  int st = UTIL_OK;
  hid_t fapl = -1;
  CK_H5(st, fapl = H5Pcreate(H5P_FILE_ACCESS), c->path, "H5Pcreate", done);
  CK_H5(st, H5Pset_fapl_mpio(fapl, ck_comm(), MPI_INFO_NULL), c->path, "H5Pset_fapl_mpio", done);
  c->fid = H5Fopen(c->path, H5F_ACC_RDONLY, fapl);
  if (c->fid < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot open checkpoint '%s': %s", c->path, ck_h5_cause());
done:
  if (fapl >= 0) H5Pclose(fapl);
  return st;
}

int io_ckpt_open(const char *path, io_ckpt **out) {
  io_ckpt *c = NULL;
  int st = out ? UTIL_OK : UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: NULL output handle");
  if (out) *out = NULL;
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  if (!st) st = ck_alloc(path, 0, &c);
  if (!st && util_rank() == 0) st = io_ckpt_verify(path);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  st = ck_h5_open(c);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  *out = c;
  return UTIL_OK;
fail:
  ck_abandon(c);
  return st;
}

/* ---- root attributes (reading) ------------------------------------------------------------ */

/* Open attribute name of the root group, of type class cls (H5T_NO_CLASS: any). */
static int ck_attr_open(const io_ckpt *c, const char *name, H5T_class_t cls, const char *kind,
                        hid_t *attr) {
  *attr = -1;
  if (!c) return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint: NULL handle");
  if (!ck_name_ok(name)) return ck_bad_name(c->path, name);
  if (H5Aexists(c->fid, name) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' has no attribute '%s'", c->path, name);
  }
  *attr = H5Aopen(c->fid, name, H5P_DEFAULT);
  if (*attr < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "checkpoint '%s': cannot open attribute '%s': %s", c->path,
                      name, ck_h5_cause());
  hid_t type = H5Aget_type(*attr);
  H5T_class_t got = type >= 0 ? H5Tget_class(type) : H5T_NO_CLASS;
  if (type >= 0) H5Tclose(type);
  if (got != cls)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': attribute '%s' is not %s", c->path, name,
                      kind);
  return UTIL_OK;
}

/* Number of elements of an attribute (0 for a null dataspace). */
static hssize_t ck_attr_npoints(hid_t attr) {
  hid_t space = H5Aget_space(attr);
  if (space < 0) return -1;
  hssize_t n = H5Sget_simple_extent_npoints(space);
  H5Sclose(space);
  return n;
}

/* Local: a scalar numeric attribute of class cls read as mtype into v. */
static int ck_get_scalar(io_ckpt *c, const char *name, H5T_class_t cls, const char *kind,
                         hid_t mtype, void *v) {
  hid_t attr;
  int st = ck_attr_open(c, name, cls, kind, &attr);
  if (!st && ck_attr_npoints(attr) != 1)
    st = UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': attribute '%s' is not a single value",
                    c->path, name);
  if (!st && H5Aread(attr, mtype, v) < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "checkpoint '%s': cannot read attribute '%s': %s", c->path,
                    name, ck_h5_cause());
  if (attr >= 0) H5Aclose(attr);
  return st;
}

int io_ckpt_get_int(io_ckpt *c, const char *name, int64_t *v) {
  UTIL_CHECK(util_agree(ck_get_scalar(c, name, H5T_INTEGER, "an integer", H5T_NATIVE_INT64, v)));
  return UTIL_OK;
}

int io_ckpt_get_double(io_ckpt *c, const char *name, double *v) {
  UTIL_CHECK(util_agree(ck_get_scalar(c, name, H5T_FLOAT, "a float", H5T_NATIVE_DOUBLE, v)));
  return UTIL_OK;
}

/* Read a string attribute (fixed-length, or variable-length as h5py writes them). */
static int ck_read_string(hid_t attr, const char *path, const char *name, char **s) {
  hid_t type = H5Aget_type(attr);
  int st = UTIL_OK;
  if (type < 0 || ck_attr_npoints(attr) != 1) {
    st = UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': attribute '%s' is not a single string",
                    path, name);
  } else if (H5Tis_variable_str(type) > 0) {
    char *vs = NULL;
    if (H5Aread(attr, type, &vs) < 0 || !vs)
      st = UTIL_ERROR(UTIL_ERR_IO, "checkpoint '%s': cannot read attribute '%s'", path, name);
    else if (!(*s = util_malloc(strlen(vs) + 1, 1)))
      st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    else
      memcpy(*s, vs, strlen(vs) + 1);
    if (vs) H5free_memory(vs);
  } else {
    size_t sz = H5Tget_size(type);
    if (!(*s = util_malloc(sz + 1, 1)))
      st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    else if (H5Aread(attr, type, *s) < 0)
      st = UTIL_ERROR(UTIL_ERR_IO, "checkpoint '%s': cannot read attribute '%s': %s", path, name,
                      ck_h5_cause());
    else
      (*s)[sz] = 0;
  }
  if (type >= 0) H5Tclose(type);
  return st;
}

int io_ckpt_get_string(io_ckpt *c, const char *name, char **s) {
  hid_t attr;
  *s = NULL;
  int st = ck_attr_open(c, name, H5T_STRING, "a string", &attr);
  if (!st) st = ck_read_string(attr, c->path, name, s);
  if (attr >= 0) H5Aclose(attr);
  st = util_agree(st);
  if (st) {
    free(*s);
    *s = NULL;
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}

/* Local: a float array attribute of exactly n values. */
static int ck_get_doubles(io_ckpt *c, const char *name, int n, double *v) {
  hid_t attr;
  int st = ck_attr_open(c, name, H5T_FLOAT, "a float array", &attr);
  hssize_t have = st ? 0 : ck_attr_npoints(attr);
  if (!st && have != n)
    st = UTIL_ERROR(UTIL_ERR_INPUT,
                    "checkpoint '%s': attribute '%s' has %lld values, the caller expects %d",
                    c->path, name, (long long)have, n);
  if (!st && n > 0 && !v)
    st = UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': NULL buffer for '%s'", c->path, name);
  if (!st && n > 0 && H5Aread(attr, H5T_NATIVE_DOUBLE, v) < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "checkpoint '%s': cannot read attribute '%s': %s", c->path,
                    name, ck_h5_cause());
  if (attr >= 0) H5Aclose(attr);
  return st;
}

int io_ckpt_get_doubles(io_ckpt *c, const char *name, int n, double *v) {
  UTIL_CHECK(util_agree(ck_get_doubles(c, name, n, v)));
  return UTIL_OK;
}

int io_ckpt_has(io_ckpt *c, const char *name) {
  if (!c || c->fid < 0 || !ck_name_ok(name)) return 0;
  int e = ck_exists(c->fid, name);
  H5Eclear2(H5E_DEFAULT);
  return e;
}

/* ---- distributed arrays: reading ---------------------------------------------------------- */

/* Local: open dataset name and check it is float [n, ncomp]. */
static int ck_dset_open(const io_ckpt *c, const ck_rows *r, hid_t *dset) {
  *dset = -1;
  if (H5Lexists(c->fid, r->name, H5P_DEFAULT) <= 0 ||
      (*dset = H5Dopen2(c->fid, r->name, H5P_DEFAULT)) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' has no dataset '%s'", c->path, r->name);
  }
  hid_t space = H5Dget_space(*dset), type = H5Dget_type(*dset);
  hsize_t dims[2] = {0, 0};
  int nd = space >= 0 ? H5Sget_simple_extent_ndims(space) : -1;
  if (nd == 2) H5Sget_simple_extent_dims(space, dims, NULL);
  H5T_class_t cls = type >= 0 ? H5Tget_class(type) : H5T_NO_CLASS;
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  if (nd != 2 || cls != H5T_FLOAT)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s': dataset '%s' is not a 2-D float array (rank %d)",
                      c->path, r->name, nd);
  if (dims[0] != (hsize_t)r->n || dims[1] != (hsize_t)r->ncomp)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s': dataset '%s' has %llu rows x %llu comps, the caller "
                      "expects %lld rows x %d comps",
                      c->path, r->name, (unsigned long long)dims[0], (unsigned long long)dims[1],
                      (long long)r->n, r->ncomp);
  return UTIL_OK;
}

/* Collective: compare the checksum of the blocks just read with the stored one (if any). */
static int ck_verify_checksum(const io_ckpt *c, const ck_rows *r, hid_t dset, const ck_blocks *p,
                              const double *block) {
  uint64_t stored = 0, sum = 0;
  int have = 0;
  if (H5Aexists(dset, "checksum") > 0) {
    hid_t attr = H5Aopen(dset, "checksum", H5P_DEFAULT);
    have = attr >= 0 && H5Aread(attr, H5T_NATIVE_UINT64, &stored) >= 0;
    if (attr >= 0) H5Aclose(attr);
  }
  H5Eclear2(H5E_DEFAULT);
  UTIL_CHECK(ck_checksum(p, block, &sum));
  if (have && sum != stored)
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "checkpoint '%s': dataset '%s' fails its checksum (stored %016llx, read "
                      "%016llx): the file is corrupted",
                      c->path, r->name, (unsigned long long)stored, (unsigned long long)sum);
  return UTIL_OK;
}

/* Owner: the rows of the keys other ranks asked for, in the order asked. */
static void ck_serve(const ck_blocks *p, const int64_t *asked, int nasked, const double *block,
                     double *reply) {
  for (int i = 0; i < nasked; i++)
    memcpy(reply + (size_t)i * (size_t)p->ncomp, block + (asked[i] - p->lo) * p->ncomp,
           (size_t)p->ncomp * sizeof *reply);
}

typedef struct {
  ck_plan pl;
  int *pos;
  int64_t *skeys, *rkeys;
  double *reply, *back;
} ck_fetch;

static void ck_fetch_free(ck_fetch *f) {
  ck_plan_free(&f->pl);
  free(f->pos);
  free(f->skeys);
  free(f->rkeys);
  free(f->reply);
  free(f->back);
}

/* Local buffers of a fetch: keys in owner order, received keys, replies both ways. */
static int ck_fetch_alloc(ck_fetch *f, const ck_blocks *p, const ck_rows *r) {
  size_t nl = (size_t)r->nlocal, nr = (size_t)f->pl.nrecv, nc = (size_t)p->ncomp;
  UTIL_CHECK(ck_send_order(&f->pl, p, r->nlocal, r->keys, &f->pos));
  UTIL_ALLOC(f->skeys, nl);
  UTIL_ALLOC(f->rkeys, nr);
  UTIL_ALLOC(f->reply, nr * nc);
  UTIL_ALLOC(f->back, nl * nc);
  for (int i = 0; i < r->nlocal; i++) f->skeys[f->pos[i]] = r->keys[i];
  return UTIL_OK;
}

/* Collective: every rank gets the rows of its keys from their owners' blocks. */
static int ck_fetch_rows(const io_ckpt *c, const ck_rows *r, const ck_blocks *p,
                         const double *block, double *vals) {
  ck_fetch f;
  memset(&f, 0, sizeof f);
  int st;
  UTIL_CHECK_GOTO(st, ck_plan_build(&f.pl, p, r->nlocal, r->keys, c->path, r->name), done);
  UTIL_CHECK_GOTO(st, util_agree(ck_fetch_alloc(&f, p, r)), done);
  UTIL_CHECK_GOTO(st, ck_exchange(&f.pl, 0, 1, f.skeys, f.rkeys), done);
  ck_serve(p, f.rkeys, f.pl.nrecv, block, f.reply);
  UTIL_CHECK_GOTO(st, ck_exchange(&f.pl, 1, p->ncomp, f.reply, f.back), done);
  for (int i = 0; i < r->nlocal; i++)
    memcpy(vals + (size_t)i * (size_t)p->ncomp, f.back + (size_t)f.pos[i] * (size_t)p->ncomp,
           (size_t)p->ncomp * sizeof *vals);
done:
  ck_fetch_free(&f);
  return st;
}

/* Collective: read this rank's block of an opened dataset and check the checksum. */
static int ck_read_block(const io_ckpt *c, const ck_rows *r, hid_t dset, const ck_blocks *p,
                         double **block) {
  *block = util_malloc((size_t)(p->cnt * p->ncomp), sizeof **block);
  int st = (!*block && p->cnt > 0) ? util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__)
                                   : UTIL_OK;
  UTIL_CHECK(util_agree(st));
  if (p->n > 0) UTIL_CHECK(util_agree(ck_block_io(dset, p, *block, 0, c->path, r->name)));
  UTIL_CHECK(util_agree(ck_verify_checksum(c, r, dset, p, *block)));
  return UTIL_OK;
}

int io_ckpt_get_rows(io_ckpt *c, const char *name, int64_t n_global, int ncomp, int nlocal,
                     const int64_t *keys, double *vals) {
  ck_rows r = {name, n_global, ncomp, nlocal, keys, vals};
  UTIL_CHECK(ck_rows_begin(c, &r, 0));
  hid_t dset;
  double *block = NULL;
  int st = ck_dset_open(c, &r, &dset);
  UTIL_CHECK_GOTO(st, util_agree(st), done);
  ck_blocks p;
  ck_blocks_init(&p, n_global, ncomp);
  UTIL_CHECK_GOTO(st, ck_read_block(c, &r, dset, &p, &block), done);
  UTIL_CHECK_GOTO(st, ck_fetch_rows(c, &r, &p, block, vals), done);
done:
  if (dset >= 0) H5Dclose(dset);
  free(block);
  return st;
}

/* ---- naming, latest, rotation ------------------------------------------------------------- */

int io_ckpt_path(const char *dir, int64_t step, char *buf, size_t n) {
  if (!dir || !*dir || !buf || n == 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint path: empty directory or buffer");
  if (step < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint path: negative step %lld", (long long)step);
  const char *sep = dir[strlen(dir) - 1] == '/' ? "" : "/";
  int w = snprintf(buf, n, "%s%scheckpoint_%08lld.h5", dir, sep, (long long)step);
  if (w < 0 || (size_t)w >= n)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint path in '%s' longer than %zu characters", dir,
                      n - 1);
  return UTIL_OK;
}

/* One checkpoint_<digits>.h5[.tmp] entry of a directory. */
typedef struct {
  int64_t step;
  int tmp;
  char name[256];
} ck_entry;

/* Parse "checkpoint_<1..18 digits>.h5" or ".h5.tmp"; 1 if name is one of those. */
static int ck_parse_name(const char *name, int64_t *step, int *tmp) {
  static const char prefix[] = "checkpoint_";
  if (strncmp(name, prefix, sizeof prefix - 1) != 0 || strlen(name) >= 256) return 0;
  const char *p = name + sizeof prefix - 1;
  int64_t s = 0;
  int nd = 0;
  for (; *p >= '0' && *p <= '9' && nd < 18; p++, nd++) s = 10 * s + (*p - '0');
  if (nd == 0) return 0;
  *step = s;
  *tmp = strcmp(p, ".h5.tmp") == 0;
  return *tmp || strcmp(p, ".h5") == 0;
}

/* Newest step first; a temporary file after the final one of the same step. */
static int ck_entry_cmp(const void *a, const void *b) {
  const ck_entry *x = a, *y = b;
  if (x->step != y->step) return x->step < y->step ? 1 : -1;
  return x->tmp - y->tmp;
}

static int ck_push_entry(ck_entry **e, int *n, int *cap, const ck_entry *x) {
  if (*n == *cap) {
    int nc = *cap ? 2 * *cap : 16;
    ck_entry *p = util_realloc(*e, (size_t)nc, sizeof *p);
    if (!p) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    *e = p;
    *cap = nc;
  }
  (*e)[(*n)++] = *x;
  return UTIL_OK;
}

/* Rank 0: the checkpoint entries of dir, newest first. UTIL_ERR_IO if dir cannot be listed. */
static int ck_list(const char *dir, ck_entry **e, int *n) {
  *e = NULL;
  *n = 0;
  DIR *d = opendir(dir);
  if (!d)
    return UTIL_ERROR(UTIL_ERR_IO, "cannot list checkpoint directory '%s': %s", dir,
                      strerror(errno));
  int cap = 0, st = UTIL_OK;
  struct dirent *de;
  while (!st && (de = readdir(d))) {
    ck_entry x;
    if (!ck_parse_name(de->d_name, &x.step, &x.tmp)) continue;
    snprintf(x.name, sizeof x.name, "%s", de->d_name);
    st = ck_push_entry(e, n, &cap, &x);
  }
  closedir(d);
  if (!st && *n > 1) qsort(*e, (size_t)*n, sizeof **e, ck_entry_cmp);
  return st;
}

static int ck_join(const char *dir, const char *name, char *buf, size_t n) {
  const char *sep = dir[strlen(dir) - 1] == '/' ? "" : "/";
  int w = snprintf(buf, n, "%s%s%s", dir, sep, name);
  if (w < 0 || (size_t)w >= n)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint path '%s%s%s' is too long", dir, sep, name);
  return UTIL_OK;
}

/* Rank 0: io_ckpt_verify, with a warning and a cleared message if the file fails it. */
static int ck_usable(const char *path) {
  if (!io_ckpt_verify(path)) return 1;
  const char *m = util_error_message();
  util_log(UTIL_LOG_WARN, "skipping %.*s", (int)strcspn(m, "\n"), m); /* cause, no trace */
  util_error_clear();
  return 0;
}

/* The row checksum of one dataset of an open file, read in slabs of CK_SLAB rows, against its stored
 * "checksum" attribute (none stored: nothing to compare). */
#define CK_SLAB 65536
static int ck_verify_dataset(hid_t fid, const char *path, const char *name) {
  hid_t d = H5Dopen2(fid, name, H5P_DEFAULT);
  if (d < 0) { /* not a dataset: nothing to check */
    H5Eclear2(H5E_DEFAULT);
    return UTIL_OK;
  }
  uint64_t stored = 0, sum = 0;
  int st = UTIL_OK, have = 0;
  if (H5Aexists(d, "checksum") > 0) {
    hid_t a = H5Aopen(d, "checksum", H5P_DEFAULT);
    have = a >= 0 && H5Aread(a, H5T_NATIVE_UINT64, &stored) >= 0;
    if (a >= 0) H5Aclose(a);
  }
  hid_t fs = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  if (!have || fs < 0 || H5Sget_simple_extent_ndims(fs) != 2 || H5Sget_simple_extent_dims(fs, dims, NULL) < 0 ||
      dims[1] == 0 || dims[1] > CK_NCOMP_MAX)
    have = 0;
  double *buf = have ? util_malloc(CK_SLAB * (size_t)dims[1], sizeof *buf) : NULL;
  if (have && !buf) st = util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
  for (hsize_t lo = 0; have && !st && lo < dims[0]; lo += CK_SLAB) {
    hsize_t start[2] = {lo, 0}, cnt[2] = {dims[0] - lo < CK_SLAB ? dims[0] - lo : CK_SLAB, dims[1]};
    hid_t ms = H5Screate_simple(2, cnt, NULL);
    if (ms < 0 || H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, cnt, NULL) < 0 ||
        H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, buf) < 0)
      st = UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': dataset '%s' cannot be read (%s)", path, name,
                      ck_h5_cause());
    for (hsize_t j = 0; !st && j < cnt[0]; j++)
      sum += ck_row_hash((int64_t)(lo + j), buf + j * dims[1], (int)dims[1]);
    if (ms >= 0) H5Sclose(ms);
  }
  if (!st && have && sum != stored)
    st = UTIL_ERROR(UTIL_ERR_INPUT,
                    "checkpoint '%s': dataset '%s' fails its checksum (stored %016llx, read %016llx): the file "
                    "is corrupted",
                    path, name, (unsigned long long)stored, (unsigned long long)sum);
  free(buf);
  if (fs >= 0) H5Sclose(fs);
  H5Dclose(d);
  H5Eclear2(H5E_DEFAULT);
  return st;
}

typedef struct {
  const char *path;
  int st;
} ck_walk_ctx;

static herr_t ck_verify_link(hid_t fid, const char *name, const H5L_info_t *info, void *data) {
  (void)info;
  ck_walk_ctx *w = data;
  w->st = ck_verify_dataset(fid, w->path, name);
  return w->st ? 1 : 0; /* stop at the first failure */
}

int io_ckpt_verify_data(const char *path) {
  UTIL_CHECK(io_ckpt_verify(path));
  char cause[512];
  hid_t fid = ck_open_serial(path, cause, sizeof cause);
  if (fid < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s' cannot be opened (HDF5: %s)", path, cause);
  ck_walk_ctx w = {path, UTIL_OK};
  hsize_t idx = 0;
  if (H5Literate(fid, H5_INDEX_NAME, H5_ITER_INC, &idx, ck_verify_link, &w) < 0 && !w.st)
    w.st = UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint '%s': its datasets cannot be listed (%s)", path, ck_h5_cause());
  H5Fclose(fid);
  H5Eclear2(H5E_DEFAULT);
  return w.st;
}

/* Rank 0: the newest checkpoint of dir that passes io_ckpt_verify_data into buf; each newer one it
 * refuses is named with its reason (a warning, and in the error if none is valid), the one chosen in an
 * info line (docs/checkpoint-format.md "latest"). */
static int ck_latest_local(const char *dir, char *buf, size_t n) {
  ck_entry *e;
  int ne, found = 0, refused = 0;
  char why[2048] = "";
  size_t wl = 0;
  DIR *d = opendir(dir);
  if (!d)
    return UTIL_ERROR(UTIL_ERR_INPUT, "no checkpoint in '%s' (cannot list it: %s)", dir,
                      strerror(errno));
  closedir(d);
  UTIL_CHECK(ck_list(dir, &e, &ne));
  for (int i = 0; i < ne && !found; i++) {
    if (e[i].tmp || ck_join(dir, e[i].name, buf, n)) continue;
    if (!io_ckpt_verify_data(buf)) {
      found = 1;
      break;
    }
    const char *cause = util_error_cause();
    util_log(UTIL_LOG_WARN, "--restart latest: refused: %s", cause);
    if (wl < sizeof why) wl += (size_t)snprintf(why + wl, sizeof why - wl, "%s%s", refused ? "; " : "", cause);
    refused++;
    util_error_clear();
  }
  if (found && refused)
    util_log(UTIL_LOG_WARN, "--restart latest: using '%s', the newest valid checkpoint (%d newer one(s) refused)",
             buf, refused);
  free(e);
  if (!found && refused)
    return UTIL_ERROR(UTIL_ERR_INPUT, "no valid checkpoint in '%s': %s", dir, why);
  if (!found) return UTIL_ERROR(UTIL_ERR_INPUT, "no checkpoint in '%s'", dir);
  return UTIL_OK;
}

int io_ckpt_latest(const char *dir, char *buf, size_t n) {
  char found[CK_PATH_MAX] = "";
  int st = (!dir || !*dir || !buf || n == 0)
               ? UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint latest: empty directory or buffer")
               : UTIL_OK;
  if (!st && util_rank() == 0) st = ck_latest_local(dir, found, sizeof found);
  UTIL_CHECK(util_agree(st));
  CK_MPI(MPI_Bcast(found, CK_PATH_MAX, MPI_CHAR, 0, ck_comm()));
  st = strlen(found) < n ? UTIL_OK
                         : UTIL_ERROR(UTIL_ERR_INPUT,
                                      "checkpoint path '%s' does not fit a buffer of %zu bytes",
                                      found, n);
  if (!st) memcpy(buf, found, strlen(found) + 1);
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}

/* Rank 0: remove one file of dir. */
static int ck_remove(const char *dir, const char *name) {
  char path[CK_PATH_MAX];
  UTIL_CHECK(ck_join(dir, name, path, sizeof path));
  if (unlink(path) && errno != ENOENT)
    return UTIL_ERROR(UTIL_ERR_IO, "cannot remove old checkpoint '%s': %s", path,
                      strerror(errno));
  return UTIL_OK;
}

/* Rank 0: walk newest to oldest; count usable checkpoints up to keep, remove everything older
 * (and every temporary file). */
static int ck_prune_local(const char *dir, int keep) {
  ck_entry *e;
  int ne, kept = 0, st;
  UTIL_CHECK(ck_list(dir, &e, &ne));
  st = UTIL_OK;
  for (int i = 0; i < ne && !st; i++) {
    char path[CK_PATH_MAX];
    if (e[i].tmp || (keep > 0 && kept >= keep)) {
      st = ck_remove(dir, e[i].name);
    } else if (keep > 0) {
      st = ck_join(dir, e[i].name, path, sizeof path);
      if (!st && ck_usable(path)) kept++;
    }
  }
  free(e);
  return st;
}

int io_ckpt_prune(const char *dir, int keep) {
  int st = (!dir || !*dir) ? UTIL_ERROR(UTIL_ERR_INPUT, "checkpoint prune: empty directory")
                           : UTIL_OK;
  if (!st && util_rank() == 0) st = ck_prune_local(dir, keep);
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}
