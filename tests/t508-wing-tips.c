/*
 * t508-wing-tips — the paper's wing-crack scene as shipped (pore water on), coarse, run to
 * completion: the crack grows from the pre-crack's tips between the paper's snapshots.
 *
 * inputs/oblique_crack_2d.yaml at Δ = 2 mm (5,041 points; its fracture energy gives
 * s_cr = 6.0e-4 there, its 0.1 mm jitter is 0.05Δ) with 5 s steps to the scene's end,
 * 3000 s, outputs at the paper's first two snapshots (u = 0.021 and 0.025 mm: 2100 s, 2500 s) and at the end.  The scene's
 * probes sit 3.6 mm beyond each tip on the pre-crack's line (tip_left, tip_right), 44 mm
 * above and below the centre (above, below) and just outside the lower grip's unbreakable
 * zone (grip_low).  Asserted (damage is the fraction of a point's bond volume lost):
 *  - the run ends at 3000 s and bonds broke (summary.json);
 *  - at 2100 s neither tip probe is cracked through, ζ < 0.25 (measured 0 and 0: the
 *    first bonds break at the tips from 1,666 s with the scene's 0.5 s steps), at 2500 s
 *    both are, ζ ≥ 0.25 (a crack running through a point takes about a third of its family
 *    at this horizon: measured 0.44 and 0.39): the crack grew at the tips between the two
 *    snapshots;
 *  - at all three times the probes above, below and by the grip are intact, ζ = 0 (the
 *    crack did not start from the grips or wander across the specimen).  At Δ = 3 mm the
 *    lattice cracks at the grip first: the scene needs Δ ≤ 2 mm, as README says;
 *  - the boundaries are impermeable, so the water mass stays what it was: the water balance
 *    closes to 1e-12 of the water mass (round-off of 600 steps).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "test_files.h"

/* Damage at probe point `name` at time t (the last field of its probes.csv row), NAN if none. */
static double probe(const char *csv, double t, const char *name) {
  double z = NAN;
  probe_samples(csv, t, name, 0, NULL, &z, 1);
  return z;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t508-XXXXXX", cmd[4096], path[1200];
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/oblique_crack_2d.yaml --quiet -o %s/out --set discretization.spacing=2mm "
           "--set time.step=5s --set 'output.times=[2100 s, 2500 s, 3000 s]' "
           "--set output.pictures=false > %s/log 2>&1",
           argv[1], dir, dir);
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "run failed (see %s/log)", dir);
  snprintf(path, sizeof path, "%s/out/probes.csv", dir);
  char *csv = slurp(path, NULL);
  CHECK(csv != NULL, "no probes.csv");
  snprintf(path, sizeof path, "%s/out/summary.json", dir);
  char *sum = slurp(path, NULL);
  const double broken = json_num(sum, "bonds_broken"), tend = json_num(sum, "t_end");
  const double water = json_num(sum, "water_mass"), balance = json_num(sum, "water_balance_error");
  printf("t_end %g s, bonds broken %g, water balance %.3g of %.6g kg/m\n", tend, broken, balance,
         water);
  CHECK(tend == 3000.0, "the run ended at %g s", tend);
  CHECK(broken > 0, "no bond broke");
  CHECK(water > 0 && fabs(balance) <= 1e-12 * water, "water balance %g of %g", balance, water);
  if (csv) {
    const char *tips[] = {"tip_left", "tip_right"}, *away[] = {"above", "below", "grip_low"};
    for (int k = 0; k < 2; ++k) {
      const double z0 = probe(csv, 2100, tips[k]), z1 = probe(csv, 2500, tips[k]);
      printf("%s damage %.3f at 2100 s, %.3f at 2500 s\n", tips[k], z0, z1);
      CHECK(z0 < 0.25, "%s already cracked through at 2100 s: %g", tips[k], z0);
      CHECK(z1 >= 0.25, "%s not damaged at 2500 s: %g", tips[k], z1);
    }
    const double ts[] = {2100, 2500, 3000};
    for (int t = 0; t < 3; ++t)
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
