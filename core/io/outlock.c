/* io output-directory lock (docs/running.md "Output-directory lock"). See outlock.h. */
#define _POSIX_C_SOURCE 200809L
#include "io/outlock.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "util/util.h"

#define IO_LOCK_PATH_MAX 4400
#define IO_LOCK_FILE_MAX 8192 /* a lock file is a few hundred bytes; more is not a lamina lock */
#define IO_LOCK_DIR_MAX 4000 /* output.directory: room for "/checkpoint_00000001.h5.tmp" etc. within PATH_MAX */
#define IO_LOCK_ATTEMPTS 8    /* a lock that vanishes while it is examined: look again, this often */

struct io_lock {
  int held; /* 1 on the rank that holds the lock file (rank 0) */
  char path[IO_LOCK_PATH_MAX];
  char token[320];
  int thread_started, stop;
  pthread_t thread;
  pthread_mutex_t mu;
  pthread_cond_t cv;
};

/* The verdict on an existing lock file. */
enum { IO_LOCK_LIVE = 0, IO_LOCK_STALE = 1 };

/* ---- this process ------------------------------------------------------------------------------ */

/* Copy the first line of a small text file (e.g. /proc/sys/kernel/random/boot_id) into buf; "" if none. */
static void lock_read_line(const char *path, char *buf, size_t n) {
  buf[0] = 0;
  FILE *f = fopen(path, "r");
  if (!f) return;
  if (!fgets(buf, (int)n, f)) buf[0] = 0;
  fclose(f);
  buf[strcspn(buf, "\r\n")] = 0;
}

/* Field 22 of /proc/<pid>/stat (the process's start in clock ticks after boot), -1 if unknown. */
static long long lock_process_start(long pid) {
  char path[64], buf[1024];
  snprintf(path, sizeof path, "/proc/%ld/stat", pid);
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = 0;
  char *p = strrchr(buf, ')'); /* the command name may contain spaces and parentheses */
  if (!p) return -1;
  p++;
  for (int field = 3; field < 22 && p; field++) p = strchr(p + 1, ' '); /* p: the space before field 3 */
  return p ? strtoll(p + 1, NULL, 10) : -1;
}

/* The state letter of /proc/<pid>/stat (field 3: R, S, D, Z zombie, X dead, ...), 0 if unknown. */
static char lock_process_state(long pid) {
  char path[64], buf[1024];
  snprintf(path, sizeof path, "/proc/%ld/stat", pid);
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = 0;
  const char *p = strrchr(buf, ')'); /* "pid (comm) S ..." */
  return p && p[1] == ' ' ? p[2] : 0;
}

/* 1 if process pid exists on this host (kill(pid, 0) succeeds or is refused for permission) and has not exited:
 * a zombie (killed, its parent gone and nobody reaping it, as in a container without an init) is dead. */
static int lock_pid_alive(long pid) {
  if (pid <= 0) return 0;
  if (kill((pid_t)pid, 0) && errno == ESRCH) return 0;
  char state = lock_process_state(pid);
  return state != 'Z' && state != 'X';
}

static void lock_hostname(char *buf, size_t n) {
  if (gethostname(buf, n - 1)) snprintf(buf, n, "unknown");
  buf[n - 1] = 0;
}

/* The command line of util_init, joined by spaces (newlines become spaces: one line in the file). */
static void lock_command(char *buf, size_t n) {
  size_t k = 0;
  buf[0] = 0;
  for (int i = 0; i < util_argc() && k + 1 < n; i++) {
    int w = snprintf(buf + k, n - k, "%s%s", i ? " " : "", util_argv()[i]);
    if (w < 0) break;
    k += (size_t)w < n - k ? (size_t)w : n - k - 1;
  }
  if (!buf[0]) snprintf(buf, n, "(unknown)");
  for (char *p = buf; *p; p++)
    if (*p == '\n' || *p == '\r') *p = ' ';
}

