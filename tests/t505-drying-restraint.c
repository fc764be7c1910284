/*
 * t505-drying-restraint — the breakage criterion under uniform drying (MODEL.md, "Bond
 * breakage and damage"): restrained uniform drying breaks bonds under the `total` stretch
 * and none under `kinematic`; free uniform drying breaks none under either; the free
 * shrinkage strain is −Δ/(d κ), Δ = S_r(s) s − S_r(s_0) s_0 (the change of q = p'_0 − S_r p
 * with p'_0 = −S_r(s_0) s_0), d = dimension, κ = K + μ/3 (2D plane strain), K (3D).
 *
 * Scenes (tests/scenes/t505-*.yaml; K = 10 MPa, μ = 6 MPa, van Genuchten n = 1.25,
 * s_a = 100 kPa, s_0 = 10 kPa, s_cr = 1.92e-3):
 *  - free-2d: a 31 × 31 mm square at 1 mm; u_x = 0 on the centre column and u_y = 0 on the
 *    centre row only (a homogeneous shrinkage about the centre satisfies both, so they
 *    remove the rigid motions and restrain nothing — periporo refuses a body with no
 *    displacement condition);
 *  - restrained-2d: the same square with its outer 7 layers (> 2δ = 6.1 mm) held at u = 0,
 *    the 17 × 17 core free;
 *  - free-3d / restrained-3d: an 11 mm cube at 1 mm, symmetry planes / every point held.
 * Uniform drying, two ways:
 *  - prescribed pressure −100 kPa on every point (region `dry` = the whole body): the suction
 *    is exactly uniform, Δ = 77.16 kPa, restrained total stretch Δ/(dκ) = 3.215e-3 (2D),
 *    2.572e-3 (3D);
 *  - a uniform sink (2D): `flux` −1e-8 m/s on the whole body without a face, which periporo
 *    applies at every point of the region as r_i = flux Δx^(d−1)/V_i (not on an outer
 *    layer only), 20 steps of 250 s to s ≈ 95–105 kPa, through the coupled fractional step.
 *
 * Assertions and tolerances:
 *  1. restrained + total: every bond breaks (bonds_broken = bonds, damage_max = 1): with
 *     u = 0 every bond has the same total stretch Δ/(dκ) > s_cr.  Sharper: with
 *     s_cr = 1.01 Δ/(dκ) none breaks and with 0.99 Δ/(dκ) all do (2D and 3D), i.e. the
 *     restrained total stretch equals Δ/(dκ) to 1 %.
 *  2. restrained + kinematic: no bond breaks, and the free core stays at |u| ≤ 1e-9 of the
 *     free shrinkage displacement |ε| L (measured: exactly 0).
 *  3. free + total and free + kinematic: no bond breaks; free + total also with
 *     s_cr = 1e-3 Δ/(dκ) (the free body's total stretch is below a thousandth of the
 *     restrained one; it is 0 up to the solver's error).
 *  4. free, prescribed pressure: strain from the probe lines' displacements.  The test's
 *     own van Genuchten gives Δ; the probes' S_r must match it to 1e-12.  Interior (2D: the
 *     points ≥ 2δ from every edge on the centre row and column, least-squares slope of u
 *     against x): ε within 1e-6 relative of −Δ/(dκ), and negative (the body shrinks).
 *     Every probe point, skin included (2D and 3D; the 3D cube has no point 2δ inside):
 *     |u − ε_pred (x − x_c)| ≤ 1e-6 |ε_pred| L/2.  Why so tight, when the lattice's surface
 *     skin spoils other elastic checks by percents: for an isotropic homogeneous strain ε I
 *     the LPS dilatation is θ_i = d ε at every point, truncated families included (m_i comes
 *     from the point's own family), and e^d = 0, so with uniform q every bond force
 *     (d/m_i) x (κ θ_i + q) vanishes at ε = −q/(dκ): the homogeneous shrinkage is the exact
 *     discrete solution.  With the pressure held, q does not depend on u, the problem is
 *     linear and one direct solve reaches it to round-off times the condition number
 *     (measured 1e-14); 1e-6 leaves room for the 1e-8 Newton tolerance times a condition
 *     number of ~1e2.
 *     The symmetry supports' reactions (history.csv) stay ≤ 1e-9 of κ |ε| L^(d−1): they
 *     do not restrain the shrinkage (measured 4e-15).
 *  5. free, uniform sink: the suction stays uniform (spread ≤ 1e-6 of the suction at every
 *     output; measured 1.4e-9: the stabilised predictor's storage χ + Δt d_i has a smaller
 *     d_i at the surface, so p* differs there by a little, and the fixed-stress passes stop
 *     at a gap of 1 % of the step's change), it rises (final > 5 s_0), and at the end the interior
 *     strain is within 2e-3 relative of −Δ/(dκ) with Δ from the probes' suction and S_r.
 *     Looser here because the mechanics (stage 1) uses the explicit pressure predictor p*
 *     (storage linearised at step n) while the probes report stage 2's p_{n+1}: a splitting
 *     error of second order in the step that does not accumulate (measured at the end:
 *     5.5e-4 at Δt = 250 s, 2.3e-5 at 50 s, 9e-7 at 10 s; at the first step 2.5e-2).
 *  6. restrained, uniform sink: under `total` every bond breaks at once, in the first step
 *     whose Δ/(dκ) (from the probes) reaches s_cr, none before; under `kinematic` none.
 *     The scene's s_cr lies 4 % from the bracketing steps' values (asserted ≥ 2 %), far
 *     more than the predictor's difference from p_{n+1}.
 * Runtime: ~1 s of CPU, a few seconds of wall time (the two free 3D runs dominate).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>

#include "check.h"
#include "test_files.h"

#define K_BULK 10e6
#define MU 6e6
#define VG_N 1.25
#define VG_SA 100e3
#define S0 10e3
#define S_DRY 100e3
#define S_CR 1.92e-3
#define SPACING 1e-3
#define DELTA (3.05 * SPACING)
#define FLUX_STEPS 20
#define FLUX_DT 250.0

static const char *exe;
static char dir[] = "/tmp/periporo-t505-XXXXXX";
static double wall_sum = 0;

/* ------------------------------------------------------------------ model values */

