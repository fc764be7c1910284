/*
 * t412-heterogeneity — the critical stretch's random field (material.fracture.heterogeneity,
 * breakage.h), and breakage under it (argv[1] is the executable).
 *
 * The field, on a 40³ block at Δ = 1 mm with ℓ = 4 mm and spread 0.2:
 *  - every factor positive and finite; the mean of h within 0.05 of 1 and its standard
 *    deviation within 30 % of the spread (the block holds some (40/4)³ = 1,000 correlation
 *    volumes, and 256 modes leave one seed's variance ~6 % off: both well inside);
 *  - the correlation of ln h at a lag of ℓ along x within [0.45, 0.75] of its variance (the
 *    Gaussian covariance gives exp(−1/2) = 0.61), and below 0.2 at 3ℓ (exp(−4.5) = 0.01);
 *  - the same bits at 1 and 2 threads and for the same positions in reverse order (the field
 *    is a function of the position and the seed only); another seed gives another field.
 * Breakage, under a homogeneous expansion u = ε x, where every bond's stretch is ε:
 *  - with s_cr = ε the bonds broken are exactly those with (h_i + h_j)/2 ≤ 1, checked bond by
 *    bond, and the largest stretch over threshold before it is ε / min (h_i + h_j)/2;
 *  - without the field every bond breaks at s_cr just below ε, none just above (a perfect
 *    lattice breaks all its equivalent bonds at once: what the field is for).
 * End to end, the restrained uniform drying of t505 (2D) held at 60 kPa of suction: without
 * the field no bond breaks (every bond stays just below its limit together), with spread 0.3
 * and ℓ = 3 mm between 10 % and 90 % of them do (measured 43 %); 1 and 2 threads break the
 * same bonds; another seed breaks a different number.
 * Through a restart: the dry wing at 3 mm, 10 s steps to 3,000 s, with the field and the
 * surface correction (both rebuilt from the scene at start, neither kept in the checkpoint):
 * stopped after 150 steps (--max-steps) and continued with --restart, its history (but the
 * clock) and its last field file equal an uninterrupted run's byte for byte, with bonds broken.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "solid_fixture.h"
#include "test_files.h"
#include "periporo/breakage.h"

static void field_statistics(void) {
  const int side = 40;
  const double h = 1e-3, ell = 4e-3, spread = 0.2;
  const pp_idx ns[3] = {side, side, side};
  pp_points *p = NULL;
  CHECK(pp_points_block(3, ns, h, &p) == 0, "block");
  if (!p) return;
  const pp_idx n = p->n;
  double *f1 = malloc((size_t)n * sizeof *f1), *f2 = malloc((size_t)n * sizeof *f2);
  double *f3 = malloc((size_t)n * sizeof *f3), *xs = malloc((size_t)n * 3 * sizeof *xs);
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  CHECK(pp_breakage_field(p, spread, ell, 7, f1) == 0, "field");
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  CHECK(pp_breakage_field(p, spread, ell, 7, f2) == 0, "field");
  CHECK(memcmp(f1, f2, (size_t)n * sizeof *f1) == 0, "1 vs 2 threads differ");
  CHECK(pp_breakage_field(p, spread, ell, 8, f3) == 0, "field");
  CHECK(memcmp(f1, f3, (size_t)n * sizeof *f1) != 0, "seeds 7 and 8 give the same field");
  /* reverse order: the same positions, the same factors */
  for (pp_idx i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) xs[3 * (size_t)(n - 1 - i) + d] = p->x[d][i];
  pp_points *q = NULL;
  CHECK(pp_points_from_array(3, n, xs, h * h * h, &q) == 0, "reversed cloud");
  if (q) {
    CHECK(pp_breakage_field(q, spread, ell, 7, f3) == 0, "field");
    int same = 1;
    for (pp_idx i = 0; i < n; ++i) same &= f3[n - 1 - i] == f1[i];
    CHECK(same, "the field depends on the point order");
    pp_points_destroy(&q);
  }
  /* moments */
  double mean = 0, var = 0, lmean = 0, lvar = 0;
  int bad = 0;
  for (pp_idx i = 0; i < n; ++i) {
    bad += !(f1[i] > 0 && isfinite(f1[i]));
    mean += f1[i] / n, lmean += log(f1[i]) / n;
  }
  for (pp_idx i = 0; i < n; ++i) {
    var += (f1[i] - mean) * (f1[i] - mean) / n;
    lvar += (log(f1[i]) - lmean) * (log(f1[i]) - lmean) / n;
  }
  /* lagged correlation of ln h along x: the block's points by lattice site */
  double *L = calloc((size_t)side * side * side, sizeof *L);
  for (pp_idx i = 0; i < n; ++i) {
    const int a = (int)lround(p->x[0][i] / h - 0.5), b = (int)lround(p->x[1][i] / h - 0.5),
              c = (int)lround(p->x[2][i] / h - 0.5);
    L[((size_t)a * side + b) * side + c] = log(f1[i]) - lmean;
  }
  double cov[2] = {0, 0};
  const int lag[2] = {4, 12};
  for (int t = 0; t < 2; ++t) {
    double s = 0;
    int cnt = 0;
    for (int a = 0; a + lag[t] < side; ++a)
      for (int b = 0; b < side; ++b)
        for (int c = 0; c < side; ++c, ++cnt)
          s += L[((size_t)a * side + b) * side + c] * L[((size_t)(a + lag[t]) * side + b) * side + c];
    cov[t] = s / cnt / lvar;
  }
  printf("field: mean %.4f, std %.4f (spread %.2f), correlation of ln h at l %.3f (Gaussian "
         "0.607), at 3 l %.3f\n", mean, sqrt(var), spread, cov[0], cov[1]);
  CHECK_EQ(bad, 0);
  CHECK(fabs(mean - 1) <= 0.05, "mean %g", mean);
  CHECK(fabs(sqrt(var) / spread - 1) <= 0.3, "std %g against spread %g", sqrt(var), spread);
  CHECK(cov[0] >= 0.45 && cov[0] <= 0.75, "correlation at l: %g", cov[0]);
  CHECK(fabs(cov[1]) < 0.2, "correlation at 3 l: %g", cov[1]);
  free(f1), free(f2), free(f3), free(xs), free(L);
  pp_points_destroy(&p);
}

