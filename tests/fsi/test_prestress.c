/* Prestress ([wall] prestress_pressure, fsi/prestress.h; docs/formulation-structure.md "Prestress") on a small
 * tube with a fluid at rest: inlet and outlet at the same constant pressure, no flow.
 *
 *   test_prestress
 *
 * 1. No prestress, load P: the wall inflates; D = max |d_s| after NSTEP steps (the scale).
 * 2. Prestress P, load P, geometric stiffness off and on: the exact discrete solution is u = 0, p = P, d_s = 0
 *    (the fluid's traction at rest equals f(P) and f0 = K0 d0 = f(P)); asserts max |d_s| <= 1e-6 D at every step
 *    (the Newton tolerance is 1e-6 relative, the static solve 1e-12).
 * 3. The static solve itself: max |d0| of the prestress (the inflation it removes) is positive and its GMRES
 *    residual <= 1e-12.
 * 4. Prestress P, load P + dP, geometric off and on, against no prestress with load dP (gauge loading): printed
 *    (docs); asserts the geometric stiffness stiffens the wall (hoop tension: max |d_s| on < off). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "prestress.h"
#include "solver/solver.h"
#include "util/util.h"
#include "lamina_test.h"
#include "fsi_fixture.h"

enum { NSTEP = 3 };
static const double PS_P = 2.0e4, PS_DP = 2.0e3; /* 15 and 1.5 mmHg, dyne/cm^2 (a sudden 1e5 on this coarse tube
                                                     inflates it by 12 % and Newton stagnates without prestress) */

/* max |d_s| over the wall of the state S. */
static double ds_max(fsi_problem *P) {
  const double *d = fsi_state_field(P, S.X, FSI_DS);
  double m[1] = {0.0};
  for (int i = 0; i < P->field[FSI_DS].nowned; i++) m[0] = fmax(m[0], fabs(d[i]));
  CHECK(util_allreduce_max_double(m, 1));
  return m[0];
}

/* NSTEP steps with prestress p0 (0 = none) and geometric stiffness geo under the fluid load `load` at both
 * ends; per-step max |d_s| in dmax[], and the prestress's static solve in *d0max, *res0. */
static void ps_run(double p0, int geo, double load, double dmax[NSTEP], double *d0max, double *res0) {
  char s_in[64], s_out[64], s_p0[64], s_geo[64];
  snprintf(s_in, sizeof s_in, "boundary.inlet.pressure=%.17g", load);
  snprintf(s_out, sizeof s_out, "outlet.pressure=%.17g", load);
  snprintf(s_p0, sizeof s_p0, "wall.prestress_pressure=%.17g", p0);
  snprintf(s_geo, sizeof s_geo, "wall.prestress_geometric=%s", geo ? "true" : "false");
  const char *sets[] = {"mesh.length=1", "mesh.n_circ=8", "mesh.n_axial=4", "mesh.n_radial_lumen=1",
                        "mesh.n_radial_layer=1", "output.directory=out_prestress", "output.log_level=warn",
                        "time.dt=5e-4", "membrane.thickness=0.02", "wall.robin_stiffness=1e4",
                        "boundary.inlet.waveform=constant", s_in, s_out, s_p0, s_geo,
                        "solver.eisenstat_walker=false"};
  config c;
  CHECK(config_init(NULL, (int)(sizeof sets / sizeof sets[0]), sets, &c));
  static fsi_problem P;
  CHECK(fsi_problem_create(&c, &P));
  int it = 0;
  if (!fsi_prestress_info(&P, &it, res0, d0max)) *d0max = 0.0, *res0 = 0.0;
  begin(&P);
  for (int n = 1; n <= NSTEP; n++) {
    solver_newton_result nr;
    step(&P, n, &nr);
    dmax[n - 1] = ds_max(&P);
  }
  if (util_rank() == 0)
    printf("p0 %-8g geometric %-3s load %-8g: max |d_s| per step %.4e %.4e %.4e (static solve: max |d0| %.4e, "
           "%d GMRES it, residual %.2e)\n", p0, geo ? "on" : "off", load, dmax[0], dmax[1], dmax[2], *d0max, it, *res0);
  end(&P);
}

int main(int argc, char **argv) {
  CHECK(util_init(&argc, &argv));
  setvbuf(stdout, NULL, _IOLBF, 0);
  double ref[NSTEP], d[NSTEP], d0, r0;
  ps_run(0.0, 0, PS_P, ref, &d0, &r0);
  EXPECT(ref[NSTEP - 1] > 0, "no inflation without prestress");
  for (int geo = 0; geo <= 1; geo++) {
    ps_run(PS_P, geo, PS_P, d, &d0, &r0);
    EXPECT(d0 > 0 && r0 <= 1e-12, "static solve: max |d0| %g, residual %g", d0, r0);
    for (int n = 0; n < NSTEP; n++)
      EXPECT(d[n] <= 1e-6 * ref[NSTEP - 1], "geometric %d, step %d: max |d_s| %.3e > 1e-6 x %.3e", geo, n + 1, d[n],
             ref[NSTEP - 1]);
    if (util_rank() == 0)
      printf("prestress = load, geometric %s: max |d_s| / inflation without prestress = %.3e\n", geo ? "on" : "off",
             d[NSTEP - 1] / ref[NSTEP - 1]);
  }
  /* the response to dP on top of the prestress, against gauge loading (no prestress, load dP) */
  double g[NSTEP], off[NSTEP], on[NSTEP];
  ps_run(0.0, 0, PS_DP, g, &d0, &r0);
  ps_run(PS_P, 0, PS_P + PS_DP, off, &d0, &r0);
  ps_run(PS_P, 1, PS_P + PS_DP, on, &d0, &r0);
  if (util_rank() == 0)
    printf("response to dP = %g after %d steps: gauge %.4e, prestress %.4e (%+.2f%%), prestress + geometric %.4e "
           "(%+.2f%%)\n", PS_DP, NSTEP, g[NSTEP - 1], off[NSTEP - 1], 100 * (off[NSTEP - 1] / g[NSTEP - 1] - 1),
           on[NSTEP - 1], 100 * (on[NSTEP - 1] / g[NSTEP - 1] - 1));
  EXPECT(on[NSTEP - 1] < off[NSTEP - 1], "geometric stiffness does not stiffen: %.4e >= %.4e", on[NSTEP - 1],
         off[NSTEP - 1]);
  int total = fails;
  util_finalize();
  if (total == 0) printf("test_prestress: passed\n");
  return total ? 1 : 0;
}
