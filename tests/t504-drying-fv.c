/*
 * t504-drying-fv — the drying column against a fine local finite-volume solution
 * (argv[1] is the executable).
 *
 * The scene inputs/drying_column_1d.yaml: rigid skeleton, a 2D strip 4 mm wide and 12 mm
 * tall at Δ = 0.5 mm (8 × 24 points, horizon δ = 3.05 Δ = 1.525 mm), evaporation
 * q_e = 1e-7 m/s from the top face with a 10 MPa suction limit, impermeable elsewhere,
 * van Genuchten n = 1.25 (m = 0.2), s_a = 100 kPa, φ = 0.25, k_w = 1e-7 m/s,
 * K_w = 2.2 GPa, initial suction 100 kPa (S_e = 2^−0.2 = 0.871), 1 h at 10 s steps; the
 * probe line `axis` (24 points, one per lattice row, read at x = 1.75 mm) at 10 min, 30 min
 * and 1 h.
 *
 * The reference, computed here and sharing no code with periporo: the 1D Richards equation
 * in pressure form without gravity, φ ∂S_r/∂t + φ S_r/K_w ∂p/∂t = ∂/∂y (k_w k_r/(ρ_w g) ∂p/∂y),
 * zero flux at y = 0, q_e leaving at y = H (switching to the held suction if the face
 * reaches 10 MPa), on uniform cells, backward Euler with the conservative storage
 * φ [S(p) − S(p_n)] + φ S(p_n)(p − p_n)/K_w, Newton with the exact tridiagonal Jacobian.
 * Face conductivity: the arithmetic mean of the two cells' k_r.  The profile is smooth (k_r
 * varies by 23 % over the column at 1 h, across one 25 µm cell by at most 0.09 %), so both
 * means are second-order consistent with the same continuum flux and the choice is
 * immaterial; the arithmetic mean does not throttle the flux towards the drier cell, and it
 * is not periporo's (harmonic, per bond) choice, which keeps the reference independent.
 * Measured: the harmonic mean moves the probe suctions by 2e-8 relative.
 *
 * Asserted:
 *  1. The reference is converged and consistent: 240 cells / 2 s against 480 cells / 1 s
 *     agree to 1e-5 relative at every probe and output time (measured 6.6e-7; 1e-5 is 30
 *     times below the tightest tolerance below); the harmonic face mean agrees to 1e-6; the
 *     reference at periporo's own 10 s steps agrees to 1e-5 (measured 9.4e-7: backward Euler
 *     at 10 s is not a source of error here, the profile is quasi-steady after ~L²/(π² D)
 *     = 25–80 s); its storage change equals the outflow q_e W t ρ_w to 1e-9; its face suction
 *     stays below the 10 MPa limit (peak 0.27 MPa at 1 h: the limit is never active).
 *  2. The lattice strip's effective conductivity.  The strip is 2.6 δ wide: every column
 *     but the middle two lies within δ of an impermeable side, and MODEL.md's bond
 *     conductance c_ij = d k̂ (1/m_f,i + 1/m_f,j) grows where m_f shrinks, so a uniform
 *     vertical gradient drives β = 1.0997 times the continuum flux through the strip
 *     (computed below from the lattice; exactly 1 on full families).  This is a nonlocal
 *     surface effect of the side faces (O(1) within δ of a boundary by design, MODEL.md) that
 *     does not shrink with Δ at a fixed W/δ.  The main comparison is therefore with the local
 *     reference at k_eff = β k_w; the plain k_w comparison follows in 4.
 *  3. Against the reference at β k_w, relative suction error in the max norm over the three
 *     output times:
 *     - the 18 probe points at least 2δ below the drying face (y ≤ 8.95 mm): ≤ 1e-3
 *       (measured 3.1e-4, at the impermeable base, whose own nonlocal skin gives 3e-4 against
 *       1e-4 in the middle);
 *     - the span s(8.75 mm) − s(3.25 mm), both points ≥ 2δ from either end, is the interior
 *       slope ∝ q/K: within 2e-3 (measured 3.8e-4), i.e. the conductivity to 0.2 %;
 *     - the 6 points within 2δ of the face: the sink sits on the top row only and the
 *       nonlocal operator spreads it over a horizon, so there the solution may differ from the
 *       local one by a fraction of the suction rise across one horizon at the face,
 *       Δs_δ = s_ref(11.75 mm) − s_ref(10.25 mm) (0.9 % of s at 10 min, 2.1 % at 1 h):
 *       allowed 0.5 Δs_δ (measured 0.14 Δs_δ, at the second row, 2.9e-3 of s at 1 h).
 *  4. Against the reference at k_w (the continuum column the scene describes): the interior
 *     points within 5e-3 (measured 3.0e-3: the strip's slope is 1 − 1/β = 9 % flatter, the
 *     span 8.9 % smaller), the face points within 1e-2 (measured 7.6e-3).
 *  5. Water: the water lost read from the probe profile, ρ_w φ W Δ Σ (S_r,0 − S_r), equals the
 *     reference's ρ_w φ W ∫ (S_r,0 − S_r) dy to 3e-4 (measured 3.4e-5: one column stands for
 *     the strip, whose lateral variation is 4e-5 of s in the interior); history.csv's
 *     water_mass loss equals q_e W t ρ_w, the reference's outflow, to 1e-9 relative.
 *  7. With `discretization.surface_correction: moments` the strip conducts k_w (β = 1: each
 *     end's own half of the conductances carries a linear pressure's flux, and summed over a
 *     cut the two-sided flux is the sum of the own halves): against the plain k_w reference
 *     the tolerances of 3 and 5 hold (measured interior 7.9e-4, span 6.4e-4, face 0.25 of the
 *     drop over a horizon, water lost 2.1e-4), where the uncorrected run is 9 % off in span.
 *  6. Negative check (cheap: 2 s): the same scene with k_w = 2e-7 m/s fails 3 by far (span
 *     error 0.50 against 2e-3, interior error 1.4e-2 against 1e-3).  Measured by hand, each
 *     fails 3: k_w = 1.1e-7 m/s (span 9.0e-2, interior 2.8e-3), k_w = 5e-8 m/s (span 0.97),
 *     flux 2e-7 m/s (interior 1.4), porosity 0.5 (interior 0.36), K_w = 2.2 MPa (0.23),
 *     n = 1.3 (0.12).
 * Runs in a few seconds: two periporo runs of 360 steps and five small reference solves.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "report_data.h"

/* ---- the scene (inputs/drying_column_1d.yaml), SI */
#define PHI 0.25       /* porosity */
#define KSAT 1e-7      /* hydraulic conductivity k_w, m/s */
#define RHOW 1000.0    /* kg/m³ */
#define GRAV 9.81      /* m/s², in k̂ = k_w k_r/(ρ_w g) only (9.80665 would move the slope 3e-4) */
#define KWATER 2.2e9   /* water bulk modulus (the default), Pa */
#define VG_N 1.25      /* van Genuchten n; m = 1 − 1/n */
#define SAIR 1e5       /* air-entry suction s_a, Pa */
#define SUC0 1e5       /* initial suction, Pa */
#define QEVAP 1e-7     /* evaporation flux, m/s */
#define SLIMIT 1e7     /* suction limit, Pa */
#define HEIGHT 0.012   /* m */
#define WIDTH 0.004    /* m */
#define SPACING 0.0005 /* lattice spacing Δ, m */
#define RATIO 3.05     /* horizon ratio: δ = 3.05 Δ */
#define NPROBE 24
#define NOUT 3
static const double tout[NOUT] = {600, 1800, 3600};

