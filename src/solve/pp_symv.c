/*
 * pp_symv.c — the product y = A x of a symmetric matrix stored as its upper triangle (CSR),
 * in fixed blocks, so that the sums are the same at any thread count (see cholesky.h,
 * pp_csr_symv_upper); the CG of pp_cholesky.c runs it through a plan made once per pattern.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/cholesky.h"
#include "periporo/error.h"
#include "pp_cholesky_internal.h"

/* ------------------------------------------------------------------ symmetric product */

/*
 * With only the upper triangle U stored (A = U + Uᵀ − diag),
 *     y_i = Σ_{j ≥ i} a_ij x_j  +  Σ_{r < i} a_ri x_r .
 * The first sum reads row i (owned, written directly); the second is scattered from the
 * earlier rows r: row r adds a_ri x_r to y_i for every i > r in its pattern.  Scattering into
 * y from several threads would race, so each block scatters into its own scratch range and a
 * second pass gathers the ranges.  A block's scatters land in rows [first row of the block,
 * largest column of the block], which keeps the scratch near n(1 + B·bandwidth/n) rather than
 * B·n for a well-ordered pattern.
 */

/*
 * Row groups.  The rows of a point's d unknowns (numbered together, as the mechanics tangent
 * numbers them) share their columns beyond the point's own d × d block.  A group of g rows
 * r .. r+g-1 is recognised when row r+a holds the block's columns r+a .. r+g-1 and then the
 * same columns as row r after its first g.  The product reads those columns, x at them and
 * the scratch at them once for the g rows instead of g times, and keeps the block's own
 * products in registers.  A group is verified entry by entry, so any upper CSR is
 * multiplied correctly; rows that form no group (a point with a prescribed component, the
 * flow matrix) are taken one at a time.  Only groups of three are formed: on the 3D bar
 * they cut the product's time by about a third, while pairs (2D) made it slower (2,002
 * against 1,807 profile samples over the wing crack at 2 mm, rows of 240 nonzeros that
 * stay in cache, where reading them twice costs little).
 */
static int group_ok(const pp_csr *a, int64_t r, int g) {
  const int64_t *ptr = a->ptr;
  const pp_idx *col = a->col;
  if (r + g > a->nrows) return 0;
  const int64_t k0 = ptr[r], m = ptr[r + 1] - k0 - g; /* the shared columns */
  if (m < 0) return 0;
  for (int i = 0; i < g; ++i) {
    const int64_t k = ptr[r + i];
    if (ptr[r + i + 1] - k != g - i + m) return 0;
    for (int b = 0; b < g - i; ++b)
      if (col[k + b] != r + i + b) return 0;
    if (i > 0 && memcmp(col + k + g - i, col + k0 + g, (size_t)m * sizeof *col) != 0) return 0;
  }
  return 1;
}

/* The groups of `a`: gs[0 .. ng] their first rows (gs[ng] = n).  O(nnz). */
int pp_symv_groups(const pp_csr *a, int32_t **gs, int64_t *ng) {
  int rc = 0;
  const int64_t n = a->nrows;
  int32_t *g = NULL;
  PP_TRY(rc, pp_alloc_raw((size_t)n + 1, sizeof *g, (void **)&g, "symmetric product groups"));
  int64_t k = 0;
  for (int64_t r = 0; r < n;) {
    int size = 1;
    if (group_ok(a, r, 3)) size = 3;
    g[k++] = (int32_t)r;
    r += size;
  }
  g[k] = (int32_t)n;
  *gs = g;
  *ng = k;
  return 0;
fail:
  return rc;
}

/* Rows in groups of three. */
int64_t pp_symv_grouped_count(const int32_t *gs, int64_t ng) {
  int64_t k = 0;
  for (int64_t g = 0; g < ng; ++g) k += gs[g + 1] - gs[g] > 1;
  return k;
}


/* Cut the rows at about equal nonzeros, at group starts; depends only on the pattern.
 * O(n). */
