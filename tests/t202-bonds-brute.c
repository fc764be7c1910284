/*
 * t202-bonds-brute — the cell-list bond build against brute force, and thread invariance.
 *
 * Random clouds in 2D and 3D (with and without pre-cracks, with and without partial
 * volumes): the fast build must produce exactly the bond set of the O(n²) oracle (same rows,
 * same order), valid mirrors, the same cut count and family volumes (to 1e-12 relative:
 * the sums run in the same order), and bit-identical arrays at 1 and 2 threads.
 */
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/points.h"

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0;
}

static pp_bonds *build_fast(pp_points *p, double horizon, pp_partial_volume pv,
                            const pp_crack *cr, int ncr, int threads) {
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
  pp_cells *c = NULL;
  pp_bonds *b = NULL;
  CHECK(pp_cells_build(p, pp_bonds_radius(horizon, p->spacing, pv), &c) == 0, "cells");
  CHECK(pp_bonds_build(p, c, horizon, pv, cr, ncr, &b) == 0, "bonds: %s", "build");
  pp_cells_destroy(&c);
  return b;
}

static void compare(const pp_bonds *a, const pp_bonds *r) {
  CHECK_EQ(a->nbonds, r->nbonds);
  CHECK_EQ(a->ncut, r->ncut);
  if (a->nbonds != r->nbonds) return;
  CHECK(memcmp(a->ptr, r->ptr, ((size_t)a->n + 1) * sizeof(int64_t)) == 0, "row offsets differ");
  CHECK(memcmp(a->j, r->j, (size_t)a->nbonds * sizeof(pp_idx)) == 0, "partners differ");
  CHECK(memcmp(a->mirror, r->mirror, (size_t)a->nbonds * sizeof(int32_t)) == 0, "mirrors differ");
  int badlen = 0, badvol = 0;
  for (int64_t k = 0; k < a->nbonds; ++k)
    if (fabs(pp_bond_len(a, k) - pp_bond_len(r, k)) > 1e-6 * pp_bond_len(r, k) ||
        fabs(pp_bond_vfrac(a, k) - pp_bond_vfrac(r, k)) > 1e-6)
      badlen++;
  for (pp_idx i = 0; i < a->n; ++i)
    if (fabs(a->vol_all[i] - r->vol_all[i]) > 1e-12 * fabs(r->vol_all[i])) badvol++;
  CHECK_EQ(badlen, 0);
  CHECK_EQ(badvol, 0);
}

static void identical(const pp_bonds *a, const pp_bonds *b) {
  CHECK_EQ(a->nbonds, b->nbonds);
  if (a->nbonds != b->nbonds) return;
  CHECK(memcmp(a->j, b->j, (size_t)a->nbonds * sizeof(pp_idx)) == 0, "1 vs 2 threads: partners");
  CHECK(memcmp(a->mirror, b->mirror, (size_t)a->nbonds * sizeof(int32_t)) == 0,
        "1 vs 2 threads: mirrors");
  CHECK(memcmp(a->len, b->len, (size_t)a->nbonds * sizeof(float)) == 0, "1 vs 2 threads: lengths");
  CHECK(memcmp(a->vol_all, b->vol_all, (size_t)a->n * sizeof(double)) == 0,
        "1 vs 2 threads: family volumes");
}

static void run_case(int dim, pp_idx n, int with_cracks, pp_partial_volume pv) {
  unsigned long long seed = 12345u + (unsigned)dim * 7u + (unsigned)with_cracks;
  const double L = 0.1; /* m */
  double *xs = malloc((size_t)n * (size_t)dim * sizeof *xs);
  for (pp_idx i = 0; i < n * dim; ++i) xs[i] = L * urand(&seed);
  const double vol = pow(L, dim) / n, h = pow(vol, 1.0 / dim), horizon = 3.05 * h;
  pp_points *p = NULL;
  CHECK(pp_points_from_array(dim, n, xs, vol, &p) == 0, "cloud");
  free(xs);
  {
    pp_cells *c = NULL; /* the fast build needs the cloud in cell order */
    CHECK(pp_cells_renumber(p, pp_bonds_radius(horizon, p->spacing, pv), &c) == 0, "renumber");
    pp_cells_destroy(&c);
  }
  pp_crack cr[2];
  memset(cr, 0, sizeof cr);
  int ncr = 0;
  if (with_cracks) {
    cr[0].dim = cr[1].dim = dim;
    if (dim == 2) {
      double a0[2] = {0.02, 0.05}, b0[2] = {0.08, 0.057}, a1[2] = {0.05, 0.01}, b1[2] = {0.052, 0.09};
      memcpy(cr[0].a, a0, sizeof a0), memcpy(cr[0].b, b0, sizeof b0);
      memcpy(cr[1].a, a1, sizeof a1), memcpy(cr[1].b, b1, sizeof b1);
    } else {
      double o0[3] = {0.02, 0.02, 0.05}, e0[3] = {0.06, 0.0, 0.01}, f0[3] = {0.0, 0.06, 0.0};
      memcpy(cr[0].a, o0, sizeof o0), memcpy(cr[0].b, e0, sizeof e0), memcpy(cr[0].c, f0, sizeof f0);
      double o1[3] = {0.05, 0.01, 0.01}, e1[3] = {0.0, 0.08, 0.0}, f1[3] = {0.0, 0.0, 0.08};
      memcpy(cr[1].a, o1, sizeof o1), memcpy(cr[1].b, e1, sizeof e1), memcpy(cr[1].c, f1, sizeof f1);
    }
    ncr = 2;
  }
  pp_bonds *ref = NULL;
  CHECK(pp_bonds_build_ref(p, horizon, pv, cr, ncr, &ref) == 0, "reference build");
  pp_bonds *b1 = build_fast(p, horizon, pv, cr, ncr, 1);
  pp_bonds *b2 = build_fast(p, horizon, pv, cr, ncr, 2);
  if (ref && b1 && b2) {
    CHECK(pp_bonds_check(b1) == 0, "CSR invariants (1 thread)");
    CHECK(pp_bonds_check(ref) == 0, "CSR invariants (reference)");
    compare(b1, ref);
    identical(b1, b2);
    CHECK(ref->nbonds > (int64_t)n * (dim == 2 ? 15 : 60), "too few bonds: %lld",
          (long long)ref->nbonds);
    if (with_cracks) CHECK(ref->ncut > 0, "pre-cracks cut no bond");
  }
  pp_bonds_destroy(&ref);
  pp_bonds_destroy(&b1);
  pp_bonds_destroy(&b2);
  pp_points_destroy(&p);
}

int main(void) {
  /* n above the 4096-point threshold, so the threaded path runs */
  run_case(2, 5000, 0, PP_PARTIAL_NONE);
  run_case(2, 5000, 1, PP_PARTIAL_LINEAR);
  run_case(3, 6000, 0, PP_PARTIAL_NONE);
  run_case(3, 6000, 1, PP_PARTIAL_NONE);
  run_case(3, 4500, 1, PP_PARTIAL_LINEAR);
  return check_status("t202-bonds-brute");
}
