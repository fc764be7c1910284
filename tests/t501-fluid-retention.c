/*
 * t501-fluid-retention — van Genuchten retention, Mualem conductivity and storage against
 * closed forms evaluated independently here in long double (MODEL.md "Unsaturated flow").
 *
 * Cases: the bar scene (n = 1.25, m = 0.45403 ≠ 1 − 1/n, s_a = 100 kPa), the wing scene
 * (n = 1.785, m = 1 − 1/n, s_a = 500 kPa), the other bar patch (m = 0.2, s_a = 34.2 kPa),
 * and one with residual/maximum saturation (S_res = 0.05, S_sat = 0.95, n = 2.5, m = 0.3).
 * Suction runs log-spaced from 1 mPa to 100 MPa, plus s = 0, p > 0, the regularisation
 * joint S_e = 1 − 10⁻³ and points just either side of it.
 *
 * Tolerances and why:
 *  - S_e, S_r, k_r, dS_r/dp, χ vs the long-double closed forms: 1e-12 relative (plus 1e-300
 *    absolute for underflow).  The code evaluates pow/expm1/log1p chains whose condition
 *    numbers are ≤ ~10 (k_r ∝ S_e^(½ + 2/m) at small S_e): tens of ulp at most; the reference
 *    takes the textbook route through S_e^(1/m) (the code uses 1/(1 + y)) in 64-bit-mantissa
 *    arithmetic, the bracket 1 − (1 − w)^m as −expm1(m log1p(−w)) (written out it loses
 *    ~1e-19/g to cancellation: 6e-10 at the smallest g here).  1e-12 leaves a wide margin.
 *  - Derivatives vs central finite differences with step h = 1e-3 s: truncation is
 *    (h/s)² |s³ f'''| / (6 |s f'|) ≲ 1e-6 (n + 1)² for these power-law-like functions, so
 *    1e-5 relative; round-off adds 4 ε |f| / h for S_r and 4 ε (|k_r| + |dk_r/dS_e|) / h for
 *    k_r (an error of ε in S_e moves k_r by ε dk_r/dS_e, up to ~300 ε on the linear part).
 *    Points where that round-off exceeds 1e-3 |f'| (near saturation f' h ≪ ε: the
 *    difference is all round-off) are not informative and skipped, as are differences
 *    straddling the joint (where dk_r/dp jumps); at least 25 points per case remain.
 *  - Continuity of k_r at the joint: |k_r(S_j⁺) − k_r(S_j⁻)| ≤ 1e-9 k_r for suctions 1e-10
 *    relative apart (the exact slope there is 14–57 in k_r per unit S_e).
 *  - MODEL.md numbers, to their printed digits: S_r = 0.730 ± 5e-4 and 0.9929 ± 5e-5.
 */
#include <float.h>
#include <math.h>

#include "check.h"
#include "periporo/fluid.h"

#define SJ (1.0L - 1e-3L) /* regularisation joint (MODEL.md) */

/* ---- independent closed forms (long double, straight from MODEL.md) */
static long double se_ld(const pp_retention *r, long double s) {
  return powl(1.0L + powl(s / r->air_entry, r->n), -(long double)r->m);
}

/* 1 − (1 − w)^m evaluated as −expm1(m log1p(−w)), w = S_e^(1/m): the bracket itself loses
 * ~1e-19/g relative to cancellation when written out (6e-10 at g = 1.7e-10 in the residual
 * case at 100 MPa) */
static long double kr_exact_ld(long double m, long double se) {
  long double g = -expm1l(m * log1pl(-powl(se, 1.0L / m)));
  return sqrtl(se) * g * g;
}

static long double kr_ld(const pp_retention *r, long double s) {
  if (s <= 0) return 1.0L;
  long double se = se_ld(r, s);
  if (se <= SJ) return kr_exact_ld(r->m, se);
  long double kj = kr_exact_ld(r->m, SJ);
  return kj + (1.0L - kj) * (se - SJ) / (1.0L - SJ);
}

