/* io/xdmf: parallel XDMF 3 + HDF5 time-series writer (see xdmf.h and docs/output.md).
 *
 * One HDF5 file per step plus one mesh file; the XDMF index is an XML text file rewritten by
 * rank 0 after each step (write <name>.xdmf.tmp, fsync, rename), so a crash at any moment leaves
 * the previous index, which only references complete, closed step files. */
#define _POSIX_C_SOURCE 200809L
#include "io/xdmf.h"

#include <errno.h>
#include <dirent.h>
#include <fcntl.h>
#include <hdf5.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "util/util.h"

#define IO_NAME_MAX 64
#define IO_FILE_MAX 128
#define IO_PATH_MAX 4096

enum { IO_CENTER_NODE = 0, IO_CENTER_CELL = 1 };

typedef struct {
  char name[IO_NAME_MAX];
  int center; /* IO_CENTER_NODE / IO_CENTER_CELL */
  int ncomp;  /* 1, 3, 9 */
  int is_int; /* int32 instead of float64 */
} io_field_rec;

/* What the index needs to know about one completed step. */
typedef struct {
  double time;
  char mesh_file[IO_FILE_MAX]; /* basename of the mesh file the step refers to */
  int64_t nnodes, ncells;
  int nfields, cap;
  io_field_rec *fields;
} io_step_rec;

struct io_xdmf {
  MPI_Comm comm;
  int rank, size;
  char dir[IO_PATH_MAX];
  char name[IO_NAME_MAX];
  char mesh_file[IO_FILE_MAX];
  char index_path[IO_PATH_MAX + IO_FILE_MAX];
  int cell_type, npc;
  int64_t n_own, node_off, nnodes; /* owned nodes: [node_off, node_off + n_own) of nnodes */
  int64_t n_cell, cell_off, ncells; /* local cells: [cell_off, cell_off + n_cell) of ncells */
  int64_t step;                     /* index of the step being / to be written */
  hid_t step_fid;                   /* open step file, or -1 */
  char step_path[IO_PATH_MAX + IO_FILE_MAX];
  io_step_rec cur;    /* the step being written */
  io_step_rec *steps; /* completed steps 0..nsteps-1 (restart-kept ones only on rank 0) */
  int64_t nsteps, cap_steps;
};

/* ---- small helpers ------------------------------------------------------------------------ */

static const char *const io_topology_names[] = {"Tetrahedron", "Tetrahedron_10", "Triangle",
                                                "Triangle_6"};
static const int io_cell_npc[] = {4, 10, 3, 6};

int io_xdmf_cell_nodes(int cell_type) {
  return (cell_type >= 0 && cell_type <= IO_CELL_TRI6) ? io_cell_npc[cell_type] : 0;
}

const char *io_xdmf_topology_name(int cell_type) {
  return io_xdmf_cell_nodes(cell_type) ? io_topology_names[cell_type] : NULL;
}

int64_t io_xdmf_num_steps(const io_xdmf *w) { return w ? w->nsteps : 0; }
int64_t io_xdmf_num_nodes(const io_xdmf *w) { return w ? w->nnodes : 0; }
int64_t io_xdmf_num_cells(const io_xdmf *w) { return w ? w->ncells : 0; }
const char *io_xdmf_index_path(const io_xdmf *w) { return w ? w->index_path : ""; }

/* Names end up in file names, HDF5 paths and XML attributes: keep them to a safe alphabet. */
static int io_name_ok(const char *s, int allow_dot) {
  if (!s || !*s || strlen(s) >= IO_NAME_MAX) return 0;
  for (const char *p = s; *p; p++) {
    char c = *p;
    int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
             c == '_' || c == '-' || (allow_dot && c == '.');
    if (!ok) return 0;
  }
  return 1;
}

/* Innermost HDF5 error description on the default stack (then cleared). */
static herr_t io_h5_walk(unsigned n, const H5E_error2_t *e, void *data) {
  if (n == 0 && e->desc) snprintf((char *)data, 512, "%s", e->desc);
  return 0;
}

static const char *io_h5_cause(void) {
  static char buf[512];
  buf[0] = 0;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, io_h5_walk, buf);
  H5Eclear2(H5E_DEFAULT);
  return buf[0] ? buf : "no HDF5 detail";
}

#define IO_H5(st, call, path, what, label)                                                    \
  do {                                                                                        \
    if ((call) < 0) {                                                                         \
      (st) = UTIL_ERROR(UTIL_ERR_IO, "HDF5 %s failed for '%s': %s", (what), (path),           \
                        io_h5_cause());                                                       \
      goto label;                                                                             \
    }                                                                                         \
  } while (0)

static void io_h5_close_all(hid_t dset, hid_t fspace, hid_t mspace, hid_t dcpl, hid_t dxpl) {
  if (dset >= 0) H5Dclose(dset);
  if (fspace >= 0) H5Sclose(fspace);
  if (mspace >= 0) H5Sclose(mspace);
  if (dcpl >= 0) H5Pclose(dcpl);
  if (dxpl >= 0) H5Pclose(dxpl);
}

static int io_step_add_field(io_step_rec *s, const io_field_rec *f) {
  if (s->nfields == s->cap) {
    int cap = s->cap ? 2 * s->cap : 8;
    io_field_rec *p = util_realloc(s->fields, (size_t)cap, sizeof *p);
    if (!p) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    s->fields = p;
    s->cap = cap;
  }
  s->fields[s->nfields++] = *f;
  return UTIL_OK;
}