/* tolerances (see the header) */
#define TOL_REF 1e-5    /* reference: two resolutions */
#define TOL_INT 1e-3    /* interior points, vs β k_w */
#define TOL_SPAN 2e-3   /* interior span, vs β k_w */
#define TOP_FRAC 0.5    /* face points, in units of Δs_δ / s */
#define TOL_INT_KW 5e-3 /* interior points, vs k_w */
#define TOL_TOP_KW 1e-2 /* face points, vs k_w */
#define TOL_LOST 3e-4   /* water lost from the probe profile */

/* ---- retention and Mualem conductivity, closed forms at suction s > 0 (own code).
 * y = (s/s_a)^n, t = 1/(1+y), S_e = (1+y)^(−m); S_e^(1/m) = t, so the Mualem bracket is
 * f = 1 − (1 − t)^m = 1 − (y t)^m, and df/dS_e = (1 − S_e^(1/m))^(m−1) S_e^(1/m − 1)
 * = (y t)^m/(y t) · t/S_e.  The column never comes near saturation (S_e ≤ 0.871), so
 * MODEL.md's regularisation above S_e = 1 − 1e-3 is not needed. */
typedef struct {
  double se, dse_ds, kr, dkr_ds;
} soil;

static soil soil_at(double s) {
  const double m = 1.0 - 1.0 / VG_N;
  soil v = {1.0, 0.0, 1.0, 0.0};
  if (s <= 0) return v;
  const double y = pow(s / SAIR, VG_N), t = 1.0 / (1.0 + y), q = y * t, qm = pow(q, m);
  v.se = pow(1.0 + y, -m);
  v.dse_ds = -m * VG_N * (y / s) * v.se * t;
  const double f = 1.0 - qm, df_dse = (qm / q) * (t / v.se);
  v.kr = sqrt(v.se) * f * f;
  v.dkr_ds = (0.5 / sqrt(v.se) * f * f + 2.0 * sqrt(v.se) * f * df_dse) * v.dse_ds;
  return v;
}

