/*
 * t506-terzaghi — the coupled step against Terzaghi's consolidation, over step sizes.
 *
 * The shipped scene (saturated column 0.1 m tall, 40 mm wide, Δ = 2.5 mm, 10 kPa applied
 * suddenly on top, drained top, impermeable base, oedometric) against the analytic series
 * p(z, t) = Σ 2 p0/M sin(M z/h) exp(−M² c_v t/h²), M = π(2m+1)/2, z the depth, c_v =
 * k_w (K + 4μ/3)/(ρ_w g), evaluated here from the scene's values (not from periporo).
 * Error e = max over the 40 probe points along the middle of |p − p_exact| / p0 at
 * T = c_v t/h² = 0.1, 0.5, 1 (t = 22.2, 111, 222 s).
 *
 * Asserted:
 *  - default coupling (fixed_stress) at Δt = 0.1, 1 and 11.1 s (Δt c_v/h² = 4.5e-4 to 5e-2):
 *    every run completes; e ≤ 0.10 at T = 0.1 and e ≤ 0.06 at T = 0.5 and 1.  The bound is
 *    the lattice's, not the step's: at Δt → 0 the T = 0.1 error is 6–7 % (the steep early
 *    profile under the drained top spans two horizons there, and the top layers are surface
 *    skin), and the same bound holds at every step: the split is stable (measured 0.062–0.086,
 *    0.022–0.049, 0.006–0.022);
 *  - the splitting error, against the Δt = 0.1 s run of the same scene at T = 0.1, falls as
 *    the step shrinks from 11.1 s to 1 s (the observed order is printed);
 *  - `solver.coupling: paper` beside it: accurate at the small step (e ≤ 0.10 at T = 0.1,
 *    Δt = 0.1 s; measured 0.085) and off at the large one (e > 0.3 at T = 0.1, Δt = 11.1 s;
 *    measured 0.94: the explicit predictor carries Δt Q_n/χ, which MODEL.md says drifts once
 *    Δt λ/χ ≫ 1);
 *  - `discretization.surface_correction: moments` at Δt = 1 s: closer to the series at each
 *    output time than the uncorrected run (measured 0.037 / 0.026 / 0.012 against 0.068 /
 *    0.046 / 0.020).  What is left is not the skin's constants: in the first step the
 *    undrained pressure already sits 14 % low two rows above the base (the stiff water turns
 *    the PD skin's unbalanced forces near the held base into pressure), a deficit that then
 *    spreads up the column.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "test_files.h"
#include "report_data.h"

#define NPROBE 40
#define NT 3
static const double T_OUT[NT] = {22.2, 111, 222};

typedef struct {
  int ok;
  double p[NT][NPROBE], y[NT][NPROBE];
  int n[NT];
} result;

static const double K = 2.2e6, MU = 1.67e6, KW = 1e-7, RHOW = 1000, G = 9.81, H = 0.1, P0 = 1e4;

static double exact(double y, double t) {
  const double cv = KW * (K + 4 * MU / 3) / (RHOW * G), z = H - y;
  double s = 0;
  for (int m = 0; m < 400; ++m) {
    const double M = 3.14159265358979323846 * (2 * m + 1) / 2;
    s += 2 * P0 / M * sin(M * z / H) * exp(-M * M * cv * t / (H * H));
  }
  return s;
}

static const char *extra = ""; /* more --set options for the next runs */

static result run(const char *exe, const char *dir, const char *coupling, const char *step,
                  const char *end) {
  result r;
  memset(&r, 0, sizeof r);
  char cmd[4096], path[1200];
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/terzaghi_1d.yaml --quiet -o %s --set solver.coupling=%s "
           "--set time.step=%s --set time.end=%s %s %s > %s.log 2>&1",
           exe, dir, coupling, step, end,
           strcmp(end, "22.2s") == 0 ? "--set 'output.times=[22.2 s]'" : "", extra, dir);
  int st = system(cmd);
  r.ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
  if (!r.ok) return r;
  snprintf(path, sizeof path, "%s/probes.csv", dir);
  char *csv = slurp(path, NULL);
  if (!csv) {
    r.ok = 0;
    return r;
  }
  /* time,probe,x,y,p,... */
  for (char *line = strtok(csv, "\n"); line; line = strtok(NULL, "\n")) {
    double t, x, y, p;
    char name[64];
    if (sscanf(line, "%lf,%63[^,],%lf,%lf,%lf", &t, name, &x, &y, &p) != 5) continue;
    for (int k = 0; k < NT; ++k)
      if (fabs(t - T_OUT[k]) < 1e-6 && r.n[k] < NPROBE) r.y[k][r.n[k]] = y, r.p[k][r.n[k]++] = p;
  }
  free(csv);
  return r;
}

/* max |p − p_exact| / p0 at output k (NAN when missing) */
static double err_exact(const result *r, int k) {
  if (!r->ok || r->n[k] != NPROBE) return NAN;
  double e = 0;
  for (int i = 0; i < NPROBE; ++i) e = fmax(e, fabs(r->p[k][i] - exact(r->y[k][i], T_OUT[k])));
  return e / P0;
}

