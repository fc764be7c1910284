/*
 * t410-cascade-tolerance — re-solves between breakages at a loose tolerance break the same
 * bonds as re-solves to the full one (argv[1] is the executable).
 *
 * The scene: the dry wing crack at 2 mm with the recommended adaptive steps (first step
 * 5 s, max_step 200 s, approach 0.5, bonds_per_step 400) to 3000 s: its crack grows through
 * a snap-back, 2,224 directed bonds in 112 re-solves.  It runs twice: with the default
 * solver.cascade_tolerance (1e-4) and with it equal to solver.tolerance (1e-8), which solves
 * every re-solve to the full tolerance (the behaviour before the key).
 *
 * What must hold, and why:
 *  - the same steps, and in every step the same count of bonds broken and of re-solves:
 *    the loose re-solves only decide which bonds break next, and the last of each step is
 *    finished to 1e-8 and checked again, so a bond can break on a loose state only when its
 *    stretch is within that state's error of the limit.  Counts, so compared exactly;
 *  - the step sizes within 1 %: both runs' accepted states agree to the Newton tolerance,
 *    but `approach` divides the margin to the limit by its rate, which magnifies that
 *    difference (measured: 0.12 % at most);
 *  - the reaction curve within 1e-4 of its peak (measured 1.7e-6: the 1e-8 residual test
 *    and the step sizes above);
 *  - fewer Newton iterations in all with the default (measured 204 against 274): the point
 *    of the key.  A count, not a timing.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "test_files.h"

#define MAXR 4096
static const char *exe;
static char root[] = "/tmp/periporo-t410-XXXXXX";

static int run(const char *out, const char *extra) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/oblique_crack_2d.yaml -o %s/%s --quiet --set output.pictures=false "
           "--set discretization.spacing=2mm --set physics.flow=false --set time.step=5s "
           "--set time.max_step=200s --set time.approach=0.5 --set time.bonds_per_step=400 %s "
           "> /dev/null 2> %s/%s.err",
           exe, root, out, extra, root, out);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000;
}

typedef struct {
  int n;
  double dt[MAXR], newton[MAXR], resolves[MAXR], broken[MAXR], reaction[MAXR];
} hist;

static int load(const char *out, hist *h) {
  char path[700];
  snprintf(path, sizeof path, "%s/%s/history.csv", root, out);
  h->n = csv_column(path, "dt", h->dt, MAXR);
  const int n1 = csv_column(path, "newton_mech", h->newton, MAXR);
  const int n2 = csv_column(path, "resolves", h->resolves, MAXR);
  const int n3 = csv_column(path, "bonds_broken", h->broken, MAXR);
  const int n4 = csv_column(path, "reaction_y", h->reaction, MAXR);
  return h->n > 0 && n1 == h->n && n2 == h->n && n3 == h->n && n4 == h->n;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s PERIPORO_EXE\n", argv[0]);
    return 2;
  }
  exe = argv[1];
  if (!mkdtemp(root)) return 2;
  static hist a, b;
  CHECK_EQ(run("loose", ""), 0);
  CHECK_EQ(run("tight", "--set solver.cascade_tolerance=1e-8"), 0);
  CHECK(load("loose", &a) && load("tight", &b), "history.csv missing or short");
  CHECK_EQ(a.n, b.n);
  int same = a.n == b.n, worst_dt = 0;
  double dtrel = 0, rdiff = 0, rmax = 0, ia = 0, ib = 0, resolves = 0, bonds = 0;
  for (int k = 0; same && k < a.n; ++k) {
    if (a.broken[k] != b.broken[k] || a.resolves[k] != b.resolves[k]) {
      CHECK(0, "step %d: %g bonds in %g re-solves against %g in %g", k + 1, a.broken[k],
            a.resolves[k], b.broken[k], b.resolves[k]);
      same = 0;
    }
    const double e = fabs(a.dt[k] - b.dt[k]) / b.dt[k];
    if (e > dtrel) dtrel = e, worst_dt = k + 1;
    rdiff = fmax(rdiff, fabs(a.reaction[k] - b.reaction[k]));
    rmax = fmax(rmax, fabs(b.reaction[k]));
    ia += a.newton[k], ib += b.newton[k];
    resolves += b.resolves[k], bonds += b.broken[k];
  }
  CHECK(resolves >= 50 && bonds >= 1000, "the scene must cascade: %g bonds in %g re-solves",
        bonds, resolves);
  CHECK(dtrel <= 1e-2, "step %d: dt differs by %g", worst_dt, dtrel);
  CHECK(rdiff <= 1e-4 * rmax, "reaction differs by %g of %g", rdiff, rmax);
  CHECK(ia < ib, "Newton iterations %g (cascade tolerance 1e-4) against %g (1e-8)", ia, ib);
  printf("%d steps, %g bonds in %g re-solves in both; Newton iterations %g against %g; dt "
         "within %.2g, reaction within %.2g of its peak\n",
         a.n, bonds, resolves, ia, ib, dtrel, rdiff / fmax(rmax, 1e-300));
  if (check_failures_ == 0) {
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf %s", root);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  }
  return check_status("t410-cascade-tolerance");
}
