/* checkpoint: io_ckpt_* round trips and refusals (core/io/checkpoint.h).
 *
 * Usage: test_checkpoint <outdir>                 all unit tests, in <outdir>/{rows,attr,...}
 *        test_checkpoint <dir> cross-write        write <dir>/cross.h5 (rows over this rank count)
 *        test_checkpoint <dir> cross-read         read it back on another rank count
 * With LAMINA_CKPT_BENCH=<rows> set, the unit run also times writing and reading 3 datasets of
 * <rows> x 3 doubles and prints the times and the file size. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <float.h>
#include <hdf5.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/checkpoint.h"
#include "util/util.h"
#include "lamina_test.h"
#include "test_must.h"

#define PATH_LEN 1024

static int P, R; /* ranks, this rank */

/* ---- helpers ---------------------------------------------------------------------------------- */

static void join(char *buf, const char *dir, const char *name) {
  if (snprintf(buf, PATH_LEN, "%s/%s", dir, name) >= PATH_LEN) {
    fprintf(stderr, "test path too long: %s/%s\n", dir, name);
    exit(1);
  }
}

/* Rank 0 empties (non-recursively) and creates dir; everybody waits. */
static void fresh_dir(const char *dir) {
  if (R == 0) {
    CHECK(util_mkdir_p(dir));
    DIR *d = opendir(dir);
    struct dirent *de;
    char p[PATH_LEN];
    while (d && (de = readdir(d)))
      if (de->d_name[0] != '.') join(p, dir, de->d_name), unlink(p);
    if (d) closedir(d);
  } else {
    CHECK(UTIL_OK);
  }
  TEST_MUST(util_barrier());
}

static int file_exists(const char *p) {
  struct stat sb;
  return stat(p, &sb) == 0;
}

/* Rank 0 writes a text file. */
static void write_text(const char *p, const char *text) {
  if (R == 0) {
    FILE *fp = fopen(p, "w");
    if (fp) fputs(text, fp), fclose(fp);
  }
  TEST_MUST(util_barrier());
}

/* Rank 0 copies src to dst, keeping only the first `keep_half ? size/2 : size` bytes
 * (the cut is done with truncate(2)). */
static void copy_file(const char *src, const char *dst, int keep_half) {
  if (R == 0) {
    FILE *in = fopen(src, "rb"), *out = fopen(dst, "wb");
    char buf[65536];
    size_t n;
    while (in && out && (n = fread(buf, 1, sizeof buf, in)) > 0) fwrite(buf, 1, n, out);
    if (in) fclose(in);
    if (out) fclose(out);
    struct stat sb;
    if (keep_half && stat(dst, &sb) == 0) EXPECT(truncate(dst, sb.st_size / 2) == 0, "truncate");
  }
  TEST_MUST(util_barrier());
}

/* Status st must be `code` on every rank and the message must contain s1 and s2 (if given).
 * The refusal message is printed (rank 0) so the test log shows what a user would see. */
static void expect_error(int st, int code, const char *s1, const char *s2, int line) {
  int64_t v[2] = {st, -st};
  CHECK(util_allreduce_max_int64(v, 2));
  const char *m = util_error_message();
  EXPECT(st == code, "line %d: status %d (%s), expected %d: %s", line, st, util_error_name(st),
         code, m);
  EXPECT(v[0] == -v[1], "line %d: ranks returned different statuses (%lld..%lld)", line,
         (long long)-v[1], (long long)v[0]);
  EXPECT(!s1 || strstr(m, s1), "line %d: message '%s' lacks '%s'", line, m, s1);
  EXPECT(!s2 || strstr(m, s2), "line %d: message '%s' lacks '%s'", line, m, s2);
  if (R == 0) printf("  refused as expected (line %d): %s\n", line, m);
  util_error_clear();
}
#define EXPECT_ERR(call, code, s1, s2) expect_error((call), (code), (s1), (s2), __LINE__)