static void io_step_free(io_step_rec *s) {
  free(s->fields);
  memset(s, 0, sizeof *s);
}

/* ---- HDF5 primitives (collective) --------------------------------------------------------- */

/* Create (truncate) an HDF5 file through the MPI-IO driver; link creation order is tracked so
 * a restart lists fields in the order they were written. */
static int io_h5_create(MPI_Comm comm, const char *path, hid_t *fid) {
  int st = UTIL_OK;
  hid_t fapl = -1, fcpl = -1;
  *fid = -1;
  IO_H5(st, fapl = H5Pcreate(H5P_FILE_ACCESS), path, "H5Pcreate", done);
  IO_H5(st, H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL), path, "H5Pset_fapl_mpio", done);
  IO_H5(st, H5Pset_coll_metadata_write(fapl, 1), path, "H5Pset_coll_metadata_write", done);
  IO_H5(st, fcpl = H5Pcreate(H5P_FILE_CREATE), path, "H5Pcreate", done);
  IO_H5(st, H5Pset_link_creation_order(fcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), path,
        "H5Pset_link_creation_order", done);
  *fid = H5Fcreate(path, H5F_ACC_TRUNC, fcpl, fapl);
  if (*fid < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot create HDF5 file '%s': %s", path, io_h5_cause());
done:
  if (fapl >= 0) H5Pclose(fapl);
  if (fcpl >= 0) H5Pclose(fcpl);
  return st;
}

/* Collective: close an HDF5 file whose content is given up after a failed write and remove it (docs/running.md
 * "I/O errors"). Rank 0 first truncates it to nothing, so on a full disk the metadata HDF5 still writes while
 * closing finds free blocks on every rank: a close whose own flush fails leaves the ranks in different
 * collective steps (a hang) or a half-closed file that MPI_Finalize trips over (io/checkpoint.c does the
 * same for a checkpoint). */
static void io_h5_discard(MPI_Comm comm, int rank, hid_t *fid, const char *path) {
  if (*fid < 0) return;
  if (rank == 0 && truncate(path, 0) && errno != ENOENT)
    util_log(UTIL_LOG_WARN, "cannot truncate the unfinished '%s': %s", path, strerror(errno));
  MPI_Barrier(comm);
  if (H5Fclose(*fid) < 0)
    util_log_all(UTIL_LOG_WARN, "closing the unfinished '%s' failed: %s", path, io_h5_cause());
  *fid = -1;
  if (rank == 0 && unlink(path) && errno != ENOENT)
    util_log(UTIL_LOG_WARN, "cannot remove the unfinished '%s': %s", path, strerror(errno));
  MPI_Barrier(comm);
}

static int io_h5_close_file(hid_t *fid, const char *path) {
  if (*fid < 0) return UTIL_OK;
  errno = 0;
  herr_t e = H5Fclose(*fid);
  *fid = -1;
  if (e < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "cannot close HDF5 file '%s': %s (%s)", path,
                      strerror(util_io_errno(path, errno, 0)), io_h5_cause());
  return UTIL_OK;
}

/* Scalar attribute of a native type on an object (every rank writes the same value). */
static int io_h5_attr(hid_t obj, const char *aname, hid_t ftype, hid_t mtype, const void *val,
                      const char *path) {
  int st = UTIL_OK;
  hid_t space = -1, attr = -1;
  IO_H5(st, space = H5Screate(H5S_SCALAR), path, "H5Screate", done);
  IO_H5(st, attr = H5Acreate2(obj, aname, ftype, space, H5P_DEFAULT, H5P_DEFAULT), path,
        "H5Acreate2", done);
  IO_H5(st, H5Awrite(attr, mtype, val), path, "H5Awrite", done);
done:
  if (attr >= 0) H5Aclose(attr);
  if (space >= 0) H5Sclose(space);
  return st;
}

static int io_h5_attr_str(hid_t obj, const char *aname, const char *val, const char *path) {
  int st = UTIL_OK;
  hid_t type = -1;
  IO_H5(st, type = H5Tcopy(H5T_C_S1), path, "H5Tcopy", done);
  IO_H5(st, H5Tset_size(type, strlen(val) + 1), path, "H5Tset_size", done);
  st = io_h5_attr(obj, aname, type, type, val, path);
done:
  if (type >= 0) H5Tclose(type);
  return st;
}

/* One distributed 2-D array [nglob, ncomp] (1-D [nglob] when ncomp == 1 and !force2d) named
 * dname; this rank writes the rows [off, off + nloc) from buf with one collective hyperslab
 * write. The dataset gets a "center" attribute when center is not NULL. */
typedef struct {
  const char *dname;
  hid_t ftype, mtype;
  int64_t nglob, off, nloc;
  int ncomp, force2d;
  const char *center;
  const void *buf;
} io_h5_array;

