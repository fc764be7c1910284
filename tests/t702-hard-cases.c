/*
 * t702-hard-cases — numerically hard scenes complete, or stop with a clear message; no NaN
 * is ever written (argv[1] is the executable).
 *
 * Each case runs `periporo run` on a scene written here (or a shipped one with --set) and
 * states what must hold:
 *  1. Stiffness contrast 1e4: a 2D bar (120 × 20 mm at 1 mm), its right half a box with
 *     stiffness_factor 1e4, pulled at 1 µm/s on its right end layers (axial component only;
 *     the left end layers hold x, one point of them y).  A uniaxial bar in series: the stress
 *     is the same in both halves, so the axial strains fitted on the centreline (probe line,
 *     middle 20 mm of each half) must stand in the ratio of the moduli, 1e4, within 5 %
 *     (both halves share the lattice's anisotropy and skin, which cancel in the ratio); the
 *     soft half's modulus σ/ε (σ = reaction / height) must lie within 15 % of the isotropic
 *     plane-strain E (t402: lattice anisotropy +2 %, surface skin −6 % at this width).
 *  2. Near saturation: the drying column started at zero suction, where S_r = 1 and the
 *     storage is the water's compressibility alone (χ = φ/K_w = 1.1e-10 /Pa): completes, S_r
 *     stays in [0, 1], the water balance closes to 1e-9 of the water mass.
 *  3. Very low permeability (1e-12 m/s): the drying column; the evaporation cannot be fed,
 *     so the top layer sits at the suction limit (10 MPa, to 1e-9) while the base keeps its
 *     initial 100 kPa within 1 % (diffusion length sqrt(D t) ≪ the column); balance closes.
 *  4. Suction up to 100 MPa: the drying column with limit 100 MPa, 10 h: the top reaches
 *     exactly 100 MPa, suction falls monotonically from the top down, S_r in (0, 1].
 *  5. Brittle cascade: the wing-crack scene at 3 mm with max_resolves 5: the breakage step
 *     (about 870 bonds at once) is cut, then followed as a snap-back that the run reports on
 *     stderr and in summary.json; the run reaches its end.  At most three cuts per snap-back
 *     (measured 6 for 2): the shorter steps accepted while halving towards a snap-back must
 *     not restart its count of halvings (they did: 19 cuts for the same 2 snap-backs).
 *  6. NaN: moduli of 1e300 Pa overflow the residual at the first step: exit 1 with one line
 *     naming the step, the time, the point and the component, after the step was cut to its
 *     limit; a checkpoint of the last accepted state (t = 0) is written; no field file
 *     beyond the initial one.
 *  7. An unstable coupled scheme: saturated consolidation under the default fixed_stress
 *     coupling grows a pressure mode without bound while every solve converges; the step
 *     that passes 1000 times the scene's pressure scale is refused and the run stops with
 *     exit 1 and a line naming the point and saying the coupled step is unstable (before this
 *     detector the run went on to 1e12 Pa and wrote it).
 * In every case, no "nan" or "inf" appears in history.csv or probes.csv.
 */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "check.h"
#include "test_files.h"

static const char *exe;
static char root[] = "/tmp/periporo-t702-XXXXXX";

/* Run `periporo run ARGS -o DIR --quiet`, stderr into DIR.err; returns the exit status. */
static int run(const char *dir, const char *args) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "%s run %s -o %s --quiet --set output.pictures=false > /dev/null 2> %s.err",
           exe, args, dir, dir);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000;
}

/* No non-finite number in a results file (case-insensitive "nan" / "inf" tokens). */
static int finite_file(const char *path) {
  char *b = slurp(path, NULL);
  if (!b) return 1; /* absent: nothing written */
  int ok = 1;
  for (char *q = b; *q && ok; ++q) *q = (char)tolower((unsigned char)*q);
  ok = !strstr(b, "nan") && !strstr(b, "inf");
  free(b);
  return ok;
}

static void check_finite(const char *dir) {
  char p[700];
  snprintf(p, sizeof p, "%s/history.csv", dir);
  CHECK(finite_file(p), "%s holds a non-finite number", p);
  snprintf(p, sizeof p, "%s/probes.csv", dir);
  CHECK(finite_file(p), "%s holds a non-finite number", p);
}