static uint64_t splitmix(uint64_t *s) {
  uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/* A pseudo-random permutation of [0, n) (Fisher-Yates, the same on every rank). */
static int64_t *permutation(int64_t n, uint64_t seed) {
  int64_t *p = malloc((size_t)(n > 0 ? n : 1) * sizeof *p);
  for (int64_t i = 0; i < n; i++) p[i] = i;
  for (int64_t i = n - 1; i > 0; i--) {
    int64_t j = (int64_t)(splitmix(&seed) % (uint64_t)(i + 1)), t = p[i];
    p[i] = p[j], p[j] = t;
  }
  return p;
}

/* The stored value of component c of row `key`. */
static double fval(int64_t key, int c) { return sin(0.001 * (double)key + c) * 1e3 + (double)key; }

/* Uneven contiguous split of [0, n): rank r gets [n r^2 / P^2, n (r+1)^2 / P^2). */
static void uneven_range(int64_t n, int64_t *lo, int64_t *hi) {
  *lo = n * R * R / ((int64_t)P * P);
  *hi = n * (R + 1) * (R + 1) / ((int64_t)P * P);
}

/* Round robin keys r, r+P, ... listed in descending order; returns the count. */
static int round_robin(int64_t n, int64_t *keys) {
  int m = 0;
  for (int64_t k = n - 1; k >= 0; k--)
    if (k % P == R) keys[m++] = k;
  return m;
}

static void fill_rows(const int64_t *keys, int m, int ncomp, double *vals) {
  for (int i = 0; i < m; i++)
    for (int c = 0; c < ncomp; c++) vals[(size_t)i * ncomp + c] = fval(keys[i], c);
}

/* Number of rows whose values are not bitwise f(key, c). */
static int count_bad_rows(const int64_t *keys, int m, int ncomp, const double *vals) {
  int bad = 0;
  for (int i = 0; i < m; i++)
    for (int c = 0; c < ncomp; c++) {
      double want = fval(keys[i], c);
      if (memcmp(&want, &vals[(size_t)i * ncomp + c], sizeof want)) {
        bad++;
        break;
      }
    }
  return bad;
}

/* The rows of key permutation `perm` given to this rank by uneven_range. */
static void write_perm_rows(io_ckpt *c, const char *name, int64_t n, int ncomp, uint64_t seed) {
  int64_t *perm = permutation(n, seed), lo, hi;
  uneven_range(n, &lo, &hi);
  int m = (int)(hi - lo);
  double *vals = malloc((size_t)(m > 0 ? m : 1) * ncomp * sizeof *vals);
  fill_rows(perm + lo, m, ncomp, vals);
  CHECK(io_ckpt_put_rows(c, name, n, ncomp, m, perm + lo, vals));
  free(vals);
  free(perm);
}

/* Read all rows of `name` round robin and compare exactly; returns the bad row count summed. */
static int64_t read_round_robin(io_ckpt *c, const char *name, int64_t n, int ncomp) {
  int64_t *keys = malloc((size_t)(n / P + 1) * sizeof *keys);
  int m = round_robin(n, keys);
  double *vals = malloc((size_t)(m + 1) * ncomp * sizeof *vals);
  CHECK(io_ckpt_get_rows(c, name, n, ncomp, m, keys, vals));
  int64_t bad = count_bad_rows(keys, m, ncomp, vals);
  CHECK(util_allreduce_sum_int64(&bad, 1));
  free(keys);
  free(vals);
  return bad;
}

/* ---- distributed rows ----------------------------------------------------------------------- */

/* Only the even keys of [0, n), round robin over the ranks. */
static void write_even_rows(io_ckpt *c, const char *name, int64_t n) {
  int64_t *keys = malloc((size_t)(n / P + 1) * sizeof *keys);
  int m = 0;
  for (int64_t k = 0; k < n; k += 2)
    if ((k / 2) % P == R) keys[m++] = k;
  double *vals = malloc((size_t)(m + 1) * sizeof *vals);
  fill_rows(keys, m, 1, vals);
  CHECK(io_ckpt_put_rows(c, name, n, 1, m, keys, vals));
  free(keys);
  free(vals);
}

static void check_even_rows(io_ckpt *c, const char *name, int64_t n) {
  int64_t *keys = malloc((size_t)(n / P + 1) * sizeof *keys);
  int m = round_robin(n, keys), bad = 0, nan = 0;
  double *vals = malloc((size_t)(m + 1) * sizeof *vals);
  CHECK(io_ckpt_get_rows(c, name, n, 1, m, keys, vals));
  for (int i = 0; i < m; i++) {
    if (keys[i] % 2) nan += isnan(vals[i]) != 0;
    else bad += count_bad_rows(&keys[i], 1, 1, &vals[i]);
  }
  int64_t s[3] = {bad, nan, 0};
  for (int i = 0; i < m; i++) s[2] += keys[i] % 2;
  CHECK(util_allreduce_sum_int64(s, 3));
  EXPECT(s[0] == 0 && s[1] == s[2] && s[2] == n / 2,
         "partial dataset: %lld bad written rows, %lld of %lld unwritten rows NaN", (long long)s[0],
         (long long)s[1], (long long)s[2]);
  free(keys);
  free(vals);
}

/* Rank 0 asks for every key (twice for key 3), the others for none. */
static void check_all_on_root(io_ckpt *c, const char *name, int64_t n, int ncomp) {
  int m = R == 0 ? (int)n + 1 : 0;
  int64_t *keys = malloc((size_t)(m + 1) * sizeof *keys);
  for (int i = 0; i < m; i++) keys[i] = i < n ? i : 3;
  double *vals = malloc((size_t)(m + 1) * ncomp * sizeof *vals);
  CHECK(io_ckpt_get_rows(c, name, n, ncomp, m, keys, vals));
  int64_t bad = count_bad_rows(keys, m, ncomp, vals);
  CHECK(util_allreduce_sum_int64(&bad, 1));
  EXPECT(bad == 0, "'%s' read on rank 0 only: %lld bad rows", name, (long long)bad);
  free(keys);
  free(vals);
}

static void test_rows(const char *out) {
  char dir[PATH_LEN], path[PATH_LEN], tmp[PATH_LEN + 8];
  join(dir, out, "rows");
  fresh_dir(dir);
  join(path, dir, "ck.h5");
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  io_ckpt *c;
  CHECK(io_ckpt_create(path, &c));
  EXPECT(file_exists(tmp) && !file_exists(path), "create makes only the .tmp file");
  write_perm_rows(c, "u", 1000, 3, 1);
  write_perm_rows(c, "tiny", 2, 2, 2); /* fewer rows than ranks: empty blocks */
  write_even_rows(c, "p", 1001);
  CHECK(io_ckpt_put_rows(c, "empty", 0, 2, 0, NULL, NULL));
  EXPECT(io_ckpt_has(c, "u") == 1 && io_ckpt_has(c, "v") == 0, "has() while writing");
  CHECK(io_ckpt_commit(&c));
  EXPECT(c == NULL && file_exists(path) && !file_exists(tmp), "commit renames .tmp");
  CHECK(io_ckpt_verify(path));

  CHECK(io_ckpt_open(path, &c));
  int64_t bad = read_round_robin(c, "u", 1000, 3);
  EXPECT(bad == 0, "permutation-written 'u' read round robin: %lld bad rows", (long long)bad);
  bad = read_round_robin(c, "tiny", 2, 2);
  EXPECT(bad == 0, "'tiny': %lld bad rows", (long long)bad);
  check_even_rows(c, "p", 1001);
  check_all_on_root(c, "u", 1000, 3);
  CHECK(io_ckpt_get_rows(c, "empty", 0, 2, 0, NULL, NULL));
  EXPECT(io_ckpt_has(c, "u") == 1 && io_ckpt_has(c, "p") == 1 && io_ckpt_has(c, "nope") == 0 &&
             io_ckpt_has(c, "a/b") == 0,
         "has() datasets");
  int64_t k0 = 0;
  double v[3];
  EXPECT_ERR(io_ckpt_get_rows(c, "u", 1001, 3, R == 0, &k0, v), UTIL_ERR_INPUT,
             "1000 rows x 3 comps", "1001 rows x 3 comps");
  EXPECT_ERR(io_ckpt_get_rows(c, "u", 1000, 2, R == 0, &k0, v), UTIL_ERR_INPUT,
             "1000 rows x 3 comps", "1000 rows x 2 comps");
  EXPECT_ERR(io_ckpt_get_rows(c, "w", 1000, 3, 0, NULL, NULL), UTIL_ERR_INPUT,
             "has no dataset 'w'", path);
  int64_t kbad = 1000;
  EXPECT_ERR(io_ckpt_get_rows(c, "u", 1000, 3, R == P - 1, &kbad, v), UTIL_ERR_INPUT,
             "key 1000", "outside [0, 1000)");
  EXPECT_ERR(io_ckpt_get_rows(c, "u", 1000, R == P - 1 ? 2 : 3, 0, NULL, NULL),
             P > 1 ? UTIL_ERR_INPUT : UTIL_ERR_INPUT, P > 1 ? "ranks disagree" : "1000 rows", "u");
  EXPECT_ERR(io_ckpt_put_int(c, "x", 1), UTIL_ERR_INPUT, "open for reading", path);
  io_ckpt_close(&c);
  EXPECT(c == NULL, "close clears the handle");
}

/* Writes that must be refused on every rank; the checkpoint stays usable afterwards. */
static void test_put_errors(const char *out) {
  char dir[PATH_LEN], path[PATH_LEN], tmp[PATH_LEN + 8];
  join(dir, out, "puterr");
  fresh_dir(dir);
  join(path, dir, "ck.h5");
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  io_ckpt *c;
  CHECK(io_ckpt_create(path, &c));
  int64_t k[2] = {R == P - 1 ? 10 : 0, 0};
  double v[4] = {1, 2, 3, 4};
  EXPECT_ERR(io_ckpt_put_rows(c, "a", 10, 1, R == P - 1, k, v), UTIL_ERR_INPUT, "key 10",
             "outside [0, 10)");
  k[0] = 0; /* key 0 on every rank (twice on one rank when P == 1) */
  EXPECT_ERR(io_ckpt_put_rows(c, "a", 10, 1, P == 1 ? 2 : 1, k, v), UTIL_ERR_INPUT,
             "key 0 is supplied more than once", path);
  EXPECT_ERR(io_ckpt_put_rows(c, "a", 10, 0, 0, NULL, NULL), UTIL_ERR_INPUT, "bad size", "'a'");
  EXPECT_ERR(io_ckpt_put_rows(c, "a", 10, 1, 1, NULL, v), UTIL_ERR_INPUT, "keys NULL", "'a'");
  if (P > 1) {
    EXPECT_ERR(io_ckpt_put_int(c, "x", R), UTIL_ERR_INPUT, "ranks disagree", "'x'");
    EXPECT_ERR(io_ckpt_put_rows(c, "a", 10 + R, 1, 0, NULL, NULL), UTIL_ERR_INPUT,
               "ranks disagree", "'a'");
  }
  EXPECT_ERR(io_ckpt_put_int(c, "complete", 1), UTIL_ERR_INPUT, "reserved", "'complete'");
  EXPECT_ERR(io_ckpt_put_int(c, "a/b", 1), UTIL_ERR_INPUT, "must be 1..63 characters", "a/b");
  EXPECT_ERR(io_ckpt_put_double(c, ".x", 1), UTIL_ERR_INPUT, "not starting with '.'", NULL);
  EXPECT_ERR(io_ckpt_put_string(c, "s", NULL), UTIL_ERR_INPUT, "NULL string", "'s'");
  EXPECT_ERR(io_ckpt_put_doubles(c, "d", -1, v), UTIL_ERR_INPUT, "bad array", "'d'");
  CHECK(io_ckpt_put_int(c, "x", 7));
  EXPECT_ERR(io_ckpt_put_int(c, "x", 7), UTIL_ERR_INPUT, "'x' is written twice", path);
  EXPECT_ERR(io_ckpt_put_rows(c, "x", 1, 1, 0, NULL, NULL), UTIL_ERR_INPUT, "written twice",
             NULL);
  k[0] = 3;
  CHECK(io_ckpt_put_rows(c, "a", 10, 1, R == 0, k, v));
  CHECK(io_ckpt_commit(&c));
  CHECK(io_ckpt_open(path, &c));
  int64_t x = 0, key = 3;
  double a = 0;
  CHECK(io_ckpt_get_int(c, "x", &x));
  CHECK(io_ckpt_get_rows(c, "a", 10, 1, 1, &key, &a));
  EXPECT(x == 7 && a == 1.0, "after refused writes: x = %lld, a[3] = %g", (long long)x, a);
  EXPECT_ERR(io_ckpt_commit(&c), UTIL_ERR_INPUT, "opened for reading", NULL);
  io_ckpt_close(&c);
  EXPECT_ERR(io_ckpt_commit(NULL), UTIL_ERR_INPUT, "NULL handle", NULL);
}

/* ---- attributes ----------------------------------------------------------------------------- */

static char *big_string(size_t n) {
  char *s = malloc(n + 1);
  uint64_t seed = 42;
  for (size_t i = 0; i < n; i++) {
    unsigned r = (unsigned)(splitmix(&seed) % 97);
    s[i] = r == 96 ? '\n' : (char)(' ' + r % 95);
  }
  s[n] = 0;
  return s;
}

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static double from_bits(uint64_t u) {
  double d;
  memcpy(&d, &u, sizeof d);
  return d;
}

static const int64_t ints[4] = {INT64_MIN, INT64_MAX, 0, -1};
static const char *const int_names[4] = {"imin", "imax", "izero", "ineg"};
static const char *const dbl_names[6] = {"pi", "negzero", "dmax", "denorm", "nan", "ninf"};

static void dbl_values(double *d) {
  d[0] = 3.14159265358979323846;
  d[1] = -0.0;
  d[2] = DBL_MAX;
  d[3] = from_bits(1); /* smallest subnormal */
  d[4] = from_bits(0x7ff8dead00000001ULL); /* quiet NaN with a payload */
  d[5] = -INFINITY;
}

static void write_attrs(const char *path, const char *big) {
  io_ckpt *c;
  double d[6], arr[5] = {1.5, -2.25, 1e-300, 1e300, -0.0};
  dbl_values(d);
  CHECK(io_ckpt_create(path, &c));
  for (int i = 0; i < 4; i++) CHECK(io_ckpt_put_int(c, int_names[i], ints[i]));
  for (int i = 0; i < 6; i++) CHECK(io_ckpt_put_double(c, dbl_names[i], d[i]));
  CHECK(io_ckpt_put_string(c, "ini", big));
  CHECK(io_ckpt_put_string(c, "empty", ""));
  CHECK(io_ckpt_put_doubles(c, "arr", 5, arr));
  CHECK(io_ckpt_put_doubles(c, "none", 0, NULL));
  CHECK(io_ckpt_commit(&c));
}

static void check_attr_values(io_ckpt *c, const char *big) {
  double d[6], arr[5] = {1.5, -2.25, 1e-300, 1e300, -0.0}, got[5];
  dbl_values(d);
  for (int i = 0; i < 4; i++) {
    int64_t v = 12345;
    CHECK(io_ckpt_get_int(c, int_names[i], &v));
    EXPECT(v == ints[i], "%s: %lld != %lld", int_names[i], (long long)v, (long long)ints[i]);
  }
  for (int i = 0; i < 6; i++) {
    double v = 0;
    CHECK(io_ckpt_get_double(c, dbl_names[i], &v));
    EXPECT(same_bits(v, d[i]), "%s: %.17g is not bitwise %.17g", dbl_names[i], v, d[i]);
  }
  char *s = NULL;
  CHECK(io_ckpt_get_string(c, "ini", &s));
  EXPECT(s && strlen(s) == strlen(big) && strcmp(s, big) == 0, "100 kB string round trip");
  free(s);
  CHECK(io_ckpt_get_string(c, "empty", &s));
  EXPECT(s && s[0] == 0, "empty string round trip");
  free(s);
  CHECK(io_ckpt_get_string(c, "format", &s));
  EXPECT(s && strcmp(s, IO_CKPT_FORMAT) == 0, "format attribute '%s'", s ? s : "(null)");
  free(s);
  CHECK(io_ckpt_get_doubles(c, "arr", 5, got));
  for (int i = 0; i < 5; i++) EXPECT(same_bits(got[i], arr[i]), "arr[%d] = %g", i, got[i]);
  CHECK(io_ckpt_get_doubles(c, "none", 0, NULL));
  int64_t v = 0;
  CHECK(io_ckpt_get_int(c, "format_version", &v));
  EXPECT(v == 1, "format_version %lld", (long long)v);
  CHECK(io_ckpt_get_int(c, "writer_ranks", &v));
  EXPECT(v == P, "writer_ranks %lld", (long long)v);
}

static void test_attrs(const char *out) {
  char dir[PATH_LEN], path[PATH_LEN];
  join(dir, out, "attr");
  fresh_dir(dir);
  join(path, dir, "ck.h5");
  char *big = big_string(100 * 1024);
  write_attrs(path, big);
  io_ckpt *c;
  CHECK(io_ckpt_open(path, &c));
  check_attr_values(c, big);
  EXPECT(io_ckpt_has(c, "ini") == 1 && io_ckpt_has(c, "complete") == 1 &&
             io_ckpt_has(c, "missing") == 0,
         "has() attributes");
  int64_t i64;
  double d, arr[6];
  char *s = (char *)"x";
  EXPECT_ERR(io_ckpt_get_int(c, "missing", &i64), UTIL_ERR_INPUT, "has no attribute 'missing'",
             path);
  EXPECT_ERR(io_ckpt_get_int(c, "pi", &i64), UTIL_ERR_INPUT, "'pi' is not an integer", path);
  EXPECT_ERR(io_ckpt_get_double(c, "ini", &d), UTIL_ERR_INPUT, "'ini' is not a float", path);
  EXPECT_ERR(io_ckpt_get_string(c, "imax", &s), UTIL_ERR_INPUT, "'imax' is not a string", path);
  EXPECT(s == NULL, "get_string clears the output on error");
  EXPECT_ERR(io_ckpt_get_doubles(c, "arr", 4, arr), UTIL_ERR_INPUT, "'arr' has 5 values",
             "expects 4");
  EXPECT_ERR(io_ckpt_get_doubles(c, "arr", 6, arr), UTIL_ERR_INPUT, "has 5 values", "expects 6");
  EXPECT_ERR(io_ckpt_get_double(c, "arr", &d), UTIL_ERR_INPUT, "not a single value", "'arr'");
  io_ckpt_close(&c);
  free(big);
}

/* ---- refused files, atomic replacement ------------------------------------------------------ */

/* A small complete checkpoint with int attribute v and a 1000 x 3 dataset. */
static void write_small(const char *path, int64_t v) {
  io_ckpt *c;
  CHECK(io_ckpt_create(path, &c));
  CHECK(io_ckpt_put_int(c, "v", v));
  write_perm_rows(c, "u", 1000, 3, (uint64_t)v);
  CHECK(io_ckpt_commit(&c));
}

static int64_t read_v(const char *path) {
  io_ckpt *c;
  int64_t v = -1;
  CHECK(io_ckpt_open(path, &c));
  CHECK(io_ckpt_get_int(c, "v", &v));
  io_ckpt_close(&c);
  return v;
}

/* Rank 0 writes an HDF5 file by hand: the format attributes, optionally complete=1. */
static void write_by_hand(const char *path, const char *format, int64_t version, int complete) {
  if (R == 0) {
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t s = H5Screate(H5S_SCALAR), t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(format) + 1);
    hid_t a = H5Acreate2(f, "format", t, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, format);
    H5Aclose(a);
    a = H5Acreate2(f, "format_version", H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT64, &version);
    H5Aclose(a);
    if (complete) {
      int64_t one = 1;
      a = H5Acreate2(f, "complete", H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, H5T_NATIVE_INT64, &one);
      H5Aclose(a);
    }
    H5Tclose(t);
    H5Sclose(s);
    EXPECT(H5Fclose(f) >= 0, "hand-written file '%s'", path);
  }
  TEST_MUST(util_barrier());
}