static int io_h5_write_array(hid_t fid, const char *path, const io_h5_array *a) {
  static const double dummy[9];
  int st = UTIL_OK, rk = (a->ncomp == 1 && !a->force2d) ? 1 : 2;
  hsize_t gdims[2] = {(hsize_t)a->nglob, (hsize_t)a->ncomp};
  hsize_t start[2] = {(hsize_t)a->off, 0}, count[2] = {(hsize_t)a->nloc, (hsize_t)a->ncomp};
  hid_t fspace = -1, mspace = -1, dcpl = -1, dxpl = -1, dset = -1;
  IO_H5(st, fspace = H5Screate_simple(rk, gdims, NULL), path, "H5Screate_simple", done);
  IO_H5(st, dcpl = H5Pcreate(H5P_DATASET_CREATE), path, "H5Pcreate", done);
  IO_H5(st, H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER), path, "H5Pset_fill_time", done);
  dset = H5Dcreate2(fid, a->dname, a->ftype, fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (dset < 0) {
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot create dataset '%s' in '%s': %s", a->dname, path,
                    io_h5_cause());
    goto done;
  }
  IO_H5(st, mspace = H5Screate_simple(rk, count, NULL), path, "H5Screate_simple", done);
  if (a->nloc > 0) {
    IO_H5(st, H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, count, NULL), path,
          "H5Sselect_hyperslab", done);
  } else { /* empty rank: still takes part in the collective write */
    IO_H5(st, H5Sselect_none(fspace), path, "H5Sselect_none", done);
    IO_H5(st, H5Sselect_none(mspace), path, "H5Sselect_none", done);
  }
  IO_H5(st, dxpl = H5Pcreate(H5P_DATASET_XFER), path, "H5Pcreate", done);
  IO_H5(st, H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE), path, "H5Pset_dxpl_mpio", done);
  errno = 0;
  if (H5Dwrite(dset, a->mtype, mspace, fspace, dxpl, a->nloc > 0 ? a->buf : dummy) < 0)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot write dataset '%s' in '%s': %s (%s)", a->dname, path,
                    strerror(util_io_errno(path, errno, 8 * a->nloc * a->ncomp)), io_h5_cause());
  /* the write may fail on one rank only: agree before the attribute, which every rank must create */
  if ((st = util_agree(st))) goto done;
  if (a->center) st = io_h5_attr_str(dset, "center", a->center, path);
done:
  io_h5_close_all(dset, fspace, mspace, dcpl, dxpl);
  return st;
}

/* ---- the XDMF index (rank 0) -------------------------------------------------------------- */

static const char *io_attr_type(int ncomp) {
  return ncomp == 1 ? "Scalar" : ncomp == 3 ? "Vector" : "Tensor";
}

/* <DataItem> for a dataset: "N" or "N C" dimensions. */
static void io_xml_item(FILE *fp, const char *indent, int64_t n, int ncomp, int force2d,
                        const char *ntype, int prec, const char *file, const char *dset) {
  if (ncomp == 1 && !force2d)
    fprintf(fp, "%s<DataItem Dimensions=\"%lld\"", indent, (long long)n);
  else
    fprintf(fp, "%s<DataItem Dimensions=\"%lld %d\"", indent, (long long)n, ncomp);
  fprintf(fp, " NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:/%s</DataItem>\n", ntype,
          prec, file, dset);
}

static void io_xml_step(FILE *fp, const io_xdmf *w, int64_t k, const io_step_rec *s) {
  char file[IO_FILE_MAX + 16];
  snprintf(file, sizeof file, "%s_%06lld.h5", w->name, (long long)k);
  fprintf(fp, "      <Grid Name=\"%s_%06lld\" GridType=\"Uniform\">\n", w->name, (long long)k);
  fprintf(fp, "        <Time Value=\"%.17g\"/>\n", s->time);
  fprintf(fp, "        <Topology TopologyType=\"%s\" NumberOfElements=\"%lld\">\n",
          io_topology_names[w->cell_type], (long long)s->ncells);
  io_xml_item(fp, "          ", s->ncells, w->npc, 1, "Int", 8, s->mesh_file, "connectivity");
  fprintf(fp, "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n");
  io_xml_item(fp, "          ", s->nnodes, 3, 1, "Float", 8, s->mesh_file, "coordinates");
  fprintf(fp, "        </Geometry>\n");
  for (int i = 0; i < s->nfields; i++) {
    const io_field_rec *f = &s->fields[i];
    int cell = f->center == IO_CENTER_CELL;
    fprintf(fp, "        <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"%s\">\n", f->name,
            io_attr_type(f->ncomp), cell ? "Cell" : "Node");
    io_xml_item(fp, "          ", cell ? s->ncells : s->nnodes, f->ncomp, 0,
                f->is_int ? "Int" : "Float", f->is_int ? 4 : 8, file, f->name);
    fprintf(fp, "        </Attribute>\n");
  }
  fprintf(fp, "      </Grid>\n");
}

static void io_xml_write(FILE *fp, const io_xdmf *w) {
  fprintf(fp, "<?xml version=\"1.0\"?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n");
  fprintf(fp, "    <Grid Name=\"%s\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
          w->name);
  for (int64_t k = 0; k < w->nsteps; k++) io_xml_step(fp, w, k, &w->steps[k]);
  fprintf(fp, "    </Grid>\n  </Domain>\n</Xdmf>\n");
}