/** van Genuchten S_r with m = 1 − 1/n, S_res = 0, S_sat = 1. */
static double sr(double s) {
  const double m = 1.0 - 1.0 / VG_N;
  return s <= 0 ? 1.0 : pow(1.0 + pow(s / VG_SA, VG_N), -m);
}
static double kappa(int d) { return d == 2 ? K_BULK + MU / 3.0 : K_BULK; }
/** Δ = S_r(s) s − S_r(s_0) s_0 (the change of q under drying from s_0 to s). */
static double delta_q(double s) { return sr(s) * s - sr(S0) * S0; }

/* ------------------------------------------------------------------ running */

/** Run a scene into dir/out; returns 0 on success. */
static int run(const char *scene, const char *sets, const char *out) {
  char cmd[8192];
  snprintf(cmd, sizeof cmd, "%s run scenes/%s.yaml --quiet -o %s/%s %s > %s/%s.log 2>&1", exe,
           scene, dir, out, sets, dir, out);
  printf("$ %s\n", cmd);
  fflush(stdout);
  int st = system(cmd);
  int ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
  CHECK(ok, "run %s failed (status %d): see %s/%s.log", out, st, dir, out);
  return ok ? 0 : 1;
}

typedef struct {
  double bonds, broken, damage, wall;
} summary;

static summary read_summary(const char *out) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s/summary.json", dir, out);
  char *b = slurp(path, NULL);
  summary s = {json_num(b, "bonds"), json_num(b, "bonds_broken"), json_num(b, "damage_max"),
               json_num(b, "total")};
  CHECK(b != NULL && isfinite(s.bonds), "no summary in %s", path);
  free(b);
  wall_sum += isfinite(s.wall) ? s.wall : 0;
  return s;
}

/* probes.csv rows: time,probe,x,y[,z],p,suction,S_r,u_x,u_y[,u_z],damage */
typedef struct {
  double t, x[3], p, s, sr, u[3], dmg;
  char name[32];
} sample;

typedef struct {
  sample *v;
  int n;
} samples;

