/* dof_part: the offline-partitioned mesh directory written by `lamina partition CASE --parts N --write DIR`
 * and read by a run with [mesh] type = partitioned, file = DIR (docs/parallel.md "Offline partitioning").
 *
 *   DIR/part_000000.h5 ... part_<N-1>.h5   one HDF5 file per part: exactly the dof_mesh rank r of an N-rank
 *                                           run holds after dof_mesh_distribute (the stored arrays of
 *                                           dof_mesh_arrays by name, the region and boundary tables, the
 *                                           global counts) plus the part index, N and the mesh fingerprint
 *   DIR/manifest.h5                         written last: format, version, N, the mesh fingerprint, the
 *                                           global mesh counts, the partition method and imbalance, the
 *                                           source case and its [mesh]/[partition] keys, and per part the
 *                                           counts, the file size and an FNV-1a 64 checksum of the arrays
 *
 * A reader opens the manifest and its own part file only (serial HDF5 driver, no collective call), so no
 * rank reads or holds another rank's part. Every function here is local ([serial] or [local]); the caller
 * agrees on the status (fsi/case.c). Every refusal of a directory or file (missing, not HDF5, truncated,
 * another format or version, another part count, part index, fingerprint, counts, size or checksum than
 * the manifest says) is UTIL_ERR_INPUT naming the file; a failed write is UTIL_ERR_IO. HDF5's own error
 * printing is off while these functions run. */
#ifndef LAMINA_DOF_PART_H
#define LAMINA_DOF_PART_H

#include <stddef.h>
#include <stdint.h>

#include "dof/dof.h"

#define DOF_PART_FORMAT "lamina-partitioned-mesh" /* the manifest's format attribute */
#define DOF_PART_FILE_FORMAT "lamina-mesh-part"   /* a part file's format attribute */
#define DOF_PART_VERSION 1
#define DOF_PART_MANIFEST "manifest.h5"
#define DOF_PART_TEXT_MAX 4096 /* capacity of the source case name and of a method name */
enum { DOF_PART_NCOUNT = 5 };  /* per part: ntet, nnode, nface, niface, nnode_face */

typedef struct dof_part_info {
  int version, nparts;
  uint64_t fingerprint;       /* mesh_fingerprint of the global mesh (the restart check) */
  /* the global mesh (struct mesh): vertices, tets, tagged boundary faces, interface triangles */
  int64_t mesh_nv, mesh_ntet, mesh_nface, mesh_niface;
  /* the distributed view's global counts (dof_mesh) */
  int64_t nnode_global, ntet_kind[2], nface_global, niface_global;
  char method[32];            /* partition method ("metis", "block") */
  double imbalance;           /* partition.imbalance of the source case */
  char source[DOF_PART_TEXT_MAX]; /* the source case's data file ("" if none) */
  char command[DOF_PART_TEXT_MAX]; /* the arguments of `lamina partition` that wrote it, without --parts
                                      (a refusal appends --parts <ranks> to re-partition) */
  char *keys;                 /* "section.key=value\n" lines of the source case's [mesh] and [partition] keys
                                 (malloc'ed, may be NULL) */
  int64_t *part_counts;       /* DOF_PART_NCOUNT * nparts (malloc'ed) */
  int64_t *part_bytes;        /* nparts: size of each part file in bytes */
  uint64_t *part_checksum;    /* nparts: dof_part_checksum of each part */
} dof_part_info;

/* DIR/part_<r>.h5 (r >= 0, six digits) or DIR/manifest.h5 (r < 0) into buf; UTIL_ERR_INPUT if it does not fit. */
int dof_part_path(char *buf, size_t n, const char *dir, int r) __attribute__((warn_unused_result));
/* FNV-1a 64 of a part: its stored arrays (dof_mesh_arrays order, native bytes) and its region and
 * boundary tables. */
uint64_t dof_part_checksum(dof_mesh *dm);
/* The counts of a part as stored in the manifest (ntet, nnode, nface, niface, nnode_face). */
void dof_part_counts(const dof_mesh *dm, int64_t out[DOF_PART_NCOUNT]);

/* [serial] Start writing DIR: create it (mkdir -p) and remove an earlier manifest, so an interrupted
 * write never leaves a directory that reads as complete. */
int dof_part_begin(const char *dir) __attribute__((warn_unused_result));
/* [serial] Write part dm->rank of dm->nparts to DIR/part_<r>.h5 (through a .tmp file renamed at the end);
 * *checksum and *bytes get the values for the manifest. */
int dof_part_write(const char *dir, const dof_mesh *dm, uint64_t fingerprint, uint64_t *checksum, int64_t *bytes)
    __attribute__((warn_unused_result));
/* [serial] Write DIR/manifest.h5 (after every part; complete = 1 is its last attribute). */
int dof_part_write_manifest(const char *dir, const dof_part_info *info) __attribute__((warn_unused_result));

/* [local] Read and check DIR/manifest.h5 into *info (free with dof_part_info_free, also on failure). */
int dof_part_read_manifest(const char *dir, dof_part_info *info) __attribute__((warn_unused_result));
/* [local] Read part r (0 <= r < info->nparts) of DIR into *dm, checked against the manifest (size, format,
 * part index, part count, fingerprint, counts, index ranges, checksum), and derive the local indices
 * (dof_mesh_finish). On failure *dm is freed. */
int dof_part_read(const char *dir, const dof_part_info *info, int r, dof_mesh *dm) __attribute__((warn_unused_result));
void dof_part_info_free(dof_part_info *info);

#endif
