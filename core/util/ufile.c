/* ufile: checked opening of input files (util.h "input files"; docs/running.md "Input limits").
 *
 * An input file must be a regular file: a directory, a character device (/dev/zero, a terminal), a FIFO
 * or a socket is refused before anything is read, so no input can hang the program or make it allocate
 * what a bogus size (a directory's "size") asks for. The file is opened with O_NONBLOCK so that opening a
 * FIFO does not wait for a writer; the flag is cleared once fstat has shown a regular file. Text files
 * (data files, CSV waveforms) are also scanned for NUL bytes, which C string functions would silently
 * take as the end of a line or a value. */
#define _POSIX_C_SOURCE 200809L
#include "util/util.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* What kind of non-regular file st describes, for the message. */
static const char *ufile_kind(const struct stat *st) {
  if (S_ISDIR(st->st_mode)) return "a directory";
  if (S_ISCHR(st->st_mode)) return "a character device (like /dev/zero or a terminal)";
  if (S_ISBLK(st->st_mode)) return "a block device";
  if (S_ISFIFO(st->st_mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(st->st_mode)) return "a socket";
  return "not a regular file";
}

/* Size as "N bytes (M MiB)" in buf. */
static void ufile_size_text(int64_t n, char *buf, size_t len) {
  snprintf(buf, len, "%lld bytes (%.1f MiB)", (long long)n, (double)n / (1024.0 * 1024.0));
}

/* fstat checks on an open descriptor: regular, at most max_bytes (if > 0). */
static int ufile_check_fd(int fd, const char *path, int64_t max_bytes, const char *what, int64_t *size) {
  struct stat st;
  if (fstat(fd, &st))
    return UTIL_ERROR(UTIL_ERR_INPUT, "cannot examine the %s '%s': %s", what, path, strerror(errno));
  if (!S_ISREG(st.st_mode))
    return UTIL_ERROR(UTIL_ERR_INPUT, "the %s '%s' is %s; allowed: a regular file", what, path, ufile_kind(&st));
  if (max_bytes > 0 && (int64_t)st.st_size > max_bytes) {
    char a[64], b[64];
    ufile_size_text((int64_t)st.st_size, a, sizeof a);
    ufile_size_text(max_bytes, b, sizeof b);
    return UTIL_ERROR(UTIL_ERR_INPUT, "the %s '%s' has %s; allowed: at most %s for a %s", what, path, a, b, what);
  }
  if (size) *size = (int64_t)st.st_size;
  return UTIL_OK;
}

int util_open_regular(const char *path, int64_t max_bytes, const char *what, FILE **f, int64_t *size) {
  *f = NULL;
  int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return UTIL_ERROR(UTIL_ERR_INPUT, "cannot open the %s '%s': %s", what, path, strerror(errno));
  int st = ufile_check_fd(fd, path, max_bytes, what, size);
  int flags = st ? 0 : fcntl(fd, F_GETFL);
  if (!st && (flags < 0 || fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) < 0))
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot set up reading the %s '%s': %s", what, path, strerror(errno));
  if (!st && !(*f = fdopen(fd, "r")))
    st = UTIL_ERROR(UTIL_ERR_IO, "cannot open the %s '%s': %s", what, path, strerror(errno));
  if (st) close(fd);
  return st;
}

/* First NUL byte of an open text file: its 1-based line (0 if none); the file is rewound. */
static int ufile_find_nul(FILE *f, const char *path, const char *what, long *nul_line) {
  char buf[65536];
  long line = 1;
  size_t n;
  *nul_line = 0;
  while (!*nul_line && (n = fread(buf, 1, sizeof buf, f)) > 0)
    for (size_t i = 0; i < n; i++) {
      if (buf[i] == '\0') {
        *nul_line = line;
        break;
      }
      if (buf[i] == '\n') line++;
    }
  if (ferror(f)) return UTIL_ERROR(UTIL_ERR_IO, "cannot read the %s '%s': %s", what, path, strerror(errno));
  rewind(f);
  return UTIL_OK;
}

int util_open_text(const char *path, int64_t max_bytes, const char *what, FILE **f, int64_t *size) {
  UTIL_CHECK(util_open_regular(path, max_bytes, what, f, size));
  long line = 0;
  int st = ufile_find_nul(*f, path, what, &line);
  if (!st && line > 0)
    st = UTIL_ERROR(UTIL_ERR_INPUT, "%s:%ld: the %s contains a NUL byte (binary data?); allowed: text without NUL "
                    "bytes", path, line, what);
  if (st) {
    fclose(*f);
    *f = NULL;
  }
  return st;
}