static void expect_refused(const char *path, int code, const char *s1) {
  io_ckpt *c = (io_ckpt *)&c; /* must be reset to NULL */
  int st = io_ckpt_open(path, &c);
  EXPECT(c == NULL, "refused open leaves a NULL handle");
  expect_error(st, code, s1, path, __LINE__);
}

/* Rank 0 flips one byte inside the data of dataset `name` (found with H5Dget_offset). */
static void flip_data_byte(const char *path, const char *name, long at) {
  if (R == 0) {
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT), d = H5Dopen2(f, name, H5P_DEFAULT);
    haddr_t off = H5Dget_offset(d);
    H5Dclose(d);
    H5Fclose(f);
    FILE *fp = fopen(path, "r+b");
    int ch = EOF;
    if (fp && off != HADDR_UNDEF && fseek(fp, (long)off + at, SEEK_SET) == 0) ch = fgetc(fp);
    if (ch != EOF && fseek(fp, (long)off + at, SEEK_SET) == 0) fputc(ch ^ 0x10, fp);
    EXPECT(ch != EOF, "cannot corrupt '%s'", path);
    if (fp) fclose(fp);
  }
  TEST_MUST(util_barrier());
}

/* A flipped data byte passes the header checks but fails the row checksum on reading. */
static void test_corrupt(const char *good, const char *dir) {
  char p[PATH_LEN];
  join(p, dir, "corrupt.h5");
  copy_file(good, p, 0);
  flip_data_byte(p, "u", 8 * 1500 + 3);
  io_ckpt *c;
  CHECK(io_ckpt_open(p, &c));
  int64_t key = 0;
  double v[3];
  EXPECT_ERR(io_ckpt_get_rows(c, "u", 1000, 3, R == 0, &key, v), UTIL_ERR_INPUT,
             "dataset 'u' fails its checksum", "the file is corrupted");
  io_ckpt_close(&c);
}

