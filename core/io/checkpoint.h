/* io/checkpoint: restart checkpoints, one HDF5 file per checkpoint (docs/checkpoint-format.md).
 *
 * A checkpoint holds root attributes (int64, float64, strings of any length, small float64
 * arrays; the same value on every rank) and distributed arrays indexed by a partition-independent
 * global key (dataset <name>: n_global rows x ncomp float64), so a run can restart on a different
 * number of ranks. Files are written collectively through HDF5's MPI-IO driver:
 *
 *   io_ckpt_create(path)   creates "<path>.tmp" (truncating)
 *   io_ckpt_put_*(...)     attributes and datasets
 *   io_ckpt_commit(&c)     complete=1 written last, flush, close, fsync, rename to <path>,
 *                          fsync the directory
 *
 * so a crash at any moment leaves every earlier checkpoint valid and never a half-written file
 * under a final name. A reader (io_ckpt_open) refuses files that are missing, not HDF5, truncated,
 * without complete=1, or not format "lamina-checkpoint" version 1.
 *
 * Names of attributes and datasets: 1..63 characters from [A-Za-z0-9_.-], not starting with '.';
 * "format", "format_version", "complete" and "writer_ranks" are reserved. A name is either an
 * attribute or a dataset, not both.
 *
 * Errors: every status-returning function returns a util status. Functions marked [collective]
 * must be called by every rank of util_comm() and return the same status on every rank
 * (util_agree), so no rank is left waiting. Missing or unreadable files: UTIL_ERR_IO; bad
 * content (not HDF5, truncated, incomplete, wrong format) and bad arguments: UTIL_ERR_INPUT.
 * HDF5's own error printing is switched off; messages name the file and the cause. */
#ifndef LAMINA_IO_CHECKPOINT_H
#define LAMINA_IO_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#define IO_CKPT_FORMAT "lamina-checkpoint"
#define IO_CKPT_FORMAT_VERSION 1
#define IO_CKPT_NAME_MAX 64
#define IO_CKPT_HASH_SEED 14695981039346656037ULL /* the FNV-1a 64 offset basis */

typedef struct io_ckpt io_ckpt;

/* ---- writing ---------------------------------------------------------------------------- */

/* [collective] Start a checkpoint: creates the parent directory if needed and "<path>.tmp"
 * (MPI-IO, truncating) with format="lamina-checkpoint", format_version=1, writer_ranks. */
int io_ckpt_create(const char *path, io_ckpt **out) __attribute__((warn_unused_result));

/* [collective, same name and value on every rank, checked] Root attributes. Strings may have any
 * length (e.g. a whole data file); put_doubles stores a small replicated array of n >= 0 values. */
int io_ckpt_put_int(io_ckpt *c, const char *name, int64_t v) __attribute__((warn_unused_result));
int io_ckpt_put_double(io_ckpt *c, const char *name, double v) __attribute__((warn_unused_result));
int io_ckpt_put_string(io_ckpt *c, const char *name, const char *s)
    __attribute__((warn_unused_result));
int io_ckpt_put_doubles(io_ckpt *c, const char *name, int n, const double *v)
    __attribute__((warn_unused_result));

/* [collective] A distributed array indexed by a partition-independent global key: dataset `name`
 * of n_global rows x ncomp doubles. This rank supplies nlocal rows: keys[i] in [0, n_global),
 * values vals[ncomp*i + c]. Every key is written by at most one rank (checked: UTIL_ERR_INPUT);
 * rows nobody writes read back as NaN (the dataset's fill value). Keys need not be sorted.
 * Rows are sent to the rank owning their block of keys, then every rank writes its contiguous
 * block with one collective hyperslab write (H5FD_MPIO_COLLECTIVE). name, n_global and ncomp
 * must be the same on every rank (checked). */
int io_ckpt_put_rows(io_ckpt *c, const char *name, int64_t n_global, int ncomp, int nlocal,
                     const int64_t *keys, const double *vals) __attribute__((warn_unused_result));

/* [collective] Finish: write the attribute complete=1 last, flush, close, fsync the temporary
 * file, then rank 0 renames "<path>.tmp" to path and fsyncs the directory. On failure the
 * temporary file is removed (the final name is untouched). Frees *c and sets it to NULL, also
 * on failure; only a refused call (NULL handle, handle opened for reading) leaves *c as it is. */
int io_ckpt_commit(io_ckpt **c) __attribute__((warn_unused_result));

/* [collective] Give up a checkpoint being written: close and remove the temporary file; a file
 * already under the final name is left untouched. Frees *c (no-op for NULL). */
