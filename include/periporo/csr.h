/*
 * periporo/csr.h — compressed sparse rows: storage, invariant checks, pattern prediction.
 *
 * A pp_csr holds rows `col[ptr[r] .. ptr[r+1])` (sorted ascending, no duplicates) with
 * optional values.  Symmetric matrices keep only the upper triangle, diagonal included:
 * CSR of the upper triangle is CSC of the lower triangle, which is what CHOLMOD factorises.
 *
 * Pattern prediction works on a graph given as CSR adjacency (any graph: the bonds are one)
 * with a number of DOFs per node (0 for a fully constrained or DOF-less node).  The block
 * pattern of a matrix that couples node i to nodes at graph distance ≤ `hops` has, in its
 * upper triangle, Σ_i [ n_i (n_i + 1)/2 + Σ_{k ∈ S(i), k > i} n_i n_k ] entries.
 *
 * Thread-safety: functions are reentrant; the predictors use OpenMP internally.
 */
#ifndef PERIPORO_CSR_H
#define PERIPORO_CSR_H

#include <stdbool.h>
#include <stdint.h>

#include "periporo/index.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  pp_idx nrows, ncols;
  int64_t nnz;
  int64_t *ptr; /**< nrows + 1 */
  pp_idx *col;  /**< nnz column indices */
  double *val;  /**< nnz values, or NULL for a pattern */
} pp_csr;

/**
 * Check: offsets monotone and spanning nnz, columns in range, strictly ascending per row,
 * and (if `need_diag`) the diagonal present in every row.
 * @return 0, or PP_ERR_INTERNAL naming the first bad row
 */
int pp_csr_check(const pp_csr *a, bool need_diag);

/**
 * Upper-triangle nonzeros of the block matrix coupling every node to the nodes within
 * `hops` (1 or 2) graph steps, with `ndof[i]` unknowns at node i.
 * @param[in] n     nodes
 * @param[in] ptr   n + 1 adjacency offsets
 * @param[in] adj   adjacency (need not be sorted; must not contain i itself)
 * @param[in] ndof  unknowns per node (0..3)
 * @param[in] hops  1 or 2
 * @param[out] nnz  predicted upper-triangle nonzeros
 */
int pp_csr_predict_upper(pp_idx n, const int64_t *ptr, const pp_idx *adj, const uint8_t *ndof,
                         int hops, int64_t *nnz);

/**
 * The upper-triangle pattern (diagonal included, columns ascending) of the nodes with
 * ndof[i] > 0, renumbered 0, 1, ... in node order, each coupled to those within `hops` (1 or
 * 2) graph steps through any node: the point pattern whose fill-reducing order the mechanics
 * (2 hops) and the flow (1 hop) factorise in.  Values are NULL.
 * @param[out] out  the pattern (pp_csr_free)
 */
int pp_csr_upper_pattern(pp_idx n, const int64_t *ptr, const pp_idx *adj, const uint8_t *ndof,
                         int hops, pp_csr *out);

/** Free the arrays of a CSR and zero it; accepts NULL. */
void pp_csr_free(pp_csr *a);

#ifdef __cplusplus
}
#endif
#endif