/* A crash while writing (simulated by copying the open .tmp file: no marker, maybe not even
 * flushed) and a discarded rewrite leave the old checkpoint; a committed rewrite replaces it. */
static void test_atomic(const char *good, const char *dir) {
  char p[PATH_LEN], tmp[PATH_LEN + 8];
  io_ckpt *c;
  CHECK(io_ckpt_create(good, &c));
  CHECK(io_ckpt_put_int(c, "v", 2));
  write_perm_rows(c, "u", 1000, 3, 2);
  snprintf(tmp, sizeof tmp, "%s.tmp", good);
  join(p, dir, "crash.h5");
  copy_file(tmp, p, 0);
  expect_refused(p, UTIL_ERR_INPUT, "incomplete or truncated");
  io_ckpt_discard(&c);
  EXPECT(c == NULL && !file_exists(tmp), "discard removes the .tmp file");
  EXPECT(read_v(good) == 1, "discarded rewrite leaves the old checkpoint");
  write_small(good, 3);
  EXPECT(read_v(good) == 3, "committed rewrite replaces the old checkpoint");
}

static void test_bad_files(const char *out) {
  char dir[PATH_LEN], good[PATH_LEN], p[PATH_LEN];
  join(dir, out, "bad");
  fresh_dir(dir);
  join(good, dir, "good.h5");
  write_small(good, 1);
  join(p, dir, "trunc.h5");
  copy_file(good, p, 1);
  expect_refused(p, UTIL_ERR_INPUT, "is incomplete or truncated");
  join(p, dir, "text.h5");
  write_text(p, "this is not HDF5\n");
  expect_refused(p, UTIL_ERR_INPUT, "is not an HDF5 file");
  join(p, dir, "zero.h5");
  write_text(p, "");
  expect_refused(p, UTIL_ERR_INPUT, "is not an HDF5 file, or is incomplete or truncated");
  join(p, dir, "missing.h5");
  expect_refused(p, UTIL_ERR_IO, "No such file");
  expect_refused(dir, UTIL_ERR_INPUT, "not a regular file");
  join(p, dir, "nocomplete.h5");
  write_by_hand(p, IO_CKPT_FORMAT, 1, 0);
  expect_refused(p, UTIL_ERR_INPUT, "is incomplete or truncated (no 'complete' marker)");
  join(p, dir, "other.h5");
  write_by_hand(p, "something-else", 1, 1);
  expect_refused(p, UTIL_ERR_INPUT, "is not a lamina checkpoint");
  join(p, dir, "v2.h5");
  write_by_hand(p, IO_CKPT_FORMAT, 2, 1);
  expect_refused(p, UTIL_ERR_INPUT, "has format_version 2");
  write_by_hand(p, IO_CKPT_FORMAT, 1, 1);
  CHECK(io_ckpt_verify(p)); /* the hand-written file itself is fine once complete */
  test_atomic(good, dir);
  test_corrupt(good, dir);
  char sub[PATH_LEN];
  join(sub, good, "x.h5"); /* the parent "directory" is a regular file */
  io_ckpt *bad = (io_ckpt *)&bad;
  EXPECT_ERR(io_ckpt_create(sub, &bad), UTIL_ERR_INPUT, "is not a directory", good); /* util_mkdir_p */
  EXPECT(bad == NULL, "refused create leaves a NULL handle");
}