/* ---- the local finite-volume reference.
 * n cells of size h on [0, H], unknown p (Pa, p = −s) at the centres.  Per cell and step,
 *   R_k = h φ [S(p_k) − S(p_n,k) + S(p_n,k)(p_k − p_n,k)/K_w] − Δt (G_k+½ − G_k−½) = 0,
 * G_k+½ = K_f (p_k+1 − p_k)/h the water flowing from cell k+1 into k, K_f the mean (arithmetic,
 * or harmonic on request) of k̂ = k_w k_r/(ρ_w g), G_−½ = 0, G_n−½ = −q_e while the face
 * suction (extrapolated from the top cell by the flux, s + q_e h/(2 k̂)) is below the limit,
 * else K_top (−s_limit − p)/(h/2).  Newton on the exact tridiagonal Jacobian, Thomas
 * algorithm (the matrix is an M-matrix plus small dk_r terms: no pivoting needed). */
typedef struct {
  double s[NOUT][NPROBE]; /* suction at the probe heights, interpolated linearly */
  double lost_sr[NOUT];   /* ρ_w φ W ∫ (S_r,0 − S_r) dy, kg/m */
  double stored;          /* Σ of the storage increments over the run, kg/m */
  double smax_face;       /* largest face suction */
  double newton_per_step;
  int held; /* the suction limit was reached */
} fvres;

