/* waveform: p(t) of a boundary group (waveform.h). Ported from fsi_case_inlet_* (fsi/case.c); the ramp
 * and the step load of a pulse (fsi_waveform_step) are documented in docs/registry.md "Waveforms". */
#include "waveform.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/config.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Append row (t, p), doubling the capacity *cap as needed. */
static int waveform_push(fsi_waveform *w, int *cap, double t, double p) {
  if (w->n == *cap) {
    int nc = *cap ? 2 * *cap : 64;
    double *nt = util_realloc(w->t, (size_t)nc, sizeof *nt);
    if (!nt) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    w->t = nt;
    double *np = util_realloc(w->p, (size_t)nc, sizeof *np);
    if (!np) return util_error_trace(UTIL_ERR_MEMORY, __func__, __FILE__, __LINE__);
    w->p = np;
    *cap = nc;
  }
  w->t[w->n] = t, w->p[w->n] = p, w->n++;
  return UTIL_OK;
}

/* Largest |pressure| of a waveform row (dyne/cm^2): 1e9 = 7.5e5 mmHg, far above any physiological or test
 * load, far below where a load would overflow the assembly (docs/waveforms.md "CSV files"). */
#define WAVEFORM_MAX_ABS_PRESSURE 1e9

/* A value of a row: finite and |v| <= limit, else an input error at file:line:column (column = the
 * 1-based character position where the field starts). */
static int waveform_value(const char *path, int lineno, const char *line, const char *field, const char *what,
                          double v, double limit) {
  int col = (int)(field - line) + 1;
  while (*field == ' ' || *field == '\t') field++, col++;
  int flow = !strcmp(what, "flow");
  if (!isfinite(v) || fabs(v) > limit)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%d:%d: %s = %g; allowed: a finite number%s", path, lineno, col, what, v,
                      limit >= DBL_MAX ? "" : flow ? " with |flow| <= 1e9 cm^3/s" : " with |pressure| <= 1e9 dyne/cm^2");
  return UTIL_OK;
}

/* Units of the value column (docs/waveforms.md "Units"): the name in the header's brackets and its factor to
 * the solver's unit (dyne/cm^2 for a pressure, cm^3/s for a flow). No brackets: the solver's unit. */
typedef struct {
  const char *name;
  double factor;
} waveform_unit;
static const waveform_unit WAVEFORM_PRESSURE_UNITS[] = {
    {"dyne/cm^2", 1.0}, {"Pa", 10.0}, {"kPa", 1e4}, {"mmHg", 1333.22}};
static const waveform_unit WAVEFORM_FLOW_UNITS[] = {
    {"cm^3/s", 1.0}, {"ml/s", 1.0}, {"ml/min", 1.0 / 60.0}, {"l/min", 1000.0 / 60.0}};
#define WAVEFORM_NUNITS 4

/* The unit of the header line (line 1 when it is not a row): the value column's name may end in [unit]
 * (spaces around it allowed), e.g. "time,pressure[mmHg]" or "time, flow [ml/min]"; the time column may carry
 * [s] only. *factor = the unit's factor; an unknown unit or a missing ']' is an input error at
 * file:1:column naming the unit and the allowed ones. */
static int waveform_header(const char *path, const char *line, const char *what, double *factor) {
  int flow = !strcmp(what, "flow");
  const waveform_unit *u = flow ? WAVEFORM_FLOW_UNITS : WAVEFORM_PRESSURE_UNITS;
  char allowed[128] = "";
  for (int k = 0; k < WAVEFORM_NUNITS; k++)
    snprintf(allowed + strlen(allowed), sizeof allowed - strlen(allowed), "%s[%s]", k ? ", " : "", u[k].name);
  *factor = 1.0;
  const char *comma = strchr(line, ',');
  for (int field = 0; field < 2; field++) {
    if (field && !comma) break;
    const char *start = field ? comma + 1 : line;
    const char *end = !field && comma ? comma : start + strcspn(start, "\r\n");
    const char *lb = memchr(start, '[', (size_t)(end - start));
    if (!lb) continue;
    const char *rb = memchr(lb, ']', (size_t)(end - lb));
    int col = (int)(lb - line) + 2;
    if (!rb)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:1:%d: unit '%.*s' has no closing ']'; allowed: %s", path, col - 1,
                        (int)(end - lb), lb, field ? allowed : "time[s]");
    const char *n0 = lb + 1, *n1 = rb;
    while (n0 < n1 && (*n0 == ' ' || *n0 == '\t')) n0++;
    while (n1 > n0 && (n1[-1] == ' ' || n1[-1] == '\t')) n1--;
    size_t len = (size_t)(n1 - n0);
    if (!field) {
      if (len == 1 && *n0 == 's') continue;
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:1:%d: unknown unit '%.*s' of the time column; allowed: time[s] or "
                        "time (seconds)", path, col, (int)len, n0);
    }
    int found = -1;
    for (int k = 0; k < WAVEFORM_NUNITS && found < 0; k++)
      if (strlen(u[k].name) == len && !strncmp(u[k].name, n0, len)) found = k;
    if (found < 0)
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:1:%d: unknown unit '%.*s' of the %s column; allowed: %s, or no unit "
                        "(%s)", path, col, (int)len, n0, what, allowed, u[0].name);
    *factor = u[found].factor;
  }
  return UTIL_OK;
}