static long double sr_ld(const pp_retention *r, long double s) {
  if (s <= 0) return r->maximum;
  return r->residual + ((long double)r->maximum - r->residual) * se_ld(r, s);
}

/* dS_r/dp = (S_sat − S_res) m n (s/s_a)^(n−1) / s_a (1 + y)^(−m−1) */
static long double dsr_ld(const pp_retention *r, long double s) {
  if (s <= 0) return 0.0L;
  long double y = powl(s / r->air_entry, r->n);
  return ((long double)r->maximum - r->residual) * r->m * r->n *
         powl(s / r->air_entry, r->n - 1.0L) / r->air_entry * powl(1.0L + y, -r->m - 1.0L);
}

static int rel_ok(long double got, long double want, long double rtol) {
  return fabsl(got - want) <= rtol * fabsl(want) + 1e-300L;
}

/* The suction at which S_e equals the joint. */
static double joint_suction(const pp_retention *r) {
  long double y = powl(SJ, -1.0L / r->m) - 1.0L;
  return (double)(r->air_entry * powl(y, 1.0L / r->n));
}

static void closed_forms(const pp_retention *r, const char *name) {
  const double phi = 0.4, Kw = 2.2e9;
  double suctions[300];
  int ns = 0;
  suctions[ns++] = 0.0;
  for (int e = -60; e <= 160; ++e) suctions[ns++] = pow(10.0, e / 20.0); /* 1 mPa .. 100 MPa */
  const double sj = joint_suction(r);
  const double rel[] = {-1e-6, -1e-9, 0.0, 1e-9, 1e-6};
  for (int k = 0; k < 5; ++k) suctions[ns++] = sj * (1.0 + rel[k]);
  int bad_se = 0, bad_sr = 0, bad_kr = 0, bad_dsr = 0, bad_chi = 0, bad_range = 0;
  long double worst_kr = 0, worst_dsr = 0;
  for (int k = 0; k < ns; ++k) {
    const double s = suctions[k], p = -s;
    const double se = pp_fluid_effective_saturation(r, p);
    const double sr = pp_fluid_saturation(r, p);
    const double kr = pp_fluid_relative_conductivity(r, p);
    const double dsr = pp_fluid_dsaturation(r, p);
    const double chi = pp_fluid_storage(r, phi, Kw, p);
    const long double sr_w = sr_ld(r, s), dsr_w = dsr_ld(r, s);
    if (!rel_ok(se, s > 0 ? se_ld(r, s) : 1.0L, 1e-12L)) {
      ++bad_se;
      fprintf(stderr, "%s: s = %g: S_e %.17g vs %.17Lg\n", name, s, se, se_ld(r, s));
    }
    if (!rel_ok(sr, sr_w, 1e-12L)) ++bad_sr;
    if (kr > 0) worst_kr = fmaxl(worst_kr, fabsl(kr - kr_ld(r, s)) / kr_ld(r, s));
    if (dsr > 0) worst_dsr = fmaxl(worst_dsr, fabsl(dsr - dsr_w) / dsr_w);
    if (!rel_ok(kr, kr_ld(r, s), 1e-12L)) {
      ++bad_kr;
      fprintf(stderr, "%s: s = %g: k_r %.17g vs %.17Lg\n", name, s, kr, kr_ld(r, s));
    }
    if (!rel_ok(dsr, dsr_w, 1e-12L)) {
      ++bad_dsr;
      fprintf(stderr, "%s: s = %g: dS_r/dp %.17g vs %.17Lg\n", name, s, dsr, dsr_w);
    }
    if (!rel_ok(chi, phi * dsr_w + phi * sr_w / Kw, 1e-12L)) ++bad_chi;
    if (!(se >= 0 && se <= 1 && kr >= 0 && kr <= 1 && dsr >= 0)) ++bad_range;
  }
  CHECK(bad_se == 0, "%s: %d S_e values off", name, bad_se);
  CHECK(bad_sr == 0, "%s: %d S_r values off", name, bad_sr);
  CHECK(bad_kr == 0, "%s: %d k_r values off", name, bad_kr);
  CHECK(bad_dsr == 0, "%s: %d dS_r/dp values off", name, bad_dsr);
  CHECK(bad_chi == 0, "%s: %d storage values off", name, bad_chi);
  CHECK(bad_range == 0, "%s: %d values out of range", name, bad_range);

  /* p ≥ 0: saturated, flat */
  const double pos[] = {0.0, 1.0, 1e5};
  for (int k = 0; k < 3; ++k) {
    CHECK(pp_fluid_saturation(r, pos[k]) == r->maximum, "%s: S_r(p = %g)", name, pos[k]);
    CHECK(pp_fluid_effective_saturation(r, pos[k]) == 1.0, "%s: S_e(p = %g)", name, pos[k]);
    CHECK(pp_fluid_relative_conductivity(r, pos[k]) == 1.0, "%s: k_r(p = %g)", name, pos[k]);
    CHECK(pp_fluid_dsaturation(r, pos[k]) == 0.0, "%s: dS_r/dp(p = %g)", name, pos[k]);
    CHECK(pp_fluid_drelative_conductivity(r, pos[k]) == 0.0, "%s: dk_r/dp(p = %g)", name, pos[k]);
    CHECK_NEAR(pp_fluid_storage(r, phi, Kw, pos[k]), phi * r->maximum / Kw, 1e-16 * phi / Kw);
  }

  /* continuity of k_r at the joint (and of k_r towards p → 0⁻) */
  const double klo = pp_fluid_relative_conductivity(r, -sj * (1 + 1e-10));
  const double khi = pp_fluid_relative_conductivity(r, -sj * (1 - 1e-10));
  CHECK(fabs(khi - klo) <= 1e-9 * klo, "%s: k_r jumps at the joint: %.17g vs %.17g", name, klo,
        khi);
  CHECK(pp_fluid_effective_saturation(r, -sj * (1 + 1e-6)) < SJ &&
            pp_fluid_effective_saturation(r, -sj * (1 - 1e-6)) > SJ,
        "%s: joint suction misplaced", name);
  CHECK_NEAR(pp_fluid_relative_conductivity(r, -1e-9), 1.0, 1e-9);

  /* derivatives vs central differences, h = 1e-3 s */
  int bad_fd = 0, nfd = 0;
  for (int e = -40; e <= 160; e += 5) {
    const double s = pow(10.0, e / 20.0), h = 1e-3 * s;
    const double sep = pp_fluid_effective_saturation(r, -(s - h));
    const double sem = pp_fluid_effective_saturation(r, -(s + h));
    if ((sep > SJ) != (sem > SJ)) continue; /* straddles the kink of k_r */
    const double fd_s = (pp_fluid_saturation(r, -s + h) - pp_fluid_saturation(r, -s - h)) / (2 * h);
    const double fd_k = (pp_fluid_relative_conductivity(r, -s + h) -
                         pp_fluid_relative_conductivity(r, -s - h)) / (2 * h);
    const double ds = pp_fluid_dsaturation(r, -s), dk = pp_fluid_drelative_conductivity(r, -s);
    /* round-off of one evaluation: a few ε of S_e (pow of 1 + y), times dk_r/dS_e for k_r */
    const double dse = ds / (r->maximum - r->residual), dk_dse = dse > 0 ? dk / dse : 0.0;
    const double ro_s = 4 * DBL_EPSILON * pp_fluid_saturation(r, -s) / h;
    const double ro_k =
        4 * DBL_EPSILON * (pp_fluid_relative_conductivity(r, -s) + fabs(dk_dse)) / h;
    if (ro_s > 1e-3 * fabs(ds) || ro_k > 1e-3 * fabs(dk)) continue; /* FD not informative */
    ++nfd;
    const double tol_s = 1e-5 * fabs(ds) + ro_s, tol_k = 1e-5 * fabs(dk) + ro_k;
    if (fabs(fd_s - ds) > tol_s || fabs(fd_k - dk) > tol_k) {
      ++bad_fd;
      fprintf(stderr, "%s: s = %g: dS_r/dp %.10g vs FD %.10g, dk_r/dp %.10g vs FD %.10g\n", name,
              s, ds, fd_s, dk, fd_k);
    }
  }
  printf("%s: worst relative error k_r %.2Lg, dS_r/dp %.2Lg; %d finite-difference points\n",
         name, worst_kr, worst_dsr, nfd);
  CHECK(nfd >= 25, "%s: only %d finite-difference points", name, nfd);
  CHECK(bad_fd == 0, "%s: %d derivative mismatches", name, bad_fd);

  /* on the linear part dk_r/dp = slope dS_e/dp, slope = (1 − k_r(S_j)) / (1 − S_j) */
  const double s_lin = 0.5 * sj, se_lin = pp_fluid_effective_saturation(r, -s_lin);
  const double slope = (double)((1.0L - kr_exact_ld(r->m, SJ)) / (1.0L - SJ));
  const double dse = pp_fluid_dsaturation(r, -s_lin) / (r->maximum - r->residual);
  CHECK(se_lin > SJ, "%s: half the joint suction is not on the linear part", name);
  CHECK(rel_ok(pp_fluid_drelative_conductivity(r, -s_lin), (long double)slope * dse, 1e-12L),
        "%s: linear-part derivative %.17g vs %.17g", name,
        pp_fluid_drelative_conductivity(r, -s_lin), slope * dse);
}

