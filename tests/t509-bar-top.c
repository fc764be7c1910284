/*
 * t509-bar-top — the paper's restrained desiccation bar, coarse, to its cracking: the bar
 * cracks from its top surface, and the damage then runs down.
 *
 * inputs/desiccation_bar_3d.yaml at Δ = 4 mm (3 soil layers, z = 2, 6, 10 mm, on the mould
 * floor's fixed layers) with adaptive steps (`time.pressure_change` 0.05, steps of 1 s to
 * 5 min, `bonds_per_step` 400) to t = 3000 s, snapshots every 10 s from 2500 s (the first
 * bonds break near 2,660–2,770 s at this spacing).  The scene's line probes sample the top
 * layer along the outer face (top_edge) and the long axis (top_axis), and the lowest soil
 * layer along the axis (bottom_axis), every 4 mm.  Asserted, with ζ a probe line's mean
 * damage (the fraction of a point's bond volume lost):
 *  - bonds break before 3000 s (history.csv);
 *  - top first: at the first snapshot with damage on any line, ζ(top_edge) > 0 and
 *    ζ(bottom_axis) ≤ ζ(top_edge) / 4 (measured: 0.0020 against 0.0133 at 2660 s; the step
 *    that breaks the first bonds runs a cascade down from the top before the snapshot);
 *  - then downward: at 3000 s ζ(bottom_axis) > 0.
 * Not asserted: the paper's "outer face first".  At the first damaged snapshot the outer
 * face's line and the axis's are damaged alike (0.0133 and 0.0124 in one run): printed only.
 * Letting the floor's bonds break (`--set boundary.base.unbreakable=0`) makes the base crack
 * first and fails the second check: bonds next to the floor break from 1,958 s, and at the
 * first damaged snapshot (2600 s) only the bottom line is damaged.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "test_files.h"

#define T0 2500.0  /* first snapshot, s */
#define DT 10.0    /* snapshot spacing, s */
#define NSNAP 51   /* snapshots: T0 … T0 + (NSNAP − 1) DT = 3000 s */

/* Mean damage of probe line `name` at time t (the last field of its probes.csv rows), or NAN
 * when the line has no sample then. */
static double line_mean(const char *csv, double t, const char *name) {
  double z[1024], sum = 0;
  const int cnt = probe_samples(csv, t, name, 0, NULL, z, 1024);
  for (int k = 0; k < cnt; ++k) sum += z[k];
  return cnt ? sum / cnt : NAN;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t509-XXXXXX", cmd[8192], times[2048], path[1200];
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  int at = snprintf(times, sizeof times, "[");
  for (int k = 0; k < NSNAP; ++k)
    at += snprintf(times + at, sizeof times - (size_t)at, "%s%g s", k ? ", " : "", T0 + k * DT);
  snprintf(times + at, sizeof times - (size_t)at, "]");
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/desiccation_bar_3d.yaml --quiet -o %s/out "
           "--set discretization.spacing=4mm --set time.end=3000s --set time.max_step=5min "
           "--set time.min_step=1s --set time.pressure_change=0.05 --set time.bonds_per_step=400 "
           "--set 'output.times=%s' --set output.pictures=false > %s/log 2>&1",
           argv[1], dir, times, dir);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "run failed (see %s/log)", dir);

  /* first step that broke bonds */
  snprintf(path, sizeof path, "%s/out/history.csv", dir);
  char *hist = slurp(path, NULL);
  CHECK(hist != NULL, "no history.csv");
  double t_break = NAN;
  for (const char *l = hist ? strchr(hist, '\n') : NULL; l && l[1]; l = strchr(l + 1, '\n')) {
    /* step,time,dt,newton_mech,newton_flow,resolves,bonds_broken,... */
    const char *f = l + 1;
    double t = NAN;
    for (int k = 0; k < 6 && f; ++k) {
      if (k == 1) t = atof(f);
      f = strchr(f, ','), f = f ? f + 1 : NULL;
    }
    if (f && atof(f) > 0) {
      t_break = t;
      break;
    }
  }
  printf("first bonds broke at %.1f s\n", t_break);
  CHECK(isfinite(t_break) && t_break < 3000, "no bond broke before 3000 s");

  snprintf(path, sizeof path, "%s/out/probes.csv", dir);
  char *csv = slurp(path, NULL);
  CHECK(csv != NULL, "no probes.csv");
  if (csv && isfinite(t_break)) {
    int first = -1;
    for (int k = 0; k < NSNAP && first < 0; ++k) {
      const double t = T0 + k * DT, e = line_mean(csv, t, "top_edge"),
                   a = line_mean(csv, t, "top_axis"), b = line_mean(csv, t, "bottom_axis");
      CHECK(isfinite(e) && isfinite(a) && isfinite(b), "probe lines missing at %g s", t);
      if (e > 0 || a > 0 || b > 0) first = k;
    }
    CHECK(first >= 0, "no damage on the probe lines by 3000 s");
    if (first >= 0) {
      const double t = T0 + first * DT, e = line_mean(csv, t, "top_edge"),
                   a = line_mean(csv, t, "top_axis"), b = line_mean(csv, t, "bottom_axis");
      printf("first damaged snapshot %.0f s: mean damage top_edge %.4f, top_axis %.4f, "
             "bottom_axis %.4f\n", t, e, a, b);
      CHECK(e > 0 && b <= 0.25 * e, "not top first: top_edge %g, bottom_axis %g", e, b);
    }
    const double e = line_mean(csv, 3000, "top_edge"), a = line_mean(csv, 3000, "top_axis"),
                 b = line_mean(csv, 3000, "bottom_axis");
    printf("3000 s: mean damage top_edge %.4f, top_axis %.4f, bottom_axis %.4f\n", e, a, b);
    CHECK(b > 0, "the damage did not reach the lowest layer by 3000 s");
  }
  free(csv);
  free(hist);
  if (!check_failures_) {
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  }
  return check_status("t509-bar-top");
}
