/*
 * t410-cascades — how a breakage cascade is solved (argv[1] is the executable): re-solves
 * between breakages at a loose tolerance break the same bonds as re-solves to the full one,
 * and a cascade is followed, not halved, where halving would go below time.min_step.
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
 *    difference (measured: 0.35 % at most; 0.12 % when CG solved to 1e-3, not 1e-2);
 *  - the reaction curve within 1e-4 of its peak (measured 3e-6: the 1e-8 residual test
 *    and the step sizes above);
 *  - fewer Newton iterations in all with the default (measured 289 against 365): the point
 *    of the key.  A count, not a timing.
 *
 * Second, a cascade in a step that halving would take below time.min_step is followed to
 * its end at once.  The same scene at fixed 5 s steps: with the default min_step (5 ms) the
 * snap-back's step is halved twice (two failed tries of 50 re-solves) before the cascade is
 * followed; with min_step = 5 s it is followed in its own step.  Both must snap back once,
 * in a step ending at the same time (measured: 2450 s in both), and break the same bonds in
 * all (2,284 in 128 re-solves in both; compared to 1 %: the halved path breaks them in
 * other steps); the second without a cut.
 *
 * Third, `solver.cascade: inside` (bonds checked after every Newton iteration of a cascade)
 * on the adaptive scene: its cascade is followed as one snap-back in a step that ends within
 * 1 ms of strict's (inside its 5 ms step), its peak reaction within 1 % of strict's, its Newton
 * iterations no more than strict's (measured 296 against 310), and its bonds within 10 % of
 * strict's.  Not the same bonds: a bond checked on a state one inexact iteration from
 * equilibrium can break where the converged state would have held it (measured 2,342
 * against 2,224, +5.3 %, in 543 steps against 386; strict itself gives 2,224 at
 * bonds_per_step 300, 400 and 500 and at cascade_tolerance 1e-5).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "report_data.h"
#include "test_files.h"

#define MAXR 4096
static const char *exe;
static char root[] = "/tmp/periporo-t410-XXXXXX";

#define ADAPTIVE "--set time.max_step=200s --set time.approach=0.5 --set time.bonds_per_step=400 "

static int run(const char *out, const char *extra) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/oblique_crack_2d.yaml -o %s/%s --quiet --set output.pictures=false "
           "--set discretization.spacing=2mm --set physics.flow=false --set time.step=5s %s "
           "> /dev/null 2> %s/%s.err",
           exe, root, out, extra, root, out);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000;
}

typedef struct {
  int n;
  double t[MAXR], dt[MAXR], newton[MAXR], resolves[MAXR], broken[MAXR], reaction[MAXR];
} hist;

static int load(const char *out, hist *h) {
  char path[700];
  snprintf(path, sizeof path, "%s/%s/history.csv", root, out);
  h->n = csv_column(path, "dt", h->dt, MAXR);
  const int n0 = csv_column(path, "time", h->t, MAXR);
  const int n1 = csv_column(path, "newton_mech", h->newton, MAXR);
  const int n2 = csv_column(path, "resolves", h->resolves, MAXR);
  const int n3 = csv_column(path, "bonds_broken", h->broken, MAXR);
  const int n4 = csv_column(path, "reaction_y", h->reaction, MAXR);
  return h->n > 0 && n0 == h->n && n1 == h->n && n2 == h->n && n3 == h->n && n4 == h->n;
}

/* the step of a history with the most re-solves (the snap-back's), its end time in *t */
static double most_resolves(const hist *h, double *t) {
  int at = 0;
  for (int k = 1; k < h->n; ++k)
    if (h->resolves[k] > h->resolves[at]) at = k;
  *t = h->t[at];
  return h->resolves[at];
}

static double summary(const char *out, const char *key) {
  char path[700];
  snprintf(path, sizeof path, "%s/%s/summary.json", root, out);
  char *js = slurp(path, NULL);
  const double v = json_num(js, key);
  free(js);
  return v;
}