/* fsync the directory so the rename itself is durable (best effort). */
static void io_sync_dir(const char *dir) {
  int fd = open(dir, O_RDONLY);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

/* Rank 0: write <index>.tmp, flush + fsync, rename over <index>. */
static int io_index_write_local(const io_xdmf *w) {
  char tmp[IO_PATH_MAX + IO_FILE_MAX + 8];
  snprintf(tmp, sizeof tmp, "%s.tmp", w->index_path);
  FILE *fp = fopen(tmp, "w");
  if (!fp) return UTIL_ERROR(UTIL_ERR_IO, "cannot create '%s': %s", tmp, strerror(errno));
  io_xml_write(fp, w);
  int bad = ferror(fp) || fflush(fp) || fsync(fileno(fp));
  int err = errno;
  if (fclose(fp) || bad) {
    remove(tmp);
    return UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': %s", tmp, strerror(bad ? err : errno));
  }
  if (rename(tmp, w->index_path))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot rename '%s' to '%s': %s", tmp, w->index_path,
                      strerror(errno));
  io_sync_dir(w->dir);
  return UTIL_OK;
}

/* Collective: rank 0 rewrites the index, everybody agrees on the outcome. */
static int io_index_write(const io_xdmf *w) {
  int st = w->rank == 0 ? io_index_write_local(w) : UTIL_OK;
  return util_agree(st);
}

/* ---- creation ----------------------------------------------------------------------------- */

static int io_check_create_args(const char *dir, const char *name, int cell_type, int64_t nn,
                                const double *xyz, int64_t nc, const int64_t *conn,
                                int64_t first_step) {
  if (!dir || !*dir) return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf: empty output directory");
  if (strlen(dir) > IO_PATH_MAX - 2 * IO_FILE_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf: output directory path too long: '%s'", dir);
  if (!io_name_ok(name, 0))
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "xdmf: block name '%s' must be 1..%d characters from [A-Za-z0-9_-]",
                      name ? name : "(null)", IO_NAME_MAX - 1);
  if (!io_xdmf_cell_nodes(cell_type))
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': unknown cell type %d", name, cell_type);
  if (nn < 0 || nc < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': negative count (nodes %lld, cells %lld)", name,
                      (long long)nn, (long long)nc);
  if ((nn > 0 && !xyz) || (nc > 0 && !conn))
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': NULL coordinates or connectivity", name);
  if (first_step < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': negative restart step %lld", name,
                      (long long)first_step);
  return UTIL_OK;
}

/* Global node/cell counts and this rank's offsets (rank-contiguous ranges). */
static int io_layout(io_xdmf *w) {
  int64_t loc[2] = {w->n_own, w->n_cell}, off[2] = {0, 0}, tot[2] = {0, 0};
  if (MPI_Exscan(loc, off, 2, MPI_INT64_T, MPI_SUM, w->comm) != MPI_SUCCESS ||
      MPI_Allreduce(loc, tot, 2, MPI_INT64_T, MPI_SUM, w->comm) != MPI_SUCCESS)
    return UTIL_ERROR(UTIL_ERR_MPI, "xdmf '%s': MPI_Exscan/MPI_Allreduce failed", w->name);
  if (w->rank == 0) off[0] = off[1] = 0; /* MPI_Exscan leaves rank 0's result undefined */
  w->node_off = off[0];
  w->cell_off = off[1];
  w->nnodes = tot[0];
  w->ncells = tot[1];
  return UTIL_OK;
}

static int io_check_conn(const io_xdmf *w, const int64_t *conn) {
  for (int64_t c = 0; c < w->n_cell; c++)
    for (int j = 0; j < w->npc; j++) {
      int64_t v = conn[c * w->npc + j];
      if (v < 0 || v >= w->nnodes)
        return UTIL_ERROR(UTIL_ERR_INPUT,
                          "xdmf '%s': local cell %lld (global %lld) node %d = %lld is outside "
                          "[0, %lld)",
                          w->name, (long long)c, (long long)(w->cell_off + c), j, (long long)v,
                          (long long)w->nnodes);
    }
  return UTIL_OK;
}

/* Rank 0: make the directory and check it is writable. */
static int io_prepare_dir(const char *dir) {
  UTIL_CHECK(util_mkdir_p(dir));
  if (access(dir, W_OK | X_OK))
    return UTIL_ERROR(UTIL_ERR_IO, "output directory '%s' is not writable: %s", dir,
                      strerror(errno));
  return UTIL_OK;
}

static int io_write_mesh(io_xdmf *w, const double *xyz, const int64_t *conn) {
  char path[IO_PATH_MAX + IO_FILE_MAX];
  hid_t fid = -1;
  snprintf(path, sizeof path, "%s/%s", w->dir, w->mesh_file);
  UTIL_CHECK(io_h5_create(w->comm, path, &fid));
  io_h5_array xa = {"coordinates", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, w->nnodes, w->node_off,
                    w->n_own, 3, 1, NULL, xyz};
  io_h5_array ca = {"connectivity", H5T_STD_I64LE, H5T_NATIVE_INT64, w->ncells, w->cell_off,
                    w->n_cell, w->npc, 1, NULL, conn};
  int st = io_h5_write_array(fid, path, &xa);
  if (!st) st = io_h5_write_array(fid, path, &ca);
  if (!st) st = io_h5_attr_str(fid, "topology", io_topology_names[w->cell_type], path);
  if (!st) st = io_h5_attr(fid, "nnodes", H5T_STD_I64LE, H5T_NATIVE_INT64, &w->nnodes, path);
  if (!st) st = io_h5_attr(fid, "ncells", H5T_STD_I64LE, H5T_NATIVE_INT64, &w->ncells, path);
  if ((st = util_agree(st))) {
    io_h5_discard(w->comm, w->rank, &fid, path);
    return st;
  }
  UTIL_CHECK(io_h5_close_file(&fid, path));
  return UTIL_OK;
}