/* What this process writes into its lock file. */
static void lock_self(io_lock_info *me) {
  memset(me, 0, sizeof *me);
  lock_hostname(me->host, sizeof me->host);
  me->pid = (long)getpid();
  time_t t = time(NULL);
  struct tm tm;
  if (!gmtime_r(&t, &tm) || !strftime(me->start_time, sizeof me->start_time, "%Y-%m-%dT%H:%M:%SZ", &tm))
    snprintf(me->start_time, sizeof me->start_time, "unknown");
  lock_command(me->command, sizeof me->command);
  lock_read_line("/proc/sys/kernel/random/boot_id", me->boot_id, sizeof me->boot_id);
  me->process_start = lock_process_start(me->pid);
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  snprintf(me->token, sizeof me->token, "%.200s:%ld:%lld.%09ld", me->host, me->pid, (long long)ts.tv_sec, ts.tv_nsec);
}

/* ---- the lock file ------------------------------------------------------------------------------ */

/* Create path exclusively with the lines of info, flushed and fsynced. */
static int lock_write_file(const char *path, const io_lock_info *info) {
  unlink(path); /* a leftover of an earlier process with this PID */
  int fd = open(path, O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) return UTIL_ERROR(UTIL_ERR_IO, "cannot create the lock file '%s': %s", path, strerror(errno));
  FILE *f = fdopen(fd, "w");
  if (!f) {
    close(fd);
    unlink(path);
    return UTIL_ERROR(UTIL_ERR_IO, "cannot write the lock file '%s': %s", path, strerror(errno));
  }
  fprintf(f, "# lamina output-directory lock (docs/running.md \"Output-directory lock\")\n"
          "host = %s\npid = %ld\nstart_time = %s\ncommand = %s\nboot_id = %s\nprocess_start = %lld\ntoken = %s\n",
          info->host, info->pid, info->start_time, info->command, info->boot_id, info->process_start, info->token);
  int bad = fflush(f) || ferror(f) || fsync(fileno(f));
  int err = errno;
  if (fclose(f)) bad = 1, err = errno;
  if (bad) {
    unlink(path);
    return UTIL_ERROR(UTIL_ERR_IO, "cannot write the lock file '%s': %s", path, strerror(err));
  }
  return UTIL_OK;
}

/* Store the value of one "key = value" line into info (unknown keys are ignored). */
static void lock_parse_line(char *line, io_lock_info *info) {
  char *eq = strstr(line, " = ");
  if (line[0] == '#' || !eq) return;
  *eq = 0;
  const char *v = eq + 3;
  if (!strcmp(line, "host")) snprintf(info->host, sizeof info->host, "%s", v);
  else if (!strcmp(line, "pid")) info->pid = strtol(v, NULL, 10) > 0 ? strtol(v, NULL, 10) : 0;
  else if (!strcmp(line, "start_time")) snprintf(info->start_time, sizeof info->start_time, "%s", v);
  else if (!strcmp(line, "command")) snprintf(info->command, sizeof info->command, "%s", v);
  else if (!strcmp(line, "boot_id")) snprintf(info->boot_id, sizeof info->boot_id, "%s", v);
  else if (!strcmp(line, "process_start")) info->process_start = strtoll(v, NULL, 10);
  else if (!strcmp(line, "token")) snprintf(info->token, sizeof info->token, "%s", v);
}

/* Parse the lock file at path: 0, or the errno of the failed open (no error message is recorded). */
static int lock_read(const char *path, io_lock_info *info) {
  memset(info, 0, sizeof *info);
  info->process_start = -1;
  FILE *f = fopen(path, "r");
  if (!f) return errno ? errno : EIO;
  char line[4096];
  size_t total = 0;
  while (total < IO_LOCK_FILE_MAX && fgets(line, sizeof line, f)) {
    total += strlen(line);
    line[strcspn(line, "\r\n")] = 0;
    lock_parse_line(line, info);
  }
  fclose(f);
  if (!info->host[0]) info->pid = 0; /* not a lamina lock */
  return 0;
}

int io_lock_read_info(const char *path, io_lock_info *info) {
  int e = lock_read(path, info);
  if (e) return UTIL_ERROR(UTIL_ERR_IO, "cannot read the lock file '%s': %s", path, strerror(e));
  return UTIL_OK;
}