int pp_symv_plan_make(const pp_csr *a, const int32_t *gs, int64_t ng, pp_symv_plan *pl) {
  const int64_t n = a->nrows, nnz = a->nnz;
  PP_CHECK(a->nrows == a->ncols, PP_ERR_INTERNAL, "symmetric product of a %d x %d matrix",
           a->nrows, a->ncols);
  PP_CHECK(a->val != NULL, PP_ERR_INTERNAL, "symmetric product of a pattern without values");
  pl->gs = ng > 0 ? gs : NULL;
  for (int b = 0; b <= PP_SYMV_BLOCKS; ++b) {
    /* first row whose offset reaches b/B of the nonzeros (binary search) */
    const int64_t target = nnz / PP_SYMV_BLOCKS * b + nnz % PP_SYMV_BLOCKS * b / PP_SYMV_BLOCKS;
    int64_t lo = 0, up = n;
    while (lo < up) {
      const int64_t mid = lo + (up - lo) / 2;
      if (a->ptr[mid] < target) lo = mid + 1; else up = mid;
    }
    pl->r0[b] = b == PP_SYMV_BLOCKS ? n : lo;
    pl->g0[b] = 0;
    if (gs && ng > 0) { /* back to the start of the group holding that row */
      int64_t g = 0, h = ng;
      while (g < h) {
        const int64_t mid = g + (h - g) / 2;
        if (gs[mid] <= pl->r0[b]) g = mid + 1; else h = mid;
      }
      pl->g0[b] = b == PP_SYMV_BLOCKS ? ng : g - 1;
      pl->r0[b] = gs[pl->g0[b]];
    }
  }
  pl->off[0] = 0;
  for (int b = 0; b < PP_SYMV_BLOCKS; ++b) {
    int64_t hi = pl->r0[b];
    for (int64_t r = pl->r0[b]; r < pl->r0[b + 1]; ++r) {
      if (a->ptr[r + 1] == a->ptr[r]) continue;
      /* rows are sorted: the first column bounds them all from below, the last from above */
      PP_CHECK(a->col[a->ptr[r]] >= r, PP_ERR_INTERNAL,
               "row %lld has an entry below the diagonal (column %d): not an upper triangle",
               (long long)r, a->col[a->ptr[r]]);
      const int64_t last = (int64_t)a->col[a->ptr[r + 1] - 1] + 1;
      if (last > hi) hi = last;
    }
    pl->hi[b] = hi;
    pl->off[b + 1] = pl->off[b] + (size_t)(hi - pl->r0[b]);
  }
  return 0;
}

/* One row r of the product: its own sum into y[r], the mirrored products into s. */
static inline void symv_row(const int64_t *ptr, const pp_idx *col, const double *val,
                            const double *x, double *y, double *s, int64_t r) {
  const double xr = x[r];
  double sum = 0;
  for (int64_t k = ptr[r]; k < ptr[r + 1]; ++k) {
    const pp_idx j = col[k];
    const double v = val[k];
    sum += v * x[j];
    if (j != r) s[j] += v * xr; /* the mirrored entry (j, r) of the lower triangle */
  }
  y[r] = sum;
}

/* A group of three rows (pp_symv_groups): the 3 × 3 block in registers, then the shared
 * columns read once. */
static inline void symv_group3(const int64_t *ptr, const pp_idx *col, const double *val,
                               const double *x, double *y, double *s, int64_t r) {
  const int64_t k0 = ptr[r], k1 = ptr[r + 1], k2 = ptr[r + 2], m = k1 - k0 - 3;
  const double x0 = x[r], x1 = x[r + 1], x2 = x[r + 2];
  const double a01 = val[k0 + 1], a02 = val[k0 + 2], a12 = val[k1 + 1];
  double s0 = val[k0] * x0 + a01 * x1 + a02 * x2;
  double s1 = a01 * x0 + val[k1] * x1 + a12 * x2;
  double s2 = a02 * x0 + a12 * x1 + val[k2] * x2;
  const pp_idx *cj = col + k0 + 3;
  const double *v0 = val + k0 + 3, *v1 = val + k1 + 2, *v2 = val + k2 + 1;
  for (int64_t q = 0; q < m; ++q) {
    const pp_idx j = cj[q];
    const double xj = x[j];
    s0 += v0[q] * xj;
    s1 += v1[q] * xj;
    s2 += v2[q] * xj;
    s[j] += v0[q] * x0 + v1[q] * x1 + v2[q] * x2;
  }
  y[r] = s0, y[r + 1] = s1, y[r + 2] = s2;
}