/* ---- naming, latest, prune ------------------------------------------------------------------ */

static void test_paths(void) {
  char buf[64];
  CHECK(io_ckpt_path("out/run", 7, buf, sizeof buf));
  EXPECT(strcmp(buf, "out/run/checkpoint_00000007.h5") == 0, "path '%s'", buf);
  CHECK(io_ckpt_path("out/", 123456789, buf, sizeof buf));
  EXPECT(strcmp(buf, "out/checkpoint_123456789.h5") == 0, "path '%s'", buf);
  EXPECT_ERR(io_ckpt_path("out", -1, buf, sizeof buf), UTIL_ERR_INPUT, "negative step", NULL);
  EXPECT_ERR(io_ckpt_path("out", 1, buf, 10), UTIL_ERR_INPUT, "longer than 9 characters", NULL);
}

static void test_latest(const char *out) {
  char dir[PATH_LEN], p[PATH_LEN], got[PATH_LEN];
  join(dir, out, "latest");
  fresh_dir(dir);
  EXPECT_ERR(io_ckpt_latest(dir, got, sizeof got), UTIL_ERR_INPUT, "no checkpoint in", dir);
  join(p, out, "no-such-dir");
  EXPECT_ERR(io_ckpt_latest(p, got, sizeof got), UTIL_ERR_INPUT, "no checkpoint in", p);
  int64_t steps[3] = {10, 200, 30};
  for (int i = 0; i < 3; i++) {
    CHECK(io_ckpt_path(dir, steps[i], p, sizeof p));
    write_small(p, steps[i]);
  }
  CHECK(io_ckpt_path(dir, 300, p, sizeof p));
  write_text(p, "bogus newer checkpoint\n"); /* fails the checks: skipped */
  CHECK(io_ckpt_path(dir, 400, p, sizeof p));
  strcat(p, ".tmp");
  write_by_hand(p, IO_CKPT_FORMAT, 1, 1); /* a complete .tmp is still skipped */
  join(p, dir, "checkpoint_99999999x.h5");
  write_text(p, "not a checkpoint name\n");
  CHECK(io_ckpt_latest(dir, got, sizeof got));
  CHECK(io_ckpt_path(dir, 200, p, sizeof p));
  EXPECT(strcmp(got, p) == 0, "latest is '%s', expected '%s'", got, p);
  EXPECT(read_v(got) == 200, "latest checkpoint content");
  EXPECT_ERR(io_ckpt_latest(dir, got, 8), UTIL_ERR_INPUT, "does not fit a buffer of 8 bytes",
             NULL);
}

