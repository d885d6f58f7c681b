/* h5_stats FILE.h5 DATASET: prints "n min max mean" (%.17g) of a float64 dataset (tests/load/check_gauge.py:
 * the XDMF pressure of two runs that differ by [fluid] reference_pressure). Exit 1 if it cannot be read. */
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: h5_stats FILE.h5 DATASET\n");
    return 1;
  }
  hid_t f = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = f < 0 ? -1 : H5Dopen2(f, argv[2], H5P_DEFAULT);
  hid_t sp = d < 0 ? -1 : H5Dget_space(d);
  hssize_t n = sp < 0 ? -1 : H5Sget_simple_extent_npoints(sp);
  double *v = n > 0 ? malloc(sizeof(double) * (size_t)n) : NULL;
  int ok = v && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
  if (ok) {
    double lo = v[0], hi = v[0], s = 0;
    for (hssize_t i = 0; i < n; i++) lo = v[i] < lo ? v[i] : lo, hi = v[i] > hi ? v[i] : hi, s += v[i];
    printf("%lld %.17g %.17g %.17g\n", (long long)n, lo, hi, s / (double)n);
  } else {
    fprintf(stderr, "h5_stats: cannot read %s:%s\n", argv[1], argv[2]);
  }
  free(v);
  if (sp >= 0) H5Sclose(sp);
  if (d >= 0) H5Dclose(d);
  if (f >= 0) H5Fclose(f);
  return ok ? 0 : 1;
}
