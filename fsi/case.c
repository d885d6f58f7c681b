/* fsi case set-up from the data file: the global mesh (rank 0), materials per region and the inlet
 * pressure function p_in(t) (docs/running.md). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "util/util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

int fsi_case_build_mesh(const config *c, mesh *m) {
  memset(m, 0, sizeof *m);
  if (c->mesh.type == CONFIG_MESH_GMSH) {
    UTIL_CHECK(mesh_read_msh(c->mesh.file, m));
    return UTIL_OK;
  }
  mesh_tube_params p;
  mesh_tube_params_default(&p);
  p.radius = c->mesh.radius;
  p.length = c->mesh.length;
  p.nlayers = c->mesh.n_wall_layers;
  for (int k = 0; k < p.nlayers; k++) p.thickness[k] = c->mesh.wall_thickness[k];
  p.n_circ = c->mesh.n_circ;
  p.n_axial = c->mesh.n_axial;
  p.n_radial_lumen = c->mesh.n_radial_lumen;
  p.n_radial_layer = c->mesh.n_radial_layer;
  p.refinement = c->mesh.refinement;
  UTIL_CHECK(mesh_tube_create(&p, m));
  return UTIL_OK;
}

/* Solid region tag -> (E, nu, rho): MESH_REGION_WALL + k takes item k of the [wall] lists (or their
 * single value), MESH_REGION_ATHEROMA takes [atheroma] (docs/running.md "Materials"). */
static double wall_item(const double *v, int n, int k) { return n == 1 ? v[0] : v[k]; }

int fsi_case_wall_material(const config *c, int region, wall_material *m) {
  if (region == MESH_REGION_ATHEROMA) {
    UTIL_CHECK(wall_material_init(c->atheroma.young, c->atheroma.poisson, c->atheroma.density, m));
    return UTIL_OK;
  }
  int k = region - MESH_REGION_WALL;
  if (k < 0 || k >= CONFIG_MAX_WALL_LAYERS)
    return UTIL_ERROR(UTIL_ERR_INPUT, "solid region tag %d is neither a wall layer (%d + k) nor atheroma (%d)", region,
                      MESH_REGION_WALL, MESH_REGION_ATHEROMA);
  const config_wall *w = &c->wall;
  const int n[3] = {w->n_young, w->n_poisson, w->n_density};
  const char *const key[3] = {"young", "poisson", "density"};
  for (int i = 0; i < 3; i++)
    if (n[i] != 1 && k >= n[i])
      return UTIL_ERROR(UTIL_ERR_INPUT, "wall layer %d (region wall%d) has no [wall] %s value (%d given)", k, k,
                        key[i], n[i]);
  UTIL_CHECK(wall_material_init(wall_item(w->young_layer, w->n_young, k), wall_item(w->poisson_layer, w->n_poisson, k),
                                wall_item(w->density_layer, w->n_density, k), m));
  return UTIL_OK;
}

/* CSV waveform: a header line, then "time,pressure" rows with increasing time. */
static int inlet_read_csv(const char *path, fsi_inlet *in) {
  FILE *f = fopen(path, "r");
  if (!f) return UTIL_ERROR(UTIL_ERR_IO, "cannot open the inlet waveform '%s'", path);
  char line[512];
  int cap = 0, lineno = 0;
  while (fgets(line, sizeof line, f)) {
    lineno++;
    double t, p;
    if (lineno == 1 && sscanf(line, "%lf,%lf", &t, &p) != 2) continue; /* header */
    if (line[0] == '\n' || line[0] == '#') continue;
    if (sscanf(line, "%lf , %lf", &t, &p) != 2) {
      fclose(f);
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%d: expected 'time,pressure', got '%.60s'", path, lineno, line);
    }
    if (in->n > 0 && !(t > in->t[in->n - 1])) {
      fclose(f);
      return UTIL_ERROR(UTIL_ERR_INPUT, "%s:%d: time %g does not increase (previous %g)", path, lineno, t,
                        in->t[in->n - 1]);
    }
    if (in->n == cap) {
      cap = cap ? 2 * cap : 64;
      double *nt = util_realloc(in->t, (size_t)cap, sizeof *nt), *np = NULL;
      if (nt) in->t = nt;
      np = nt ? util_realloc(in->p, (size_t)cap, sizeof *np) : NULL;
      if (!np) {
        fclose(f);
        return UTIL_ERROR(UTIL_ERR_MEMORY, "inlet waveform '%s': out of memory", path);
      }
      in->p = np;
    }
    in->t[in->n] = t, in->p[in->n] = p, in->n++;
  }
  fclose(f);
  if (in->n < 2) return UTIL_ERROR(UTIL_ERR_INPUT, "inlet waveform '%s' has %d rows; need >= 2", path, in->n);
  return UTIL_OK;
}

int fsi_case_inlet_init(const config *c, fsi_inlet *in) {
  memset(in, 0, sizeof *in);
  in->type = c->inlet.type;
  in->amplitude = c->inlet.amplitude;
  in->duration = c->inlet.duration;
  in->periodic = c->inlet.periodic;
  if (in->type == CONFIG_INLET_CSV) UTIL_CHECK(inlet_read_csv(c->inlet.file, in));
  return UTIL_OK;
}

/* sine2: amplitude sin^2(pi t/duration) on (0, duration), else 0;
 * pulse: amplitude while t < duration (a relative tolerance of 1e-9 keeps t = n dt = duration off),
 * csv: piecewise linear, periodic or held constant outside the table. */
double fsi_case_inlet_pressure(const fsi_inlet *in, double t) {
  if (in->type == CONFIG_INLET_PULSE) return t < in->duration * (1 - 1e-9) ? in->amplitude : 0.0;
  if (in->type == CONFIG_INLET_SINE2) { /* smooth (C1) pulse A sin^2(pi t / T0) on [0, T0] */
    if (t <= 0 || t >= in->duration) return 0.0;
    double s = sin(M_PI * t / in->duration);
    return in->amplitude * s * s;
  }
  double t0 = in->t[0], t1 = in->t[in->n - 1];
  if (in->periodic) t = t0 + fmod(fmod(t - t0, t1 - t0) + (t1 - t0), t1 - t0);
  if (t <= t0) return in->p[0];
  if (t >= t1) return in->p[in->n - 1];
  int lo = 0, hi = in->n - 1;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (in->t[mid] <= t) lo = mid;
    else hi = mid;
  }
  double s = (t - in->t[lo]) / (in->t[hi] - in->t[lo]);
  return (1 - s) * in->p[lo] + s * in->p[hi];
}

void fsi_case_inlet_free(fsi_inlet *in) {
  free(in->t), free(in->p);
  in->t = in->p = NULL;
  in->n = 0;
}