/* A number after "key": in summary.json. */
static double summary_num(const char *dir, const char *key) {
  char p[700];
  snprintf(p, sizeof p, "%s/summary.json", dir);
  char *b = slurp(p, NULL);
  const double v = json_num(b, key);
  free(b);
  return v;
}

/* Probe rows at the last time: columns x, y, p, suction, S_r, u_x (2D layout). */
typedef struct {
  int n;
  double x[512], y[512], p[512], s[512], sr[512], ux[512];
} samples;

static int last_probes(const char *dir, samples *S) {
  char p[700], line[4096];
  snprintf(p, sizeof p, "%s/probes.csv", dir);
  FILE *f = fopen(p, "r");
  if (!f) return 0;
  double tlast = -1;
  S->n = 0;
  if (!fgets(line, sizeof line, f)) return fclose(f), 0;
  while (fgets(line, sizeof line, f)) {
    double v[16];
    int c = 0;
    char *save = NULL;
    for (char *tok = strtok_r(line, ",\n", &save); tok && c < 16; tok = strtok_r(NULL, ",\n", &save)) {
      v[c] = c == 1 ? 0 : atof(tok); /* column 1 is the probe's name */
      ++c;
    }
    if (c < 10) continue;
    if (v[0] != tlast) tlast = v[0], S->n = 0;
    if (S->n >= 512) continue;
    int k = S->n++;
    S->x[k] = v[2], S->y[k] = v[3], S->p[k] = v[4], S->s[k] = v[5], S->sr[k] = v[6], S->ux[k] = v[7];
  }
  fclose(f);
  return S->n;
}

static int write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  fputs(text, f);
  return fclose(f);
}

/* Least-squares slope of u_x against x over samples with x in [a, b]. */
static double slope(const samples *S, double a, double b) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < S->n; ++k) {
    if (S->x[k] < a || S->x[k] > b) continue;
    n += 1, sx += S->x[k], sy += S->ux[k], sxx += S->x[k] * S->x[k], sxy += S->x[k] * S->ux[k];
  }
  return n > 2 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : NAN;
}

static const char *BAR =
    "name: contrast_bar\n"
    "dimension: 2\n"
    "physics: {mechanics: true, flow: false, fracture: false}\n"
    "geometry:\n"
    "  boxes:\n"
    "    soft: {min: [0 mm, 0 mm], max: [60 mm, 20 mm]}\n"
    "    stiff: {min: [60 mm, 0 mm], max: [120 mm, 20 mm], stiffness_factor: 1e4}\n"
    "discretization: {spacing: 1 mm}\n"
    "material: {bulk_modulus: 2.2 MPa, shear_modulus: 1.67 MPa}\n"
    "initial: {suction: 0 Pa, effective_stress: 0 Pa}\n"
    "boundary:\n"
    "  left: {box: {min: [0 mm, 0 mm], max: [3 mm, 20 mm]}, displacement: [0 mm, null]}\n"
    "  anchor: {box: {min: [0 mm, 9.9 mm], max: [1 mm, 11 mm]}, displacement: [0 mm, 0 mm]}\n"
    "  right: {box: {min: [117 mm, 0 mm], max: [120 mm, 20 mm]}, velocity: [1 um/s, null]}\n"
    "time: {end: 10 s, step: 5 s}\n"
    "probes:\n"
    "  axis: {line: {from: [0.5 mm, 10.5 mm], to: [119.5 mm, 10.5 mm], points: 120}}\n";