static int io_writer_alloc(const char *dir, const char *name, int cell_type, int64_t nn,
                           int64_t nc, int64_t first_step, io_xdmf **out) {
  io_xdmf *w;
  UTIL_CALLOC(w, 1);
  w->comm = *(MPI_Comm *)util_comm();
  MPI_Comm_rank(w->comm, &w->rank);
  MPI_Comm_size(w->comm, &w->size);
  snprintf(w->dir, sizeof w->dir, "%s", dir);
  snprintf(w->name, sizeof w->name, "%s", name);
  if (first_step == 0)
    snprintf(w->mesh_file, sizeof w->mesh_file, "%s_mesh.h5", name);
  else
    snprintf(w->mesh_file, sizeof w->mesh_file, "%s_mesh.%06lld.h5", name, (long long)first_step);
  snprintf(w->index_path, sizeof w->index_path, "%s/%s.xdmf", dir, name);
  w->cell_type = cell_type;
  w->npc = io_xdmf_cell_nodes(cell_type);
  w->n_own = nn;
  w->n_cell = nc;
  w->step = first_step;
  w->step_fid = -1;
  *out = w;
  return UTIL_OK;
}

static void io_writer_free(io_xdmf *w) {
  if (!w) return;
  for (int64_t k = 0; k < w->nsteps; k++) io_step_free(&w->steps[k]);
  free(w->steps);
  io_step_free(&w->cur);
  free(w);
}

/* ---- restart: read the records of the kept steps back from their files (rank 0) ---------- */

static int io_h5_read_attr(hid_t obj, const char *aname, hid_t mtype, void *val,
                           const char *path) {
  hid_t a = H5Aopen(obj, aname, H5P_DEFAULT);
  if (a < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "'%s': missing attribute '%s': %s", path, aname, io_h5_cause());
  herr_t e = H5Aread(a, mtype, val);
  H5Aclose(a);
  if (e < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "'%s': cannot read attribute '%s': %s", path, aname,
                      io_h5_cause());
  return UTIL_OK;
}

static int io_h5_read_attr_str(hid_t obj, const char *aname, char *buf, size_t n,
                               const char *path) {
  hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0 || H5Tset_size(type, n) < 0) {
    if (type >= 0) H5Tclose(type);
    return UTIL_ERROR(UTIL_ERR_IO, "'%s': HDF5 string type: %s", path, io_h5_cause());
  }
  memset(buf, 0, n);
  int st = io_h5_read_attr(obj, aname, type, buf, path);
  H5Tclose(type);
  buf[n - 1] = 0;
  return st;
}

typedef struct {
  io_step_rec *rec;
  const char *path;
  int status;
} io_scan_ctx;

static int io_scan_dataset(hid_t fid, const char *dname, io_scan_ctx *ctx) {
  io_field_rec f = {0};
  char center[16];
  hsize_t dims[2] = {0, 1};
  hid_t d = H5Dopen2(fid, dname, H5P_DEFAULT);
  if (d < 0) return UTIL_ERROR(UTIL_ERR_IO, "'%s': cannot open dataset '%s'", ctx->path, dname);
  hid_t sp = H5Dget_space(d), ty = H5Dget_type(d);
  int nd = sp >= 0 ? H5Sget_simple_extent_dims(sp, dims, NULL) : -1;
  H5T_class_t cls = ty >= 0 ? H5Tget_class(ty) : H5T_NO_CLASS;
  int st = io_h5_read_attr_str(d, "center", center, sizeof center, ctx->path);
  if (sp >= 0) H5Sclose(sp);
  if (ty >= 0) H5Tclose(ty);
  H5Dclose(d);
  if (st) return st;
  if (nd < 1 || nd > 2 || cls == H5T_NO_CLASS)
    return UTIL_ERROR(UTIL_ERR_IO, "'%s': dataset '%s' has an unexpected shape or type", ctx->path,
                      dname);
  snprintf(f.name, sizeof f.name, "%s", dname);
  f.center = strcmp(center, "Cell") == 0 ? IO_CENTER_CELL : IO_CENTER_NODE;
  f.ncomp = nd == 2 ? (int)dims[1] : 1;
  f.is_int = cls == H5T_INTEGER;
  return io_step_add_field(ctx->rec, &f);
}

static herr_t io_scan_link(hid_t fid, const char *lname, const H5L_info_t *info, void *data) {
  (void)info;
  io_scan_ctx *ctx = data;
  ctx->status = io_scan_dataset(fid, lname, ctx);
  return ctx->status ? -1 : 0;
}

static int io_read_step_record(const char *path, io_step_rec *rec) {
  hid_t fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (fid < 0)
    return UTIL_ERROR(UTIL_ERR_IO, "restart: cannot open step file '%s': %s", path, io_h5_cause());
  int st = io_h5_read_attr(fid, "time", H5T_NATIVE_DOUBLE, &rec->time, path);
  if (!st) st = io_h5_read_attr(fid, "nnodes", H5T_NATIVE_INT64, &rec->nnodes, path);
  if (!st) st = io_h5_read_attr(fid, "ncells", H5T_NATIVE_INT64, &rec->ncells, path);
  if (!st) st = io_h5_read_attr_str(fid, "mesh_file", rec->mesh_file, sizeof rec->mesh_file, path);
  if (!st) {
    io_scan_ctx ctx = {rec, path, UTIL_OK};
    hsize_t idx = 0;
    if (H5Literate(fid, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, io_scan_link, &ctx) < 0)
      st = ctx.status ? ctx.status
                      : UTIL_ERROR(UTIL_ERR_IO, "'%s': cannot list datasets: %s", path,
                                   io_h5_cause());
  }
  H5Fclose(fid);
  return st;
}