/* 0, or −1 when out of memory or Newton fails (then res is incomplete). */
static int fv_solve(int n, double dt, double kfac, int harmonic, fvres *res) {
  const double h = HEIGHT / n, kh = kfac * KSAT / (RHOW * GRAV);
  double *p = malloc(7 * (size_t)n * sizeof(double));
  soil *v = malloc((size_t)n * sizeof(soil));
  memset(res, 0, sizeof *res);
  if (!p || !v) {
    free(p);
    free(v);
    return -1;
  }
  double *pn = p + n, *a = pn + n, *b = a + n, *c = b + n, *r = c + n, *sn = r + n;
  for (int k = 0; k < n; ++k) p[k] = -SUC0;
  const double se0 = soil_at(SUC0).se;
  const long nsteps = lround(tout[NOUT - 1] / dt);
  long newton = 0;
  int o = 0;
  for (long step = 1; step <= nsteps; ++step) {
    memcpy(pn, p, (size_t)n * sizeof(double));
    for (int k = 0; k < n; ++k) sn[k] = soil_at(-pn[k]).se;
    for (int it = 0;; ++it) {
      for (int k = 0; k < n; ++k) v[k] = soil_at(-p[k]);
      for (int k = 0; k < n; ++k) {
        r[k] = h * PHI * ((v[k].se - sn[k]) + sn[k] * (p[k] - pn[k]) / KWATER);
        b[k] = h * PHI * (-v[k].dse_ds + sn[k] / KWATER); /* dS/dp = −dS_e/ds */
        a[k] = c[k] = 0;
      }
      for (int k = 0; k + 1 < n; ++k) {
        const double Kl = kh * v[k].kr, Kr = kh * v[k + 1].kr;
        double Kf, wl, wr; /* wl = ∂K_f/∂K_l, wr = ∂K_f/∂K_r */
        if (harmonic) {
          Kf = 2 * Kl * Kr / (Kl + Kr);
          wl = 2 * Kr * Kr / ((Kl + Kr) * (Kl + Kr));
          wr = 2 * Kl * Kl / ((Kl + Kr) * (Kl + Kr));
        } else {
          Kf = 0.5 * (Kl + Kr), wl = wr = 0.5;
        }
        const double g = (p[k + 1] - p[k]) / h, G = Kf * g;
        /* ∂G/∂p_k and ∂G/∂p_k+1; dK/dp = −dK/ds */
        const double dGl = -wl * kh * v[k].dkr_ds * g - Kf / h;
        const double dGr = -wr * kh * v[k + 1].dkr_ds * g + Kf / h;
        r[k] -= dt * G, b[k] -= dt * dGl, c[k] -= dt * dGr;
        r[k + 1] += dt * G, a[k + 1] += dt * dGl, b[k + 1] += dt * dGr;
      }
      const int top = n - 1;
      if (!res->held) {
        r[top] += dt * QEVAP;
      } else {
        const double Kt = kh * v[top].kr, dp = p[top] + SLIMIT;
        r[top] += dt * Kt * dp / (0.5 * h);
        b[top] += dt * (Kt - kh * v[top].dkr_ds * dp) / (0.5 * h);
      }
      for (int k = 1; k < n; ++k) {
        const double w = a[k] / b[k - 1];
        b[k] -= w * c[k - 1];
        r[k] -= w * r[k - 1];
      }
      r[top] /= b[top];
      for (int k = n - 2; k >= 0; --k) r[k] = (r[k] - c[k] * r[k + 1]) / b[k];
      double dmax = 0;
      for (int k = 0; k < n; ++k) p[k] -= r[k], dmax = fmax(dmax, fabs(r[k]));
      ++newton;
      if (dmax < 1e-6) break; /* Pa: 1e-11 of the suction */
      if (it == 50) {
        fprintf(stderr, "reference: Newton did not converge at step %ld\n", step);
        free(p);
        free(v);
        return -1;
      }
    }
    for (int k = 0; k < n; ++k)
      res->stored += RHOW * WIDTH * h * PHI *
                     (soil_at(-p[k]).se - sn[k] + sn[k] * (p[k] - pn[k]) / KWATER);
    if (!res->held) {
      const double sface = -p[n - 1] + QEVAP * 0.5 * h / (kh * soil_at(-p[n - 1]).kr);
      res->smax_face = fmax(res->smax_face, sface);
      if (sface >= SLIMIT) res->held = 1; /* from the next step on */
    }
    if (o < NOUT && fabs(step * dt - tout[o]) < 1e-6 * dt) {
      for (int j = 0; j < NPROBE; ++j) {
        const double u = (j + 0.5) * SPACING / h - 0.5;
        int k = (int)floor(u);
        k = k < 0 ? 0 : k > n - 2 ? n - 2 : k;
        const double w = u - k;
        res->s[o][j] = -((1 - w) * p[k] + w * p[k + 1]);
      }
      double l = 0;
      for (int k = 0; k < n; ++k) l += RHOW * PHI * WIDTH * h * (se0 - soil_at(-p[k]).se);
      res->lost_sr[o] = l;
      ++o;
    }
  }
  res->newton_per_step = (double)newton / (double)nsteps;
  free(p);
  free(v);
  return 0;
}

/* ---- the lattice strip's vertical conductivity relative to k̂, from MODEL.md's nonlocal
 * Darcy flow: inflow Q_i = Σ_j c_ij (p_j − p_i)/x V_j, c_ij = d k̂ (1/m_f,i + 1/m_f,j),
 * m_f,i = Σ_j x V_j over i's family (x ≤ δ, inside the strip).  Under p = G y every point's
 * Q vanishes (the families are symmetric in y away from the ends), and the flow through a
 * horizontal cut is Σ over bonds crossing it of c_ij G Δy/x V_i V_j; a bond of vertical
 * offset Δy = b Δ is cut in b rows.  Divided by k̂ G W this is β (exactly 1 on a full
 * family: the kernel's normalisation).  Lengths in units of Δ. */
static double strip_factor(void) {
  const int W = (int)lround(WIDTH / SPACING), R = (int)ceil(RATIO);
  const double d = 2.0, reach = RATIO * (1 + 1e-12);
  double mf[64] = {0};
  for (int a = 0; a < W; ++a)
    for (int da = -R; da <= R; ++da)
      for (int db = -R; db <= R; ++db)
        if ((da || db) && a + da >= 0 && a + da < W && hypot(da, db) <= reach)
          mf[a] += hypot(da, db);
  double flow = 0;
  for (int a = 0; a < W; ++a)
    for (int da = -R; da <= R; ++da)
      for (int db = 1; db <= R; ++db) {
        const double x = hypot(da, db);
        if (a + da < 0 || a + da >= W || x > reach) continue;
        flow += db * d * (1.0 / mf[a] + 1.0 / mf[a + da]) * db / x;
      }
  return flow / W;
}