/* link(2) src to dst: 0 on success, else the errno. A failure whose link nevertheless exists (a lost
 * NFS reply: the link count of src went up) counts as success. */
static int lock_link(const char *src, const char *dst) {
  struct stat s0, s1;
  if (stat(src, &s0)) return errno;
  if (!link(src, dst)) return 0;
  int err = errno;
  if (err != EEXIST && !stat(src, &s1) && s1.st_nlink == s0.st_nlink + 1) return 0;
  return err;
}

/* Age of the file at path in the file server's clock: the mtime of ref (written just now) minus its mtime. */
static int lock_age(const char *path, const char *ref, double *age) {
  struct stat a, r;
  if (stat(path, &a)) return errno;
  if (stat(ref, &r)) return errno;
  *age = (double)(r.st_mtim.tv_sec - a.st_mtim.tv_sec) + 1e-9 * (double)(r.st_mtim.tv_nsec - a.st_mtim.tv_nsec);
  return 0;
}

/* The verdict on the holder h of a lock of age `age` seconds, with the reason in why. */
static int lock_judge(const io_lock_info *h, double age, double stale_seconds, char *why, size_t n) {
  char host[256];
  lock_hostname(host, sizeof host);
  if (!h->pid) {
    snprintf(why, n, "it is not a lamina lock file (no host and pid lines)");
    return IO_LOCK_STALE;
  }
  if (strcmp(h->host, host)) {
    if (age > stale_seconds) {
      snprintf(why, n, "no heartbeat from host %s for %.0f s (stale after %.0f s)", h->host, age, stale_seconds);
      return IO_LOCK_STALE;
    }
    snprintf(why, n, "a run on host %s, last heartbeat %.0f s ago (stale after %.0f s without one)", h->host,
             age > 0 ? age : 0.0, stale_seconds);
    return IO_LOCK_LIVE;
  }
  char boot[64];
  lock_read_line("/proc/sys/kernel/random/boot_id", boot, sizeof boot);
  long long ps = lock_process_start(h->pid);
  if (h->boot_id[0] && boot[0] && strcmp(h->boot_id, boot)) snprintf(why, n, "this host rebooted since");
  else if (!lock_pid_alive(h->pid)) snprintf(why, n, "PID %ld is not running on this host", h->pid);
  else if (h->process_start >= 0 && ps >= 0 && ps != h->process_start)
    snprintf(why, n, "PID %ld now belongs to another process", h->pid);
  else {
    snprintf(why, n, "PID %ld is running on this host", h->pid);
    return IO_LOCK_LIVE;
  }
  return IO_LOCK_STALE;
}

/* "host H, PID P, started T, command 'C'" of a lock holder. */
static void lock_describe(const io_lock_info *h, char *buf, size_t n) {
  if (!h->pid) snprintf(buf, n, "unknown holder");
  else
    snprintf(buf, n, "host %s, PID %ld, started %s, command '%.1500s'", h->host, h->pid,
             h->start_time[0] ? h->start_time : "(unknown)", h->command[0] ? h->command : "(unknown)");
}

static int lock_refuse_live(const char *dir, const io_lock_info *h, const char *why) {
  char who[2048];
  lock_describe(h, who, sizeof who);
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "output directory '%s' is in use by another run: %s/%s is held by %s (%s); wait until that run "
                    "ends, stop it (kill -USR1 %ld on its host: checkpoint and exit), or give this run another "
                    "output.directory; --force never takes over the lock of a running process",
                    dir, dir, IO_LOCK_NAME, who, why, h->pid);
}

static int lock_refuse_stale(const char *dir, const io_lock_info *h, const char *why) {
  char who[2048];
  lock_describe(h, who, sizeof who);
  return UTIL_ERROR(UTIL_ERR_INPUT,
                    "output directory '%s' has a stale lock: %s/%s of %s, and %s (a run that was killed or "
                    "crashed); if no other run uses this directory, run again with --force to take it over, or "
                    "give this run another output.directory",
                    dir, dir, IO_LOCK_NAME, who, why);
}

