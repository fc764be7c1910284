/*
 * t904-adaptive — adaptive steps buy accuracy per step (argv[1] is the executable).
 *
 *  1. The dry wing crack at 3 mm (the scene with physics.flow=false) against a reference at
 *     fixed 0.5 s steps (6000 steps).
 *     Error: the L1-in-time difference of the reaction curve, relative to the reference's
 *     L1 (robust to the time of a load drop, unlike a pointwise norm).  A fixed 5 s step (600
 *     steps) reaches 1.7e-3.  The adaptive run (first step 5 s, max_step 200 s, approach
 *     0.5, bonds_per_step 400) must take fewer steps than that fixed run and reach an error
 *     at most a tenth of the fixed run's (measured: 270 steps, 1.2e-6 with the scene's
 *     fracture energy and jitter; 285 steps and 1.6e-6 on the exact lattice at 0.717 J/m^2,
 *     260 and 1.1e-6 at s_cr = 5e-4: the approach target lands steps on the breakage
 *     events).
 *  2. The drying column against fixed 2 s steps (1800 steps): pressure_change 0.05 with
 *     max_step 10 min must take at most 40 steps and keep the suction profile at 1 h within
 *     3e-5 of the reference's largest suction (measured 27 steps, 1.3e-5; fixed 120 s steps, 30
 *     of them, reach 1.4e-5: first order, the step follows the rate).
 *  3. The adaptive step sequence does not depend on the thread count (every measure is a
 *     maximum or a count): the dt column at 1 and 2 threads is identical, to the bit.
 *  4. time.max_step shorter than time.step is a located input error (exit 2).
 *  5. Unconstrained, the step doubles every step up to max_step: the drying column from
 *     0.3 s with pressure_change 1000 (never binding) and one output time at the end takes
 *     0.3, 0.6, 1.2, … 307.2, then 600 s steps, the last one shortened to land on 1 h (each
 *     step exactly twice the last, to 1e-9).  The step used to stay put whenever (t + dt) − t
 *     fell an ulp short of dt (0.3, 0.6, 0.6, 1.2, … here; on the bar at 4 mm it held the step
 *     at 3.9 s for a hundred steps): the controller took it for a step shortened to land on an
 *     output time.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"

static const char *exe;
static char root[] = "/tmp/periporo-t904-XXXXXX";

static int run(const char *out, const char *args) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "%s run %s -o %s/%s --quiet --set output.pictures=false > /dev/null 2> %s/%s.err",
           exe, args, root, out, root, out);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000;
}

#define MAXR 8192
typedef struct {
  int n;
  double t[MAXR], dt[MAXR], r[MAXR];
} hist;

static int load_history(const char *out, hist *h) {
  char path[700], line[8192];
  snprintf(path, sizeof path, "%s/%s/history.csv", root, out);
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  int col = -1, c = 0;
  if (fgets(line, sizeof line, f))
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c)
      if (!strcmp(tok, "reaction_y")) col = c;
  h->n = 0;
  while (h->n < MAXR && fgets(line, sizeof line, f)) {
    c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c) {
      if (c == 1) h->t[h->n] = atof(tok);
      if (c == 2) h->dt[h->n] = atof(tok);
      if (c == col) h->r[h->n] = atof(tok);
    }
    h->n++;
  }
  fclose(f);
  return h->n;
}

/* ∫|R − R_ref| dt / ∫|R_ref| dt over the reference's steps, R interpolated linearly. */
static double l1_error(const hist *ref, const hist *h) {
  double num = 0, den = 0;
  int j = 0;
  for (int k = 1; k < ref->n; ++k) {
    const double t = ref->t[k];
    while (j + 1 < h->n && h->t[j + 1] < t) ++j;
    double v;
    if (t <= h->t[0]) v = h->r[0] * t / h->t[0];
    else if (j + 1 >= h->n) v = h->r[h->n - 1];
    else v = h->r[j] + (t - h->t[j]) / (h->t[j + 1] - h->t[j]) * (h->r[j + 1] - h->r[j]);
    const double w = ref->t[k] - ref->t[k - 1];
    num += fabs(v - ref->r[k]) * w;
    den += fabs(ref->r[k]) * w;
  }
  return num / den;
}

/* The largest |suction − reference| at the last probe time, relative to the reference's largest. */
static double suction_error(const char *ref, const char *out) {
  double a[256], b[256];
  int na = 0, nb = 0;
  const char *names[2] = {ref, out};
  for (int q = 0; q < 2; ++q) {
    char path[700], line[4096], last[64] = "";
    snprintf(path, sizeof path, "%s/%s/probes.csv", root, names[q]);
    FILE *f = fopen(path, "r");
    if (!f) return INFINITY;
    double *v = q ? b : a;
    int *n = q ? &nb : &na;
    if (!fgets(line, sizeof line, f)) line[0] = '\0';
    while (fgets(line, sizeof line, f)) {
      char t[64];
      snprintf(t, sizeof t, "%.*s", (int)strcspn(line, ","), line);
      if (strcmp(t, last)) snprintf(last, sizeof last, "%s", t), *n = 0;
      char *c = line;
      for (int k = 0; k < 5 && c; ++k) c = strchr(c + 1, ',');
      if (c && *n < 256) v[(*n)++] = atof(c + 1);
    }
    fclose(f);
  }
  if (na != nb || na == 0) return INFINITY;
  double m = 0, e = 0;
  for (int k = 0; k < na; ++k) m = fmax(m, a[k]), e = fmax(e, fabs(a[k] - b[k]));
  return e / m;
}

