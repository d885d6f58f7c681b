#define _POSIX_C_SOURCE 200809L
/* The output-directory lock (core/io/outlock.c, docs/running.md "Output-directory lock"), without MPI (the
 * lock is taken by rank 0 alone; the race forks processes): a lock is taken and names its holder; a second
 * acquisition is refused naming the first, with --force too; a lock of a dead PID is stale, refused without
 * force and taken with it, and the stale "*.tmp.<pid>" files of dead PIDs are removed then; of 8 processes
 * racing for a fresh directory (and of 8 forcing a stale lock) exactly one wins; a lock of another host is
 * refused while young and stale when older than the stated age; a file that is not a lamina lock is stale;
 * the heartbeat refreshes the mtime; a symbolic-link loop and a too long path are input errors. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "io/outlock.h"
#include "util/util.h"

static int fails = 0;
#define EXPECT(c)                                                                                        \
  do {                                                                                                   \
    if (!(c)) {                                                                                          \
      fprintf(stderr, "FAIL %s:%d: %s\n  message: %s\n", __FILE__, __LINE__, #c, util_error_message()); \
      fails++;                                                                                           \
    }                                                                                                    \
  } while (0)

static int has(const char *s) { return strstr(util_error_message(), s) != NULL; }

static void fresh(const char *dir) {
  char cmd[256];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd)) exit(1);
}

static int exists(const char *path) {
  struct stat st;
  return !stat(path, &st);
}

/* A PID that ran on this host and is gone (a child that exited and was reaped). */
static long dead_pid(void) {
  pid_t p = fork();
  if (p == 0) _exit(0);
  waitpid(p, NULL, 0);
  return (long)p;
}

/* Write a lock file of holder host/pid into dir, with its mtime `age` seconds in the past. */
static void write_lock(const char *dir, const char *host, long pid, double age) {
  char path[512];
  if (mkdir(dir, 0777) && errno != EEXIST) exit(1);
  snprintf(path, sizeof path, "%s/%s", dir, IO_LOCK_NAME);
  FILE *f = fopen(path, "w");
  if (!f) exit(1);
  fprintf(f, "host = %s\npid = %ld\nstart_time = 2026-01-01T00:00:00Z\ncommand = lamina run old.ini\n"
          "process_start = -1\ntoken = %s:%ld:1.0\n", host, pid, host, pid);
  fclose(f);
  struct timespec ts[2];
  clock_gettime(CLOCK_REALTIME, &ts[0]);
  ts[0].tv_sec -= (time_t)age;
  ts[1] = ts[0];
  if (utimensat(AT_FDCWD, path, ts, 0)) exit(1);
}

static void test_acquire_and_refuse(void) {
  const char *d = "outlock_d1";
  fresh(d);
  io_lock *a = NULL, *b = NULL;
  EXPECT(io_lock_acquire(d, 0, &a) == UTIL_OK && a);
  io_lock_info info;
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  EXPECT(io_lock_read_info("outlock_d1/lamina.lock", &info) == UTIL_OK);
  EXPECT(info.pid == (long)getpid() && !strcmp(info.host, host) && strlen(info.start_time) == 20 &&
         info.command[0] && info.token[0]);
  char pid[64];
  snprintf(pid, sizeof pid, "PID %ld, started %s", (long)getpid(), info.start_time);
  EXPECT(io_lock_acquire(d, 0, &b) == UTIL_ERR_INPUT && !b);
  EXPECT(has("output directory 'outlock_d1' is in use by another run") && has(pid) && has(host) &&
         has("is running on this host") && has("another output.directory"));
  EXPECT(io_lock_acquire(d, 1, &b) == UTIL_ERR_INPUT && !b && has("--force never takes over")); /* live: no force */
  io_lock_release(&a);
  EXPECT(!a && !exists("outlock_d1/lamina.lock"));
  EXPECT(io_lock_acquire(d, 0, &a) == UTIL_OK); /* free again */
  io_lock_release(&a);
}

static void test_stale_dead_pid(void) {
  const char *d = "outlock_d2";
  fresh(d);
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  long dead = dead_pid();
  write_lock(d, host, dead, 0);
  char tmp_dead[128], tmp_live[128], why[64];
  snprintf(tmp_dead, sizeof tmp_dead, "%s/run.json.tmp.%ld", d, dead);
  snprintf(tmp_live, sizeof tmp_live, "%s/run.ini.tmp.1", d); /* PID 1 runs */
  fclose(fopen(tmp_dead, "w"));
  fclose(fopen(tmp_live, "w"));
  snprintf(why, sizeof why, "PID %ld is not running on this host", dead);
  io_lock *a = NULL;
  EXPECT(io_lock_acquire(d, 0, &a) == UTIL_ERR_INPUT && !a);
  EXPECT(has("has a stale lock") && has(why) && has("command 'lamina run old.ini'") && has("--force"));
  EXPECT(exists(tmp_dead)); /* nothing is touched by a refused run */
  EXPECT(io_lock_acquire(d, 1, &a) == UTIL_OK && a);
  io_lock_info info;
  EXPECT(io_lock_read_info("outlock_d2/lamina.lock", &info) == UTIL_OK && info.pid == (long)getpid());
  EXPECT(!exists(tmp_dead) && exists(tmp_live)); /* the dead PID's temporary file only */
  EXPECT(!exists("outlock_d2/" IO_LOCK_GUARD_NAME));
  io_lock_release(&a);
  EXPECT(!exists("outlock_d2/lamina.lock"));
}

/* n processes acquire dir at once (released by a pipe); returns the number that won, *refused those refused
 * with UTIL_ERR_INPUT. A winner holds the lock until every process has tried. */
