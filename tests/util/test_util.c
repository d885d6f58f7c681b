#define _POSIX_C_SOURCE 200809L
/* util: error messages carry frames; util_agree reports the lowest failing rank's cause on every rank;
 * timers accumulate; int64 sort/search. */
#include "util/util.h"
#include <stdio.h>
#include <string.h>
#include <time.h>

static int fails = 0;
#define EXPECT(c) do { if (!(c)) { fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #c); fails++; } } while (0)

static int inner(void) { return UTIL_ERROR(UTIL_ERR_INPUT, "bad value %d", 42); }
static int outer(void) { UTIL_CHECK(inner()); return 0; }

int main(int argc, char **argv) {
  util_init(&argc, &argv);
  int st = outer();
  EXPECT(st == UTIL_ERR_INPUT);
  EXPECT(strstr(util_error_message(), "bad value 42") != NULL);
  EXPECT(strstr(util_error_message(), "in inner") != NULL);
  EXPECT(strstr(util_error_message(), "from outer") != NULL);
  util_error_clear();
  /* only the last rank fails; every rank must see its code and message */
  int last = util_size() - 1;
  int local = util_rank() == last ? UTIL_ERROR(UTIL_ERR_MESH, "rank %d is broken", last) : 0;
  int agreed = util_agree(local);
  EXPECT(agreed == UTIL_ERR_MESH);
  char want[64];
  snprintf(want, sizeof want, "rank %d is broken", last);
  EXPECT(strstr(util_error_message(), want) != NULL);
  EXPECT(util_agree(0) == 0);
  util_timer_start("phase");
  nanosleep(&(struct timespec){0, 20000000}, NULL);
  util_timer_stop("phase");
  util_timer_start("phase");
  nanosleep(&(struct timespec){0, 20000000}, NULL);
  util_timer_stop("phase");
  EXPECT(util_timer_count("phase") == 2);
  EXPECT(util_timer_seconds("phase") >= 0.039 && util_timer_seconds("phase") < 1.0);
  int64_t a[] = {5, -3, 9, 0, 7};
  util_sort_int64(a, 5);
  EXPECT(a[0] == -3 && a[4] == 9);
  EXPECT(util_search_int64(a, 5, 7) == 3 && util_search_int64(a, 5, 8) == -1);
  int64_t s = util_rank() + 1;
  util_allreduce_sum_int64(&s, 1);
  EXPECT(s == (int64_t)util_size() * (util_size() + 1) / 2);
  int total = fails;
  printf("%s: %d failure(s) on rank %d\n", fails ? "FAILED" : "passed", total, util_rank());
  util_finalize();
  return fails ? 1 : 0;
}