int main(int argc, char **argv) {
  if (argc < 2) return fprintf(stderr, "usage: t904-adaptive PERIPORO\n"), 2;
  exe = argv[1];
  if (!mkdtemp(root)) return perror("mkdtemp"), 1;
  static hist ref, fixed, ad, ad1;

  /* 1. wing crack */
  const char *W = "../inputs/oblique_crack_2d.yaml --set discretization.spacing=3mm "
                  "--set physics.flow=false";
  const char *A = "--set time.step=5s --set time.max_step=200s --set time.approach=0.5 "
                  "--set time.bonds_per_step=400";
  char args[2048];
  snprintf(args, sizeof args, "%s --set time.step=0.5s", W);
  CHECK_EQ(run("wref", args), 0);
  snprintf(args, sizeof args, "%s --set time.step=5s", W);
  CHECK_EQ(run("wfixed", args), 0);
  snprintf(args, sizeof args, "%s %s --threads 2", W, A);
  CHECK_EQ(run("wad", args), 0);
  snprintf(args, sizeof args, "%s %s --threads 1", W, A);
  CHECK_EQ(run("wad1", args), 0);
  if (load_history("wref", &ref) && load_history("wfixed", &fixed) && load_history("wad", &ad) &&
      load_history("wad1", &ad1)) {
    double ef = l1_error(&ref, &fixed), ea = l1_error(&ref, &ad);
    printf("wing crack: fixed 5 s: %d steps, error %.3g; adaptive: %d steps, error %.3g\n",
           fixed.n, ef, ad.n, ea);
    CHECK(ad.n < fixed.n, "adaptive took %d steps, fixed %d", ad.n, fixed.n);
    CHECK(ea <= 0.1 * ef, "adaptive error %g against fixed %g", ea, ef);
    /* 3. the same steps at 1 and 2 threads */
    CHECK_EQ(ad1.n, ad.n);
    int same = ad1.n == ad.n;
    for (int k = 0; same && k < ad.n; ++k) same = ad1.dt[k] == ad.dt[k];
    CHECK(same, "the adaptive steps differ between 1 and 2 threads");
  } else {
    CHECK(0, "missing histories");
  }

  /* 2. drying column */
  const char *D = "../inputs/drying_column_1d.yaml";
  snprintf(args, sizeof args, "%s --set time.step=2s", D);
  CHECK_EQ(run("dref", args), 0);
  snprintf(args, sizeof args, "%s --set time.max_step=10min --set time.pressure_change=0.05", D);
  CHECK_EQ(run("dad", args), 0);
  static hist dh;
  if (load_history("dad", &dh)) {
    double e = suction_error("dref", "dad");
    printf("drying column: adaptive %d steps, suction error %.3g\n", dh.n, e);
    CHECK(dh.n <= 40, "%d steps", dh.n);
    CHECK(e <= 3e-5, "suction error %g", e);
  } else {
    CHECK(0, "missing drying history");
  }

  /* 5. unconstrained growth */
  snprintf(args, sizeof args,
           "%s --set time.step=0.3s --set time.max_step=10min --set time.pressure_change=1000 "
           "--set 'output.times=[1 hr]'", D);
  CHECK_EQ(run("grow", args), 0);
  static hist gh;
  if (load_history("grow", &gh) && gh.n > 13) {
    int ok = 1;
    for (int k = 0; k + 2 < gh.n; ++k) { /* the last step lands on the end */
      const double want = fmin(2 * gh.dt[k], 600.0);
      if (fabs(gh.dt[k + 1] - want) > 1e-9 * want) {
        printf("step %d: %.17g after %.17g (want %.17g)\n", k + 2, gh.dt[k + 1], gh.dt[k], want);
        ok = 0;
      }
    }
    printf("unconstrained growth: %d steps, first %.3g s, last full %.3g s\n", gh.n, gh.dt[0],
           gh.dt[gh.n - 2]);
    CHECK(ok, "the step did not double up to max_step");
    CHECK(fabs(gh.dt[0] - 0.3) < 1e-12 && fabs(gh.dt[gh.n - 2] - 600) < 1e-9, "first %g, last %g",
          gh.dt[0], gh.dt[gh.n - 2]);
  } else {
    CHECK(0, "missing growth history (%d rows)", gh.n);
  }

  /* 4. bad bounds */
  snprintf(args, sizeof args, "%s --set time.max_step=1s", D);
  CHECK_EQ(run("bad", args), 2);
  char path[700];
  snprintf(path, sizeof path, "%s/bad.err", root);
  FILE *f = fopen(path, "r");
  char line[1024] = "";
  if (f) {
    if (!fgets(line, sizeof line, f)) line[0] = '\0';
    fclose(f);
  }
  CHECK_CONTAINS(line, "time.max_step");
  CHECK_CONTAINS(line, "shorter than time.step");

  char cmd[800];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  return check_status("t904-adaptive");
}