/* Rank 0 counts the entries of dir whose name starts with "checkpoint_"; broadcast. */
static int64_t count_ckpt_files(const char *dir, int64_t *has_tmp) {
  int64_t v[2] = {0, 0};
  if (R == 0) {
    DIR *d = opendir(dir);
    struct dirent *de;
    while (d && (de = readdir(d)))
      if (strncmp(de->d_name, "checkpoint_", 11) == 0)
        v[strstr(de->d_name, ".tmp") ? 1 : 0]++;
    if (d) closedir(d);
  }
  CHECK(util_allreduce_sum_int64(v, 2));
  *has_tmp = v[1];
  return v[0];
}

static void test_prune(const char *out) {
  char dir[PATH_LEN], p[PATH_LEN];
  join(dir, out, "prune");
  fresh_dir(dir);
  for (int64_t s = 1; s <= 5; s++) {
    CHECK(io_ckpt_path(dir, s, p, sizeof p));
    write_small(p, s);
  }
  CHECK(io_ckpt_path(dir, 6, p, sizeof p));
  strcat(p, ".tmp");
  write_text(p, "stale temporary\n");
  int64_t ntmp, n;
  CHECK(io_ckpt_prune(dir, 0));
  n = count_ckpt_files(dir, &ntmp);
  EXPECT(n == 5 && ntmp == 0, "prune keep=0: %lld files, %lld tmp", (long long)n, (long long)ntmp);
  CHECK(io_ckpt_prune(dir, 2));
  n = count_ckpt_files(dir, &ntmp);
  EXPECT(n == 2 && ntmp == 0, "prune keep=2: %lld files, %lld tmp", (long long)n, (long long)ntmp);
  CHECK(io_ckpt_path(dir, 4, p, sizeof p));
  EXPECT(file_exists(p), "step 4 kept");
  CHECK(io_ckpt_path(dir, 5, p, sizeof p));
  EXPECT(file_exists(p), "step 5 kept");
  CHECK(io_ckpt_prune(dir, 3));
  EXPECT(count_ckpt_files(dir, &ntmp) == 2, "prune keep=3 of 2 removes nothing");
  CHECK(io_ckpt_path(dir, 9, p, sizeof p));
  write_text(p, "corrupt newest\n"); /* not counted, not removed */
  CHECK(io_ckpt_prune(dir, 1));
  n = count_ckpt_files(dir, &ntmp);
  EXPECT(n == 2 && file_exists(p), "keep=1 with a corrupt newest: %lld files", (long long)n);
  char got[PATH_LEN];
  CHECK(io_ckpt_latest(dir, got, sizeof got));
  EXPECT(read_v(got) == 5, "latest after prune is step 5");
}

