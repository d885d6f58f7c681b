/* io output-directory lock: one run at a time per output directory (docs/running.md "Output-directory lock").
 *
 * `lamina run` and `lamina mesh` take the lock <output.directory>/lamina.lock after the configuration is
 * loaded and before anything is written there, and give it back on every exit path. The lock file is a
 * few "key = value" lines (host, pid, start_time, command, boot_id, process_start, token). It is created
 * atomically without flock (which NFS may not honour): rank 0 writes the whole file under a unique
 * temporary name, then link(2)s it to lamina.lock (atomic on NFS too; a lost NFS reply is recognised by
 * the temporary file's link count). A second run is refused (UTIL_ERR_INPUT: exit status 2) naming the
 * holder. A lock is stale when
 *   - its host is this host and its process is gone (kill(pid, 0) gives ESRCH), the host rebooted since
 *     (another boot_id) or the PID now belongs to another process (another process_start), or
 *   - its host is another one and the file's mtime is IO_LOCK_STALE_SECONDS older than the server's
 *     "now" (the mtime of a file just written next to it: no clock skew between hosts); the holder
 *     refreshes the mtime every IO_LOCK_HEARTBEAT_SECONDS from a thread, so the age means "no sign of
 *     life for that long", or
 *   - the file is not a lamina lock (no host or pid line).
 * A stale lock is reported and refused too, unless force is set: then it is taken over, under a second
 * atomic guard file (lamina.lock.takeover) so that of several forced runs exactly one wins. A live
 * process on this host is refused even with force. Once the lock is held, temporary files "*.tmp.<pid>"
 * of processes that no longer run on this host (run.json.tmp.<pid> of a killed run, core/io/provenance.c)
 * are removed and each removal is logged.
 *
 * Typical use (every rank):
 *   io_lock *lk = NULL;
 *   UTIL_CHECK(io_lock_acquire(c.output.directory, force, &lk));   // collective; exit 2 if refused
 *   int st = ... the run ...;
 *   io_lock_release(&lk);                                           // local, on every path
 */
#ifndef LAMINA_IO_OUTLOCK_H
#define LAMINA_IO_OUTLOCK_H

#include <stdint.h>

#define IO_LOCK_NAME "lamina.lock"
#define IO_LOCK_GUARD_NAME "lamina.lock.takeover"
#define IO_LOCK_STALE_SECONDS 600.0   /* a lock of another host without a heartbeat for 10 min is stale */
#define IO_LOCK_HEARTBEAT_SECONDS 60  /* the holder touches its lock file this often */
#define IO_LOCK_GUARD_STALE_SECONDS 60.0 /* a takeover guard older than this is left over from a crash */

typedef struct io_lock io_lock;

/* What a lock file says, as read by io_lock_read_info. */
typedef struct io_lock_info {
  char host[256];
  long pid;                  /* 0 if the file has no valid pid line */
  char start_time[32];       /* ISO 8601 UTC */
  char command[2048];
  char boot_id[64];          /* /proc/sys/kernel/random/boot_id of the holder's host, "" if unknown */
  long long process_start;   /* field 22 of /proc/<pid>/stat (clock ticks after boot), -1 if unknown */
  char token[320];           /* unique per acquisition: host:pid:nanoseconds */
} io_lock_info;

/* Collective: rank 0 creates dir (util_mkdir_p) and takes the lock dir/lamina.lock as described above;
 * the result is agreed on every rank. A refusal (held by a live run, or stale without force) is
 * UTIL_ERR_INPUT with a message naming the holder (host, PID, start time, command) and what to do.
 * *out is the held lock on rank 0 and a placeholder on the other ranks (release it there too); NULL on
 * failure. stale_seconds <= 0 means IO_LOCK_STALE_SECONDS. */
int io_lock_acquire(const char *dir, int force, io_lock **out) __attribute__((warn_unused_result));
int io_lock_acquire_ex(const char *dir, int force, double stale_seconds, io_lock **out)
    __attribute__((warn_unused_result));

/* Local: stop the heartbeat and remove the lock file if it is still this acquisition's (its token);
 * free *l and set it to NULL. Safe with *l == NULL, on every rank, on every exit path. */
void io_lock_release(io_lock **l);

/* Local: refresh the lock file's mtime now (what the heartbeat thread does). UTIL_ERR_IO if it fails. */
int io_lock_heartbeat(io_lock *l) __attribute__((warn_unused_result));

/* Local: parse the lock file at path into *info. UTIL_ERR_IO if it cannot be read; a file without a
 * valid host and pid line gives info->pid == 0 (and UTIL_OK). */
int io_lock_read_info(const char *path, io_lock_info *info) __attribute__((warn_unused_result));

/* Local: the path of the lock file of an acquired lock ("" for a placeholder). */
const char *io_lock_path(const io_lock *l);

#endif
