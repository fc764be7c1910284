/*
 * pp_csr.c — CSR checks and pattern prediction (see csr.h).
 *
 * The predictor visits, for every node i, its 1- or 2-hop neighbourhood with a per-thread
 * stamp array (no clearing between rows: a slot is "seen in row i" when stamp == i + 1),
 * and sums the block counts.  Rows are independent, so OpenMP splits them statically and
 * the integer sum does not depend on the thread count.
 */
#include "periporo/csr.h"

#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "periporo/error.h"

int pp_csr_check(const pp_csr *a, bool need_diag) {
  PP_CHECK(a->ptr[0] == 0 && a->ptr[a->nrows] == a->nnz, PP_ERR_INTERNAL,
           "CSR offsets do not span its %lld entries", (long long)a->nnz);
  for (pp_idx r = 0; r < a->nrows; ++r) {
    PP_CHECK(a->ptr[r + 1] >= a->ptr[r], PP_ERR_INTERNAL, "CSR offsets decrease at row %d", r);
    bool diag = false;
    for (int64_t k = a->ptr[r]; k < a->ptr[r + 1]; ++k) {
      PP_CHECK(a->col[k] >= 0 && a->col[k] < a->ncols, PP_ERR_INTERNAL,
               "CSR row %d: column %d out of range", r, a->col[k]);
      PP_CHECK(k == a->ptr[r] || a->col[k - 1] < a->col[k], PP_ERR_INTERNAL,
               "CSR row %d is not strictly ascending", r);
      diag |= a->col[k] == r;
    }
    PP_CHECK(!need_diag || diag, PP_ERR_INTERNAL, "CSR row %d has no diagonal entry", r);
  }
  return 0;
}

void pp_csr_free(pp_csr *a) {
  if (!a) return;
  free(a->ptr);
  free(a->col);
  free(a->val);
  a->ptr = NULL;
  a->col = NULL;
  a->val = NULL;
  a->nnz = 0;
}

int pp_csr_predict_upper(pp_idx n, const int64_t *ptr, const pp_idx *adj, const uint8_t *ndof,
                         int hops, int64_t *nnz) {
  PP_CHECK(hops == 1 || hops == 2, PP_ERR_INTERNAL, "hops must be 1 or 2, not %d", hops);
  int64_t total = 0;
  int err = 0;
#pragma omp parallel default(none) shared(n, ptr, adj, ndof, hops, err) reduction(+ : total)
  {
    pp_idx *stamp = calloc((size_t)n + 1, sizeof *stamp);
    if (!stamp) {
#pragma omp atomic write
      err = 1;
    }
#pragma omp for schedule(dynamic, 256)
    for (pp_idx i = 0; i < n; ++i) {
      if (!stamp || ndof[i] == 0) continue;
      const int64_t ni = ndof[i];
      int64_t row = ni * (ni + 1) / 2;
      const pp_idx mark = i + 1;
      stamp[i] = mark;
      for (int64_t a = ptr[i]; a < ptr[i + 1]; ++a) {
        pp_idx j = adj[a];
        if (stamp[j] != mark) {
          stamp[j] = mark;
          if (j > i) row += ni * ndof[j];
        }
        if (hops == 1) continue;
        for (int64_t b = ptr[j]; b < ptr[j + 1]; ++b) {
          pp_idx k = adj[b];
          if (stamp[k] == mark) continue;
          stamp[k] = mark;
          if (k > i) row += ni * ndof[k];
        }
      }
      total += row;
    }
    free(stamp);
  }
  PP_CHECK(!err, PP_ERR_NOMEM, "out of memory predicting the matrix pattern");
  *nnz = total;
  return 0;
}

static int cmp_idx(const void *a, const void *b) {
  const pp_idx x = *(const pp_idx *)a, y = *(const pp_idx *)b;
  return (x > y) - (x < y);
}

/* Two passes over the kept nodes, with a stamp per thread: count each row, then fill and sort
 * it.  A row's columns are the kept nodes within `hops` steps whose new number is at least
 * the row's. */
int pp_csr_upper_pattern(pp_idx n, const int64_t *ptr, const pp_idx *adj, const uint8_t *ndof,
                         int hops, pp_csr *out) {
  PP_CHECK(hops == 1 || hops == 2, PP_ERR_INTERNAL, "hops must be 1 or 2, not %d", hops);
  memset(out, 0, sizeof *out);
  int rc = 0, err = 0;
  pp_idx *id = NULL, m = 0;
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof *id, (void **)&id, "point pattern"));
  for (pp_idx i = 0; i < n; ++i) id[i] = ndof[i] ? m++ : -1;
  out->nrows = out->ncols = m;
  PP_TRY(rc, pp_alloc((size_t)m + 1, sizeof *out->ptr, (void **)&out->ptr, "point pattern"));
  for (int pass = 0; pass < 2; ++pass) {
#pragma omp parallel default(none) shared(n, ptr, adj, hops, id, out, pass, err)
    {
      pp_idx *stamp = malloc(((size_t)n + 1) * sizeof *stamp);
      if (!stamp) {
#pragma omp atomic write
        err = 1;
      } else {
        for (pp_idx i = 0; i <= n; ++i) stamp[i] = -1;
      }
#pragma omp for schedule(dynamic, 256)
      for (pp_idx i = 0; i < n; ++i) {
        if (!stamp || id[i] < 0) continue;
        const pp_idx q = id[i];
        int64_t cnt = 0, at = pass ? out->ptr[q] : 0;
        stamp[i] = i;
        if (pass) out->col[at] = q;
        ++cnt;
        for (int64_t a = ptr[i]; a < ptr[i + 1]; ++a)
          for (int h = 0; h < hops; ++h) {
            /* h = 0: the partner j itself; h = 1: the partners of j */
            const int64_t lo = h ? ptr[adj[a]] : a, hi = h ? ptr[adj[a] + 1] : a + 1;
            for (int64_t b = lo; b < hi; ++b) {
              const pp_idx k = adj[b];
              if (stamp[k] == i) continue;
              stamp[k] = i;
              if (id[k] < q) continue;
              if (pass) out->col[at + cnt] = id[k];
              ++cnt;
            }
          }
        if (pass) qsort(out->col + at, (size_t)cnt, sizeof *out->col, cmp_idx);
        else out->ptr[q + 1] = cnt;
      }
      free(stamp);
    }
    if (err) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory building the point pattern");
    if (pass == 0) {
      for (pp_idx q = 0; q < m; ++q) out->ptr[q + 1] += out->ptr[q];
      out->nnz = out->ptr[m];
      PP_TRY(rc, pp_alloc((size_t)out->nnz + 1, sizeof *out->col, (void **)&out->col,
                          "point pattern"));
    }
  }
  free(id);
  return 0;
fail:
  free(id);
  pp_csr_free(out);
  return rc;
}