/* ---- periporo runs and their files */
static char root[] = "/tmp/periporo-t504-XXXXXX";
static const char *exe;

static int run(const char *out, const char *args) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd,
           "%s run ../inputs/drying_column_1d.yaml %s -o %s/%s --quiet --set output.pictures=false"
           " > /dev/null 2> %s/%s.err",
           exe, args, root, out, root, out);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000;
}

/* Column index of `name` in a CSV header line, or −1. */
static int column(char *header, const char *name) {
  int c = 0;
  for (char *tok = strtok(header, ",\r\n"); tok; tok = strtok(NULL, ",\r\n"), ++c)
    if (!strcmp(tok, name)) return c;
  return -1;
}

/* Field `col` of a CSV line (NAN if missing); the line is not modified. */
static double field(const char *line, int col) {
  for (int c = 0; c < col; ++c) {
    line = strchr(line, ',');
    if (!line) return NAN;
    ++line;
  }
  return atof(line);
}

typedef struct {
  double s[NOUT][NPROBE], sr[NOUT][NPROBE], y[NPROBE];
  double water[NOUT]; /* water_mass at the output times */
  int rows;
} ppres;

static int read_run(const char *out, ppres *pr) {
  char path[1024], line[8192], hdr[8192];
  memset(pr, 0, sizeof *pr);
  snprintf(path, sizeof path, "%s/%s/probes.csv", root, out);
  FILE *f = fopen(path, "r");
  if (!f || !fgets(line, sizeof line, f)) {
    if (f) fclose(f);
    return -1;
  }
  int ct, cy, cs, cr;
  strcpy(hdr, line), ct = column(hdr, "time");
  strcpy(hdr, line), cy = column(hdr, "y");
  strcpy(hdr, line), cs = column(hdr, "suction");
  strcpy(hdr, line), cr = column(hdr, "S_r");
  int count[NOUT] = {0};
  while (ct >= 0 && cy >= 0 && cs >= 0 && cr >= 0 && fgets(line, sizeof line, f))
    for (int o = 0; o < NOUT; ++o)
      if (fabs(field(line, ct) - tout[o]) < 1e-6 && count[o] < NPROBE) {
        pr->s[o][count[o]] = field(line, cs);
        pr->sr[o][count[o]] = field(line, cr);
        pr->y[count[o]] = field(line, cy);
        ++count[o], ++pr->rows;
      }
  fclose(f);
  snprintf(path, sizeof path, "%s/%s/history.csv", root, out);
  f = fopen(path, "r");
  if (!f || !fgets(line, sizeof line, f)) {
    if (f) fclose(f);
    return -1;
  }
  strcpy(hdr, line), ct = column(hdr, "time");
  strcpy(hdr, line), cs = column(hdr, "water_mass");
  for (int o = 0; o < NOUT; ++o) pr->water[o] = NAN;
  while (ct >= 0 && cs >= 0 && fgets(line, sizeof line, f))
    for (int o = 0; o < NOUT; ++o)
      if (fabs(field(line, ct) - tout[o]) < 1e-6) pr->water[o] = field(line, cs);
  fclose(f);
  return pr->rows;
}

/* Errors of a run against a reference (relative, max over the output times). */
typedef struct {
  double interior, span, top, top_frac, lost;
} errs;