static samples read_probes(const char *out, int dim) {
  char path[1200], line[4096];
  snprintf(path, sizeof path, "%s/%s/probes.csv", dir, out);
  samples S = {NULL, 0};
  FILE *f = fopen(path, "r");
  CHECK(f != NULL, "no %s", path);
  if (!f) return S;
  int cap = 0;
  if (!fgets(line, sizeof line, f)) line[0] = '\0'; /* header */
  while (fgets(line, sizeof line, f)) {
    char *tok[16];
    int c = 0;
    for (char *q = strtok(line, ",\n"); q && c < 16; q = strtok(NULL, ",\n")) tok[c++] = q;
    if (c != 2 * dim + 6) continue;
    if (S.n == cap) {
      cap = cap ? 2 * cap : 256;
      S.v = realloc(S.v, (size_t)cap * sizeof *S.v);
    }
    sample *e = &S.v[S.n++];
    memset(e, 0, sizeof *e);
    e->t = atof(tok[0]);
    snprintf(e->name, sizeof e->name, "%s", tok[1]);
    for (int d = 0; d < dim; ++d) e->x[d] = atof(tok[2 + d]);
    e->p = atof(tok[2 + dim]);
    e->s = atof(tok[3 + dim]);
    e->sr = atof(tok[4 + dim]);
    for (int d = 0; d < dim; ++d) e->u[d] = atof(tok[5 + dim + d]);
    e->dmg = atof(tok[5 + 2 * dim]);
  }
  fclose(f);
  return S;
}

static double last_time(const samples *S) {
  double t = -1;
  for (int k = 0; k < S->n; ++k) t = fmax(t, S->v[k].t);
  return t;
}

/** Least-squares slope of u_a against x_a over the samples of probe `name` at time t whose
 * x_a lies in [lo, hi]; *npts the number used. */
static double slope(const samples *S, double t, const char *name, int a, double lo, double hi,
                    int *npts) {
  double sx = 0, su = 0, sxx = 0, sxu = 0;
  int n = 0;
  for (int k = 0; k < S->n; ++k) {
    const sample *e = &S->v[k];
    if (e->t != t || strcmp(e->name, name) != 0 || e->x[a] < lo - 1e-12 || e->x[a] > hi + 1e-12)
      continue;
    sx += e->x[a], su += e->u[a], sxx += e->x[a] * e->x[a], sxu += e->x[a] * e->u[a];
    ++n;
  }
  *npts = n;
  return n >= 2 ? (n * sxu - sx * su) / (n * sxx - sx * sx) : NAN;
}

/* history.csv: bonds broken per step (column 7) and its time (column 2); reactions */
typedef struct {
  int steps;
  double t[64], broken[64];
  double max_reaction; /* largest |reaction_*| over every step and column */
} history;

static history read_history(const char *out) {
  char path[1200], line[8192];
  snprintf(path, sizeof path, "%s/%s/history.csv", dir, out);
  history h;
  memset(&h, 0, sizeof h);
  FILE *f = fopen(path, "r");
  CHECK(f != NULL, "no %s", path);
  if (!f) return h;
  int isreact[64] = {0}, ncol = 0;
  if (fgets(line, sizeof line, f))
    for (char *q = strtok(line, ",\n"); q && ncol < 64; q = strtok(NULL, ",\n"))
      isreact[ncol++] = strncmp(q, "reaction_", 9) == 0;
  while (fgets(line, sizeof line, f) && h.steps < 64) {
    int c = 0;
    for (char *q = strtok(line, ",\n"); q && c < 64; q = strtok(NULL, ",\n"), ++c) {
      if (c == 1) h.t[h.steps] = atof(q);
      if (c == 6) h.broken[h.steps] = atof(q);
      if (isreact[c]) h.max_reaction = fmax(h.max_reaction, fabs(atof(q)));
    }
    h.steps++;
  }
  fclose(f);
  return h;
}

/* ------------------------------------------------------------------ cases */

/** Restrained, prescribed pressure: all break under total, none under kinematic; s_cr at
 * 1.01 and 0.99 of Δ/(dκ). */
