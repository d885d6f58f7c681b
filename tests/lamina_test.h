/* Shared assertions of the MPI test programs (include after util/util.h):
 *   EXPECT(cond, fmt, ...)  counts a failure in `fails` and prints it (rank 0) with the condition;
 *   EXPECT_TRUE(cond)       the same without a message;
 *   EXPECT_OK(call)         counts a failure if a lamina call returns an error and prints the call and the
 *                           error message (on the rank where it failed; the status is not agreed);
 *   CHECK(call)             agrees on the status of a lamina call across ranks and exits 1 on failure
 *                           with the message, so no rank is left waiting;
 *   lamina_test_compare_files(a, b, min_values, rtol)  0 if the whitespace-separated numbers of the files
 *                           a and b (e.g. the errors of a 1-rank and a 2-rank run) agree to rtol relative
 *                           and there are at least min_values of them, 1 otherwise. */
#ifndef LAMINA_TESTS_LAMINA_TEST_H
#define LAMINA_TESTS_LAMINA_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "util/util.h"

static int fails = 0;
#define EXPECT(c, ...)                                                     \
  do {                                                                     \
    if (!(c)) {                                                            \
      if (util_rank() == 0) {                                              \
        fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #c);       \
        fprintf(stderr, __VA_ARGS__);                                      \
        fputc('\n', stderr);                                               \
      }                                                                    \
      fails++;                                                             \
    }                                                                      \
  } while (0)
#define EXPECT_TRUE(c)                                                                  \
  do {                                                                                  \
    if (!(c)) {                                                                         \
      if (util_rank() == 0) fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #c); \
      fails++;                                                                          \
    }                                                                                   \
  } while (0)
#define EXPECT_OK(call)                                                                           \
  do {                                                                                            \
    int ok_st_ = (call);                                                                          \
    if (ok_st_) {                                                                                 \
      fprintf(stderr, "FAIL %s:%d: %s -> %s\n", __FILE__, __LINE__, #call, util_error_message()); \
      fails++;                                                                                    \
    }                                                                                             \
  } while (0)
#define CHECK(call)                                                                \
  do {                                                                             \
    int st_ = util_agree(call);                                                    \
    if (st_) {                                                                     \
      if (util_rank() == 0) fprintf(stderr, "error: %s\n", util_error_message()); \
      util_finalize();                                                             \
      exit(1);                                                                     \
    }                                                                              \
  } while (0)

/* The source tree: $LAMINA_SOURCE_DIR (set for every test by tests/CMakeLists.txt), else `fallback`
 * (the source root seen from the test's working directory). */
static inline const char *lamina_test_src_dir(const char *fallback) {
  const char *s = getenv("LAMINA_SOURCE_DIR");
  return s ? s : fallback;
}

static inline int lamina_test_compare_files(const char *a, const char *b, int min_values, double rtol) {
  FILE *fa = fopen(a, "r"), *fb = fopen(b, "r");
  if (!fa || !fb) {
    fprintf(stderr, "FAIL: cannot open %s or %s\n", a, b);
    if (fa) fclose(fa);
    if (fb) fclose(fb);
    return 1;
  }
  double x, y, worst = 0;
  int n = 0;
  while (fscanf(fa, "%lg", &x) == 1 && fscanf(fb, "%lg", &y) == 1) {
    double rel = fabs(x - y) / fmax(fabs(x), 1e-300);
    if (rel > worst) worst = rel;
    n++;
  }
  fclose(fa), fclose(fb);
  printf("compare %s %s: %d values, max relative difference %.3e (tolerance %.1e)\n", a, b, n, worst, rtol);
  return (n >= min_values && worst <= rtol) ? 0 : 1;
}

#endif