static int io_restart_records(io_xdmf *w, int64_t kept) {
  UTIL_CALLOC(w->steps, kept);
  w->cap_steps = kept;
  w->nsteps = kept;
  if (w->rank != 0) return UTIL_OK;
  char path[IO_PATH_MAX + IO_FILE_MAX];
  for (int64_t k = 0; k < kept; k++) {
    snprintf(path, sizeof path, "%s/%s_%06lld.h5", w->dir, w->name, (long long)k);
    UTIL_CHECK(io_read_step_record(path, &w->steps[k]));
  }
  return UTIL_OK;
}

int io_xdmf_create_restart(const char *dir, const char *name, int cell_type, int64_t nnodes_owned,
                           const double *xyz_owned, int64_t ncells_local, const int64_t *conn,
                           int64_t first_step, io_xdmf **out) {
  io_xdmf *w = NULL;
  *out = NULL;
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors are reported through util */
  int st = io_check_create_args(dir, name, cell_type, nnodes_owned, xyz_owned, ncells_local, conn,
                                first_step);
  if (!st) st = io_writer_alloc(dir, name, cell_type, nnodes_owned, ncells_local, first_step, &w);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  UTIL_CHECK_GOTO(st, io_layout(w), fail);
  st = io_check_conn(w, conn);
  if (!st && w->rank == 0) st = io_prepare_dir(dir);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  if (first_step > 0) { /* before writing anything: a failed restart leaves no new file */
    st = io_restart_records(w, first_step);
    UTIL_CHECK_GOTO(st, util_agree(st), fail);
  }
  st = io_write_mesh(w, xyz_owned, conn);
  UTIL_CHECK_GOTO(st, util_agree(st), fail);
  if (first_step > 0) UTIL_CHECK_GOTO(st, io_index_write(w), fail);
  *out = w;
  return UTIL_OK;
fail:
  io_writer_free(w);
  return st;
}

int io_xdmf_create(const char *dir, const char *name, int cell_type, int64_t nnodes_owned,
                   const double *xyz_owned, int64_t ncells_local, const int64_t *conn,
                   io_xdmf **out) {
  UTIL_CHECK(io_xdmf_create_restart(dir, name, cell_type, nnodes_owned, xyz_owned, ncells_local,
                                    conn, 0, out));
  return UTIL_OK;
}

/* ---- steps -------------------------------------------------------------------------------- */

static int io_write_step_attrs(io_xdmf *w) {
  hid_t f = w->step_fid;
  const char *p = w->step_path;
  UTIL_CHECK(io_h5_attr(f, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &w->cur.time, p));
  UTIL_CHECK(io_h5_attr(f, "step", H5T_STD_I64LE, H5T_NATIVE_INT64, &w->step, p));
  UTIL_CHECK(io_h5_attr(f, "nnodes", H5T_STD_I64LE, H5T_NATIVE_INT64, &w->nnodes, p));
  UTIL_CHECK(io_h5_attr(f, "ncells", H5T_STD_I64LE, H5T_NATIVE_INT64, &w->ncells, p));
  UTIL_CHECK(io_h5_attr_str(f, "mesh_file", w->mesh_file, p));
  return UTIL_OK;
}

int io_xdmf_begin_step(io_xdmf *w, double time) {
  if (!w) return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf: NULL writer");
  if (w->step_fid >= 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': begin_step while step %lld is open", w->name,
                      (long long)w->step);
  io_step_free(&w->cur);
  w->cur.time = time;
  w->cur.nnodes = w->nnodes;
  w->cur.ncells = w->ncells;
  snprintf(w->cur.mesh_file, sizeof w->cur.mesh_file, "%s", w->mesh_file);
  snprintf(w->step_path, sizeof w->step_path, "%s/%s_%06lld.h5", w->dir, w->name,
           (long long)w->step);
  int st = io_h5_create(w->comm, w->step_path, &w->step_fid);
  if (!st) st = io_write_step_attrs(w);
  st = util_agree(st);
  if (st) {
    io_h5_discard(w->comm, w->rank, &w->step_fid, w->step_path);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  return UTIL_OK;
}

/* Local checks + a collective check that every rank passes the same field (a cheap hash of name,
 * centre, ncomp and kind compared by max(h) == -max(-h)). */
static uint64_t io_hash(const char *s, uint64_t h) {
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ull; /* FNV-1a */
  return h;
}

static int io_field_check_local(const io_xdmf *w, const io_field_rec *f, int64_t nloc,
                                const void *vals) {
  if (w->step_fid < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': field '%s' written outside begin/end_step",
                      w->name, f->name);
  if (f->ncomp != 1 && f->ncomp != 3 && f->ncomp != 9)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': field '%s' has ncomp %d (allowed 1, 3, 9)",
                      w->name, f->name, f->ncomp);
  if (nloc > 0 && !vals)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': field '%s': NULL values", w->name, f->name);
  for (int i = 0; i < w->cur.nfields; i++)
    if (strcmp(w->cur.fields[i].name, f->name) == 0)
      return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': field '%s' written twice in step %lld",
                        w->name, f->name, (long long)w->step);
  return UTIL_OK;
}