int main(void) {
  const pp_retention bar = {1.25, 0.45403, 100e3, 0.0, 1.0};
  const pp_retention wing = {1.785, 1.0 - 1.0 / 1.785, 500e3, 0.0, 1.0};
  const pp_retention patch = {1.25, 0.2, 34.2e3, 0.0, 1.0};
  const pp_retention resid = {2.5, 0.3, 20e3, 0.05, 0.95};
  closed_forms(&bar, "bar");
  closed_forms(&wing, "wing");
  closed_forms(&patch, "patch");
  closed_forms(&resid, "residual");

  /* MODEL.md: the bar scene's S_r(100 kPa) = 0.730, the wing's S_r(50 kPa) = 0.9929 */
  CHECK_NEAR(pp_fluid_saturation(&bar, -100e3), 0.730, 5e-4);
  CHECK_NEAR(pp_fluid_saturation(&wing, -50e3), 0.9929, 5e-5);
  /* the other patch: same S_r, far smaller k_r (MODEL.md: 35×) */
  const double kb = pp_fluid_relative_conductivity(&bar, -100e3);
  const double kp = pp_fluid_relative_conductivity(&patch, -100e3);
  printf("bar patch: S_r %.5f vs %.5f; k_r %.4g vs %.4g (ratio %.1f)\n",
         pp_fluid_saturation(&bar, -100e3), pp_fluid_saturation(&patch, -100e3), kb, kp, kb / kp);
  CHECK_NEAR(pp_fluid_saturation(&patch, -100e3), 0.730, 5e-4);
  CHECK(kb / kp > 30 && kb / kp < 40, "k_r ratio of the two bar patches %g, MODEL.md says 35",
        kb / kp);
  /* residual and maximum saturation shift and scale S_r, not S_e or k_r */
  const pp_retention unit = {2.5, 0.3, 20e3, 0.0, 1.0};
  const double se = pp_fluid_effective_saturation(&unit, -30e3);
  CHECK(pp_fluid_effective_saturation(&resid, -30e3) == se, "S_e depends on S_res, S_sat");
  CHECK(pp_fluid_relative_conductivity(&resid, -30e3) ==
            pp_fluid_relative_conductivity(&unit, -30e3),
        "k_r depends on S_res, S_sat");
  CHECK_NEAR(pp_fluid_saturation(&resid, -30e3), 0.05 + 0.9 * se, 1e-15);
  return check_status("t501-fluid-retention");
}
