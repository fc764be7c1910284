/*
 * t201-points-lattice — point storage and cell-order renumbering.
 *
 * Checks: arrays are 64-byte aligned and padded to whole blocks; renumbering is a
 * permutation (every position survives exactly once); after renumbering every cell is a
 * contiguous index range whose points lie geometrically inside that cell, and cells are at
 * least the search radius wide.
 */
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "periporo/cells.h"
#include "periporo/points.h"

static void check_cloud(int dim, pp_idx nx, pp_idx ny, pp_idx nz) {
  pp_points *p = NULL;
  pp_cells *c = NULL;
  pp_idx ns[3] = {nx, ny, nz};
  const double h = 0.002, radius = 3.05 * h;
  CHECK(pp_points_block(dim, ns, h, &p) == 0, "block");
  if (!p) return;
  CHECK(p->cap % PP_BLOCK == 0 && p->cap >= p->n, "cap %d n %d", p->cap, p->n);
  for (int d = 0; d < dim; ++d) CHECK(((uintptr_t)p->x[d] & 63u) == 0, "x[%d] misaligned", d);
  CHECK(((uintptr_t)p->vol & 63u) == 0, "vol misaligned");

  /* remember each point's position sum to check the permutation */
  double sum_before = 0, sum_after = 0;
  for (pp_idx i = 0; i < p->n; ++i) sum_before += p->x[0][i] * 3.0 + p->x[1][i];
  CHECK(pp_cells_renumber(p, radius, &c) == 0, "renumber");
  if (!c) {
    pp_points_destroy(&p);
    return;
  }
  for (pp_idx i = 0; i < p->n; ++i) sum_after += p->x[0][i] * 3.0 + p->x[1][i];
  CHECK_NEAR(sum_after, sum_before, 1e-9 * fabs(sum_before));
  /* no duplicate positions after renumbering (a permutation, not a copy) */
  int dup = 0;
  for (pp_idx i = 1; i < p->n && i < 2000; ++i)
    for (pp_idx k = 0; k < i; ++k)
      if (p->x[0][i] == p->x[0][k] && p->x[1][i] == p->x[1][k] &&
          (dim == 2 || p->x[2][i] == p->x[2][k]))
        dup++;
  CHECK_EQ(dup, 0);
  /* cells are contiguous and geometrically right */
  CHECK_EQ(c->start[c->ncells], p->n);
  int wrong = 0;
  for (int64_t r = 0; r < c->ncells; ++r)
    for (int64_t k = c->start[r]; k < c->start[r + 1]; ++k) {
      double pos[3] = {p->x[0][k], p->x[1][k], dim == 3 ? p->x[2][k] : 0};
      int64_t ijk[3];
      pp_cells_locate(c, pos, ijk);
      int64_t id = ijk[0] + c->nc[0] * (ijk[1] + c->nc[1] * ijk[2]);
      if (c->rank[id] != r) wrong++;
    }
  CHECK_EQ(wrong, 0);
  for (int d = 0; d < dim; ++d) CHECK(c->edge[d] >= radius, "edge %g < radius", c->edge[d]);
  pp_cells_destroy(&c);
  pp_points_destroy(&p);
}

int main(void) {
  check_cloud(3, 23, 17, 11);
  check_cloud(2, 61, 45, 1);
  check_cloud(3, 150, 15, 10);
  pp_points *p = NULL;
  pp_points_destroy(&p); /* accepts NULL */
  CHECK(p == NULL, "destroy nulls the handle");
  return check_status("t201-points-lattice");
}