/* y = A x with the plan and scratch of pl->off[B] doubles.  Phase 1: blocks in parallel,
 * each writing its rows of y and its scratch range.  Phase 2: rows in parallel, each adding
 * the scratch of the blocks covering it in block order. */
void pp_symv_run(const pp_csr *a, const pp_symv_plan *pl, const double *x, double *y,
                     double *scratch) {
  const int64_t n = a->nrows, nnz = a->nnz;
  const int64_t *ptr = a->ptr;
  const pp_idx *col = a->col;
  const double *val = a->val;
  /* phase 1: block b computes its rows' own sums and scatters the mirrored products */
#pragma omp parallel for default(none) shared(pl, ptr, col, val, x, y, scratch) \
    schedule(static, 1) if (nnz > SYMV_OMP_MIN)
  for (int b = 0; b < PP_SYMV_BLOCKS; ++b) {
    const int64_t lo = pl->r0[b];
    double *s = scratch + pl->off[b] - lo; /* s[c] for lo <= c < hi[b] */
    memset(scratch + pl->off[b], 0, (pl->off[b + 1] - pl->off[b]) * sizeof *scratch);
    if (pl->gs) {
      const int32_t *gs = pl->gs;
      for (int64_t g = pl->g0[b]; g < pl->g0[b + 1]; ++g) {
        const int64_t r = gs[g];
        switch (gs[g + 1] - r) {
          case 3: symv_group3(ptr, col, val, x, y, s, r); break;
          default: symv_row(ptr, col, val, x, y, s, r); break;
        }
      }
    } else {
      for (int64_t r = lo; r < pl->r0[b + 1]; ++r) symv_row(ptr, col, val, x, y, s, r);
    }
  }
  /* phase 2: y_i += scratch of every block covering row i, always in block order 0, 1, ... */
#pragma omp parallel for default(none) shared(pl, y, scratch, n) schedule(static) \
    if (nnz > SYMV_OMP_MIN)
  for (int64_t i = 0; i < n; ++i) {
    double t = y[i];
    for (int b = 0; b < PP_SYMV_BLOCKS && pl->r0[b] <= i; ++b)
      if (i < pl->hi[b]) t += scratch[pl->off[b] + (size_t)(i - pl->r0[b])];
    y[i] = t;
  }
}

/* Public product: allocates its scratch per call (the CG inside pp_chol uses the scratch it
 * keeps instead). */
int pp_csr_symv_upper(const pp_csr *a, const double *x, double *y) {
  int rc = 0;
  double *scratch = NULL;
  int32_t *gs = NULL;
  int64_t ng = 0;
  pp_symv_plan pl;
  PP_CHECK(x != y, PP_ERR_INTERNAL, "pp_csr_symv_upper: x and y alias");
  PP_TRY(rc, pp_symv_groups(a, &gs, &ng));
  PP_TRY(rc, pp_symv_plan_make(a, gs, ng, &pl));
  PP_TRY(rc, pp_alloc_raw(pl.off[PP_SYMV_BLOCKS] ? pl.off[PP_SYMV_BLOCKS] : 1, sizeof *scratch,
                          (void **)&scratch, "symmetric product scratch"));
  pp_symv_run(a, &pl, x, y, scratch);
fail:
  free(scratch);
  free(gs);
  return rc;
}
