/*
 * t511-wing-direction — on a jittered lattice the wing crack turns towards the diagonal
 * opposite to the loading one, as the paper observes (argv[1] is the executable).
 *
 * inputs/oblique_crack_2d.yaml at Δ = 1.5 mm with the jitter at a tenth of the spacing
 * (0.15 mm), dry (the direction is the solid's: at 1 mm the wet and the dry runs turn
 * alike) and with the adaptive steps of profiling/README.md's speed-against-error table, to 3000 s.
 * Two vertical probe lines, x = 30 mm (left of the pre-crack, whose tips are at 55.6 and
 * 85.6 mm on y = 70.6 mm) and x = 110 mm (right of it), 95 points each.  The crack crosses a
 * line where its damage peaks.  Asserted at 3000 s:
 *  - both lines are crossed: peak ζ ≥ 0.25 (as in t508: a crack running through a point
 *    takes about a third of its family; the line's nearest points need not be the crack's
 *    core, measured 0.50 and 0.39; intact points have ζ = 0);
 *  - the right branch has fallen at least 25° from the right tip: y_peak ≤ 70.6 mm −
 *    tan 25° × 24.4 mm = 59.2 mm (measured 50.1 mm: 40°);
 *  - the left branch has risen at least 12° from the left tip: y_peak ≥ 70.6 mm +
 *    tan 12° × 25.6 mm = 76.0 mm (measured 81.8 mm: 24°; the branch flattens near the edge).
 * The exact lattice (`--set discretization.jitter=0`) fails both: its crack runs along the
 * pre-crack's line, the lattice's axis (the same run crosses the lines at y = 72.8 and
 * 68.3 mm: 5° and 6°).  About 80 s on 2 threads.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "test_files.h"

#define NLINE 95
#define DEG (3.14159265358979323846 / 180.0)

/* y (m) of the peak damage on probe line `name` at 3000 s, the peak in *zmax; NAN if none. */
static double crossing(const char *csv, const char *name, double *zmax) {
  double y[NLINE], z[NLINE];
  const int n = probe_samples(csv, 3000.0, name, 3, y, z, NLINE);
  int at = -1;
  for (int k = 0; k < n; ++k)
    if (at < 0 || z[k] > z[at]) at = k;
  *zmax = at >= 0 ? z[at] : NAN;
  return at >= 0 ? y[at] : NAN;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t511-XXXXXX", cmd[4096], path[1200];
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/oblique_crack_2d.yaml --quiet -o %s/out "
           "--set discretization.spacing=1.5mm --set discretization.jitter=0.15mm "
           "--set physics.flow=false --set time.step=5s --set time.max_step=200s "
           "--set time.approach=0.5 --set time.bonds_per_step=400 --set 'output.times=[3000 s]' "
           "--set output.pictures=false "
           "--set 'probes.left_line={line: {from: [30 mm, 0 mm], to: [30 mm, 141 mm], points: %d}}' "
           "--set 'probes.right_line={line: {from: [110 mm, 0 mm], to: [110 mm, 141 mm], points: %d}}' "
           "> %s/log 2>&1",
           argv[1], dir, NLINE, NLINE, dir);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "run failed (see %s/log)", dir);
  snprintf(path, sizeof path, "%s/out/probes.csv", dir);
  char *csv = slurp(path, NULL);
  CHECK(csv != NULL, "no probes.csv");
  if (csv) {
    double zl, zr;
    const double yl = crossing(csv, "left_line", &zl), yr = crossing(csv, "right_line", &zr);
    const double tip = 70.6e-3;
    printf("left branch crosses x = 30 mm at y = %.1f mm (peak damage %.2f): %.0f deg from the "
           "tip\n", yl * 1e3, zl, atan((yl - tip) / 25.6e-3) / DEG);
    printf("right branch crosses x = 110 mm at y = %.1f mm (peak damage %.2f): %.0f deg from "
           "the tip\n", yr * 1e3, zr, atan((tip - yr) / 24.4e-3) / DEG);
    CHECK(zl >= 0.25 && zr >= 0.25, "a line is not crossed by the crack (peaks %g, %g)", zl, zr);
    CHECK(yr <= tip - tan(25 * DEG) * 24.4e-3, "the right branch at y = %g mm has not "
          "turned 25 degrees towards the opposite diagonal", yr * 1e3);
    CHECK(yl >= tip + tan(12 * DEG) * 25.6e-3, "the left branch at y = %g mm has not "
          "turned 12 degrees towards the opposite diagonal", yl * 1e3);
  }
  free(csv);
  if (!check_failures_) {
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  }
  return check_status("t511-wing-direction");
}