void io_ckpt_discard(io_ckpt **c);

/* ---- reading ---------------------------------------------------------------------------- */

/* [local, any rank] Check that path is a complete lamina checkpoint: exists (else UTIL_ERR_IO),
 * is an HDF5 file that HDF5 can open (not truncated), has format="lamina-checkpoint",
 * format_version=1 and complete=1 (else UTIL_ERR_INPUT). Opens the file with the serial driver. */
int io_ckpt_verify(const char *path) __attribute__((warn_unused_result));

/* [local, any rank] io_ckpt_verify, then the row checksum of every dataset (reads the whole file
 * serially): a flipped data byte is refused with "... fails its checksum ...: the file is corrupted"
 * (UTIL_ERR_INPUT). io_ckpt_latest uses it. */
int io_ckpt_verify_data(const char *path) __attribute__((warn_unused_result));

/* [collective] Open for reading: rank 0 runs io_ckpt_verify, then every rank opens the file
 * through MPI-IO. Same status on every rank. */
int io_ckpt_open(const char *path, io_ckpt **out) __attribute__((warn_unused_result));

/* [collective] Root attributes; an error names the file and the attribute if it is missing or
 * of another kind (integer / float / string / float array). get_string returns a malloc'ed
 * copy the caller frees (NULL on error). get_doubles: n must equal the stored count (the
 * message names both). */
int io_ckpt_get_int(io_ckpt *c, const char *name, int64_t *v) __attribute__((warn_unused_result));
int io_ckpt_get_double(io_ckpt *c, const char *name, double *v)
    __attribute__((warn_unused_result));
int io_ckpt_get_string(io_ckpt *c, const char *name, char **s) __attribute__((warn_unused_result));
int io_ckpt_get_doubles(io_ckpt *c, const char *name, int n, double *v)
    __attribute__((warn_unused_result));

/* [local] 1 if an attribute or a dataset `name` exists in the (open or being written)
 * checkpoint, 0 otherwise (also for NULL c or an invalid name). */
int io_ckpt_has(io_ckpt *c, const char *name);

/* [collective] Read rows keys[0..nlocal) of dataset name into vals[ncomp*i + c]; checks n_global
 * and ncomp against the file (the message names both sizes if they differ). Any distribution
 * of keys over the ranks (restart on another rank count); a key may be asked by several ranks.
 * The stored row checksum is verified (UTIL_ERR_INPUT "... is corrupted" on mismatch). */
int io_ckpt_get_rows(io_ckpt *c, const char *name, int64_t n_global, int ncomp, int nlocal,
                     const int64_t *keys, double *vals) __attribute__((warn_unused_result));

/* [collective] Close a checkpoint opened for reading (a checkpoint being written is discarded).
 * Frees *c (no-op for NULL). */
void io_ckpt_close(io_ckpt **c);

/* ---- naming and rotation: dir/checkpoint_<step, at least 8 digits>.h5 ------------------- */

/* [local] buf = "<dir>/checkpoint_<step:08d>.h5"; UTIL_ERR_INPUT if step < 0 or buf too small. */
int io_ckpt_path(const char *dir, int64_t step, char *buf, size_t n)
    __attribute__((warn_unused_result));

/* [collective] Newest valid checkpoint in dir (by the step number in the name; skips *.tmp and
 * files failing io_ckpt_verify_data, each named with its reason in a warning, and then names the
 * one chosen): its path into buf (same on every rank); UTIL_ERR_INPUT "no checkpoint in '<dir>'"
 * if there is none, "no valid checkpoint in '<dir>': <each refusal>" if every one was refused. */
int io_ckpt_latest(const char *dir, char *buf, size_t n) __attribute__((warn_unused_result));

/* [collective] Rotation: keep the `keep` newest complete checkpoint_*.h5 of dir and remove every
 * older checkpoint_*.h5 (rank 0 removes); keep <= 0 keeps all. Files newer than the oldest kept
 * one that fail io_ckpt_verify are not counted and not removed (warning). Also removes stale
 * checkpoint_*.h5.tmp files, so it must not run while a checkpoint of dir is being written. */
int io_ckpt_prune(const char *dir, int keep) __attribute__((warn_unused_result));

/* ---- helpers ------------------------------------------------------------------------------ */

/* 64-bit FNV-1a of n bytes continuing from h (start with IO_CKPT_HASH_SEED). */
uint64_t io_ckpt_hash(uint64_t h, const void *data, size_t n);

/* The path of the file (the final name, also while it is being written as "<path>.tmp"). */
const char *io_ckpt_file(const io_ckpt *c);

#endif