static void test_hash(void) {
  const uint64_t fnv = 0xcbf29ce484222325ULL; /* the standard FNV-1a 64 offset basis */
  EXPECT(io_ckpt_hash(fnv, "a", 1) == 0xaf63dc4c8601ec8cULL, "FNV-1a('a')");
  EXPECT(io_ckpt_hash(fnv, "foobar", 6) == 0x85944171f73967e8ULL, "FNV-1a('foobar')");
  EXPECT(io_ckpt_hash(IO_CKPT_HASH_SEED, "", 0) == IO_CKPT_HASH_SEED, "empty input");
  EXPECT(io_ckpt_hash(io_ckpt_hash(IO_CKPT_HASH_SEED, "foo", 3), "bar", 3) ==
             io_ckpt_hash(IO_CKPT_HASH_SEED, "foobar", 6),
         "hash chaining");
}

/* ---- restart on another rank count ---------------------------------------------------------- */

static int cross(const char *dir, const char *mode) {
  char path[PATH_LEN];
  join(path, dir, "cross.h5");
  if (strcmp(mode, "cross-write") == 0) {
    if (R == 0) CHECK(util_mkdir_p(dir));
    else CHECK(UTIL_OK);
    io_ckpt *c;
    CHECK(io_ckpt_create(path, &c));
    CHECK(io_ckpt_put_int(c, "ranks", P));
    write_perm_rows(c, "u", 5003, 3, 99);
    CHECK(io_ckpt_commit(&c));
    if (R == 0) printf("wrote %s on %d ranks\n", path, P);
    return 0;
  }
  io_ckpt *c;
  int64_t wr = 0;
  CHECK(io_ckpt_open(path, &c));
  CHECK(io_ckpt_get_int(c, "ranks", &wr));
  int64_t bad = read_round_robin(c, "u", 5003, 3);
  EXPECT(bad == 0, "written on %lld ranks, read on %d: %lld bad rows", (long long)wr, P,
         (long long)bad);
  io_ckpt_close(&c);
  if (R == 0) printf("read %s (written on %lld ranks) on %d ranks\n", path, (long long)wr, P);
  return 0;
}