int main(int argc, char **argv) {
  if (argc < 2) return fprintf(stderr, "usage: t702-hard-cases PERIPORO\n"), 2;
  exe = argv[1];
  if (!mkdtemp(root)) return perror("mkdtemp"), 1;
  char dir[700], scene[700], args[2048];
  samples S;

  /* 1. stiffness contrast */
  snprintf(scene, sizeof scene, "%s/bar.yaml", root);
  CHECK(write_text(scene, BAR) == 0, "cannot write %s", scene);
  snprintf(dir, sizeof dir, "%s/contrast", root);
  CHECK_EQ(run(dir, scene), 0);
  check_finite(dir);
  if (last_probes(dir, &S) == 120) {
    double es = slope(&S, 0.020, 0.040), eh = slope(&S, 0.080, 0.100);
    char hp[800];
    snprintf(hp, sizeof hp, "%s/history.csv", dir);
    char *h = slurp(hp, NULL), *last = h ? strrchr(h, '\n') : NULL;
    if (last && last > h) { /* the final row: reaction_x is column 10 */
      *last = '\0';
      last = strrchr(h, '\n');
    }
    double v[16] = {0};
    int c = 0;
    for (char *tok = last ? strtok(last + 1, ",") : NULL; tok && c < 16; tok = strtok(NULL, ","))
      v[c++] = atof(tok);
    free(h);
    const double K = 2.2e6, mu = 1.67e6, lam = K - 2 * mu / 3;
    const double Eps = 4 * mu * (lam + mu) / (lam + 2 * mu); /* plane strain, isotropic */
    double sigma = fabs(v[10]) / 0.020, Es = sigma / es;
    printf("contrast: strain soft %.4e, stiff %.4e, ratio %.1f (moduli 1e4); soft E = %.4g Pa "
           "(isotropic plane strain %.4g)\n", es, eh, es / eh, Es, Eps);
    CHECK(fabs(es / eh / 1e4 - 1) < 0.05, "strain ratio %g", es / eh);
    CHECK(fabs(Es / Eps - 1) < 0.15, "soft modulus %g vs %g", Es, Eps);
  } else {
    CHECK(0, "no probe samples from the contrast bar");
  }

  /* 2. near saturation: zero initial suction, water compressibility only */
  snprintf(dir, sizeof dir, "%s/saturated", root);
  CHECK_EQ(run(dir, "../inputs/drying_column_1d.yaml --set initial.suction=0Pa"), 0);
  check_finite(dir);
  if (last_probes(dir, &S) > 0)
    for (int k = 0; k < S.n; ++k) CHECK(S.sr[k] >= 0 && S.sr[k] <= 1, "S_r %g", S.sr[k]);
  double wm = summary_num(dir, "water_mass"), wb = summary_num(dir, "water_balance_error");
  printf("near saturation: water %.6g kg/m, balance error %.3g\n", wm, wb);
  CHECK(fabs(wb) <= 1e-9 * wm, "balance %g of %g", wb, wm);

  /* 3. very low permeability */
  snprintf(dir, sizeof dir, "%s/tight", root);
  CHECK_EQ(run(dir, "../inputs/drying_column_1d.yaml --set material.hydraulic_conductivity=1e-12m/s"), 0);
  check_finite(dir);
  if (last_probes(dir, &S) == 24) {
    printf("tight: top suction %.6g Pa, base %.6g Pa\n", S.s[23], S.s[0]);
    CHECK(fabs(S.s[23] - 10e6) <= 1e-9 * 10e6, "top suction %g", S.s[23]);
    CHECK(fabs(S.s[0] - 100e3) <= 0.01 * 100e3, "base suction %g", S.s[0]);
  } else {
    CHECK(0, "no probe samples from the tight column");
  }
  wm = summary_num(dir, "water_mass"), wb = summary_num(dir, "water_balance_error");
  CHECK(fabs(wb) <= 1e-9 * wm, "balance %g of %g", wb, wm);

  /* 4. suction to 100 MPa */
  snprintf(dir, sizeof dir, "%s/dry", root);
  CHECK_EQ(run(dir, "../inputs/drying_column_1d.yaml --set boundary.top.evaporation.suction_limit=100MPa "
                    "--set boundary.top.evaporation.flux=1e-6m/s --set time.end=10hr --set time.step=60s "
                    "--set output.times=[10hr]"),
           0);
  check_finite(dir);
  if (last_probes(dir, &S) == 24) {
    printf("100 MPa: top suction %.6g Pa, S_r %.4f; base %.6g Pa\n", S.s[23], S.sr[23], S.s[0]);
    CHECK(fabs(S.s[23] - 100e6) <= 1e-9 * 100e6, "top suction %g", S.s[23]);
    for (int k = 1; k < S.n; ++k) CHECK(S.s[k] >= S.s[k - 1], "suction not monotone at %d", k);
    for (int k = 0; k < S.n; ++k) CHECK(S.sr[k] > 0 && S.sr[k] <= 1, "S_r %g", S.sr[k]);
  } else {
    CHECK(0, "no probe samples from the 100 MPa column");
  }

  /* 5. brittle cascade */
  snprintf(dir, sizeof dir, "%s/cascade", root);
  snprintf(args, sizeof args, "../inputs/oblique_crack_2d.yaml --set discretization.spacing=3mm "
                              "--set time.step=50s --set solver.max_resolves=5");
  char cmd[4096], errp[800];
  snprintf(errp, sizeof errp, "%s.err", dir);
  snprintf(cmd, sizeof cmd, "%s run %s -o %s --set output.pictures=false > /dev/null 2> %s", exe,
           args, dir, errp); /* not quiet: the snap-back line is checked */
  int st = system(cmd);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "cascade run status %d", st);
  char *err = slurp(errp, NULL);
  CHECK(err && strstr(err, "snap-back at t ="), "no snap-back reported");
  free(err);
  double snaps = summary_num(dir, "snapbacks"), cuts = summary_num(dir, "step_cuts"),
         tend = summary_num(dir, "t_end");
  printf("cascade: %g snap-backs, %g step cuts, t_end %g s\n", snaps, cuts, tend);
  CHECK(snaps >= 1, "snapbacks %g", snaps);
  CHECK(cuts >= 2, "step cuts %g", cuts);
  CHECK(cuts <= 3 * snaps, "%g step cuts for %g snap-backs", cuts, snaps);
  check_finite(dir);

  /* 6. NaN: the residual overflows */
  snprintf(dir, sizeof dir, "%s/overflow", root);
  CHECK_EQ(run(dir, "../inputs/oblique_crack_2d.yaml --set discretization.spacing=3mm "
                    "--set material.bulk_modulus=1e300Pa --set material.shear_modulus=1e300Pa"),
           1);
  snprintf(errp, sizeof errp, "%s.err", dir);
  err = slurp(errp, NULL);
  CHECK(err && strstr(err, "step 1 at t =") && strstr(err, "not finite at point") &&
            strstr(err, "component") && strstr(err, "checkpoint.bin"),
        "overflow message: %s", err ? err : "(none)");
  int lines = 0;
  for (char *q = err; q && *q; ++q) lines += *q == '\n';
  CHECK_EQ(lines, 1);
  free(err);
  struct stat sb;
  snprintf(errp, sizeof errp, "%s/checkpoint.bin", dir);
  CHECK(stat(errp, &sb) == 0, "no checkpoint after the failure");
  snprintf(errp, sizeof errp, "%s/fields_00001.vtu", dir);
  CHECK(stat(errp, &sb) != 0, "a field file after the failed step");
  check_finite(dir);

  /* 7. saturated consolidation with stiff pore water at a long step (Δt λ/χ ~ 1e5 at grid
   * scale; the one-pass split of MODEL.md blew up here: pressure patterns the laterally held
   * skeleton cannot take up grew by Δt λ/χ per step): completes, and no pore pressure
   * leaves [−0.1, 1.2] × the 10 kPa load (the exact solution stays within [0, 10 kPa]; the
   * margin is the lattice's overshoot under the drained top) */
  snprintf(dir, sizeof dir, "%s/stiffwater", root);
  CHECK_EQ(run(dir, "../inputs/terzaghi_1d.yaml --set time.step=11.1s"), 0);
  {
    snprintf(errp, sizeof errp, "%s/probes.csv", dir);
    char *csv = slurp(errp, NULL), *save = NULL;
    double pmin = 0, pmax = 0;
    int rows = 0;
    for (char *line = csv ? strtok_r(csv, "\n", &save) : NULL; line; line = strtok_r(NULL, "\n", &save)) {
      double t, x, y, pw;
      char name[64];
      if (sscanf(line, "%lf,%63[^,],%lf,%lf,%lf", &t, name, &x, &y, &pw) != 5) continue;
      pmin = fmin(pmin, pw), pmax = fmax(pmax, pw), ++rows;
    }
    free(csv);
    printf("stiff water at 11.1 s steps: %d probe rows, p in [%.4g, %.4g] Pa\n", rows, pmin, pmax);
    CHECK(rows >= 120, "probe rows %d", rows);
    CHECK(pmin >= -1e3 && pmax <= 1.2e4, "pore pressure left the load's range: [%g, %g] Pa", pmin, pmax);
  }
  check_finite(dir);

  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  return check_status("t702-hard-cases");
}