static int race(const char *dir, int n, int force, int *refused) {
  int go[2], done[2];
  if (pipe(go) || pipe(done)) exit(1);
  pid_t kids[16];
  for (int i = 0; i < n; i++) {
    kids[i] = fork();
    if (kids[i] == 0) {
      char c;
      close(go[1]);
      if (read(go[0], &c, 1) != 1) _exit(9);
      io_lock *l = NULL;
      int st = io_lock_acquire(dir, force, &l);
      if (write(done[1], "x", 1) != 1) _exit(9);
      if (!st) { /* hold it until all have tried */
        struct timespec hold = {2, 0};
        nanosleep(&hold, NULL);
        io_lock_release(&l);
      }
      _exit(st == UTIL_OK ? 0 : st == UTIL_ERR_INPUT ? 2 : 1);
    }
  }
  close(go[0]);
  for (int i = 0; i < n; i++)
    if (write(go[1], "g", 1) != 1) exit(1);
  close(go[1]);
  int won = 0;
  *refused = 0;
  for (int i = 0; i < n; i++) {
    int status = 0;
    waitpid(kids[i], &status, 0);
    int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    won += code == 0;
    *refused += code == 2;
  }
  close(done[0]), close(done[1]);
  return won;
}

static void test_races(void) {
  int refused = 0;
  fresh("outlock_race");
  EXPECT(race("outlock_race", 8, 0, &refused) == 1 && refused == 7);
  EXPECT(!exists("outlock_race/lamina.lock"));
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  fresh("outlock_race_force");
  write_lock("outlock_race_force", host, dead_pid(), 0);
  EXPECT(race("outlock_race_force", 8, 1, &refused) == 1 && refused == 7);
  EXPECT(!exists("outlock_race_force/lamina.lock") && !exists("outlock_race_force/" IO_LOCK_GUARD_NAME));
}

static void test_other_host(void) {
  const char *d = "outlock_d3";
  fresh(d);
  io_lock *a = NULL;
  write_lock(d, "otherhost.invalid", 12345, 30); /* last heartbeat 30 s ago: live */
  EXPECT(io_lock_acquire(d, 0, &a) == UTIL_ERR_INPUT && has("is in use by another run") &&
         has("host otherhost.invalid, PID 12345") && has("last heartbeat 3") && has("stale after 600 s"));
  EXPECT(io_lock_acquire(d, 1, &a) == UTIL_ERR_INPUT && !a);
  write_lock(d, "otherhost.invalid", 12345, IO_LOCK_STALE_SECONDS + 100); /* 700 s: stale */
  EXPECT(io_lock_acquire(d, 0, &a) == UTIL_ERR_INPUT && has("has a stale lock") &&
         has("no heartbeat from host otherhost.invalid for 70") && has("--force"));
  EXPECT(io_lock_acquire(d, 1, &a) == UTIL_OK && a);
  io_lock_release(&a);
  write_lock(d, "otherhost.invalid", 12345, 100); /* a shorter stated age */
  EXPECT(io_lock_acquire_ex(d, 0, 50, &a) == UTIL_ERR_INPUT && has("stale after 50 s"));
}

static void test_not_a_lock_and_heartbeat(void) {
  const char *d = "outlock_d4";
  fresh(d);
  if (mkdir(d, 0777)) exit(1);
  FILE *f = fopen("outlock_d4/lamina.lock", "w");
  fputs("something else\n", f);
  fclose(f);
  io_lock *a = NULL;
  EXPECT(io_lock_acquire(d, 0, &a) == UTIL_ERR_INPUT && has("not a lamina lock file"));
  EXPECT(io_lock_acquire(d, 1, &a) == UTIL_OK && a);
  struct timespec old[2] = {{1000000000, 0}, {1000000000, 0}};
  EXPECT(!utimensat(AT_FDCWD, "outlock_d4/lamina.lock", old, 0));
  EXPECT(io_lock_heartbeat(a) == UTIL_OK);
  struct stat st;
  EXPECT(!stat("outlock_d4/lamina.lock", &st) && st.st_mtim.tv_sec > time(NULL) - 60);
  io_lock_release(&a);
}

static void test_paths(void) {
  fresh("outlock_loop");
  EXPECT(!symlink("outlock_loop", "outlock_loop"));
  io_lock *a = NULL;
  EXPECT(util_mkdir_p("outlock_loop") == UTIL_ERR_INPUT && has("'outlock_loop' is a symbolic-link loop (ELOOP"));
  EXPECT(io_lock_acquire("outlock_loop/sub", 0, &a) == UTIL_ERR_INPUT && has("symbolic-link loop"));
  unlink("outlock_loop");
  static char longdir[5000];
  memset(longdir, 'a', sizeof longdir - 1);
  EXPECT(util_mkdir_p(longdir) == UTIL_ERR_INPUT && has("path too long (4999 bytes)"));
  longdir[4001] = 0;
  EXPECT(io_lock_acquire(longdir, 0, &a) == UTIL_ERR_INPUT && has("is 4001 bytes long (path too long)"));
  longdir[300] = 0;
  EXPECT(util_mkdir_p(longdir) == UTIL_ERR_INPUT && has("path too long (File name too long)"));
}

int main(void) {
  test_acquire_and_refuse();
  test_stale_dead_pid();
  test_races();
  test_other_host();
  test_not_a_lock_and_heartbeat();
  test_paths();
  if (fails) fprintf(stderr, "%d failure(s)\n", fails);
  else printf("test_outlock: all checks passed\n");
  return fails ? 1 : 0;
}
