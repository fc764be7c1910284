/*
 * t301-csr-predict — predicted matrix nonzeros against an explicit dense pattern, and the
 * CSR checker catching each broken invariant.
 *
 * Reference: on a small lattice, mark every DOF pair (r, c) with r ≤ c whose points are
 * within one or two bond steps in a dense boolean matrix (built by squaring the adjacency),
 * with some points fully or partly constrained, and count the marks.  The point pattern
 * (pp_csr_upper_pattern) of the points with unknowns must hold exactly the marks between
 * them, renumbered in point order, each row ascending from its diagonal.
 */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/csr.h"
#include "periporo/points.h"

static void predict_case(int dim, int hops) {
  const double h = 1e-3, horizon = 2.2 * h;
  pp_idx ns[3] = {9, 8, dim == 3 ? 5 : 1};
  pp_points *p = NULL;
  pp_cells *cl = NULL;
  pp_bonds *b = NULL;
  CHECK(pp_points_block(dim, ns, h, &p) == 0, "block");
  CHECK(pp_cells_renumber(p, horizon, &cl) == 0, "renumber");
  CHECK(pp_bonds_build(p, cl, horizon, PP_PARTIAL_NONE, NULL, 0, &b) == 0, "bonds");
  if (!b) return;
  const pp_idx n = p->n;
  uint8_t *ndof = malloc((size_t)n);
  for (pp_idx i = 0; i < n; ++i) ndof[i] = (uint8_t)(i % 7 == 0 ? 0 : (i % 5 == 0 ? 1 : dim));
  int64_t pred = 0;
  CHECK(pp_csr_predict_upper(n, b->ptr, b->j, ndof, hops, &pred) == 0, "predict");
  /* dense reachability */
  char *A = calloc((size_t)n * (size_t)n, 1), *R = calloc((size_t)n * (size_t)n, 1);
  for (pp_idx i = 0; i < n; ++i) {
    A[(size_t)i * n + i] = 1;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) A[(size_t)i * n + b->j[k]] = 1;
  }
  for (pp_idx i = 0; i < n; ++i)
    for (pp_idx k = 0; k < n; ++k) {
      if (hops == 1) {
        R[(size_t)i * n + k] = A[(size_t)i * n + k];
        continue;
      }
      for (pp_idx m = 0; m < n && !R[(size_t)i * n + k]; ++m)
        if (A[(size_t)i * n + m] && A[(size_t)m * n + k]) R[(size_t)i * n + k] = 1;
    }
  int64_t ref = 0;
  for (pp_idx i = 0; i < n; ++i) {
    ref += ndof[i] * (ndof[i] + 1) / 2;
    for (pp_idx k = i + 1; k < n; ++k)
      if (R[(size_t)i * n + k]) ref += ndof[i] * ndof[k];
  }
  CHECK_EQ(pred, ref);
  /* the point pattern, entry by entry */
  pp_csr P;
  CHECK(pp_csr_upper_pattern(n, b->ptr, b->j, ndof, hops, &P) == 0, "point pattern");
  CHECK(pp_csr_check(&P, true) == 0, "the point pattern is not a valid CSR with diagonals");
  pp_idx *id = malloc((size_t)n * sizeof *id), m = 0;
  for (pp_idx i = 0; i < n; ++i) id[i] = ndof[i] ? m++ : -1;
  CHECK_EQ(P.nrows, m);
  int64_t bad = 0;
  for (pp_idx i = 0; i < n && P.nrows == m; ++i) {
    if (id[i] < 0) continue;
    int64_t at = P.ptr[id[i]];
    for (pp_idx k = 0; k < n; ++k) {
      if (id[k] < id[i] || !(k == i || R[(size_t)i * n + k])) continue;
      bad += at >= P.ptr[id[i] + 1] || P.col[at] != id[k];
      ++at;
    }
    bad += at != P.ptr[id[i] + 1];
  }
  CHECK(bad == 0, "%d-hop point pattern (%dD): %lld rows or entries differ from the dense one",
        hops, dim, (long long)bad);
  free(id);
  pp_csr_free(&P);
  free(A);
  free(R);
  free(ndof);
  pp_bonds_destroy(&b);
  pp_cells_destroy(&cl);
  pp_points_destroy(&p);
}

static void checker_case(void) {
  int64_t ptr[4] = {0, 2, 4, 5};
  pp_idx col[5] = {0, 2, 1, 2, 2};
  pp_csr a = {3, 3, 5, ptr, col, NULL};
  CHECK(pp_csr_check(&a, true) == 0, "a valid upper triangle");
  col[1] = 0; /* duplicate / descending */
  CHECK(pp_csr_check(&a, true) < 0, "duplicate column not caught");
  col[1] = 2;
  col[2] = 2; /* row 1 loses its diagonal and duplicates */
  CHECK(pp_csr_check(&a, true) < 0, "missing diagonal not caught");
  col[2] = 1;
  col[4] = 3; /* out of range */
  CHECK(pp_csr_check(&a, true) < 0, "column out of range not caught");
  col[4] = 2;
  ptr[2] = 1; /* offsets decrease? 0,2,1,5 */
  CHECK(pp_csr_check(&a, false) < 0, "decreasing offsets not caught");
}

int main(void) {
  predict_case(2, 1);
  predict_case(2, 2);
  predict_case(3, 1);
  predict_case(3, 2);
  checker_case();
  return check_status("t301-csr-predict");
}