/* ---- timing --------------------------------------------------------------------------------- */

/* Rows i of [lo, hi) carry key (a i + 13) mod n: a = 1 gives each rank (nearly) its own block
 * of keys, a large odd a scatters the keys over all owners (the worst case for the exchange). */
static void bench_keys(int64_t n, int64_t a, int64_t lo, int64_t hi, int64_t *keys) {
  while (a > 1 && n > 1 && n % a == 0) a += 2;
  for (int64_t i = lo; i < hi; i++) keys[i - lo] = (int64_t)((a * (i % n) + 13) % n);
}

/* One timed write + read of 3 datasets of n x 3 doubles, keys from bench_keys(a). */
static void bench_once(const char *path, int64_t n, int64_t a, const char *order) {
  const char *names[3] = {"u0", "u1", "u2"};
  int64_t lo = n * R / P, hi = n * (R + 1) / P, m = hi - lo;
  int64_t *keys = malloc((size_t)(m + 1) * sizeof *keys), *rk = malloc((size_t)(n / P + 2) * 8);
  double *vals = malloc((size_t)(m + 1) * 3 * sizeof *vals), *got = malloc((size_t)(n / P + 2) * 24);
  bench_keys(n, a, lo, hi, keys);
  fill_rows(keys, (int)m, 3, vals);
  int mr = 0;
  for (int64_t k = (a == 1 ? lo : R); k < (a == 1 ? hi : n); k += (a == 1 ? 1 : P)) rk[mr++] = k;
  io_ckpt *c;
  TEST_MUST(util_barrier());
  double t0 = util_wtime();
  CHECK(io_ckpt_create(path, &c));
  for (int d = 0; d < 3; d++) CHECK(io_ckpt_put_rows(c, names[d], n, 3, (int)m, keys, vals));
  double t1 = util_wtime();
  CHECK(io_ckpt_commit(&c));
  TEST_MUST(util_barrier());
  double t2 = util_wtime();
  CHECK(io_ckpt_open(path, &c));
  int64_t bad = 0;
  for (int d = 0; d < 3; d++) {
    CHECK(io_ckpt_get_rows(c, names[d], n, 3, mr, rk, got));
    bad += count_bad_rows(rk, mr, 3, got);
  }
  io_ckpt_close(&c);
  TEST_MUST(util_barrier());
  double t3 = util_wtime();
  CHECK(util_allreduce_sum_int64(&bad, 1));
  EXPECT(bad == 0, "bench: %lld bad rows", (long long)bad);
  struct stat sb;
  stat(path, &sb);
  if (R == 0)
    printf("bench %d ranks, %s keys, 3 x %lld x 3 doubles: write %.3f s (create+puts %.3f, "
           "commit %.3f), read %.3f s (open+gets+close), file %lld bytes (payload %lld)\n",
           P, order, (long long)n, t2 - t0, t1 - t0, t2 - t1, t3 - t2, (long long)sb.st_size,
           (long long)(3 * n * 3 * 8));
  free(keys), free(rk), free(vals), free(got);
}

static void bench(const char *out, int64_t n) {
  char dir[PATH_LEN], path[PATH_LEN];
  join(dir, out, "bench");
  fresh_dir(dir);
  join(path, dir, "bench.h5");
  for (int rep = 0; rep < 3; rep++) bench_once(path, n, 1000003, "scattered");
  for (int rep = 0; rep < 3; rep++) bench_once(path, n, 1, "block");
  if (R == 0) unlink(path);
}

int main(int argc, char **argv) {
  TEST_MUST(util_init(&argc, &argv));
  P = util_size();
  R = util_rank();
  const char *out = argc > 1 ? argv[1] : "ckpt_out";
  if (argc > 2) {
    cross(out, argv[2]);
  } else {
    test_hash();
    test_paths();
    test_rows(out);
    test_put_errors(out);
    test_attrs(out);
    test_bad_files(out);
    test_latest(out);
    test_prune(out);
    const char *b = getenv("LAMINA_CKPT_BENCH");
    if (b && atoll(b) > 0) bench(out, atoll(b));
  }
  ssize_t open_ids = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  EXPECT(open_ids == 0, "%lld HDF5 identifiers left open", (long long)open_ids);
  int64_t total = fails;
  CHECK(util_allreduce_sum_int64(&total, 1));
  if (R == 0) printf("test_checkpoint (%d ranks): %lld failures\n", P, (long long)total);
  util_finalize();
  return total ? 1 : 0;
}