static int io_field_check(const io_xdmf *w, const char *fname, const io_field_rec *f,
                          int64_t nloc, const void *vals) {
  if (!w) return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf: NULL writer");
  int st = io_name_ok(fname, 1)
               ? io_field_check_local(w, f, nloc, vals)
               : UTIL_ERROR(UTIL_ERR_INPUT,
                            "xdmf '%s': field name '%s' must be 1..%d characters from "
                            "[A-Za-z0-9_.-]",
                            w->name, fname ? fname : "(null)", IO_NAME_MAX - 1);
  UTIL_CHECK(util_agree(st));
  uint64_t h = io_hash(f->name, 1469598103934665603ull);
  h = (h ^ (uint64_t)(f->center * 100 + f->ncomp * 10 + f->is_int)) & 0x3fffffffffffffffull;
  int64_t v[2] = {(int64_t)h, -(int64_t)h};
  UTIL_CHECK(util_allreduce_max_int64(v, 2));
  if (v[0] != -v[1])
    return UTIL_ERROR(UTIL_ERR_INPUT,
                      "xdmf '%s': ranks disagree on field '%s' (name, centre or ncomp differ)",
                      w->name, f->name);
  return UTIL_OK;
}

static int io_field(io_xdmf *w, const char *fname, int center, int ncomp, int is_int,
                    const void *vals) {
  io_field_rec f = {{0}, center, ncomp, is_int};
  if (fname) snprintf(f.name, sizeof f.name, "%s", fname);
  int64_t nloc = w ? (center == IO_CENTER_CELL ? w->n_cell : w->n_own) : 0;
  UTIL_CHECK(io_field_check(w, fname, &f, nloc, vals));
  int cell = center == IO_CENTER_CELL;
  io_h5_array a = {f.name,
                   is_int ? H5T_STD_I32LE : H5T_IEEE_F64LE,
                   is_int ? H5T_NATIVE_INT : H5T_NATIVE_DOUBLE,
                   cell ? w->ncells : w->nnodes,
                   cell ? w->cell_off : w->node_off,
                   nloc,
                   ncomp,
                   0,
                   cell ? "Cell" : "Node",
                   vals};
  int st = io_h5_write_array(w->step_fid, w->step_path, &a);
  int fe = st ? 0 : util_fault_io("xdmf"); /* docs/running.md "I/O errors" */
  if (fe)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot write dataset '%s' in '%s': %s (LAMINA_FAULT_IO)", f.name,
                    w->step_path, strerror(fe));
  UTIL_CHECK(util_agree(st));
  UTIL_CHECK(io_step_add_field(&w->cur, &f));
  return UTIL_OK;
}

int io_xdmf_node_field(io_xdmf *w, const char *fname, int ncomp, const double *vals_owned) {
  UTIL_CHECK(io_field(w, fname, IO_CENTER_NODE, ncomp, 0, vals_owned));
  return UTIL_OK;
}

int io_xdmf_cell_field(io_xdmf *w, const char *fname, int ncomp, const double *vals_local) {
  UTIL_CHECK(io_field(w, fname, IO_CENTER_CELL, ncomp, 0, vals_local));
  return UTIL_OK;
}

int io_xdmf_node_field_int(io_xdmf *w, const char *fname, const int *vals_owned) {
  UTIL_CHECK(io_field(w, fname, IO_CENTER_NODE, 1, 1, vals_owned));
  return UTIL_OK;
}

int io_xdmf_cell_field_int(io_xdmf *w, const char *fname, const int *vals_local) {
  UTIL_CHECK(io_field(w, fname, IO_CENTER_CELL, 1, 1, vals_local));
  return UTIL_OK;
}

static int io_push_step(io_xdmf *w) {
  if (w->nsteps == w->cap_steps) {
    int64_t cap = w->cap_steps ? 2 * w->cap_steps : 16;
    io_step_rec *p = util_realloc(w->steps, (size_t)cap, sizeof *p);
    if (!p) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    w->steps = p;
    w->cap_steps = cap;
  }
  w->steps[w->nsteps++] = w->cur; /* ownership of cur.fields moves to the list */
  memset(&w->cur, 0, sizeof w->cur);
  return UTIL_OK;
}

int io_xdmf_end_step(io_xdmf *w) {
  if (!w) return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf: NULL writer");
  if (w->step_fid < 0)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf '%s': end_step without begin_step", w->name);
  errno = 0;
  int st = H5Fflush(w->step_fid, H5F_SCOPE_GLOBAL) < 0
               ? UTIL_ERROR(UTIL_ERR_IO, "cannot write '%s': %s (%s)", w->step_path,
                            strerror(util_io_errno(w->step_path, errno, 0)), io_h5_cause())
               : UTIL_OK;
  if ((st = util_agree(st))) { /* the step is not listed: drop its file (every rank) */
    io_h5_discard(w->comm, w->rank, &w->step_fid, w->step_path);
    return util_error_trace(st, __func__, __FILE__, __LINE__);
  }
  UTIL_CHECK(util_agree(io_h5_close_file(&w->step_fid, w->step_path)));
  /* the step file is complete and closed on every rank (H5Fclose is collective and the agree
   * above synchronises): only now list it */
  UTIL_CHECK(io_push_step(w));
  w->step++;
  UTIL_CHECK(io_index_write(w));
  return UTIL_OK;
}