static void follow_below_min_step(void) {
  static hist a, b;
  CHECK_EQ(run("halved", ""), 0);
  CHECK_EQ(run("followed", "--set time.min_step=5s"), 0);
  CHECK(load("halved", &a) && load("followed", &b), "history.csv missing or short");
  CHECK(summary("halved", "step_cuts") >= 1, "the halved run made %g cuts",
        summary("halved", "step_cuts"));
  CHECK_EQ(summary("followed", "step_cuts"), 0);
  CHECK_EQ(summary("halved", "snapbacks"), 1);
  CHECK_EQ(summary("followed", "snapbacks"), 1);
  double ta = 0, tb = 0;
  const double ra = most_resolves(&a, &ta), rb = most_resolves(&b, &tb);
  CHECK(fabs(ta - tb) < 1e-6 && ra > 50 && rb > 50,
        "snap-backs at %g s (%g re-solves) and %g s (%g)", ta, ra, tb, rb);
  const double ba = summary("halved", "bonds_broken"), bb = summary("followed", "bonds_broken");
  CHECK(fabs(ba - bb) <= 0.01 * ba, "bonds broken %g against %g", ba, bb);
  printf("snap-back at %g s in both (%g and %g re-solves), %g and %g bonds; %g cuts against "
         "none\n", ta, ra, rb, ba, bb, summary("halved", "step_cuts"));
}

/* The inside mode against strict's run `a` of the adaptive scene. */
static void inside_mode(const hist *a, double strict_bonds) {
  static hist c;
  CHECK_EQ(run("inside", ADAPTIVE "--set solver.cascade=inside"), 0);
  CHECK(load("inside", &c), "history.csv of the inside run missing or short");
  CHECK_EQ(summary("inside", "snapbacks"), 1);
  double ta = 0, tc = 0, pa = 0, pc = 0;
  most_resolves(a, &ta);
  most_resolves(&c, &tc);
  for (int k = 0; k < a->n; ++k) pa = fmax(pa, fabs(a->reaction[k]));
  for (int k = 0; k < c.n; ++k) pc = fmax(pc, fabs(c.reaction[k]));
  const double bc = summary("inside", "bonds_broken"), na = summary("loose", "newton_iterations"),
               nc = summary("inside", "newton_iterations");
  /* the steps before it differ (the approach target divides by the stretch rate), so its
   * time agrees to well within its 5 ms step (measured 5.4e-5 s apart), not to the bit */
  CHECK(fabs(ta - tc) < 1e-3, "snap-back at %.9g s (strict) and %.9g s (inside)", ta, tc);
  CHECK(fabs(pc - pa) <= 1e-2 * pa, "peak reaction %g (inside) against %g", pc, pa);
  CHECK(nc <= na, "Newton iterations %g (inside) against %g (strict)", nc, na);
  CHECK(fabs(bc - strict_bonds) <= 0.1 * strict_bonds, "bonds %g (inside) against %g", bc,
        strict_bonds);
  printf("inside: snap-back at %g s as strict, %g bonds against %g, Newton iterations %g "
         "against %g, %d steps against %d\n", tc, bc, strict_bonds, nc, na, c.n, a->n);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s PERIPORO_EXE\n", argv[0]);
    return 2;
  }
  exe = argv[1];
  if (!mkdtemp(root)) return 2;
  static hist a, b;
  CHECK_EQ(run("loose", ADAPTIVE), 0);
  CHECK_EQ(run("tight", ADAPTIVE "--set solver.cascade_tolerance=1e-8"), 0);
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
  FILE *rep = report_open("wing_reaction"); /* the reaction (kN/m) against time, both runs */
  const int every = a.n / 250 + 1; /* the plotter takes 256 points a curve */
  for (int k = 0; rep && k < a.n; k += every)
    fprintf(rep, "cascade_tolerance 1e-4,%.6g,%.6g\n", a.t[k], -1e-3 * a.reaction[k]);
  for (int k = 0; rep && k < b.n; k += every)
    fprintf(rep, "cascade_tolerance 1e-8,%.6g,%.6g\n", b.t[k], -1e-3 * b.reaction[k]);
  if (rep) fclose(rep);
  CHECK(ia < ib, "Newton iterations %g (cascade tolerance 1e-4) against %g (1e-8)", ia, ib);
  printf("%d steps, %g bonds in %g re-solves in both; Newton iterations %g against %g; dt "
         "within %.2g, reaction within %.2g of its peak\n",
         a.n, bonds, resolves, ia, ib, dtrel, rdiff / fmax(rmax, 1e-300));
  follow_below_min_step();
  inside_mode(&a, bonds);
  if (check_failures_ == 0) {
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf %s", root);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  }
  return check_status("t410-cascades");
}