/* One line of the table: a header on line 1 (its unit: waveform_header) and blank or '#' lines are skipped;
 * else "time,pressure" with a time above the previous one, both finite and in range after the conversion
 * to the solver's unit (x *factor). A first line whose two fields read as numbers (even nan) is a row, so
 * a bad first value is reported where it is. */
static int waveform_line(fsi_waveform *w, int *cap, const char *path, const char *what, int lineno, const char *line,
                         double *factor) {
  double t, p;
  if (lineno == 1 && sscanf(line, "%lf,%lf", &t, &p) != 2) return waveform_header(path, line, what, factor);
  if (line[0] == '\n' || line[0] == '\r' || line[0] == '#') return UTIL_OK;
  if (sscanf(line, "%lf , %lf", &t, &p) != 2)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%d: expected 'time,%s', got '%.60s'", path, lineno, what, line);
  const char *comma = strchr(line, ',');
  UTIL_CHECK(waveform_value(path, lineno, line, line, "time", t, DBL_MAX));
  if (*factor != 1.0) p *= *factor;
  UTIL_CHECK(waveform_value(path, lineno, line, comma ? comma + 1 : line, what, p, WAVEFORM_MAX_ABS_PRESSURE));
  if (w->n > 0 && !(t > w->t[w->n - 1]))
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%d: time %g does not increase (previous %g)", path, lineno, t,
                      w->t[w->n - 1]);
  return waveform_push(w, cap, t, p);
}

/* CSV waveform: a header line, then "time,pressure" rows with increasing time; >= 2 rows. */
static int waveform_read_csv(const char *path, const char *origin, const char *what, fsi_waveform *w) {
  FILE *f; /* regular, <= 256 MiB, no NUL byte (docs/running.md "Input limits") */
  if (util_open_text(path, UTIL_LIMIT_CSV_FILE, "waveform file", &f, NULL))
    return UTIL_ERROR(UTIL_ERR_IO, "%s: %s", origin ? origin : "waveform file", util_error_cause());
  char line[512];
  int cap = 0, lineno = 0, st = UTIL_OK;
  double factor = 1.0; /* the header's unit (waveform_header) */
  while (!st && fgets(line, sizeof line, f)) st = waveform_line(w, &cap, path, what, ++lineno, line, &factor);
  fclose(f);
  if (st) return st;
  if (w->n < 2) return UTIL_ERROR(UTIL_ERR_INPUT, "waveform file '%s' has %d rows; need >= 2", path, w->n);
  return UTIL_OK;
}

int fsi_waveform_init(const fsi_waveform_params *p, fsi_waveform *w) {
  memset(w, 0, sizeof *w);
  if (p->type < CONFIG_WAVE_CONSTANT || p->type > CONFIG_WAVE_SINE2)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s: unknown waveform type %d (allowed: constant, pulse, csv, sine2)",
                      p->origin ? p->origin : "waveform", p->type);
  w->type = p->type;
  w->value = p->value;
  w->amplitude = p->amplitude;
  w->duration = p->duration;
  w->periodic = p->periodic;
  w->ramp = p->ramp > 0 ? p->ramp : 0.0;
  w->reference = p->reference;
  if (w->type != CONFIG_WAVE_CSV) return UTIL_OK;
  if (!p->file || !*p->file)
    return UTIL_ERROR(UTIL_ERR_INPUT, "%s: waveform csv needs a file (columns time,%s)",
                      p->origin ? p->origin : "waveform", p->quantity ? p->quantity : "pressure");
  int st = waveform_read_csv(p->file, p->origin, p->quantity ? p->quantity : "pressure", w);
  if (st) fsi_waveform_free(w);
  return st;
}

