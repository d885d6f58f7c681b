/* fsi case set-up from the data file: the global mesh (rank 0), materials per region and the inlet
 * pressure function p_in(t) (docs/running.md). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsi.h"
#include "util/util.h"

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

/* Every solid region (wall layers, atheroma) takes the [wall] material today. */
int fsi_case_wall_material(const config *c, int region, wall_material *m) {
  (void)region;
  UTIL_CHECK(wall_material_init(c->wall.young, c->wall.poisson, c->wall.density, m));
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

/* pulse: amplitude while t < duration (a relative tolerance of 1e-9 keeps t = n dt = duration off),
 * csv: piecewise linear, periodic or held constant outside the table. */
double fsi_case_inlet_pressure(const fsi_inlet *in, double t) {
  if (in->type == CONFIG_INLET_PULSE) return t < in->duration * (1 - 1e-9) ? in->amplitude : 0.0;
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