static void restrained_pressure(int dim) {
  const char *scene = dim == 2 ? "t505-restrained-2d" : "t505-restrained-3d";
  const double st = delta_q(S_DRY) / (dim * kappa(dim)), L = dim == 2 ? 31e-3 : 11e-3;
  char out[64], sets[256];
  printf("-- restrained %dD, prescribed pressure: Delta = %.6g Pa, Delta/(d kappa) = %.6g, "
         "s_cr = %g\n",
         dim, delta_q(S_DRY), st, S_CR);
  snprintf(out, sizeof out, "r%d-total", dim);
  if (run(scene, "--set material.fracture.stretch=total", out) == 0) {
    summary s = read_summary(out);
    printf("   total: %.0f of %.0f bonds broken, damage_max %g (%.2f s)\n", s.broken, s.bonds,
           s.damage, s.wall);
    CHECK(s.bonds > 0 && s.broken == s.bonds, "%dD restrained total: %g of %g bonds broken",
          dim, s.broken, s.bonds);
    CHECK_NEAR(s.damage, 1.0, 1e-12);
  }
  snprintf(out, sizeof out, "r%d-kinematic", dim);
  if (run(scene, "--set material.fracture.stretch=kinematic", out) == 0) {
    summary s = read_summary(out);
    samples P = read_probes(out, dim);
    double umax = 0;
    for (int k = 0; k < P.n; ++k)
      for (int d = 0; d < dim; ++d) umax = fmax(umax, fabs(P.v[k].u[d]));
    printf("   kinematic: %.0f of %.0f bonds broken, max |u| on the probes %.3g m (%.2f s)\n",
           s.broken, s.bonds, umax, s.wall);
    CHECK(s.broken == 0, "%dD restrained kinematic: %g bonds broken", dim, s.broken);
    CHECK(P.n > 0 && umax <= 1e-9 * st * L, "%dD restrained: the core moved by %g m", dim, umax);
    free(P.v);
  }
  for (int k = 0; k < 2; ++k) {
    const double f = k == 0 ? 1.01 : 0.99;
    snprintf(out, sizeof out, "r%d-total-%.2f", dim, f);
    snprintf(sets, sizeof sets, "--set material.fracture.critical_stretch=%.17g", f * st);
    if (run(scene, sets, out) != 0) continue;
    summary s = read_summary(out);
    printf("   total, s_cr = %.2f Delta/(d kappa): %.0f of %.0f bonds broken\n", f, s.broken,
           s.bonds);
    if (k == 0) CHECK(s.broken == 0, "%dD s_cr above Delta/(d kappa): %g broke", dim, s.broken);
    else CHECK(s.broken == s.bonds, "%dD s_cr below Delta/(d kappa): %g of %g", dim, s.broken, s.bonds);
  }
}

/** Free, prescribed pressure: none breaks (total, kinematic, total at a tiny s_cr); the
 * strain is −Δ/(dκ), in the interior and on every probe point. */
