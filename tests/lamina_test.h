/* Shared assertions of the MPI test programs (include after util/util.h):
 *   EXPECT(cond, fmt, ...)  counts a failure in `fails` and prints it (rank 0) with the condition;
 *   CHECK(call)             agrees on the status of a lamina call across ranks and exits 1 on failure
 *                           with the message, so no rank is left waiting. */
#ifndef LAMINA_TESTS_LAMINA_TEST_H
#define LAMINA_TESTS_LAMINA_TEST_H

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
#define CHECK(call)                                                                \
  do {                                                                             \
    int st_ = util_agree(call);                                                    \
    if (st_) {                                                                     \
      if (util_rank() == 0) fprintf(stderr, "error: %s\n", util_error_message()); \
      util_finalize();                                                             \
      exit(1);                                                                     \
    }                                                                              \
  } while (0)

#endif