/* ---- acquisition (rank 0) ------------------------------------------------------------------------ */

typedef struct lock_ctx {
  const char *dir;
  int force;
  double stale_seconds;
  char lock[IO_LOCK_PATH_MAX], guard[IO_LOCK_PATH_MAX], tmp[IO_LOCK_PATH_MAX];
  io_lock_info me;
} lock_ctx;

/* Take the takeover guard (an atomic link of our temporary file); a guard left by a dead process or older
 * than IO_LOCK_GUARD_STALE_SECONDS is removed once. UTIL_ERR_INPUT if another run is taking over now. */
static int lock_guard_take(lock_ctx *x) {
  for (int attempt = 0; attempt < 2; attempt++) {
    int e = lock_link(x->tmp, x->guard);
    if (!e) return UTIL_OK;
    if (e != EEXIST) return UTIL_ERROR(UTIL_ERR_IO, "cannot create '%s': %s", x->guard, strerror(e));
    io_lock_info g;
    double age = 0;
    char why[512];
    if (lock_read(x->guard, &g) || lock_age(x->guard, x->tmp, &age)) continue; /* gone meanwhile */
    if (lock_judge(&g, age, IO_LOCK_GUARD_STALE_SECONDS, why, sizeof why) == IO_LOCK_LIVE) {
      char who[2048];
      lock_describe(&g, who, sizeof who);
      return UTIL_ERROR(UTIL_ERR_INPUT, "output directory '%s': another run (%s) is taking over its stale lock "
                        "at this moment (%s); give this run another output.directory", x->dir, who, x->guard);
    }
    util_log(UTIL_LOG_WARN, "removing the takeover guard %s left by %s: %s", x->guard, g.host, why);
    unlink(x->guard);
  }
  return UTIL_ERROR(UTIL_ERR_IO, "cannot take the takeover guard '%s'", x->guard);
}

/* Remove the guard if it is still ours (the same inode as our temporary file). */
static void lock_guard_drop(lock_ctx *x) {
  struct stat g, t;
  if (!stat(x->guard, &g) && !stat(x->tmp, &t) && g.st_ino == t.st_ino && g.st_dev == t.st_dev) unlink(x->guard);
}

/* With force: replace the stale lock whose token is stale_token, under the guard. *won = 1 if the lock is
 * ours now; 0 if the lock changed meanwhile (examine it again). */