static errs compare(const ppres *pr, const fvres *ref, const char *label, int verbose) {
  const double delta = RATIO * SPACING, se0 = soil_at(SUC0).se;
  errs e = {0, 0, 0, 0, 0};
  for (int o = 0; o < NOUT; ++o) {
    int lo = -1, hi = -1;
    /* the suction rise across one horizon at the face (probe rows 23 and 20: 1.5 mm) */
    const double drop = (ref->s[o][NPROBE - 1] - ref->s[o][NPROBE - 4]) / ref->s[o][NPROBE - 1];
    double top = 0, lost = 0;
    for (int j = 0; j < NPROBE; ++j) {
      const double y = (j + 0.5) * SPACING, d = fabs(pr->s[o][j] - ref->s[o][j]) / ref->s[o][j];
      if (y <= HEIGHT - 2 * delta) e.interior = fmax(e.interior, d), hi = j;
      else top = fmax(top, d);
      if (y >= 2 * delta && lo < 0) lo = j;
      lost += RHOW * PHI * WIDTH * SPACING * (se0 - pr->sr[o][j]);
      if (verbose)
        printf("  %-6s t %4.0f s  y %5.2f mm: periporo %11.3f Pa, reference %11.3f Pa, %+.2e\n",
               label, tout[o], y * 1e3, pr->s[o][j], ref->s[o][j],
               (pr->s[o][j] - ref->s[o][j]) / ref->s[o][j]);
    }
    const double sp = pr->s[o][hi] - pr->s[o][lo], sq = ref->s[o][hi] - ref->s[o][lo];
    e.span = fmax(e.span, fabs(sp - sq) / sq);
    e.top = fmax(e.top, top);
    e.top_frac = fmax(e.top_frac, top / drop);
    e.lost = fmax(e.lost, fabs(lost - ref->lost_sr[o]) / ref->lost_sr[o]);
    if (verbose)
      printf("  %-6s t %4.0f s: span %.2f vs %.2f Pa (%+.2e); face drop over δ %.2e of s; "
             "water lost from S_r %.6e vs %.6e kg/m\n",
             label, tout[o], sp, sq, (sp - sq) / sq, drop, lost, ref->lost_sr[o]);
  }
  printf("%s: interior %.2e, span %.2e, face %.2e (%.2f of the drop over δ), lost %.2e\n", label,
         e.interior, e.span, e.top, e.top_frac, e.lost);
  return e;
}

