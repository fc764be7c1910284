/*
 * t507-mandel — the coupled step and the rigid plate against Mandel's problem, over step sizes.
 *
 * The shipped scene inputs/mandel_2d.yaml: a saturated specimen 2a = 0.1 m wide between two
 * rigid frictionless plates (`rigid: [~, true]` plus a traction: force-controlled), mean
 * vertical stress σ0 = 10 kPa applied suddenly at t = 0, lateral edges drained, plates
 * impermeable, plane strain, incompressible grains and water stiff enough to be irrelevant
 * (K_w = 2.2 GPa: φ/K_w is 6e-4 of the skeleton's compliance 1/M).  The half above the
 * mid-plane is modelled (held there in y), full width, Δ = 2.5 mm, 77.5 mm tall; the centre
 * pressure is read at the middle row, 15 rows (5 horizons) from both the plate and the base,
 * at x = Δ/2 = 1.25 mm.
 *
 * Analytic solution (plane strain; B = 1 and ν_u = 1/2 for incompressible constituents):
 *   p(x, t) = 2 p0 Σ_n sin α_n / (α_n − sin α_n cos α_n) · (cos(α_n x/a) − cos α_n) · exp(−α_n² c t/a²)
 *   tan α_n = (1 − ν)/(ν_u − ν) · α_n,  α_n ∈ ((n−1)π, (n−1)π + π/2),
 *   p0 = B (1 + ν_u) σ0 / 3 = σ0/2,  c = k_w (K + 4μ/3) / (ρ_w g),  ν = (3K − 2μ)/(2(3K + μ)).
 * (the Cheng–Detournay / Abousleiman form with 2F = σ0 · 2a; its c = 2 κ B² μ (1 − ν)(1 + ν_u)² /
 * (9 (1 − ν_u)(ν_u − ν)) reduces to κ · 2μ(1 − ν)/(1 − 2ν) = κ (K + 4μ/3) at B = 1, ν_u = 1/2,
 * κ = k_w/(ρ_w g): the same c_v as Terzaghi's).  Here ν = 0.197, c = 4.512e-5 m²/s,
 * a²/c = 55.4 s, α_1 = 1.2853.
 *
 * Why these formulas (derived independently, and checked below by a separate computation):
 * frictionless rigid plates make ε_yy uniform (depending on t only) and every field depend on
 * x only.  Lateral equilibrium with free edges gives σ_xx = 0, i.e. σ'_xx = p, so
 * ε_xx = (p − λ ε_yy)/M and ε_v = (p + 2μ ε_yy)/M (M = λ + 2μ = K + 4μ/3).  Mass balance with
 * incompressible constituents: ∂ε_v/∂t = κ p_xx.  Vertical equilibrium of the plate,
 * mean over x of σ_yy = −σ0, gives ε_yy = (2μ p̄/M − σ0) M / (4μ(λ + μ)).  Together:
 *   ∂p/∂t = c p_xx − β dp̄/dt,  β = μ/(λ + μ) = 1 − 2ν,  p(±a, t) = 0,
 * and the undrained start (ε_v = 0: p = −2μ ε_yy) gives p(x, 0+) = σ0/2 = p0.  In the centre
 * p_xx ≈ 0 early while p̄ falls (the edges drain), so p rises above p0: the Mandel–Cryer
 * effect (analytic peak 5.51 kPa near t = 4 s).  The test integrates this equation by finite
 * differences (backward Euler, 400 cells, Sherman–Morrison for the p̄ term) and asserts that
 * the series agrees with it within 0.3 % of p0 at every time used (at early time the series and
 * the FD solution meet the initial value p0 and the rise; at late time the decay rate
 * α_1² c/a²).
 *
 * Asserted (errors e = max over the output times of |p_centre − p_exact| / p0):
 *  - the analytic series: equals the independent FD solution within 3e-3 p0 (measured 5e-4);
 *    starts at p0 (t* = c t/a² = 1e-4: within 2 %) and rises above it (> 1.05 p0 at t = 3 s);
 *  - the undrained start, one step of 0.1 s (Δt c/a² = 1.8e-3): centre within 3 % of p0
 *    (measured 4966 Pa).  Not shorter: a first step of 1 ms gives 9.0 kPa with fixed_stress,
 *    2.2 kPa with iterated and 11 kPa with paper (10 ms: 5.02, 5.01 kPa) — in the undrained
 *    limit the lattice's pressure has modes that exert no force on the skeleton (README), and
 *    only the step's flow term picks the smooth pressure;
 *  - default coupling at Δt = 0.5 s (Δt c/a² = 9e-3) and 5 s (9e-2), to t = 30 s: e ≤ 0.10
 *    (measured 0.060 and 0.077).  The bound is the lattice's: `iterated` (the split converged)
 *    gives 0.059 and 0.076 at the same steps, so the split adds ≤ 0.005 p0 there; the centre
 *    runs 1–6 % of p0 below the series because the surface skins under the plate and over the
 *    base start the column ~1 % low and the drained layer sits Δ/2 inside the edge; the error
 *    falls from 5 s to 0.5 s (backward Euler in time; observed order printed, ~0.1, since the
 *    lattice floor dominates);
 *  - the Mandel–Cryer rise in the 0.5 s run: the centre climbs above its undrained start and
 *    above p0 by more than 4 % (measured 8.7 % over the start, peak 5399 Pa at 3 s; the series
 *    peaks 10.2 % above p0) and then decays below half its peak by t = 30 s;
 *  - the rigid plate: its 40 points' vertical displacements agree within 1e-4 of their mean
 *    (penalty tie, measured 1.0e-5) at every output, and its reaction is the applied
 *    −1000 N/m (the settlement is printed against the analytic ε_yy: ratio 0.99–1.01);
 *  - `solver.coupling: paper` beside it: accurate at the small step (Δt = 5 ms to t = 3 s:
 *    e ≤ 0.10, measured 0.055); at 0.5 s it is printed (e ≈ 1: the explicit predictor drifts);
 *  - 1 and 2 threads agree to 1e-9 p0 (measured: identical);
 *  - `discretization.surface_correction: moments` at 0.5 s: e below the uncorrected run's
 *    (measured 0.049 against 0.065; the 3 % is not reached: the pressure's skins at the
 *    plate and the base are boundary conditions, not constants), equal at 1 and 2 threads;
 *  - the rigid key's errors: rigid on a prescribed component (located at the later key) and
 *    a rigid region in two pieces (tests/scenes/t507-split-plate.yaml, located at the region).
 *  - the default at Δt = 0.05 s (9e-4), to t = 5 s: e ≤ 0.10 (measured 0.03).  This step
 *    caught a one-pass rule that was too loose (one pass when the split gap was below 0.2 of
 *    the step's largest pressure change, which on Mandel is the change at the drained edge:
 *    the centre ran 0.18–0.21 p0 low); the rule is now 0.05 and the step takes fixed-stress
 *    passes (5096 Pa at 0.5 s against 5209 analytic, 5201 iterated).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>

#include "check.h"
#include "test_files.h"
#include "report_data.h"

static const double K = 2.2e6, MU = 1.67e6, KW = 1e-7, RHOW = 1000, G = 9.81, A = 0.05,
                    SIG0 = 1e4;
#define PI 3.14159265358979323846
#define NROOT 400

static double nu_, c_, p0_, alpha_[NROOT];

/* roots of sin α − r α cos α = 0 (tan α = r α, r > 1) in ((n−1)π, (n−1)π + π/2), bisection */
static void analytic_setup(void) {
  nu_ = (3 * K - 2 * MU) / (2 * (3 * K + MU));
  const double nuu = 0.5, r = (1 - nu_) / (nuu - nu_);
  c_ = KW * (K + 4 * MU / 3) / (RHOW * G);
  p0_ = SIG0 / 2; /* B (1 + ν_u) σ0 / 3 with B = 1, ν_u = 1/2 */
  for (int n = 0; n < NROOT; ++n) {
    double lo = n * PI + 1e-12, hi = n * PI + PI / 2 - 1e-12;
    for (int it = 0; it < 200; ++it) {
      double m = 0.5 * (lo + hi);
      double flo = sin(lo) - r * lo * cos(lo), fm = sin(m) - r * m * cos(m);
      if (flo * fm <= 0) hi = m; else lo = m;
    }
    alpha_[n] = 0.5 * (lo + hi);
  }
}

