/*
 * t508-wing-tips — the paper's wing-crack scene, coarse, to its cracking: the crack grows
 * from the pre-crack's tips.
 *
 * inputs/oblique_crack_2d.yaml at Δ = 2 mm (4,970 points) with 5 s steps to t = 2200 s
 * (breakage starts near 1,565 s), dry as shipped, outputs at 1600 s and 2200 s.  The scene's
 * probes sit 3.6 mm beyond each tip on the pre-crack's line (tip_left, tip_right), 44 mm
 * above and below the centre (above, below) and just outside the lower grip's unbreakable
 * zone (grip_low).  Asserted (damage is the fraction of a point's bond volume lost):
 *  - bonds broke (history.csv);
 *  - at 2200 s both tip probes are damaged, ζ ≥ 0.25 (a crack running through a point takes
 *    about a third of its family at this horizon: measured 0.36);
 *  - at both times the probes above, below and by the grip are intact, ζ = 0 (the crack did
 *    not start from the grips or wander across the specimen).  At Δ = 3 mm the lattice cracks
 *    at the grip first and this check fails: the scene needs Δ ≤ 2 mm, as README says.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "test_files.h"

static double probe(const char *csv, double t, const char *name) {
  char pat[128];
  const char *q = csv;
  double v = NAN;
  snprintf(pat, sizeof pat, ",%s,", name);
  while ((q = strstr(q, pat)) != NULL) {
    const char *ls = q;
    while (ls > csv && ls[-1] != '\n') --ls;
    if (fabs(atof(ls) - t) < 1e-6) {
      /* time,probe,x,y,p,suction,S_r,u_x,u_y,damage: the 10th field */
      const char *f = ls;
      for (int k = 0; k < 9 && f; ++k) f = strchr(f, ','), f = f ? f + 1 : NULL;
      if (f) v = atof(f);
    }
    q += strlen(pat);
  }
  return v;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t508-XXXXXX", cmd[4096], path[1200];
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/oblique_crack_2d.yaml --quiet -o %s/out --set discretization.spacing=2mm "
           "--set time.step=5s --set time.end=2200s --set 'output.times=[1600 s, 2200 s]' "
           "--set output.pictures=false > %s/log 2>&1",
           argv[1], dir, dir);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "run failed (see %s/log)", dir);
  snprintf(path, sizeof path, "%s/out/probes.csv", dir);
  char *csv = slurp(path, NULL);
  CHECK(csv != NULL, "no probes.csv");
  snprintf(path, sizeof path, "%s/out/summary.json", dir);
  char *sum = slurp(path, NULL);
  const char *bb = sum ? strstr(sum, "\"bonds_broken\":") : NULL;
  const double broken = bb ? atof(bb + strlen("\"bonds_broken\":")) : NAN;
  printf("bonds broken %g\n", broken);
  CHECK(broken > 0, "no bond broke");
  if (csv) {
    const char *tips[] = {"tip_left", "tip_right"}, *away[] = {"above", "below", "grip_low"};
    for (int k = 0; k < 2; ++k) {
      const double z = probe(csv, 2200, tips[k]);
      printf("2200 s: %s damage %.3f\n", tips[k], z);
      CHECK(z >= 0.25, "%s not damaged at 2200 s: %g", tips[k], z);
    }
    const double ts[] = {1600, 2200};
    for (int t = 0; t < 2; ++t)
      for (int k = 0; k < 3; ++k) {
        const double z = probe(csv, ts[t], away[k]);
        printf("%g s: %s damage %.3f\n", ts[t], away[k], z);
        CHECK(z == 0.0, "%s damaged at %g s: %g", away[k], ts[t], z);
      }
  }
  free(csv);
  free(sum);
  if (!check_failures_) {
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  }
  return check_status("t508-wing-tips");
}