/* Linear interpolation in the table (periodic or held constant outside it). */
static double waveform_table(const fsi_waveform *w, double t) {
  double t0 = w->t[0], t1 = w->t[w->n - 1];
  if (w->periodic) t = t0 + fmod(fmod(t - t0, t1 - t0) + (t1 - t0), t1 - t0);
  if (t <= t0) return w->p[0];
  if (t >= t1) return w->p[w->n - 1];
  int lo = 0, hi = w->n - 1;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (w->t[mid] <= t) lo = mid;
    else hi = mid;
  }
  double s = (t - w->t[lo]) / (w->t[hi] - w->t[lo]);
  return (1 - s) * w->p[lo] + s * w->p[hi];
}

/* p(t) without the ramp. */
static double waveform_shape(const fsi_waveform *w, double t) {
  switch (w->type) {
  case CONFIG_WAVE_CONSTANT: return w->value;
  case CONFIG_WAVE_PULSE: return t < w->duration * (1 - 1e-9) ? w->amplitude : 0.0;
  case CONFIG_WAVE_SINE2: {
    if (t <= 0 || t >= w->duration) return 0.0;
    double s = sin(M_PI * t / w->duration);
    return w->amplitude * s * s;
  }
  default: return waveform_table(w, t);
  }
}

/* Ramp r(t) = (1 - cos(pi t / T)) / 2 on (0, T) (docs/registry.md "Ramp"): r(0) = 0, r(T) = 1,
 * r'(0) = r'(T) = 0, so r p is C1 where p is. */
double fsi_waveform_ramp(double T, double t) {
  if (!(T > 0) || t >= T) return 1.0;
  if (t <= 0) return 0.0;
  return 0.5 * (1.0 - cos(M_PI * t / T));
}

double fsi_waveform_ramp_integral(double T, double t) {
  if (t <= 0) return 0.0;
  if (!(T > 0)) return t;
  if (t >= T) return t - 0.5 * T;
  return 0.5 * t - T / (2.0 * M_PI) * sin(M_PI * t / T);
}

double fsi_waveform_eval(const fsi_waveform *w, double t) {
  double p = waveform_shape(w, t);
  if (!(w->ramp > 0)) return p;
  if (w->reference == 0.0) return fsi_waveform_ramp(w->ramp, t) * p;
  return w->reference + fsi_waveform_ramp(w->ramp, t) * (p - w->reference); /* waveform.h: ramp from p_ref */
}

/* Step average of the pulse amplitude on [0, duration) over [t0, t1], ramp included:
 *   (amplitude / (t1 - t0)) (R(b) - R(a)),  a = max(t0, 0), b = min(t1, duration),
 * R the ramp's antiderivative (R(t) = t without ramp). Overlap fractions within 1e-12 of 0 or 1 are
 * snapped (the round-off of t^n = t^{n+1} - dt must not load a step that only touches the pulse). */
static double waveform_pulse_step(const fsi_waveform *w, double t0, double t1) {
  double h = t1 - t0, a = fmax(t0, 0.0), b = fmin(t1, w->duration);
  if (!(b > a)) return 0.0;
  double frac = (b - a) / h;
  if (frac < 1e-12) return 0.0;
  if (frac > 1.0 - 1e-12) a = t0, b = t1; /* the whole step lies in the pulse */
  if (!(w->ramp > 0)) return w->amplitude * (b - a) / h;
  return w->amplitude * (fsi_waveform_ramp_integral(w->ramp, b) - fsi_waveform_ramp_integral(w->ramp, a)) / h;
}

/* With a reference p_ref and a ramp the pulse's step load is p_ref + avg(r (p - p_ref)) =
 * p_ref + avg(r p) - p_ref (R(t1) - R(t0)) / (t1 - t0) (waveform.h); without a ramp avg(r) = 1. */
double fsi_waveform_step(const fsi_waveform *w, double t0, double t1) {
  if (w->type != CONFIG_WAVE_PULSE || !(t1 > t0)) return fsi_waveform_eval(w, t1);
  double s = waveform_pulse_step(w, t0, t1);
  if (w->reference == 0.0 || !(w->ramp > 0)) return s;
  double avg_r = (fsi_waveform_ramp_integral(w->ramp, t1) - fsi_waveform_ramp_integral(w->ramp, t0)) / (t1 - t0);
  return w->reference + s - w->reference * avg_r;
}

void fsi_waveform_free(fsi_waveform *w) {
  free(w->t), free(w->p);
  memset(w, 0, sizeof *w);
}