static int lock_takeover(lock_ctx *x, const char *stale_token, int *won) {
  *won = 0;
  UTIL_CHECK(lock_guard_take(x));
  io_lock_info now;
  int st = UTIL_OK;
  int present = !lock_read(x->lock, &now);
  if (present && !strcmp(now.token, stale_token) && unlink(x->lock) && errno != ENOENT)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot remove the stale lock '%s': %s", x->lock, strerror(errno));
  if (!st && (!present || !strcmp(now.token, stale_token))) {
    int e = lock_link(x->tmp, x->lock);
    if (!e) *won = 1;
    else if (e != EEXIST) st = UTIL_ERROR(UTIL_ERR_IO, "cannot create the lock '%s': %s", x->lock, strerror(e));
  }
  lock_guard_drop(x);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* Examine the existing lock: refuse a live one, refuse a stale one without force, else take it over.
 * *won as in lock_takeover; *won = 0 with UTIL_OK also when the lock vanished meanwhile. */
static int lock_examine(lock_ctx *x, int *won) {
  *won = 0;
  io_lock_info h;
  double age = 0;
  char why[512];
  if (lock_read(x->lock, &h)) return UTIL_OK; /* released meanwhile: try again */
  if (lock_age(x->lock, x->tmp, &age)) return UTIL_OK;
  if (lock_judge(&h, age, x->stale_seconds, why, sizeof why) == IO_LOCK_LIVE) return lock_refuse_live(x->dir, &h, why);
  if (!x->force) return lock_refuse_stale(x->dir, &h, why);
  char who[2048];
  lock_describe(&h, who, sizeof who);
  util_log(UTIL_LOG_WARN, "taking over the stale lock %s of %s: %s (--force)", x->lock, who, why);
  UTIL_CHECK(lock_takeover(x, h.token, won));
  return UTIL_OK;
}

/* The paths of the lock, the guard and our temporary file "lamina.lock.<host>.tmp.<pid>". */
static int lock_paths(lock_ctx *x) {
  char host[256];
  snprintf(host, sizeof host, "%s", x->me.host);
  for (char *p = host; *p; p++)
    if (*p == '/') *p = '_';
  int a = snprintf(x->lock, sizeof x->lock, "%s/%s", x->dir, IO_LOCK_NAME);
  int b = snprintf(x->guard, sizeof x->guard, "%s/%s", x->dir, IO_LOCK_GUARD_NAME);
  int c = snprintf(x->tmp, sizeof x->tmp, "%s/%s.%s.tmp.%ld", x->dir, IO_LOCK_NAME, host, x->me.pid);
  if (a < 0 || b < 0 || c < 0 || (size_t)c >= sizeof x->tmp || (size_t)a >= sizeof x->lock ||
      (size_t)b >= sizeof x->guard)
    return UTIL_ERROR(UTIL_ERR_INPUT, "output directory path too long for its lock file: '%s'", x->dir);
  return UTIL_OK;
}

/* Rank 0: create dir, write the temporary file, link it to the lock (or examine the lock in the way). */
static int lock_try(lock_ctx *x) {
  size_t len = strlen(x->dir);
  if (!len || len > IO_LOCK_DIR_MAX)
    return UTIL_ERROR(UTIL_ERR_INPUT, "[output] directory = '%.200s%s' is %zu bytes long (path too long); allowed: "
                      "1 to %d bytes, so that the names of the files in it fit the system's limit of 4096",
                      x->dir, len > 200 ? "..." : "", len, IO_LOCK_DIR_MAX);
  UTIL_CHECK(util_mkdir_p(x->dir));
  UTIL_CHECK(lock_paths(x));
  UTIL_CHECK(lock_write_file(x->tmp, &x->me));
  int st = UTIL_OK, won = 0;
  for (int attempt = 0; !st && !won && attempt < IO_LOCK_ATTEMPTS; attempt++) {
    int e = lock_link(x->tmp, x->lock);
    if (!e) won = 1;
    else if (e != EEXIST) st = UTIL_ERROR(UTIL_ERR_IO, "cannot create the lock file '%s': %s", x->lock, strerror(e));
    else st = lock_examine(x, &won);
  }
  if (!st && !won)
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot take the lock '%s': it changed %d times while it was examined", x->lock,
                    IO_LOCK_ATTEMPTS);
  unlink(x->tmp);
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

/* ---- stale temporary files ----------------------------------------------------------------------- */

/* The PID of a name "<anything>.tmp.<digits>", 0 if the name is not of that form. */
static long lock_tmp_pid(const char *name) {
  const char *p = NULL;
  for (const char *q = strstr(name, ".tmp."); q; q = strstr(q + 1, ".tmp.")) p = q;
  if (!p || p == name || !p[5]) return 0;
  for (const char *d = p + 5; *d; d++)
    if (*d < '0' || *d > '9') return 0;
  return strtol(p + 5, NULL, 10);
}

/* Remove the "*.tmp.<pid>" files of dir whose process does not run on this host (a lock's temporary file
 * "lamina.lock.<host>.tmp.<pid>" only if <host> is this host), logging each. Best effort. */
static void lock_clean_tmp(const char *dir, const char *host) {
  DIR *d = opendir(dir);
  if (!d) return;
  char mine[300];
  snprintf(mine, sizeof mine, "%s.%s.tmp.", IO_LOCK_NAME, host);
  for (struct dirent *e; (e = readdir(d));) {
    long pid = lock_tmp_pid(e->d_name);
    if (pid <= 0 || pid == (long)getpid() || lock_pid_alive(pid)) continue;
    if (!strncmp(e->d_name, IO_LOCK_NAME ".", sizeof IO_LOCK_NAME) && strncmp(e->d_name, mine, strlen(mine))) continue;
    char path[IO_LOCK_PATH_MAX];
    if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) >= (int)sizeof path) continue;
    if (!unlink(path))
      util_log(UTIL_LOG_WARN, "removed the stale temporary file %s of process %ld (not running on this host)", path,
               pid);
  }
  closedir(d);
}