/* 3 and 5: a run against the reference it should match. */
static void check_close(const errs *e, const char *what) {
  CHECK(e->interior <= TOL_INT, "%s: interior suction error %g", what, e->interior);
  CHECK(e->span <= TOL_SPAN, "%s: interior span error %g", what, e->span);
  CHECK(e->top_frac <= TOP_FRAC, "%s: face suction error %g of the drop over a horizon", what,
        e->top_frac);
  CHECK(e->lost <= TOL_LOST, "%s: water lost from S_r: error %g", what, e->lost);
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  exe = argv[1];
  CHECK(mkdtemp(root) != NULL, "mkdtemp");

  /* 1. the reference and its convergence */
  const double beta = strip_factor();
  static fvres coarse, fine, harm, dt10, kw;
  CHECK_EQ(fv_solve(240, 2.0, beta, 0, &coarse), 0);
  CHECK_EQ(fv_solve(480, 1.0, beta, 0, &fine), 0);
  CHECK_EQ(fv_solve(240, 2.0, beta, 1, &harm), 0);
  CHECK_EQ(fv_solve(240, 10.0, beta, 0, &dt10), 0);
  CHECK_EQ(fv_solve(480, 1.0, 1.0, 0, &kw), 0);
  double conv = 0, hdiff = 0, tdiff = 0;
  for (int o = 0; o < NOUT; ++o)
    for (int j = 0; j < NPROBE; ++j) {
      conv = fmax(conv, fabs(coarse.s[o][j] - fine.s[o][j]) / fine.s[o][j]);
      hdiff = fmax(hdiff, fabs(harm.s[o][j] - coarse.s[o][j]) / fine.s[o][j]);
      tdiff = fmax(tdiff, fabs(dt10.s[o][j] - coarse.s[o][j]) / fine.s[o][j]);
    }
  const double outflow = RHOW * QEVAP * WIDTH * tout[NOUT - 1];
  printf("strip conductivity factor beta = %.6f\n", beta);
  printf("reference: 240 cells/2 s vs 480/1 s %.2e, harmonic mean %.2e, 10 s steps %.2e; "
         "%.2f Newton iterations per step; face suction at most %.6g Pa; stored %.10e kg/m, "
         "outflow %.10e kg/m\n",
         conv, hdiff, tdiff, fine.newton_per_step, fine.smax_face, fine.stored, outflow);
  CHECK(conv <= TOL_REF, "reference resolutions differ by %g", conv);
  CHECK(hdiff <= 0.1 * TOL_REF, "harmonic and arithmetic face means differ by %g", hdiff);
  CHECK(tdiff <= TOL_REF, "the reference at 10 s steps differs by %g", tdiff);
  CHECK(fabs(fine.stored + outflow) <= 1e-9 * outflow, "reference balance %.12g vs %.12g",
        fine.stored, -outflow);
  CHECK(!fine.held && !kw.held && fine.smax_face < SLIMIT && kw.smax_face < SLIMIT,
        "the reference reached the suction limit (%g, %g Pa)", fine.smax_face, kw.smax_face);

  /* 2.–5. periporo against the references */
  static ppres base;
  CHECK_EQ(run("base", ""), 0);
  CHECK_EQ(read_run("base", &base), NOUT * NPROBE);
  for (int j = 0; j < NPROBE; ++j)
    CHECK(fabs(base.y[j] - (j + 0.5) * SPACING) < 1e-9, "probe %d at y = %g", j, base.y[j]);
  const errs eb = compare(&base, &fine, "beta", 1);
  check_close(&eb, "the run against beta k_w");
  const errs ek = compare(&base, &kw, "k_w", 0);
  CHECK(ek.interior <= TOL_INT_KW, "interior suction error %g vs k_w", ek.interior);
  CHECK(ek.top <= TOL_TOP_KW, "face suction error %g vs k_w", ek.top);
  const double w0 = RHOW * PHI * soil_at(SUC0).se * HEIGHT * WIDTH;
  for (int o = 0; o < NOUT; ++o) {
    const double out = RHOW * QEVAP * WIDTH * tout[o];
    CHECK(fabs(w0 - base.water[o] - out) <= 1e-9 * out, "t %g: water lost %.12g vs %.12g",
          tout[o], w0 - base.water[o], out);
  }

  /* 7. the surface correction (surface.h): each end's half of the conductances carries a
   * linear pressure's flux, so the flux summed over a horizontal cut is exactly the
   * continuum's (Σ_i of the two-sided tensor = Σ_i of the own halves, each I): the strip
   * conducts k_w, and the run meets the plain k_w reference within the tolerances the
   * uncorrected run meets at β k_w (measured 7.9e-4, 6.4e-4 and 0.25 of the drop) */
  static ppres corr;
  CHECK_EQ(run("corrected", "--set discretization.surface_correction=moments"), 0);
  CHECK_EQ(read_run("corrected", &corr), NOUT * NPROBE);
  const errs ec = compare(&corr, &kw, "k_w, corrected", 0);
  check_close(&ec, "the corrected run against k_w");
  FILE *rep = report_open("drying"); /* suction (kPa) against height at the last output */
  const int last = NOUT - 1;
  for (int j = 0; rep && j < NPROBE; ++j)
    fprintf(rep, "reference at beta k_w,%.6g,%.6g\n", 1e3 * base.y[j], 1e-3 * fine.s[last][j]);
  for (int j = 0; rep && j < NPROBE; ++j)
    fprintf(rep, "periporo (none),%.6g,%.6g\n", 1e3 * base.y[j], 1e-3 * base.s[last][j]);
  for (int j = 0; rep && j < NPROBE; ++j)
    fprintf(rep, "reference at k_w,%.6g,%.6g\n", 1e3 * base.y[j], 1e-3 * kw.s[last][j]);
  for (int j = 0; rep && j < NPROBE; ++j)
    fprintf(rep, "periporo (moments),%.6g,%.6g\n", 1e3 * corr.y[j], 1e-3 * corr.s[last][j]);
  if (rep) fclose(rep);
  for (int o = 0; o < NOUT; ++o) {
    const double out = RHOW * QEVAP * WIDTH * tout[o];
    CHECK(fabs(w0 - corr.water[o] - out) <= 1e-9 * out, "corrected, t %g: water lost %.12g vs %.12g",
          tout[o], w0 - corr.water[o], out);
  }

  /* 6. twice the conductivity must fail the comparison by far */
  static ppres k2;
  CHECK_EQ(run("k2", "--set material.hydraulic_conductivity=2e-7m/s"), 0);
  CHECK_EQ(read_run("k2", &k2), NOUT * NPROBE);
  const errs e2 = compare(&k2, &fine, "2 k_w", 0);
  CHECK(e2.span > 10 * TOL_SPAN && e2.interior > 5 * TOL_INT,
        "doubled conductivity not detected: span %g, interior %g", e2.span, e2.interior);

  char cmd[1200];
  snprintf(cmd, sizeof cmd, "rm -rf %s", root);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  return check_status("t504-drying-fv");
}
