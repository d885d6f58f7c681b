#define _POSIX_C_SOURCE 200809L
/* ufile (core/util/ufile.c, docs/running.md "Input limits"): util_open_regular / util_open_text accept a
 * regular file within the limit and refuse, with UTIL_ERR_INPUT and a message naming the file and the
 * cause, a missing file, a directory, /dev/zero, a FIFO (without blocking: no writer is ever opened), a
 * file one byte above the limit, and (text) a NUL byte, naming its line. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "test_must.h"
#include "util/util.h"

static int fails = 0;
#define EXPECT(c) do { if (!(c)) { fprintf(stderr, "FAIL %s:%d: %s\n  message: %s\n", __FILE__, __LINE__, #c, \
                                         util_error_message()); fails++; } } while (0)

static int has(const char *s) { return strstr(util_error_message(), s) != NULL; }

static void write_bytes(const char *path, const char *buf, size_t n) {
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(buf, 1, n, f) != n || fclose(f)) {
    perror(path);
    exit(1);
  }
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  FILE *f = NULL;
  int64_t size = -1;
  write_bytes("ufile_ok.txt", "a\nbb\n", 5);
  EXPECT(util_open_text("ufile_ok.txt", 5, "test file", &f, &size) == 0 && f && size == 5);
  if (f) {
    char line[8];
    EXPECT(fgets(line, sizeof line, f) && !strcmp(line, "a\n")); /* rewound after the NUL scan */
    fclose(f);
  }
  EXPECT(util_open_regular("ufile_ok.txt", 4, "test file", &f, NULL) == UTIL_ERR_INPUT && !f &&
         has("the test file 'ufile_ok.txt' has 5 bytes (0.0 MiB); allowed: at most 4 bytes"));
  EXPECT(util_open_regular("ufile_ok.txt", 0, "test file", &f, NULL) == 0 && f); /* 0: no limit */
  if (f) fclose(f);
  EXPECT(util_open_regular("ufile_missing.txt", 0, "test file", &f, NULL) == UTIL_ERR_INPUT &&
         has("cannot open the test file 'ufile_missing.txt': No such file or directory"));
  EXPECT(util_open_regular(".", 0, "test file", &f, NULL) == UTIL_ERR_INPUT && has("'.' is a directory"));
  EXPECT(util_open_text("/dev/zero", 0, "test file", &f, NULL) == UTIL_ERR_INPUT && has("is a character device"));
  unlink("ufile_fifo");
  TEST_MUST(mkfifo("ufile_fifo", 0600) ? UTIL_ERR_IO : 0);
  EXPECT(util_open_text("ufile_fifo", 0, "test file", &f, NULL) == UTIL_ERR_INPUT && has("is a FIFO (named pipe)"));
  write_bytes("ufile_nul.txt", "line1\nline2\nab\0c\nline4\n", 23);
  EXPECT(util_open_text("ufile_nul.txt", 0, "test file", &f, NULL) == UTIL_ERR_INPUT && !f &&
         has("ufile_nul.txt:3: the test file contains a NUL byte"));
  EXPECT(util_open_regular("ufile_nul.txt", 0, "test file", &f, NULL) == 0 && f); /* binary is fine unscanned */
  if (f) fclose(f);
  unlink("ufile_fifo");
  unlink("ufile_ok.txt");
  unlink("ufile_nul.txt");
  printf("%s: %d failure(s)\n", fails ? "FAILED" : "passed", fails);
  util_finalize();
  return fails ? 1 : 0;
}
