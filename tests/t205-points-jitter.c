/*
 * t205-points-jitter — discretization.jitter moves each point off its lattice site by an
 * independent uniform shift in [−j, j] per axis, and changes nothing else.
 *
 * The wing scene at 2 mm (5,041 points; the grips are boundary regions), built with
 * jitter 0 and jitter 0.4 mm (0.2Δ) from the generator (lattice order, the same index in
 * both clouds):
 *  1. the same points: count, boxes, flags, regions and volumes equal point by point;
 *  2. every shift is within [−j, j] on every axis, and pp_points_site gives back the
 *     unjittered position exactly (the pictures draw a point in its cell by it);
 *  3. the shifts are uniform on [−j, j]: over the 10,082 components the mean is within
 *     4 standard errors of 0 (j / sqrt(3N) each) and the mean square within 5 % of j²/3
 *     (its relative standard error is sqrt(4/5 / N) = 0.9 %: 5 % is over 5 of them); both
 *     halves of the interval are used (min < −0.95 j, max > 0.95 j);
 *  4. the same cloud, bit for bit, on 1 and 2 threads; another seed gives another cloud
 *     (every point moved) and seed 1 is the default.
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/points.h"
#include "periporo/scene.h"

static pp_points *cloud(const char *jitter, const char *seed, int threads) {
  char js[64], ss[64];
  snprintf(js, sizeof js, "discretization.jitter=%s", jitter);
  snprintf(ss, sizeof ss, "discretization.seed=%s", seed);
  const char *sets[] = {"discretization.spacing=2mm", js, ss};
  pp_scene *s = NULL;
  pp_points *p = NULL;
  CHECK(pp_scene_load("../inputs/oblique_crack_2d.yaml", sets, seed[0] ? 3 : 2, &s) == 0,
        "scene: %s", pp_error_message());
  omp_set_num_threads(threads);
  if (s) CHECK(pp_points_from_scene(s, &p) == 0, "points: %s", pp_error_message());
  pp_scene_destroy(&s);
  return p;
}

int main(void) {
  const double j = 0.4e-3;
  pp_points *a = cloud("0", "", 2), *b = cloud("0.4mm", "", 1), *c = cloud("0.4mm", "", 2);
  pp_points *d = cloud("0.4mm", "7", 2), *e = cloud("0.4mm", "1", 2);
  if (!a || !b || !c || !d || !e) goto done;
  CHECK(a->lattice && a->jitter == 0 && !b->lattice && b->jitter == j, "lattice flags");

  /* 1. the same points */
  CHECK(a->n == b->n && a->n == 5041, "points %d and %d (5,041 expected)", (int)a->n, (int)b->n);
  if (a->n != b->n) goto done;
  const pp_idx n = a->n;
  int same = 1;
  for (pp_idx i = 0; i < n; ++i)
    same &= a->box[i] == b->box[i] && a->flags[i] == b->flags[i] &&
            a->regions[i] == b->regions[i] && a->vol[i] == b->vol[i];
  CHECK(same, "boxes, flags, regions or volumes differ");
  for (int k = 0; k < 3; ++k) CHECK(a->lo[k] == b->lo[k] && a->hi[k] == b->hi[k], "bounds");

  /* 2, 3. the shifts */
  double sum = 0, sum2 = 0, lo = INFINITY, hi = -INFINITY;
  int inside = 1, site = 1;
  for (pp_idx i = 0; i < n; ++i) {
    double q[3];
    pp_points_site(b, i, q);
    for (int k = 0; k < 2; ++k) {
      const double dx = b->x[k][i] - a->x[k][i];
      inside &= fabs(dx) <= j;
      site &= q[k] == a->x[k][i];
      sum += dx, sum2 += dx * dx;
      lo = fmin(lo, dx), hi = fmax(hi, dx);
    }
  }
  const double N = 2.0 * (double)n, mean = sum / N, ms = sum2 / N;
  printf("shifts: mean %.3e m (standard error %.3e), mean square / (j^2/3) = %.4f, range "
         "[%.3f, %.3f] j\n", mean, j / sqrt(3.0 * N), ms / (j * j / 3.0), lo / j, hi / j);
  CHECK(inside, "a shift exceeds the jitter");
  CHECK(site, "pp_points_site does not give back the lattice site");
  CHECK(fabs(mean) <= 4.0 * j / sqrt(3.0 * N), "mean shift %g m", mean);
  CHECK(fabs(ms / (j * j / 3.0) - 1.0) <= 0.05, "mean square %g, uniform gives %g", ms,
        j * j / 3.0);
  CHECK(lo < -0.95 * j && hi > 0.95 * j, "shifts span only [%g, %g] j", lo / j, hi / j);

  /* 4. determinism and the seed */
  int bits = 1, dseed = 1, dflt = 1;
  for (pp_idx i = 0; i < n; ++i)
    for (int k = 0; k < 2; ++k) {
      bits &= memcmp(&b->x[k][i], &c->x[k][i], sizeof(double)) == 0;
      dflt &= memcmp(&b->x[k][i], &e->x[k][i], sizeof(double)) == 0;
    }
  for (pp_idx i = 0; i < n; ++i) dseed &= b->x[0][i] != d->x[0][i] || b->x[1][i] != d->x[1][i];
  CHECK(bits, "the jittered cloud differs between 1 and 2 threads");
  CHECK(dseed, "seed 7 leaves a point where seed 1 put it");
  CHECK(dflt, "seed 1 is not the default");
done:
  pp_points_destroy(&a);
  pp_points_destroy(&b);
  pp_points_destroy(&c);
  pp_points_destroy(&d);
  pp_points_destroy(&e);
  return check_status("t205-points-jitter");
}
