/* h5_readback FILE.h5:/DATASET:DIMS ...: reads every listed dataset back (tests/fault/run_faults.py: the
 * XDMF steps left by a killed run must all be readable). DIMS is the XDMF Dimensions attribute with
 * spaces replaced by 'x' (e.g. 11193x3); the dataset's shape must match it and every value must be
 * finite. Prints one line per failing dataset; exit status 0 if all are good, 1 otherwise. */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Shape of the open dataset d against "AxB..." (at most 4 dims); number of values in *n. */
static int shape_ok(hid_t d, const char *dims, hsize_t *n) {
  hid_t sp = H5Dget_space(d);
  hsize_t ext[4];
  int nd = sp < 0 ? -1 : H5Sget_simple_extent_dims(sp, ext, NULL);
  if (sp >= 0) H5Sclose(sp);
  if (nd < 1 || nd > 4) return 0;
  *n = 1;
  const char *p = dims;
  for (int k = 0; k < nd; k++) {
    char *end;
    unsigned long long v = strtoull(p, &end, 10);
    if (end == p || v != ext[k]) return 0;
    *n *= ext[k];
    p = *end == 'x' ? end + 1 : end;
  }
  return *p == '\0';
}

/* One "file:/dataset:dims" item; 1 if it reads back with the right shape and finite values. */
static int check_item(const char *item) {
  char buf[4096];
  snprintf(buf, sizeof buf, "%s", item);
  char *c1 = strstr(buf, ":/"), *c2 = c1 ? strrchr(c1 + 1, ':') : NULL;
  if (!c1 || !c2) return fprintf(stderr, "bad item '%s'\n", item), 0;
  *c1 = *c2 = '\0';
  const char *file = buf, *dset = c1 + 1, *dims = c2 + 1;
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return printf("%s: cannot open\n", file), 0;
  hid_t d = H5Dopen2(f, dset, H5P_DEFAULT);
  hsize_t n = 0;
  int ok = d >= 0 && shape_ok(d, dims, &n);
  double *v = ok ? malloc((n ? n : 1) * sizeof *v) : NULL;
  ok = ok && v && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
  for (hsize_t i = 0; ok && i < n; i++) ok = isfinite(v[i]);
  if (!ok) printf("%s:%s: %s\n", file, dset, d < 0 ? "no such dataset" : "wrong shape, unreadable or not finite");
  free(v);
  if (d >= 0) H5Dclose(d);
  H5Fclose(f);
  return ok;
}

int main(int argc, char **argv) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  int bad = 0;
  for (int i = 1; i < argc; i++) bad += !check_item(argv[i]);
  printf("h5_readback: %d dataset(s), %d bad\n", argc - 1, bad);
  return bad ? 1 : 0;
}