static void free_pressure(int dim) {
  const char *scene = dim == 2 ? "t505-free-2d" : "t505-free-3d";
  const double L = dim == 2 ? 31e-3 : 11e-3, xc = L / 2;
  const double eps = -delta_q(S_DRY) / (dim * kappa(dim));
  char out[64], sets[256];
  printf("-- free %dD, prescribed pressure: predicted strain -Delta/(d kappa) = %.10g\n", dim, eps);
  snprintf(out, sizeof out, "f%d-total", dim);
  if (run(scene, "--set material.fracture.stretch=total", out) == 0) {
    summary s = read_summary(out);
    history h = read_history(out);
    samples P = read_probes(out, dim);
    const double t = last_time(&P);
    printf("   total: %.0f of %.0f bonds broken (%.2f s); support reactions max %.3g\n", s.broken,
           s.bonds, s.wall, h.max_reaction);
    CHECK(s.broken == 0, "%dD free total: %g bonds broken", dim, s.broken);
    const double fscale = kappa(dim) * fabs(eps) * pow(L, dim - 1);
    CHECK(h.steps > 0 && h.max_reaction <= 1e-9 * fscale,
          "%dD free: support reaction %g of the force scale %g", dim, h.max_reaction, fscale);
    /* the probes' saturation and suction against the test's van Genuchten */
    double srerr = 0, serr = 0, dev = 0;
    int nlast = 0;
    for (int k = 0; k < P.n; ++k) {
      const sample *e = &P.v[k];
      if (e->t != t) continue;
      ++nlast;
      srerr = fmax(srerr, fabs(e->sr - sr(S_DRY)));
      serr = fmax(serr, fabs(e->s - S_DRY));
      for (int d = 0; d < dim; ++d) dev = fmax(dev, fabs(e->u[d] - eps * (e->x[d] - xc)));
    }
    CHECK(t > 0 && nlast > 0, "no probe output after t = 0");
    CHECK(srerr <= 1e-12, "%dD probes' S_r off the van Genuchten value by %g", dim, srerr);
    CHECK(serr <= 1e-9 * S_DRY, "%dD probes' suction off by %g Pa", dim, serr);
    const double devrel = dev / (fabs(eps) * L / 2);
    printf("   every probe point: max |u - eps (x - x_c)| = %.3g m = %.3g of |eps| L/2\n", dev,
           devrel);
    CHECK(devrel <= 1e-6, "%dD free: displacement deviates %g of |eps| L/2", dim, devrel);
    const char *lines2[] = {"row", "col"}, *lines3[] = {"xline", "yline", "zline"};
    for (int a = 0; a < dim; ++a) {
      /* 2D: interior points, >= 2 delta from the edges; 3D (no such point): the whole line */
      const double lo = dim == 2 ? 2 * DELTA : 0, hi = dim == 2 ? L - 2 * DELTA : L;
      int n = 0;
      const double e = slope(&P, t, dim == 2 ? lines2[a] : lines3[a], a, lo, hi, &n);
      printf("   strain e_%c%c over %d %s points: %.10g (predicted %.10g, relative error %.3g)\n",
             "xyz"[a], "xyz"[a], n, dim == 2 ? "interior" : "line", e, eps, e / eps - 1);
      CHECK(n >= (dim == 2 ? 19 : 11), "%dD: only %d probe points on line %d", dim, n, a);
      CHECK(e < 0, "%dD free: the body does not shrink (strain %g)", dim, e);
      CHECK(fabs(e / eps - 1) <= 1e-6, "%dD free strain %.12g vs %.12g", dim, e, eps);
    }
    free(P.v);
  }
  snprintf(out, sizeof out, "f%d-kinematic", dim);
  if (run(scene, "--set material.fracture.stretch=kinematic", out) == 0) {
    summary s = read_summary(out);
    printf("   kinematic: %.0f of %.0f bonds broken (%.2f s)\n", s.broken, s.bonds, s.wall);
    CHECK(s.broken == 0, "%dD free kinematic: %g bonds broken", dim, s.broken);
  }
  if (dim == 2) { /* the free body's total stretch is below a thousandth of the restrained one */
    const double scr = 1e-3 * fabs(eps);
    snprintf(out, sizeof out, "f%d-total-tiny", dim);
    snprintf(sets, sizeof sets,
             "--set material.fracture.stretch=total --set material.fracture.critical_stretch=%.17g",
             scr);
    if (run(scene, sets, out) == 0) {
      summary s = read_summary(out);
      printf("   total, s_cr = %.3g (1e-3 Delta/(d kappa)): %.0f bonds broken\n", scr, s.broken);
      CHECK(s.broken == 0, "2D free total at s_cr %g: %g bonds broken", scr, s.broken);
    }
  }
}

/** The --set options that replace the held pressure by a uniform sink, output every step. */
static void flux_sets(char *sets, size_t n, const char *stretch) {
  size_t o = (size_t)snprintf(sets, n,
                              "--set material.fracture.stretch=%s --set boundary.dry.pressure=null "
                              "--set boundary.dry.flux=-1e-8m/s --set time.end=%gs "
                              "--set time.step=%gs --set 'output.times=[",
                              stretch, FLUX_STEPS * FLUX_DT, FLUX_DT);
  for (int k = 1; k <= FLUX_STEPS && o < n; ++k)
    o += (size_t)snprintf(sets + o, n - o, "%s%g s", k > 1 ? ", " : "", k * FLUX_DT);
  if (o < n) snprintf(sets + o, n - o, "]'");
}