static double exact(double x, double t) {
  double s = 0;
  for (int n = 0; n < NROOT; ++n) {
    const double al = alpha_[n];
    s += sin(al) / (al - sin(al) * cos(al)) * (cos(al * x / A) - cos(al)) *
         exp(-al * al * c_ * t / (A * A));
  }
  return 2 * p0_ * s;
}

/* Finite differences of ∂p/∂t = c p_xx − β dp̄/dt on [0, a] (symmetric at 0, p(a) = 0),
 * backward Euler: (I − h c D²) p' + β 1 wᵀp' = p + β 1 wᵀp.  Returns p(x_q, t_q) for the
 * ascending times tq[] at the node nearest xq. */
#define FD_N 400
static void fd_solve(double xq, const double *tq, int nq, double *out) {
  const double dx = A / FD_N, beta = 1 - 2 * nu_;
  static double p[FD_N + 1], w[FD_N + 1], y[FD_N + 1], z[FD_N + 1], cp[FD_N + 1], dp[FD_N + 1];
  for (int i = 0; i <= FD_N; ++i) {
    p[i] = i < FD_N ? p0_ : 0.0;
    w[i] = (i == 0 || i == FD_N ? 0.5 : 1.0) * dx / A; /* trapezoid mean over [0, a] */
  }
  const int iq = (int)lround(xq / dx);
  double t = 0;
  const double h = 2e-5 * A * A / c_; /* Δt c/a² = 2e-5 */
  for (int q = 0; q < nq; ++q) {
    while (t < tq[q] - 1e-12) {
      const double hs = fmin(h, tq[q] - t), g = hs * c_ / (dx * dx);
      double pbar = 0;
      for (int i = 0; i <= FD_N; ++i) pbar += w[i] * p[i];
      /* tridiagonal rows 0..N−1 (p_N = 0): −g p_{i−1} + (1 + 2g) p_i − g p_{i+1}; row 0 has
       * the mirror p_{−1} = p_1, so its upper entry is −2g */
      for (int pass = 0; pass < 2; ++pass) {
        double *v = pass ? z : y;
        for (int i = 0; i < FD_N; ++i) v[i] = pass ? 1.0 : p[i] + beta * pbar;
        /* Thomas */
        double up = -2 * g / (1 + 2 * g);
        cp[0] = up;
        dp[0] = v[0] / (1 + 2 * g);
        for (int i = 1; i < FD_N; ++i) {
          const double den = 1 + 2 * g + g * cp[i - 1];
          cp[i] = -g / den;
          dp[i] = (v[i] + g * dp[i - 1]) / den;
        }
        v[FD_N - 1] = dp[FD_N - 1];
        for (int i = FD_N - 2; i >= 0; --i) v[i] = dp[i] - cp[i] * v[i + 1];
        v[FD_N] = 0;
      }
      double wy = 0, wz = 0;
      for (int i = 0; i <= FD_N; ++i) wy += w[i] * y[i], wz += w[i] * z[i];
      const double s = beta * wy / (1 + beta * wz);
      for (int i = 0; i < FD_N; ++i) p[i] = y[i] - s * z[i];
      t += hs;
    }
    out[q] = p[iq];
  }
}

