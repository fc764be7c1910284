/*
 * t404-fracture-energy — energy dissipated per unit of new crack against G0.
 *
 * A double-cantilever strip (60 × 24 mm, Δ = 1 mm, plane strain) with a 20 mm pre-crack on
 * its mid-line is opened at the ends of its arms at constant rate (displacement control), so
 * the crack grows stably along the mid-line.  The critical stretch comes from G0 = 1 J/m²
 * through MODEL.md's 2D LPS relation.  Over the stable growth (from 5 steps after the first
 * broken bond to the end) the dissipated energy is D = ΔW_ext − ΔU_el, with W_ext = ∫ R du
 * (trapezoids over the history's reactions and load displacements of both arms) and
 * U_el = ½ Σ R·u (Clapeyron: the response is linear at a frozen bond set); the new crack
 * length is the number of bonds broken divided by the number of bonds a straight crack
 * cuts per unit length, taken from the pre-crack (bonds_cut / 20 mm).  Both choices bias
 * G low, if anything (end-of-step reactions are post-breakage; a damage band wider than
 * one line counts more bonds than crack).
 *
 * The lattice dissipates more than the continuum relation promises, by a factor that falls
 * with the horizon ratio m = δ/Δ (the crack advances bond by bond; the tip field is
 * resolved by m spacings): measured G/G0 = 2.13 (m = 2), 1.22 (m = 3.05, the paper's),
 * 1.13 (m = 4, Δ = 0.76 mm) and 1.08 (m = 4, Δ = 1 mm); it does not depend on the step (1.219,
 * 1.219, 1.226 at 0.01, 0.005, 0.0025 s) and rises slightly as δ shrinks at fixed m (1.30
 * at m = 3.05, Δ = 0.5 mm).  Asserted: at m = 4 the ±15 % target of the mechanics work,
 * 0.85 ≤ G/G0 ≤ 1.15; at m = 3.05 the present behaviour is pinned, 1.0 ≤ G/G0 ≤ 1.3 (the
 * target is not met there: README says so), and G(m = 4) < G(m = 3.05) (m-convergence).
 * With `discretization.surface_correction: moments` (weights frozen once bonds break) G stays
 * within 5 % of the uncorrected value at both ratios (measured 1.215 and 1.067).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "report_data.h"

static const char *scene =
    "name: dcb\n"
    "dimension: 2\n"
    "physics: {mechanics: true, flow: false, fracture: true}\n"
    "geometry:\n"
    "  boxes: {strip: {min: [0 mm, 0 mm], max: [60 mm, 24 mm]}}\n"
    "  precracks: {notch: {from: [0 mm, 12 mm], to: [20 mm, 12 mm]}}\n"
    "discretization: {spacing: 1 mm}\n"
    "material:\n"
    "  bulk_modulus: 2.2e6 Pa\n"
    "  shear_modulus: 1.67e6 Pa\n"
    "  fracture: {fracture_energy: 1 J/m^2, stretch: kinematic}\n"
    "boundary:\n"
    "  top: {box: {min: [0 mm, 21 mm], max: [3 mm, 24 mm]}, velocity: [0 m/s, 1 mm/s], "
    "unbreakable: 3 mm}\n"
    "  bottom: {box: {min: [0 mm, 0 mm], max: [3 mm, 3 mm]}, velocity: [0 m/s, -1 mm/s], "
    "unbreakable: 3 mm}\n"
    "time: {end: 1 s, step: 0.01 s}\n";

#define MAXR 512
static double R[2][MAXR], U[2][MAXR];
static long broken[MAXR];

static double dcb(const char *exe, const char *ratio, const char *correction) {
  char dir[] = "/tmp/periporo-t404-XXXXXX", path[1200], cmd[4096], line[8192], set[256];
  snprintf(set, sizeof set, "--set discretization.horizon_ratio=%s --set discretization.surface_correction=%s",
           ratio, correction);
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  snprintf(path, sizeof path, "%s/dcb.yaml", dir);
  FILE *f = fopen(path, "w");
  fputs(scene, f);
  fclose(f);
  /* bonds a straight crack cuts per metre, from the pre-crack */
  snprintf(cmd, sizeof cmd, "%s check %s %s --json", exe, path, set);
  FILE *pp = popen(cmd, "r");
  size_t n = fread(line, 1, sizeof line - 1, pp);
  line[n] = '\0';
  pclose(pp);
  const char *at = strstr(line, "\"bonds_cut\": ");
  CHECK(at != NULL, "no bonds_cut");
  const double per_m = at ? atof(at + 13) / 0.020 : 1;
  snprintf(cmd, sizeof cmd, "%s run %s %s --quiet -o %s/out > /dev/null 2>&1", exe, path, set, dir);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "run failed");
  snprintf(path, sizeof path, "%s/out/history.csv", dir);
  f = fopen(path, "r");
  CHECK(f != NULL, "no history");
  if (!f) return NAN;
  int col[5] = {-1, -1, -1, -1, -1}; /* bonds_broken, R_top, u_top, R_bottom, u_bottom */
  const char *names[5] = {"bonds_broken", "reaction_y_top", "load_disp_y_top", "reaction_y_bottom",
                          "load_disp_y_bottom"};
  if (fgets(line, sizeof line, f)) {
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c)
      for (int k = 0; k < 5; ++k)
        if (!strcmp(tok, names[k])) col[k] = c;
  }
  int rows = 1; /* row 0: the unloaded state */
  while (rows < MAXR && fgets(line, sizeof line, f)) {
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c) {
      if (c == col[0]) broken[rows] = atol(tok);
      if (c == col[1]) R[0][rows] = atof(tok);
      if (c == col[2]) U[0][rows] = atof(tok);
      if (c == col[3]) R[1][rows] = atof(tok);
      if (c == col[4]) U[1][rows] = atof(tok);
    }
    ++rows;
  }
  fclose(f);
  CHECK(rows == 101, "rows %d", rows);
  static double W[MAXR];
  for (int r = 1; r < rows; ++r) {
    W[r] = W[r - 1];
    for (int a = 0; a < 2; ++a) W[r] += 0.5 * (R[a][r - 1] + R[a][r]) * (U[a][r] - U[a][r - 1]);
  }
  int first = 0;
  for (int r = 1; r < rows && !first; ++r)
    if (broken[r] > 0) first = r;
  CHECK(first > 0 && first + 20 < rows, "crack growth from step %d", first);
  int a = first + 5, b = rows - 1;
  double Ua = 0.5 * (R[0][a] * U[0][a] + R[1][a] * U[1][a]);
  double Ub = 0.5 * (R[0][b] * U[0][b] + R[1][b] * U[1][b]);
  double D = (W[b] - Ub) - (W[a] - Ua);
  long nb = 0;
  for (int r = a + 1; r <= b; ++r) nb += broken[r];
  double da = nb / per_m, G = da > 0 ? D / da : 0;
  printf("m = %s, surface_correction %s: crack growth %.2f mm over steps %d..%d, dissipated %.5g J/m, G = %.4f J/m^2 "
         "(G0 = 1)\n",
         ratio, correction, 1e3 * da, a, b, D, G);
  CHECK(da > 0.010, "the crack grew only %g m", da);
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return G;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  double g3 = dcb(argv[1], "3.05", "none"), g4 = dcb(argv[1], "4.015", "none");
  double c3 = dcb(argv[1], "3.05", "moments"), c4 = dcb(argv[1], "4.015", "moments");
  /* the surface correction, its weights frozen at the reference configuration (surface.h):
   * the pre-crack's faces are corrected, the faces that breakage opens are not, and the
   * dissipation per unit crack stays the uncorrected one (measured 1.215 / 1.067 against
   * 1.219 / 1.079) */
  FILE *rep = report_open("dcb"); /* G/G0 against the horizon ratio, and the asserted bands */
  if (rep) {
    fprintf(rep, "none,3.05,%.6g\nnone,4.015,%.6g\nmoments,3.05,%.6g\nmoments,4.015,%.6g\n", g3, g4, c3, c4);
    fprintf(rep, "band low,3.05,1.0\nband low,4.015,0.85\nband high,3.05,1.3\nband high,4.015,1.15\n");
    fprintf(rep, "G0,3,1\nG0,4.1,1\n");
    fclose(rep);
  }
  CHECK(fabs(c3 - g3) <= 0.05 * g3 && fabs(c4 - g4) <= 0.05 * g4,
        "the correction moves G: %g vs %g (m = 3.05), %g vs %g (m = 4)", c3, g3, c4, g4);
  CHECK(g3 >= 1.0 && g3 <= 1.3, "G / G0 = %g at m = 3.05", g3);
  CHECK(g4 >= 0.85 && g4 <= 1.15, "G / G0 = %g at m = 4", g4);
  CHECK(g4 < g3, "no m-convergence: %g (m = 4) vs %g (m = 3.05)", g4, g3);
  return check_status("t404-fracture-energy");
}