/* ---- heartbeat ------------------------------------------------------------------------------------ */

int io_lock_heartbeat(io_lock *l) {
  if (!l || !l->held) return UTIL_OK;
  if (utimensat(AT_FDCWD, l->path, NULL, 0))
    return UTIL_ERROR(UTIL_ERR_IO, "cannot refresh the lock file '%s': %s", l->path, strerror(errno));
  return UTIL_OK;
}

/* The heartbeat thread: touch the lock file every IO_LOCK_HEARTBEAT_SECONDS until stopped (no MPI). */
static void *lock_heartbeat_main(void *arg) {
  io_lock *l = arg;
  pthread_mutex_lock(&l->mu);
  while (!l->stop) {
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_sec += IO_LOCK_HEARTBEAT_SECONDS;
    while (!l->stop && pthread_cond_timedwait(&l->cv, &l->mu, &until) != ETIMEDOUT) {}
    if (!l->stop) (void)utimensat(AT_FDCWD, l->path, NULL, 0); /* a missed beat only ages the lock */
  }
  pthread_mutex_unlock(&l->mu);
  return NULL;
}

static void lock_heartbeat_start(io_lock *l) {
  pthread_mutex_init(&l->mu, NULL);
  pthread_cond_init(&l->cv, NULL);
  l->thread_started = !pthread_create(&l->thread, NULL, lock_heartbeat_main, l);
  if (!l->thread_started)
    util_log(UTIL_LOG_WARN, "no heartbeat thread for %s: on another host the lock counts as stale after %.0f s",
             l->path, IO_LOCK_STALE_SECONDS);
}

static void lock_heartbeat_stop(io_lock *l) {
  if (!l->thread_started) return;
  pthread_mutex_lock(&l->mu);
  l->stop = 1;
  pthread_cond_signal(&l->cv);
  pthread_mutex_unlock(&l->mu);
  pthread_join(l->thread, NULL);
  l->thread_started = 0;
}

/* ---- public ----------------------------------------------------------------------------------------- */

int io_lock_acquire_ex(const char *dir, int force, double stale_seconds, io_lock **out) {
  *out = NULL;
  io_lock *l = util_calloc(1, sizeof *l);
  int st = l ? UTIL_OK : UTIL_ERR_MEMORY;
  lock_ctx *x = util_calloc(1, sizeof *x);
  if (!st && !x) st = UTIL_ERR_MEMORY;
  if (!st && util_rank() == 0) {
    x->dir = dir;
    x->force = force;
    x->stale_seconds = stale_seconds > 0 ? stale_seconds : IO_LOCK_STALE_SECONDS;
    lock_self(&x->me);
    st = lock_try(x);
    if (!st) {
      l->held = 1;
      snprintf(l->path, sizeof l->path, "%s", x->lock);
      snprintf(l->token, sizeof l->token, "%s", x->me.token);
      lock_clean_tmp(dir, x->me.host);
      lock_heartbeat_start(l);
    }
  }
  free(x);
  st = util_agree(st);
  if (st) io_lock_release(&l);
  *out = l;
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

int io_lock_acquire(const char *dir, int force, io_lock **out) { return io_lock_acquire_ex(dir, force, 0, out); }

void io_lock_release(io_lock **lp) {
  io_lock *l = *lp;
  if (!l) return;
  lock_heartbeat_stop(l);
  if (l->held) {
    io_lock_info now;
    if (!lock_read(l->path, &now) && !strcmp(now.token, l->token)) unlink(l->path);
    l->held = 0;
  }
  free(l);
  *lp = NULL;
}

const char *io_lock_path(const io_lock *l) { return l && l->held ? l->path : ""; }
