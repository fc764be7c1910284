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