int io_xdmf_close(io_xdmf **pw) {
  if (!pw || !*pw) return UTIL_OK;
  io_xdmf *w = *pw;
  /* a step still open was not completed (a failed write): its file is not listed, drop it */
  io_h5_discard(w->comm, w->rank, &w->step_fid, w->step_path);
  io_writer_free(w);
  *pw = NULL;
  return UTIL_OK;
}

/* ---- restart: check and prune the series a restart continues (docs/running.md "Checkpoint and restart") */
/* Entries (Uniform grids) listed in the index file, -1 if it cannot be read. */
static int64_t io_index_count(const char *path) {
  FILE *fp = fopen(path, "r");
  if (!fp) return -1;
  char line[1024];
  int64_t n = 0;
  while (fgets(line, sizeof line, fp)) n += strstr(line, "GridType=\"Uniform\"") != NULL;
  fclose(fp);
  return n;
}

/* Step file k: readable HDF5 with its time and the mesh file it refers to, and that mesh file present;
 * else a cause in why (returns 0). */
static int io_step_file_ok(const char *dir, const char *path, double *time, char *why, size_t n) {
  if (access(path, R_OK)) {
    snprintf(why, n, "%s", strerror(errno));
    return 0;
  }
  hid_t fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (fid < 0) {
    snprintf(why, n, "not a readable HDF5 file (%s)", io_h5_cause());
    return 0;
  }
  char mesh[IO_FILE_MAX], mpath[IO_PATH_MAX + IO_FILE_MAX];
  int st = io_h5_read_attr(fid, "time", H5T_NATIVE_DOUBLE, time, path);
  if (!st) st = io_h5_read_attr_str(fid, "mesh_file", mesh, sizeof mesh, path);
  H5Fclose(fid);
  if (st) {
    snprintf(why, n, "%s", util_error_cause());
    util_error_clear();
    return 0;
  }
  snprintf(mpath, sizeof mpath, "%s/%s", dir, mesh);
  if (access(mpath, R_OK)) {
    snprintf(why, n, "its mesh file %s is missing (%s)", mesh, strerror(errno));
    return 0;
  }
  return 1;
}

int io_xdmf_restart_scan(const char *dir, const char *name, int64_t first_step, io_xdmf_restart_info *info) {
  memset(info, 0, sizeof *info);
  info->missing = -1;
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors are reported through util */
  if (!io_name_ok(name, 0) || strlen(dir) > IO_PATH_MAX - 2 * IO_FILE_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "xdmf restart: bad block name '%s' or directory '%s'", name, dir);
  snprintf(info->index_path, sizeof info->index_path, "%s/%s.xdmf", dir, name);
  info->index_steps = io_index_count(info->index_path);
  for (int64_t k = 0; k < first_step; k++) {
    snprintf(info->step_path, sizeof info->step_path, "%s/%s_%06lld.h5", dir, name, (long long)k);
    if (!io_step_file_ok(dir, info->step_path, &info->last_time, info->why, sizeof info->why)) {
      info->missing = k;
      return UTIL_OK;
    }
  }
  return UTIL_OK;
}

/* Which file of block `name` d_name is: 1 = step file (*k its step), 2 = restart mesh file, 0 = neither. */
static int io_series_file(const char *d_name, const char *name, long long *k) {
  size_t ln = strlen(name);
  char tail[8] = "";
  if (strncmp(d_name, name, ln) || d_name[ln] != '_') return 0;
  const char *s = d_name + ln + 1;
  if (strlen(s) == 9 && sscanf(s, "%6lld.%2s", k, tail) == 2 && !strcmp(tail, "h5")) return 1;
  if (strlen(s) == 14 && sscanf(s, "mesh.%6lld.%2s", k, tail) == 2 && !strcmp(tail, "h5")) return 2;
  return 0;
}

/* Rank 0: remove the step files >= first_step and the restart mesh files > first_step of block name. */
static int io_prune_local(const char *dir, const char *name, int64_t first_step, int64_t *removed) {
  DIR *d = opendir(dir);
  if (!d) return UTIL_ERROR(UTIL_ERR_IO, "restart: cannot list '%s': %s", dir, strerror(errno));
  struct dirent *e;
  char path[IO_PATH_MAX + 300];
  int st = UTIL_OK;
  while (!st && (e = readdir(d))) {
    long long k = -1;
    int kind = io_series_file(e->d_name, name, &k);
    if (!kind || (kind == 1 && k < first_step) || (kind == 2 && k <= first_step)) continue;
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    if (unlink(path) && errno != ENOENT)
      st = UTIL_ERROR(UTIL_ERR_IO, "restart: cannot remove '%s' (after the checkpoint's XDMF step %lld): %s", path,
                      (long long)first_step - 1, strerror(errno));
    else (*removed)++;
  }
  closedir(d);
  return st;
}

int io_xdmf_restart_prune(const char *dir, const char *name, int64_t first_step, int64_t *removed) {
  *removed = 0;
  int st = util_rank() == 0 ? io_prune_local(dir, name, first_step, removed) : UTIL_OK;
  UTIL_CHECK(util_agree(st));
  return UTIL_OK;
}
