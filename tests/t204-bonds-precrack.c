/*
 * t204-bonds-precrack — bonds cut by pre-cracks are never formed.
 *
 * Independent reference: for an axis-aligned crack (a segment on the line y = c in 2D, a
 * rectangle in the plane z = c in 3D, placed between lattice rows), a bond crosses it
 * exactly when its ends lie on opposite sides of the plane and the crossing point, found by
 * linear interpolation, lies inside the crack.  The build must drop exactly those bonds
 * (both directions), count them in `ncut`, keep them in the family volume, and give damage
 * only to points within the horizon of the crack.  A tilted 2D crack is checked against
 * the brute-force build.
 */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/points.h"

static int crosses_axis_crack(int dim, const double *p, const double *q, double c, const double *lo,
                              const double *hi) {
  int ax = dim - 1; /* y in 2D, z in 3D */
  if ((p[ax] - c) * (q[ax] - c) >= 0) return 0;
  double t = (c - p[ax]) / (q[ax] - p[ax]);
  for (int d = 0; d < dim - 1; ++d) {
    double r = p[d] + t * (q[d] - p[d]);
    if (r < lo[d] || r > hi[d]) return 0;
  }
  return 1;
}

static void axis_case(int dim) {
  const double h = 1e-3, horizon = 3.05 * h;
  pp_idx ns[3] = {40, dim == 2 ? 40 : 24, 20};
  pp_points *p = NULL;
  pp_cells *cl = NULL;
  pp_bonds *b = NULL;
  CHECK(pp_points_block(dim, ns, h, &p) == 0, "block");
  CHECK(pp_cells_renumber(p, horizon, &cl) == 0, "renumber");
  pp_crack cr;
  memset(&cr, 0, sizeof cr);
  cr.dim = dim;
  double lo[2] = {10.3e-3, 6.1e-3}, hi[2] = {29.7e-3, 17.9e-3}, c = dim == 2 ? 20e-3 : 10e-3;
  if (dim == 2) {
    cr.a[0] = lo[0], cr.a[1] = c, cr.b[0] = hi[0], cr.b[1] = c;
  } else {
    cr.a[0] = lo[0], cr.a[1] = lo[1], cr.a[2] = c;
    cr.b[0] = hi[0] - lo[0];
    cr.c[1] = hi[1] - lo[1];
  }
  CHECK(pp_bonds_build(p, cl, horizon, PP_PARTIAL_NONE, &cr, 1, &b) == 0, "bonds");
  if (!b) goto done;
  CHECK(pp_bonds_check(b) == 0, "CSR invariants");
  /* reference: all pairs within the horizon, split by the crossing rule */
  int64_t expect_cut = 0, formed_crossing = 0, missing = 0;
  const double R2 = horizon * horizon * (1 + 1e-10);
  for (pp_idx i = 0; i < p->n; ++i) {
    double pi[3] = {p->x[0][i], p->x[1][i], dim == 3 ? p->x[2][i] : 0};
    int64_t k = b->ptr[i];
    for (pp_idx j = 0; j < p->n; ++j) {
      double pj[3] = {p->x[0][j], p->x[1][j], dim == 3 ? p->x[2][j] : 0}, r2 = 0;
      for (int d = 0; d < dim; ++d) r2 += (pj[d] - pi[d]) * (pj[d] - pi[d]);
      if (j == i || r2 > R2) continue;
      int cut = crosses_axis_crack(dim, pi, pj, c, lo, hi);
      int formed = k < b->ptr[i + 1] && b->j[k] == j;
      if (formed) ++k;
      if (cut) {
        ++expect_cut;
        formed_crossing += formed;
      } else if (!formed) {
        ++missing;
      }
    }
  }
  CHECK(expect_cut > 0, "the reference crack cuts nothing");
  CHECK_EQ(b->ncut, expect_cut);
  CHECK_EQ(formed_crossing, 0);
  CHECK_EQ(missing, 0);
  /* damage: positive only within the horizon of the crack plane, and below 1/2 */
  double *z = calloc((size_t)p->n, sizeof *z);
  int far_damaged = 0, near_damaged = 0;
  pp_bonds_precrack_damage(b, p, z);
  for (pp_idx i = 0; i < p->n; ++i) {
    double dist = fabs(p->x[dim - 1][i] - c);
    if (dist > horizon && z[i] != 0) far_damaged++;
    if (z[i] > 0) near_damaged++;
    CHECK(z[i] >= 0 && z[i] < 0.5 + 1e-12, "damage %g at %d", z[i], i);
  }
  free(z);
  CHECK_EQ(far_damaged, 0);
  CHECK(near_damaged > 0, "no damage next to the pre-crack");
done:
  pp_bonds_destroy(&b);
  pp_cells_destroy(&cl);
  pp_points_destroy(&p);
}

/* A crack at an angle: the fast build equals the brute-force build. */
static void tilted_case(void) {
  const double h = 1e-3, horizon = 3.05 * h;
  pp_idx ns[3] = {70, 70, 1};
  pp_points *p = NULL;
  pp_cells *cl = NULL;
  pp_bonds *b = NULL, *r = NULL;
  CHECK(pp_points_block(2, ns, h, &p) == 0, "block");
  CHECK(pp_cells_renumber(p, horizon, &cl) == 0, "renumber");
  pp_crack cr;
  memset(&cr, 0, sizeof cr);
  cr.dim = 2;
  cr.a[0] = 0.0243, cr.a[1] = 0.0251, cr.b[0] = 0.0457, cr.b[1] = 0.0462;
  CHECK(pp_bonds_build(p, cl, horizon, PP_PARTIAL_NONE, &cr, 1, &b) == 0, "bonds");
  CHECK(pp_bonds_build_ref(p, horizon, PP_PARTIAL_NONE, &cr, 1, &r) == 0, "reference");
  if (b && r) {
    CHECK_EQ(b->nbonds, r->nbonds);
    CHECK_EQ(b->ncut, r->ncut);
    CHECK(b->ncut > 100, "tilted crack cut only %lld bonds", (long long)b->ncut);
    if (b->nbonds == r->nbonds)
      CHECK(memcmp(b->j, r->j, (size_t)b->nbonds * sizeof(pp_idx)) == 0, "partners differ");
  }
  pp_bonds_destroy(&b);
  pp_bonds_destroy(&r);
  pp_cells_destroy(&cl);
  pp_points_destroy(&p);
}

int main(void) {
  axis_case(2);
  axis_case(3);
  tilted_case();
  return check_status("t204-bonds-precrack");
}