static void breaking(void) {
  fixture fx;
  const pp_idx ns[3] = {12, 12, 12};
  if (fixture_make(&fx, 3, ns, 1e-3, 3.05e-3, PP_PARTIAL_NONE, 1, NULL) != 0) {
    fixture_free(&fx);
    return;
  }
  const pp_points *p = fx.p;
  const pp_bonds *b = fx.b;
  const pp_idx n = p->n;
  const double eps = 1e-3;
  double *u = malloc((size_t)n * 3 * sizeof *u), *hf = malloc((size_t)n * sizeof *hf);
  for (pp_idx i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) u[(size_t)i * 3 + d] = eps * p->x[d][i];
  /* without the field: all or nothing */
  CHECK_EQ(pp_solid_break(fx.s, u, eps * (1 + 1e-9), 0), 0);
  CHECK_EQ(pp_solid_break(fx.s, u, eps * (1 - 1e-9), 0), b->nbonds);
  memset(fx.s->state, 0, (size_t)b->nbonds);
  fx.s->nbroken = 0;
  /* with it */
  CHECK(pp_breakage_field(p, 0.2, 3e-3, 3, hf) == 0, "field");
  CHECK(pp_solid_set_threshold(fx.s, hf) == 0, "threshold");
  double hmin = INFINITY;
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) hmin = fmin(hmin, 0.5 * (hf[i] + hf[b->j[k]]));
  const double ms = pp_solid_max_stretch(fx.s, u, 0);
  CHECK(fabs(ms - eps / hmin) <= 1e-12 * ms, "largest normalised stretch %g vs %g", ms, eps / hmin);
  const int64_t nb = pp_solid_break(fx.s, u, eps, 0);
  int64_t expect = 0, wrong = 0;
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      const double dot = (p->x[0][j] - p->x[0][i]) * (u[3 * (size_t)j] - u[3 * (size_t)i]) +
                         (p->x[1][j] - p->x[1][i]) * (u[3 * (size_t)j + 1] - u[3 * (size_t)i + 1]) +
                         (p->x[2][j] - p->x[2][i]) * (u[3 * (size_t)j + 2] - u[3 * (size_t)i + 2]);
      const double x = pp_bond_len(b, k), st = dot / (x * x);
      const int should = st >= eps * 0.5 * (hf[i] + hf[j]);
      expect += should;
      wrong += should != ((fx.s->state[k] & PP_BOND_BROKEN) != 0);
    }
  printf("breaking at s_cr = eps under the field: %lld of %lld directed bonds\n", (long long)nb,
         (long long)b->nbonds);
  CHECK_EQ(wrong, 0);
  CHECK_EQ(nb, expect);
  CHECK(nb > b->nbonds / 10 && nb < b->nbonds * 9 / 10, "%lld of %lld broke", (long long)nb,
        (long long)b->nbonds);
  free(u), free(hf);
  fixture_free(&fx);
}

/* bonds_broken of summary.json after the restrained drying at 60 kPa; -1 if the run failed */
static long drying(const char *exe, const char *dir, const char *extra) {
  char cmd[4096], path[1200];
  snprintf(cmd, sizeof cmd,
           "%s run scenes/t505-restrained-2d.yaml --quiet -o %s --set 'boundary.dry.pressure=-60kPa' "
           "%s > %s.log 2>&1", exe, dir, extra, dir);
  int st = system(cmd);
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) return -1;
  snprintf(path, sizeof path, "%s/summary.json", dir);
  char *js = slurp(path, NULL);
  const char *at = js ? strstr(js, "\"bonds_broken\":") : NULL;
  long v = at ? atol(at + strlen("\"bonds_broken\":")) : -1;
  free(js);
  return v;
}