/* ------------------------------------------------------------------ runs */

#define MAXT 16
#define NPLATE 40
typedef struct {
  int ok, nt;
  double t[MAXT], pc[MAXT], xc;    /* centre pressure at the output times */
  double spread[MAXT], umean[MAXT]; /* plate: (max − min)/|mean| of u_y, and the mean */
  double reaction_y;               /* the plate's reaction in the last history row */
  double wall;
} result;

static result run(const char *exe, const char *dir, const char *coupling, const char *step,
                  const char *end, const char *times, const char *extra) {
  result r;
  memset(&r, 0, sizeof r);
  char cmd[4096], path[1200];
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/mandel_2d.yaml --quiet -o %s --set output.pictures=false "
           "--set solver.coupling=%s --set time.step=%s --set time.end=%s "
           "--set 'output.times=%s' %s > %s.log 2>&1",
           exe, dir, coupling, step, end, times, extra, dir);
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  int st = system(cmd);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  r.wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  r.ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
  if (!r.ok) return r;
  snprintf(path, sizeof path, "%s/probes.csv", dir);
  char *csv = slurp(path, NULL);
  if (!csv) {
    r.ok = 0;
    return r;
  }
  double umin[MAXT], umax[MAXT], usum[MAXT];
  int ucnt[MAXT];
  for (int k = 0; k < MAXT; ++k) umin[k] = INFINITY, umax[k] = -INFINITY, usum[k] = 0, ucnt[k] = 0;
  /* time,probe,x,y,p,suction,S_r,u_x,u_y,damage */
  for (char *line = strtok(csv, "\n"); line; line = strtok(NULL, "\n")) {
    double t, x, y, p, su, sr, ux, uy;
    char name[64];
    if (sscanf(line, "%lf,%63[^,],%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, name, &x, &y, &p, &su, &sr,
               &ux, &uy) != 9 || t <= 0)
      continue;
    if (!strcmp(name, "centre") && r.nt < MAXT) {
      r.t[r.nt] = t, r.pc[r.nt] = p, r.xc = x;
      r.nt++;
    } else if (!strcmp(name, "plate") && r.nt > 0) {
      const int k = r.nt - 1; /* probes of one time follow the centre's row */
      umin[k] = fmin(umin[k], uy), umax[k] = fmax(umax[k], uy), usum[k] += uy, ucnt[k]++;
    }
  }
  free(csv);
  for (int k = 0; k < r.nt; ++k)
  {
    r.spread[k] = ucnt[k] == NPLATE ? (umax[k] - umin[k]) / fabs(usum[k] / ucnt[k]) : NAN;
    r.umean[k] = ucnt[k] == NPLATE ? usum[k] / ucnt[k] : NAN;
  }
  /* the plate's reaction: column reaction_y_plate of the last history row */
  snprintf(path, sizeof path, "%s/history.csv", dir);
  char *hist = slurp(path, NULL);
  r.reaction_y = NAN;
  if (hist) {
    const char *want = "reaction_y_plate";
    int col = -1, c = 0;
    for (const char *q = hist; *q && *q != '\n'; ++c) { /* header: the column's index */
      size_t len = strcspn(q, ",\n");
      if (len == strlen(want) && !strncmp(q, want, len)) col = c;
      q += len + (q[len] == ',');
    }
    size_t end = strlen(hist);
    while (end > 0 && hist[end - 1] == '\n') hist[--end] = '\0';
    const char *row = strrchr(hist, '\n');
    row = row ? row + 1 : hist;
    for (c = 0; col >= 0 && *row; ++c) {
      if (c == col) r.reaction_y = atof(row);
      row += strcspn(row, ",");
      if (*row == ',') ++row;
    }
    free(hist);
  }
  return r;
}

