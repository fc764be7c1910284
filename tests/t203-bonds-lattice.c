/*
 * t203-bonds-lattice — bond counts and storage on full lattices.
 *
 * Independent reference: the number of integer lattice offsets within R/Δ, enumerated here.
 * At horizon ratio 3.05 every point at least R from the boundary has 28 partners in 2D and
 * 122 in 3D (the counts the method is known by); with linear partial volumes the search
 * radius grows to δ + Δ/2 and the counts to the offsets within 3.55.  Also: the CSR
 * invariants, exact lattice lengths Δ√k, the 9-byte bond storage, and the family volume
 * of an interior point equal to Σ β Δ^d over the offsets.
 */
#include "check.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/points.h"

/* Offsets (a, b, c) ≠ 0 with a² + b² + c² ≤ r², and their Σ β. */
static int offsets_within(int dim, double ratio, int partial, double *sum_beta) {
  int cnt = 0, m = (int)ratio + 2;
  *sum_beta = 0;
  double rr = partial ? ratio + 0.5 : ratio;
  for (int a = -m; a <= m; ++a)
    for (int b = -m; b <= m; ++b)
      for (int c = (dim == 3 ? -m : 0); c <= (dim == 3 ? m : 0); ++c) {
        int k = a * a + b * b + c * c;
        if (k == 0 || k > rr * rr * (1 + 1e-10)) continue;
        ++cnt;
        double x = sqrt((double)k), beta = 1.0;
        if (partial && x > ratio - 0.5) beta = ratio + 0.5 - x;
        *sum_beta += beta;
      }
  return cnt;
}

static void lattice_case(int dim, int side, double ratio, pp_partial_volume pv, int expect_known) {
  const double h = 1e-3;
  pp_idx ns[3] = {side, side + 3, side + 1};
  pp_points *p = NULL;
  pp_cells *c = NULL;
  pp_bonds *b = NULL;
  const double horizon = ratio * h, radius = pp_bonds_radius(horizon, h, pv);
  CHECK(pp_points_block(dim, ns, h, &p) == 0, "block");
  CHECK(pp_cells_renumber(p, radius, &c) == 0, "renumber");
  CHECK(pp_bonds_build(p, c, horizon, pv, NULL, 0, &b) == 0, "bonds");
  if (!b) goto done;
  CHECK(pp_bonds_check(b) == 0, "CSR invariants");
  CHECK(b->cls != NULL, "lattice clouds store length classes");
  CHECK_NEAR(pp_bonds_bytes_per_bond(b), 9.0, 0.0);
  double sum_beta = 0;
  int expect = offsets_within(dim, ratio, pv == PP_PARTIAL_LINEAR, &sum_beta);
  if (expect_known) CHECK_EQ(expect, expect_known);
  int interior = 0, wrong = 0, badlen = 0, badvol = 0;
  for (pp_idx i = 0; i < p->n; ++i) {
    int in = 1;
    for (int d = 0; d < dim; ++d)
      in &= p->x[d][i] > radius + h && p->x[d][i] < ns[d] * h - radius - h;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      pp_idx j = b->j[k];
      double r2 = 0;
      for (int d = 0; d < dim; ++d) r2 += (p->x[d][j] - p->x[d][i]) * (p->x[d][j] - p->x[d][i]);
      if (fabs(pp_bond_len(b, k) - sqrt(r2)) > 1e-12 * h) badlen++;
    }
    if (!in) continue;
    ++interior;
    if (b->ptr[i + 1] - b->ptr[i] != expect) wrong++;
    if (fabs(b->vol_all[i] - sum_beta * pow(h, dim)) > 1e-12 * b->vol_all[i]) badvol++;
  }
  CHECK(interior > 0, "no interior point");
  CHECK_EQ(wrong, 0);
  CHECK_EQ(badlen, 0);
  CHECK_EQ(badvol, 0);
done:
  pp_bonds_destroy(&b);
  pp_cells_destroy(&c);
  pp_points_destroy(&p);
}

int main(void) {
  lattice_case(2, 40, 3.05, PP_PARTIAL_NONE, 28);
  lattice_case(3, 18, 3.05, PP_PARTIAL_NONE, 122);
  lattice_case(2, 40, 3.05, PP_PARTIAL_LINEAR, 36);
  lattice_case(3, 18, 3.05, PP_PARTIAL_LINEAR, 0);
  lattice_case(3, 16, 2.0, PP_PARTIAL_NONE, 32);
  lattice_case(2, 30, 4.0, PP_PARTIAL_NONE, 48);
  return check_status("t203-bonds-lattice");
}