static void restart(const char *exe, const char *root) {
  const char *sets = "--set discretization.spacing=3mm --set time.step=10s --set physics.flow=false "
                     "--set output.pictures=false --set 'output.times=[3000s]' "
                     "--set discretization.surface_correction=moments "
                     "--set material.fracture.heterogeneity.spread=0.1";
  char cmd[4096], a[1200], b[1200];
  snprintf(a, sizeof a, "%s/whole", root);
  snprintf(b, sizeof b, "%s/pieces", root);
  int ok = 1;
  snprintf(cmd, sizeof cmd, "%s run ../inputs/oblique_crack_2d.yaml --quiet -o %s %s > %s.log 2>&1",
           exe, a, sets, a);
  ok &= system(cmd) == 0;
  snprintf(cmd, sizeof cmd, "%s run ../inputs/oblique_crack_2d.yaml --quiet -o %s %s --max-steps 150 "
           "> %s.log 2>&1", exe, b, sets, b);
  ok &= system(cmd) == 0;
  snprintf(cmd, sizeof cmd, "%s run ../inputs/oblique_crack_2d.yaml --quiet --restart %s %s >> %s.log 2>&1",
           exe, b, sets, b);
  ok &= system(cmd) == 0;
  CHECK(ok, "a run of the restart check failed (see %s.log, %s.log)", a, b);
  char *ha = history_without_clock(a), *hb = history_without_clock(b);
  CHECK(ha && hb && strcmp(ha, hb) == 0, "the restarted history differs from the whole run's");
  free(ha), free(hb);
  char fa[1300], fb[1300];
  snprintf(fa, sizeof fa, "%s/fields_00001.vtu", a);
  snprintf(fb, sizeof fb, "%s/fields_00001.vtu", b);
  size_t na = 0, nb = 0;
  char *va = slurp(fa, &na), *vb = slurp(fb, &nb);
  CHECK(va && vb && na == nb && memcmp(va, vb, na) == 0, "the restarted field file differs");
  free(va), free(vb);
  snprintf(fa, sizeof fa, "%s/summary.json", a);
  char *js = slurp(fa, NULL);
  const char *at = js ? strstr(js, "\"bonds_broken\":") : NULL;
  const long broken = at ? atol(at + strlen("\"bonds_broken\":")) : 0;
  printf("restart with the field and the correction: %ld directed bonds broken, the same bits\n", broken);
  CHECK(broken > 0, "no bond broke: the restart check sees no breakage");
  free(js);
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  field_statistics();
  breaking();
  char root[] = "/tmp/periporo-t412-XXXXXX", dir[1200];
  CHECK(mkdtemp(root) != NULL, "mkdtemp");
  const char *field = "--set material.fracture.heterogeneity.spread=0.3 "
                      "--set material.fracture.heterogeneity.correlation_length=3mm";
  char with1[512], with2[512], seed2[512];
  snprintf(with1, sizeof with1, "%s --threads 1", field);
  snprintf(with2, sizeof with2, "%s --threads 2", field);
  snprintf(seed2, sizeof seed2, "%s --set material.fracture.heterogeneity.seed=2", field);
  snprintf(dir, sizeof dir, "%s/none", root);
  const long none = drying(argv[1], dir, "");
  snprintf(dir, sizeof dir, "%s/field1", root);
  const long f1 = drying(argv[1], dir, with1);
  snprintf(dir, sizeof dir, "%s/field2", root);
  const long f2 = drying(argv[1], dir, with2);
  snprintf(dir, sizeof dir, "%s/seed2", root);
  const long s2 = drying(argv[1], dir, seed2);
  const long all = 24712; /* the scene's directed bonds (t505) */
  printf("restrained drying at 60 kPa: %ld directed bonds broken without the field, %ld with "
         "it (1 thread), %ld (2 threads), %ld with seed 2, of %ld\n", none, f1, f2, s2, all);
  CHECK_EQ(none, 0);
  CHECK(f1 > all / 10 && f1 < all * 9 / 10, "with the field %ld of %ld broke", f1, all);
  CHECK_EQ(f1, f2);
  CHECK(s2 > 0 && s2 != f1, "seed 2 broke %ld, seed 1 %ld", s2, f1);
  restart(argv[1], root);
  if (!check_failures_) {
    snprintf(dir, sizeof dir, "rm -rf '%s'", root);
    if (system(dir) != 0) fprintf(stderr, "could not remove %s\n", root);
  }
  return check_status("t412-heterogeneity");
}
