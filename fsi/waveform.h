/* waveform: a pressure history p(t) on a boundary group (docs/registry.md "Waveforms"): constant,
 * pulse, sine2 or a CSV table, the table optionally periodic. The logic of the former [inlet]
 * functions fsi_case_inlet_* (fsi/case.c), unchanged:
 *   constant  p = value
 *   pulse     p = amplitude while t < duration (1 - 1e-9), else 0 (so t = n dt = duration is off)
 *   sine2     p = amplitude sin^2(pi t / duration) on (0, duration), else 0 (smooth, C1)
 *   csv       piecewise linear in (t, p) rows; periodic: t wrapped into [t_first, t_last), else the
 *             end values are held outside the table.
 * Any of them is multiplied by the start-up ramp r(t) = (1 - cos(pi t / T)) / 2 for t < T, 1 after
 * (C1; T = ramp, 0 = none).
 * With a reference pressure p_ref (a pressure section's [fluid]/[boundary NAME] reference_pressure,
 * docs/registry.md "Reference pressure") the ramp acts on the gauge part: p_ref + r(t) (p(t) - p_ref), so
 * the section starts from rest at p_ref; p_ref = 0 is the plain r(t) p(t).
 * The load of a time step [t0, t1] (docs/registry.md "Waveforms"): fsi_waveform_step. A pulse gives its
 * step average (1/(t1-t0)) int_{t0}^{t1} r p dt, so the impulse sum p_n dt is amplitude x duration for any
 * dt (a partial last step when dt does not divide the duration); constant, sine2 and csv give the point
 * value r(t1) p(t1), the value BDF2 needs at the new time level t^{n+1}. */
#ifndef LAMINA_FSI_WAVEFORM_H
#define LAMINA_FSI_WAVEFORM_H

typedef struct fsi_waveform {
  int type;                  /* CONFIG_WAVE_* (io/config.h) */
  double value;              /* constant */
  double amplitude, duration; /* pulse, sine2 */
  int periodic;              /* csv */
  double ramp;               /* start-up ramp length T [s]; 0 = none */
  double reference;          /* p_ref: the level the ramp starts from (see the top of this file); 0 = none */
  int n;                     /* csv rows */
  double *t, *p;             /* csv: n times (strictly increasing) and pressures */
} fsi_waveform;

typedef struct fsi_waveform_params {
  int type;                  /* CONFIG_WAVE_* */
  double value, amplitude, duration;
  const char *file;          /* csv: path (columns time,pressure; a header line, '#' comments) */
  int periodic;
  double ramp;               /* start-up ramp T [s] (>= 0; 0 = none) */
  double reference;          /* p_ref the ramp starts from (0 = none; pressure sections only) */
  const char *origin;        /* names the setting in error messages, e.g. "[boundary inlet] file = x.csv
                                (case.ini:14)"; NULL: "waveform file" */
  const char *quantity;      /* the second csv column in messages: "flow" (cm^3/s) for a flow rate Q(t);
                                NULL: "pressure" (both share the range check |value| <= 1e9) */
} fsi_waveform_params;

/* Set up w from p (reading the CSV file for type csv). UTIL_ERR_IO naming origin, the path and the
 * errno text if the file cannot be opened; UTIL_ERR_INPUT naming file:line for a malformed row, a
 * non-increasing time or fewer than 2 rows; UTIL_ERR_INPUT for an unknown type. w is empty on error. */
int fsi_waveform_init(const fsi_waveform_params *p, fsi_waveform *w) __attribute__((warn_unused_result));
/* p(t): the point value, ramp included (p_ref + r (p - p_ref) with a reference). */
double fsi_waveform_eval(const fsi_waveform *w, double t);
/* The load of the time step [t0, t1] (t1 > t0; t1 <= t0 gives the point value at t1): the step average
 * of r p for a pulse, the point value r(t1) p(t1) for the other types (see the top of this file); with a
 * reference p_ref: p_ref + that of r (p - p_ref). */
double fsi_waveform_step(const fsi_waveform *w, double t0, double t1);
/* The start-up ramp r(t) of length T: (1 - cos(pi t / T)) / 2 on (0, T), 0 for t <= 0, 1 for t >= T
 * (T <= 0: 1 for every t). */
double fsi_waveform_ramp(double T, double t);
/* Its antiderivative R(t) = int_0^t r (t >= 0): t/2 - T/(2 pi) sin(pi t / T) on [0, T], t - T/2 after. */
double fsi_waveform_ramp_integral(double T, double t);
/* Release the table (w becomes a zero constant). */
void fsi_waveform_free(fsi_waveform *w);

#endif
