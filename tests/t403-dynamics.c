/*
 * t403-dynamics — implicit Newmark (average acceleration) against the closed-form response
 * of an elastic bar to a suddenly applied end load.
 *
 * A 2D strip 60 × 20 mm (Δ = 1 mm), held at x < 3 mm (axial component; one point pair holds
 * the lateral translation), gets a traction σ = 1 kPa on its x+ face at t = 0.  Closed form
 * (fixed–free bar, step load): the tip oscillates about its static displacement u_s between
 * 0 and 2 u_s with period T = 4 L / c, c = √(E/ρ).  E is taken from a quasi-static run of the
 * same scene (E = σ L / u_s, so the lattice's anisotropy and surface effects cancel), L is
 * the free length 57.5 mm (from the last held point), ρ = (1 − φ) ρ_s + φ ρ_w the saturated
 * mixture density of the scene.  Asserted: the period from up-crossings of u − u_s within
 * 3 % of T (Newmark's period error at Δt = T/200 is 0.01 %, the peridynamic dispersion of
 * the fundamental at k δ ≈ 0.08 about 0.1 %, the free length ±1 mm is ±0.9 %); the mean over
 * the two periods within 3 % of u_s and the peak within 10 % of 2 u_s (the corners of the
 * exact triangle wave are smoothed by the lattice's dispersion).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"

static const char *scene =
    "name: bar_dynamics\n"
    "dimension: 2\n"
    "physics: {mechanics: true, flow: false, fracture: false, dynamics: %s}\n"
    "geometry: {boxes: {bar: {min: [0 mm, 0 mm], max: [60 mm, 20 mm]}}}\n"
    "discretization: {spacing: 1 mm}\n"
    "material: {density: 2000 kg/m^3, bulk_modulus: 2.2e6 Pa, shear_modulus: 1.67e6 Pa,\n"
    "           porosity: 0.3, water_density: 1000 kg/m^3}\n"
    "boundary:\n"
    "  held: {box: {min: [0 mm, 0 mm], max: [3 mm, 20 mm]}, displacement: [0 mm, ~]}\n"
    "  anchor: {box: {min: [0 mm, 9.5 mm], max: [1 mm, 10.5 mm]}, displacement: [~, 0 mm]}\n"
    "  tip: {of: bar, face: x+, traction: [1 kPa, 0 Pa]}\n"
    "time: {end: %s, step: %s}\n"
    "output: {times: [%s]}\n";

/* Run the scene; return the number of history rows read into t[], u[] (tip x displacement). */
static int run(const char *exe, const char *dir, const char *tag, const char *dyn, const char *end,
               const char *step, double *t, double *u, int max) {
  char path[1024], cmd[4096];
  snprintf(path, sizeof path, "%s/%s.yaml", dir, tag);
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  fprintf(f, scene, dyn, end, step, end);
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s run %s --quiet -o %s/%s > %s/%s.log 2>&1", exe, path, dir, tag, dir,
           tag);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "%s run failed (see %s/%s.log)", tag, dir, tag);
  snprintf(path, sizeof path, "%s/%s/history.csv", dir, tag);
  f = fopen(path, "r");
  if (!f) return -1;
  char line[8192];
  int col = -1, rows = 0;
  if (fgets(line, sizeof line, f)) { /* find load_disp_x_tip */
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c)
      if (!strcmp(tok, "load_disp_x_tip")) col = c;
  }
  CHECK(col >= 0, "no load_disp_x_tip column in %s", path);
  while (col >= 0 && rows < max && fgets(line, sizeof line, f)) {
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c) {
      if (c == 1) t[rows] = atof(tok);
      if (c == col) u[rows] = atof(tok);
    }
    ++rows;
  }
  fclose(f);
  return rows;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t403-XXXXXX";
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  static double t[4096], u[4096];
  /* static reference */
  int n = run(argv[1], dir, "static", "false", "1 s", "1 s", t, u, 4096);
  CHECK(n == 1, "static run rows %d", n);
  const double us = n == 1 ? u[0] : 1.0;
  const double sigma = 1e3, L = 57.5e-3, rho = 0.7 * 2000 + 0.3 * 1000;
  const double E = sigma * L / us, T = 4 * L / sqrt(E / rho);
  printf("static tip displacement %.6g m, E = %.5g Pa, closed-form period %.6g s\n", us, E, T);
  /* dynamic run: two periods at T/200 */
  char end[64], step[64];
  snprintf(end, sizeof end, "%.9g s", 2 * T);
  snprintf(step, sizeof step, "%.9g s", T / 200);
  n = run(argv[1], dir, "dynamic", "true", end, step, t, u, 4096);
  CHECK(n >= 390, "dynamic run rows %d", n);
  double up[8], peak = 0, mean = 0, tprev = 0;
  int nup = 0;
  for (int k = 0; k < n; ++k) {
    double dt = t[k] - tprev;
    mean += u[k] * dt;
    tprev = t[k];
    peak = fmax(peak, u[k]);
    if (k > 0 && u[k - 1] < us && u[k] >= us && nup < 8) /* up-crossing, interpolated */
      up[nup++] = t[k - 1] + (us - u[k - 1]) / (u[k] - u[k - 1]) * (t[k] - t[k - 1]);
  }
  mean /= t[n - 1];
  CHECK(nup >= 2, "%d up-crossings", nup);
  double period = nup >= 2 ? up[1] - up[0] : 0;
  printf("dynamic: period %.6g s (closed form %.6g, %.2f %%), mean %.6g (static %.6g), peak %.6g "
         "(2 u_s = %.6g)\n",
         period, T, 100 * (period - T) / T, mean, us, peak, 2 * us);
  CHECK(fabs(period - T) <= 0.03 * T, "period %g vs %g", period, T);
  CHECK(fabs(mean - us) <= 0.03 * us, "mean %g vs %g", mean, us);
  CHECK(fabs(peak - 2 * us) <= 0.10 * 2 * us, "peak %g vs %g", peak, 2 * us);
  char cmd[1200];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return check_status("t403-dynamics");
}