static double err_between(const result *a, const result *b, int k) {
  if (!a->ok || !b->ok || a->n[k] != NPROBE || b->n[k] != NPROBE) return NAN;
  double e = 0;
  for (int i = 0; i < NPROBE; ++i) e = fmax(e, fabs(a->p[k][i] - b->p[k][i]));
  return e / P0;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char root[] = "/tmp/periporo-t506-XXXXXX", dir[1200];
  CHECK(mkdtemp(root) != NULL, "mkdtemp");
  const char *steps[] = {"0.1s", "1s", "11.1s"};
  result fs[3], pa[3];
  for (int s = 0; s < 3; ++s) {
    const char *end = s == 0 ? "22.2s" : "222s"; /* the small step only to T = 0.1 */
    snprintf(dir, sizeof dir, "%s/fs-%s", root, steps[s]);
    fs[s] = run(argv[1], dir, "fixed_stress", steps[s], end);
    snprintf(dir, sizeof dir, "%s/paper-%s", root, steps[s]);
    pa[s] = run(argv[1], dir, "paper", steps[s], end);
    CHECK(fs[s].ok, "fixed_stress at %s did not complete", steps[s]);
    printf("dt = %-6s fixed_stress e(T=0.1, 0.5, 1) = %.4f %.4f %.4f   paper = %.4f %.4f %.4f\n",
           steps[s], err_exact(&fs[s], 0), err_exact(&fs[s], 1), err_exact(&fs[s], 2),
           err_exact(&pa[s], 0), err_exact(&pa[s], 1), err_exact(&pa[s], 2));
    CHECK(err_exact(&fs[s], 0) <= 0.10, "fixed_stress, dt %s: T = 0.1 error %g", steps[s],
          err_exact(&fs[s], 0));
    if (s > 0)
      for (int k = 1; k < NT; ++k)
        CHECK(err_exact(&fs[s], k) <= 0.06, "fixed_stress, dt %s: error %g at t = %g s", steps[s],
              err_exact(&fs[s], k), T_OUT[k]);
  }
  /* splitting error against the fine step of the same scene */
  const double e1 = err_between(&fs[1], &fs[0], 0), e11 = err_between(&fs[2], &fs[0], 0);
  printf("fixed_stress against dt = 0.1 s at T = 0.1: %.4g (dt = 1 s), %.4g (dt = 11.1 s): order %.2f\n",
         e1, e11, log(e11 / e1) / log(11.1));
  CHECK(e1 < e11, "the splitting error does not fall with the step: %g (1 s) vs %g (11.1 s)", e1, e11);
  /* the paper's coupling beside it */
  CHECK(pa[0].ok && err_exact(&pa[0], 0) <= 0.10, "paper at 0.1 s: error %g", err_exact(&pa[0], 0));
  CHECK(!pa[2].ok || err_exact(&pa[2], 0) > 0.3, "paper at 11.1 s is accurate (%g): the test's premise",
        err_exact(&pa[2], 0));
  /* the surface correction at 1 s: closer to the series at every output */
  extra = "--set discretization.surface_correction=moments";
  snprintf(dir, sizeof dir, "%s/moments-1s", root);
  const result mo = run(argv[1], dir, "fixed_stress", "1s", "222s");
  CHECK(mo.ok, "the corrected run did not complete");
  printf("dt = 1s     surface_correction moments e(T=0.1, 0.5, 1) = %.4f %.4f %.4f (none: %.4f %.4f "
         "%.4f)\n", err_exact(&mo, 0), err_exact(&mo, 1), err_exact(&mo, 2), err_exact(&fs[1], 0),
         err_exact(&fs[1], 1), err_exact(&fs[1], 2));
  for (int k = 0; k < NT; ++k)
    CHECK(err_exact(&mo, k) < err_exact(&fs[1], k), "corrected: error %g at t = %g s, none %g",
          err_exact(&mo, k), T_OUT[k], err_exact(&fs[1], k));
  FILE *rep = report_open("terzaghi");
  static const char *const TN[NT] = {"T = 0.1", "T = 0.5", "T = 1"};
  for (int k = 0; rep && k < NT; ++k) {
    if (fs[1].n[k] != NPROBE || mo.n[k] != NPROBE) continue;
    for (int i = 0; i < NPROBE; ++i)
      fprintf(rep, "%s series,%.6g,%.6g\n", TN[k], 1e3 * fs[1].y[k][i], exact(fs[1].y[k][i], T_OUT[k]) / P0);
    for (int i = 0; i < NPROBE; ++i)
      fprintf(rep, "%s none,%.6g,%.6g\n", TN[k], 1e3 * fs[1].y[k][i], fs[1].p[k][i] / P0);
    for (int i = 0; i < NPROBE; ++i)
      fprintf(rep, "%s moments,%.6g,%.6g\n", TN[k], 1e3 * mo.y[k][i], mo.p[k][i] / P0);
  }
  if (rep) fclose(rep);
  /* the asserted quantity: (p − p_exact)/p0 along the column, with the bounds */
  rep = report_open("terzaghi_error");
  for (int k = 0; rep && k < NT; ++k) {
    if (fs[1].n[k] != NPROBE || mo.n[k] != NPROBE) continue;
    for (int i = 0; i < NPROBE; ++i)
      fprintf(rep, "%s none,%.6g,%.6g\n", TN[k], 1e3 * fs[1].y[k][i],
              (fs[1].p[k][i] - exact(fs[1].y[k][i], T_OUT[k])) / P0);
    for (int i = 0; i < NPROBE; ++i)
      fprintf(rep, "%s moments,%.6g,%.6g\n", TN[k], 1e3 * mo.y[k][i],
              (mo.p[k][i] - exact(mo.y[k][i], T_OUT[k])) / P0);
  }
  if (rep) {
    fprintf(rep, "bound T = 0.1,0,-0.10\nbound T = 0.1,100,-0.10\n");
    fprintf(rep, "bound T >= 0.5,0,-0.06\nbound T >= 0.5,100,-0.06\n");
    fclose(rep);
  }
  if (!check_failures_) {
    snprintf(dir, sizeof dir, "rm -rf '%s'", root);
    if (system(dir) != 0) fprintf(stderr, "could not remove %s\n", root);
  }
  return check_status("t506-terzaghi");
}
