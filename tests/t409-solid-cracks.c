/*
 * t409-solid-cracks — cracks are the connected sets of fracture points.
 *
 * pp_solid_cracks on damage fields made by hand on lattice blocks, whose crack count is known
 * by construction (the reference is the construction itself):
 *  - 3D, 20 × 6 × 6: two slabs of fracture points (x layers 5 and 12–13) are 2 cracks; a
 *    third layer next to the second (14) joins it (still 2); a layer at 8 with ζ just below
 *    the threshold is no crack until the threshold drops below its ζ (then 3);
 *  - every point of one slab carries one label, the two slabs different ones, the others −1;
 *  - points one spacing apart along a cell diagonal are one crack (√3 Δ in 3D, √2 Δ in 2D);
 *    points two spacings apart are separate cracks (the reach is the cell diagonal, not the
 *    horizon of 3.05 Δ, which would join them);
 *  - the count does not depend on the point numbering (the cell renumbering shuffles it).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "solid_fixture.h"

#define H 1e-3
#define RATIO 3.05

/* lattice index of point i along axis a (points sit at (k + 1/2) Δ) */
static int idx(const pp_points *p, pp_idx i, int a) { return (int)floor(p->x[a][i] / H); }

int main(void) {
  fixture fx;
  const pp_idx ns3[3] = {20, 6, 6};
  if (fixture_make(&fx, 3, ns3, H, RATIO * H, PP_PARTIAL_NONE, 1, NULL) != 0)
    return check_status("t409-solid-cracks");
  const pp_idx n = fx.p->n;
  double *zeta = calloc((size_t)n, sizeof *zeta);
  pp_idx *lab = calloc((size_t)n, sizeof *lab);

  /* two slabs */
  for (pp_idx i = 0; i < n; ++i) {
    const int ix = idx(fx.p, i, 0);
    zeta[i] = (ix == 5 || ix == 12 || ix == 13) ? 0.6 : (ix == 8 ? 0.49 : 0.1);
  }
  int64_t c = pp_solid_cracks(fx.s, zeta, 0.5, lab);
  printf("3D slabs at x = 5 and 12-13: %lld cracks\n", (long long)c);
  CHECK_EQ(c, 2);
  pp_idx l5 = -2, l12 = -2;
  int same = 1, rest = 1;
  for (pp_idx i = 0; i < n; ++i) {
    const int ix = idx(fx.p, i, 0);
    if (ix == 5) {
      if (l5 == -2) l5 = lab[i];
      same &= lab[i] == l5;
    } else if (ix == 12 || ix == 13) {
      if (l12 == -2) l12 = lab[i];
      same &= lab[i] == l12;
    } else {
      rest &= lab[i] == -1;
    }
  }
  CHECK(same, "a slab carries more than one label");
  CHECK(l5 >= 0 && l12 >= 0 && l5 != l12, "slab labels %d and %d", (int)l5, (int)l12);
  CHECK(rest, "a point below the threshold has a label");

  /* a third layer next to the second joins it */
  for (pp_idx i = 0; i < n; ++i)
    if (idx(fx.p, i, 0) == 14) zeta[i] = 0.7;
  c = pp_solid_cracks(fx.s, zeta, 0.5, lab);
  printf("with layer 14 beside 12-13: %lld cracks\n", (long long)c);
  CHECK_EQ(c, 2);
  /* the threshold decides: layer 8 (ζ = 0.49) counts once the threshold is below it */
  c = pp_solid_cracks(fx.s, zeta, 0.45, lab);
  printf("threshold 0.45 (layer 8 at 0.49 counts): %lld cracks\n", (long long)c);
  CHECK_EQ(c, 3);

  /* a chain along the cell diagonal is one crack; every other point of it is 3 cracks */
  for (int step = 1; step <= 2; ++step) {
    for (pp_idx i = 0; i < n; ++i) {
      const int ix = idx(fx.p, i, 0), iy = idx(fx.p, i, 1), iz = idx(fx.p, i, 2);
      zeta[i] = (ix == iy && iy == iz && ix % step == 0) ? 1.0 : 0.0;
    }
    c = pp_solid_cracks(fx.s, zeta, 0.5, lab);
    printf("3D diagonal chain, points %d spacing(s) apart: %lld cracks\n", step, (long long)c);
    CHECK_EQ(c, step == 1 ? 1 : 3); /* the block is 6 deep: 6 points, or 3 */
  }
  fixture_free(&fx);

  /* 2D: the same along the square's diagonal */
  const pp_idx ns2[3] = {10, 10, 1};
  if (fixture_make(&fx, 2, ns2, H, RATIO * H, PP_PARTIAL_NONE, 1, NULL) != 0)
    return check_status("t409-solid-cracks");
  for (int step = 1; step <= 2; ++step) {
    for (pp_idx i = 0; i < fx.p->n; ++i) {
      const int ix = idx(fx.p, i, 0), iy = idx(fx.p, i, 1);
      zeta[i] = (ix == iy && ix % step == 0) ? 1.0 : 0.0;
    }
    c = pp_solid_cracks(fx.s, zeta, 0.5, lab);
    printf("2D diagonal, points %d spacing(s) apart: %lld cracks\n", step, (long long)c);
    CHECK_EQ(c, step == 1 ? 1 : 5);
  }
  fixture_free(&fx);
  free(zeta);
  free(lab);
  return check_status("t409-solid-cracks");
}