/** Δ/(dκ) at each output time from the probes (uniform: the first sample of that time);
 * also the spread of the suction over the samples of each time. */
static int flux_series(const samples *P, int dim, double *t, double *st, double *s,
                       double *spread_rel) {
  int nt = 0;
  *spread_rel = 0;
  for (int k = 0; k < P->n; ++k) {
    const sample *e = &P->v[k];
    if (nt == 0 || e->t != t[nt - 1]) {
      if (nt == FLUX_STEPS + 1) break;
      t[nt] = e->t;
      s[nt] = e->s;
      st[nt] = (e->sr * e->s - sr(S0) * S0) / (dim * kappa(dim));
      CHECK(fabs(e->sr - sr(e->s)) <= 1e-12, "probe S_r %.15g vs van Genuchten %.15g", e->sr,
            sr(e->s));
      ++nt;
    }
    *spread_rel = fmax(*spread_rel, fabs(e->s - s[nt - 1]) / fmax(s[nt - 1], 1.0));
  }
  return nt;
}

static void flux_2d(void) {
  const int dim = 2;
  const double L = 31e-3;
  char sets[2048];
  double t[FLUX_STEPS + 2], st[FLUX_STEPS + 2], s[FLUX_STEPS + 2], spread;
  printf("-- 2D, uniform sink %d x %g s\n", FLUX_STEPS, FLUX_DT);
  /* free: uniform suction, no breakage, the strain at the end */
  flux_sets(sets, sizeof sets, "total");
  if (run("t505-free-2d", sets, "f2-flux-total") == 0) {
    summary sm = read_summary("f2-flux-total");
    samples P = read_probes("f2-flux-total", dim);
    const int nt = flux_series(&P, dim, t, st, s, &spread);
    printf("   free, total: %.0f bonds broken (%.2f s); suction %.6g -> %.6g Pa, spread %.3g\n",
           sm.broken, sm.wall, nt ? s[0] : NAN, nt ? s[nt - 1] : NAN, spread);
    CHECK(sm.broken == 0, "2D free flux total: %g bonds broken", sm.broken);
    CHECK_EQ(nt, FLUX_STEPS + 1);
    CHECK(spread <= 1e-6, "suction not uniform: spread %g", spread);
    CHECK(nt > 0 && s[nt - 1] > 5 * S0, "the body did not dry: final suction %g", s[nt - 1]);
    for (int k = 1; k < nt; ++k) {
      int n = 0;
      const double ex = slope(&P, t[k], "row", 0, 2 * DELTA, L - 2 * DELTA, &n);
      const double ey = slope(&P, t[k], "col", 1, 2 * DELTA, L - 2 * DELTA, &n);
      const double pred = -st[k];
      if (k == 1 || k == nt / 2 || k == nt - 1)
        printf("   t = %g s: s = %.6g Pa, interior strain %.8g / %.8g, predicted %.8g "
               "(relative %.3g)\n",
               t[k], s[k], ex, ey, pred, ex / pred - 1);
      CHECK(ex < 0 && ey < 0, "free body not shrinking at t = %g", t[k]);
      if (k == nt - 1) {
        CHECK(fabs(ex / pred - 1) <= 2e-3, "flux strain x %.10g vs %.10g", ex, pred);
        CHECK(fabs(ey / pred - 1) <= 2e-3, "flux strain y %.10g vs %.10g", ey, pred);
      }
    }
    free(P.v);
  }
  flux_sets(sets, sizeof sets, "kinematic");
  if (run("t505-free-2d", sets, "f2-flux-kinematic") == 0) {
    summary sm = read_summary("f2-flux-kinematic");
    printf("   free, kinematic: %.0f bonds broken (%.2f s)\n", sm.broken, sm.wall);
    CHECK(sm.broken == 0, "2D free flux kinematic: %g bonds broken", sm.broken);
  }
  /* restrained: all bonds break in the step where Δ/(dκ) first reaches s_cr */
  flux_sets(sets, sizeof sets, "total");
  if (run("t505-restrained-2d", sets, "r2-flux-total") == 0) {
    summary sm = read_summary("r2-flux-total");
    history h = read_history("r2-flux-total");
    samples P = read_probes("r2-flux-total", dim);
    const int nt = flux_series(&P, dim, t, st, s, &spread);
    int expect = -1; /* output index (= step) of the first Δ/(dκ) >= s_cr */
    for (int k = 0; k < nt && expect < 0; ++k)
      if (st[k] >= S_CR) expect = k;
    int first = -1;
    for (int k = 0; k < h.steps && first < 0; ++k)
      if (h.broken[k] > 0) first = k + 1;
    printf("   restrained, total: %.0f of %.0f bonds broken (%.2f s), first at step %d "
           "(t = %g s); Delta/(d kappa) crosses s_cr between t = %g s (%.6g) and %g s (%.6g)\n",
           sm.broken, sm.bonds, sm.wall, first, first > 0 ? h.t[first - 1] : NAN,
           expect > 0 ? t[expect - 1] : NAN, expect > 0 ? st[expect - 1] : NAN,
           expect > 0 ? t[expect] : NAN, expect > 0 ? st[expect] : NAN);
    CHECK(spread <= 1e-9, "restrained suction not uniform: spread %g", spread);
    CHECK(expect > 0, "Delta/(d kappa) never reaches s_cr: the scene dries too little");
    if (expect > 0) {
      CHECK(st[expect - 1] <= 0.98 * S_CR && st[expect] >= 1.02 * S_CR,
            "s_cr %g too close to a step's Delta/(d kappa) (%g, %g)", S_CR, st[expect - 1],
            st[expect]);
      CHECK_EQ(first, expect);
      CHECK(first > 0 && h.broken[first - 1] == sm.bonds, "step %d broke %g of %g", first,
            first > 0 ? h.broken[first - 1] : 0, sm.bonds);
    }
    CHECK(sm.broken == sm.bonds, "2D restrained flux total: %g of %g", sm.broken, sm.bonds);
    free(P.v);
  }
  flux_sets(sets, sizeof sets, "kinematic");
  if (run("t505-restrained-2d", sets, "r2-flux-kinematic") == 0) {
    summary sm = read_summary("r2-flux-kinematic");
    samples P = read_probes("r2-flux-kinematic", dim);
    double umax = 0, smax = 0;
    for (int k = 0; k < P.n; ++k) {
      umax = fmax(umax, fmax(fabs(P.v[k].u[0]), fabs(P.v[k].u[1])));
      smax = fmax(smax, P.v[k].s);
    }
    const double stmax = delta_q(smax) / (dim * kappa(dim));
    printf("   restrained, kinematic: %.0f bonds broken (%.2f s), max |u| %.3g m, final "
           "Delta/(d kappa) %.6g\n",
           sm.broken, sm.wall, umax, stmax);
    CHECK(sm.broken == 0, "2D restrained flux kinematic: %g bonds broken", sm.broken);
    CHECK(stmax > S_CR, "the restrained run dried too little (%g)", stmax);
    /* zero up to Newton's floor (a residual below the force of a 1e-9 strain is converged):
     * 10x that strain over L, under 3e-6 of the free shrinkage stmax L */
    CHECK(umax <= 1e-8 * L, "the restrained core moved by %g m", umax);
    free(P.v);
  }
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: t505-drying-restraint PERIPORO\n");
    return 1;
  }
  exe = argv[1];
  struct timespec w0, w1;
  clock_gettime(CLOCK_MONOTONIC, &w0);
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  restrained_pressure(2);
  free_pressure(2);
  flux_2d();
  restrained_pressure(3);
  free_pressure(3);
  clock_gettime(CLOCK_MONOTONIC, &w1);
  printf("wall: %.2f s in all (periporo's own total: %.2f s)\n",
         (double)(w1.tv_sec - w0.tv_sec) + 1e-9 * (double)(w1.tv_nsec - w0.tv_nsec), wall_sum);
  if (check_failures_ == 0) {
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  } else {
    fprintf(stderr, "results kept in %s\n", dir);
  }
  return check_status("t505-drying-restraint");
}