/* max |p_c − p_exact| / p0 over the outputs at t ≥ tmin (NAN when the run failed) */
static double err_exact(const result *r, double tmin) {
  if (!r->ok || r->nt == 0) return NAN;
  double e = 0;
  for (int k = 0; k < r->nt; ++k)
    if (r->t[k] >= tmin - 1e-9) e = fmax(e, fabs(r->pc[k] - exact(r->xc, r->t[k])));
  return e / p0_;
}

/* max |a − b| / p0 over the outputs of b that a also has */
static double err_between(const result *a, const result *b) {
  if (!a->ok || !b->ok) return NAN;
  double e = 0;
  for (int k = 0; k < b->nt; ++k)
    for (int l = 0; l < a->nt; ++l)
      if (fabs(a->t[l] - b->t[k]) < 1e-9) e = fmax(e, fabs(a->pc[l] - b->pc[k]));
  return e / p0_;
}

static void print_run(const char *what, const result *r) {
  printf("%-24s %s wall %5.1f s  e = %.4f |", what, r->ok ? "ok  " : "FAIL", r->wall,
         err_exact(r, 0));
  for (int k = 0; k < r->nt; ++k)
    printf(" t=%g: %.0f (%.0f)", r->t[k], r->pc[k], exact(r->xc, r->t[k]));
  printf("\n");
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  analytic_setup();
  printf("nu = %.4f, c = %.5g m^2/s, a^2/c = %.2f s, alpha_1 = %.5f, p0 = %g Pa\n", nu_, c_,
         A * A / c_, alpha_[0], p0_);

  /* ---- the series against the independent FD solution, its start and its rise */
  {
    const double tq[] = {0.5, 1, 2, 3, 5, 10, 20, 30, 60};
    const int nq = (int)(sizeof tq / sizeof tq[0]);
    double fd[16], emax = 0;
    fd_solve(0.0, tq, nq, fd);
    for (int q = 0; q < nq; ++q) emax = fmax(emax, fabs(fd[q] - exact(0.0, tq[q])) / p0_);
    printf("series vs finite differences at the centre, t = 0.5 ... 60 s: %.2e p0\n", emax);
    CHECK(emax <= 3e-3, "the series and the FD solution differ by %g p0", emax);
    const double tstart = 1e-4 * A * A / c_;
    CHECK(fabs(exact(0.0, tstart) / p0_ - 1) <= 0.02, "p(0, t* = 1e-4) = %g, not p0 = %g",
          exact(0.0, tstart), p0_);
    CHECK(exact(0.0, 3.0) > 1.05 * p0_, "no Mandel-Cryer rise in the series: p(0, 3 s) = %g",
          exact(0.0, 3.0));
  }

  char root[] = "/tmp/periporo-t507-XXXXXX", dir[1200];
  CHECK(mkdtemp(root) != NULL, "mkdtemp");
  const char *t_all = "[0.5 s, 1 s, 2 s, 3 s, 5 s, 10 s, 15 s, 20 s, 30 s]";
  const char *t_5s = "[5 s, 10 s, 15 s, 20 s, 30 s]";

  /* ---- the undrained start: one step of 0.1 s (Δt c/a² = 1.8e-3; see the header for why
   * not shorter) */
  snprintf(dir, sizeof dir, "%s/start", root);
  result st = run(argv[1], dir, "fixed_stress", "0.1s", "0.1s", "[0.1 s]", "");
  CHECK(st.ok && st.nt == 1, "the 0.1 s run did not complete");
  const double pstart = st.ok && st.nt ? st.pc[0] : NAN;
  printf("undrained start (one 0.1 s step): centre %.1f Pa (p0 = %g; series %.1f)\n", pstart,
         p0_, exact(st.xc, 0.1));
  CHECK(fabs(pstart / p0_ - 1) <= 0.03, "the undrained start %g is not p0 = %g", pstart, p0_);

  /* ---- default coupling at 0.5 s and 5 s */
  snprintf(dir, sizeof dir, "%s/fs-0.5s", root);
  result fs05 = run(argv[1], dir, "fixed_stress", "0.5s", "30s", t_all, "");
  snprintf(dir, sizeof dir, "%s/fs-5s", root);
  result fs5 = run(argv[1], dir, "fixed_stress", "5s", "30s", t_5s, "");
  print_run("fixed_stress dt = 0.5 s", &fs05);
  print_run("fixed_stress dt = 5 s", &fs5);
  CHECK(fs05.ok && fs5.ok, "a fixed_stress run did not complete");
  CHECK(err_exact(&fs05, 0) <= 0.10, "fixed_stress, dt 0.5 s: error %g", err_exact(&fs05, 0));
  CHECK(err_exact(&fs5, 0) <= 0.10, "fixed_stress, dt 5 s: error %g", err_exact(&fs5, 0));
  /* the Mandel–Cryer rise: above the undrained start, then down */
  double peak = -INFINITY, tpeak = 0;
  for (int k = 0; k < fs05.nt; ++k)
    if (fs05.pc[k] > peak) peak = fs05.pc[k], tpeak = fs05.t[k];
  printf("Mandel-Cryer: centre peak %.0f Pa at t = %g s, %.1f %% above the start %.0f Pa "
         "(series: %.1f %% above p0)\n",
         peak, tpeak, 100 * (peak / pstart - 1), pstart, 100 * (exact(fs05.xc, 3.0) / p0_ - 1));
  CHECK(peak > 1.04 * pstart && peak > 1.04 * p0_, "no Mandel-Cryer rise: peak %g vs start %g",
        peak, pstart);
  CHECK(fs05.ok && fs05.pc[fs05.nt - 1] < 0.5 * peak, "the centre pressure does not decay");
  /* the rigid plate */
  double spread = 0;
  for (int k = 0; k < fs05.nt; ++k) spread = fmax(spread, fs05.spread[k]);
  printf("plate: largest spread of u_y %.2e of its mean; reaction %.6g N/m\n", spread,
         fs05.reaction_y);
  /* its settlement against the analytic ε_yy = (2μ p̄/M − σ0) M/(4μ(λ + μ)) over the 75 mm
   * between the base row and the plate row (printed: the lattice's moduli and skins differ) */
  for (int k = 0; k < fs05.nt; k += 4) {
    double pbar = 0;
    for (int n = 0; n < NROOT; ++n) {
      const double al = alpha_[n];
      pbar += 2 * p0_ * sin(al) / (al - sin(al) * cos(al)) * (sin(al) / al - cos(al)) *
              exp(-al * al * c_ * fs05.t[k] / (A * A));
    }
    const double M = K + 4 * MU / 3, lpm = K + MU / 3; /* λ + μ */
    const double eyy = (2 * MU * pbar / M - SIG0) * M / (4 * MU * lpm);
    printf("  t = %4g s: plate u_y %.4e m, analytic %.4e m (ratio %.3f)\n", fs05.t[k],
           fs05.umean[k], eyy * 0.075, fs05.umean[k] / (eyy * 0.075));
  }
  CHECK(spread <= 1e-4, "the rigid plate's points spread by %g of their mean", spread);
  CHECK(fabs(fs05.reaction_y + SIG0 * 2 * A) <= 1e-9 * SIG0 * 2 * A,
        "the plate's reaction %g is not the applied %g N/m", fs05.reaction_y, -SIG0 * 2 * A);
  /* the splitting error against the 0.5 s run falls as the step shrinks */
  const double e5 = err_between(&fs05, &fs5), ea5 = err_exact(&fs5, 5), ea05 = err_exact(&fs05, 5);
  printf("fixed_stress at t = 5 ... 30 s: error %.4f (dt = 5 s), %.4f (dt = 0.5 s): order %.2f; "
         "the two runs differ by %.4f p0\n",
         ea5, ea05, log(ea5 / ea05) / log(10.0), e5);
  CHECK(ea05 < ea5, "the error does not fall with the step: %g (0.5 s) vs %g (5 s)", ea05, ea5);

  /* ---- the default at 0.05 s */
  snprintf(dir, sizeof dir, "%s/fs-0.05s", root);
  result fs005 = run(argv[1], dir, "fixed_stress", "0.05s", "5s", "[0.5 s, 1 s, 2 s, 3 s, 5 s]", "");
  print_run("fixed_stress dt = 0.05 s", &fs005);
  CHECK(fs005.ok, "fixed_stress at 0.05 s did not complete");
  CHECK(err_exact(&fs005, 0) <= 0.10, "fixed_stress at 0.05 s: error %g", err_exact(&fs005, 0));

  /* ---- the paper's coupling beside it */
  snprintf(dir, sizeof dir, "%s/paper-5ms", root);
  result pa = run(argv[1], dir, "paper", "5ms", "3s", "[0.5 s, 1 s, 2 s, 3 s]", "");
  snprintf(dir, sizeof dir, "%s/paper-0.5s", root);
  result pa05 = run(argv[1], dir, "paper", "0.5s", "30s", t_all, "");
  print_run("paper dt = 5 ms", &pa);
  print_run("paper dt = 0.5 s", &pa05);
  CHECK(pa.ok && err_exact(&pa, 0) <= 0.10, "paper at 5 ms: error %g", err_exact(&pa, 0));

  /* ---- the rigid key's errors: on a prescribed component (scene), a plate in two pieces (run) */
  {
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "%s check ../inputs/mandel_2d.yaml --set 'boundary.plate.displacement=[~, 0]' "
             "> %s/err1.log 2>&1", argv[1], root);
    int stc = system(cmd);
    snprintf(dir, sizeof dir, "%s/err1.log", root);
    char *log1 = slurp(dir, NULL);
    CHECK(WIFEXITED(stc) && WEXITSTATUS(stc) == 2, "rigid + displacement: exit %d", stc);
    CHECK(log1 && strstr(log1, "--set:1:") && strstr(log1, "contradicts boundary.plate.rigid"),
          "rigid + displacement: '%s'", log1 ? log1 : "");
    free(log1);
    snprintf(cmd, sizeof cmd,
             "%s run scenes/t507-split-plate.yaml --quiet -o %s/split > %s/err2.log 2>&1",
             argv[1], root, root);
    stc = system(cmd);
    snprintf(dir, sizeof dir, "%s/err2.log", root);
    char *log2 = slurp(dir, NULL);
    CHECK(WIFEXITED(stc) && WEXITSTATUS(stc) == 2, "split plate: exit %d", stc);
    CHECK(log2 && strstr(log2, "t507-split-plate.yaml:14:3: region 'plate' is rigid in y but its "
                                "points fall into 2 pieces"),
          "split plate: '%s'", log2 ? log2 : "");
    free(log2);
  }

  /* ---- 1 and 2 threads */
  snprintf(dir, sizeof dir, "%s/th1", root);
  result th1 = run(argv[1], dir, "fixed_stress", "0.5s", "2s", "[0.5 s, 1 s, 2 s]", "--threads 1");
  snprintf(dir, sizeof dir, "%s/th2", root);
  result th2 = run(argv[1], dir, "fixed_stress", "0.5s", "2s", "[0.5 s, 1 s, 2 s]", "--threads 2");
  const double eth = err_between(&th1, &th2);
  printf("1 vs 2 threads: %.2e p0\n", eth);
  CHECK(th1.ok && th2.ok && th1.nt == 3 && th2.nt == 3 && eth <= 1e-9,
        "1 and 2 threads differ by %g p0", eth);

  /* ---- the surface correction at 0.5 s: closer to the series; 1 and 2 threads equal */
  snprintf(dir, sizeof dir, "%s/moments", root);
  result mo = run(argv[1], dir, "fixed_stress", "0.5s", "30s", t_all,
                  "--set discretization.surface_correction=moments --threads 2");
  snprintf(dir, sizeof dir, "%s/moments-th1", root);
  result mo1 = run(argv[1], dir, "fixed_stress", "0.5s", "30s", t_all,
                   "--set discretization.surface_correction=moments --threads 1");
  printf("surface_correction moments, dt = 0.5 s: error %.4f (none %.4f); 1 vs 2 threads %.2e p0\n",
         err_exact(&mo, 0), err_exact(&fs05, 0), err_between(&mo, &mo1));
  CHECK(mo.ok && err_exact(&mo, 0) < err_exact(&fs05, 0), "corrected: error %g, none %g",
        err_exact(&mo, 0), err_exact(&fs05, 0));
  CHECK(mo1.ok && err_between(&mo, &mo1) <= 1e-9, "corrected: 1 and 2 threads differ by %g p0",
        err_between(&mo, &mo1));
  FILE *rep = report_open("mandel"); /* centre pressure / p0 against time, and the 0.10 bound */
  for (int k = 1; rep && k <= 300; k += 2) /* the plotter takes 256 points a curve */
    fprintf(rep, "series,%.6g,%.6g\n", 0.1 * k, exact(fs05.xc, 0.1 * k) / p0_);
  for (int k = 1; rep && k <= 300; k += 5)
    fprintf(rep, "series - 0.10 (bound),%.6g,%.6g\n", 0.1 * k, exact(fs05.xc, 0.1 * k) / p0_ - 0.10);
  for (int k = 1; rep && k <= 300; k += 5)
    fprintf(rep, "series + 0.10 (bound),%.6g,%.6g\n", 0.1 * k, exact(fs05.xc, 0.1 * k) / p0_ + 0.10);
  for (int k = 0; rep && k < fs05.nt; ++k) fprintf(rep, "none (0.5 s steps),%.6g,%.6g\n", fs05.t[k], fs05.pc[k] / p0_);
  for (int k = 0; rep && k < mo.nt; ++k) fprintf(rep, "moments (0.5 s steps),%.6g,%.6g\n", mo.t[k], mo.pc[k] / p0_);
  if (rep) fclose(rep);

  if (!check_failures_) {
    snprintf(dir, sizeof dir, "rm -rf '%s'", root);
    if (system(dir) != 0) fprintf(stderr, "could not remove %s\n", root);
  }
  return check_status("t507-mandel");
}
