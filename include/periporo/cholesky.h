/*
 * periporo/cholesky.h — sparse symmetric positive definite solves on SuiteSparse CHOLMOD.
 *
 * Owns: the CHOLMOD common object, the symbolic analysis of one matrix pattern, the numeric
 * factor, and the iterative refinement around it (CG preconditioned by a possibly stale
 * factor).  Knows nothing of physics: it sees an upper-triangular CSR (diagonal included,
 * columns ascending), which is the CSC of the lower triangle, handed to CHOLMOD with
 * stype = -1 without transposing or copying the values.
 *
 * Life cycle: create → analyse (once per pattern: the ordering and the supernodal structure)
 * → factorise (whenever the values change) → solve / pcg (as often as needed) → destroy.
 * A factorise with a pattern other than the analysed one is an error (PP_ERR_INTERNAL).
 * A matrix that is not positive definite returns PP_ERR_NOT_SPD and pp_chol_minor() gives
 * the row (DOF) where the factorisation broke down, so the caller can name the point.
 *
 * Reuse: `pp_chol_pcg` runs CG on the current matrix preconditioned by the factor it holds,
 * which may belong to an older matrix of the same pattern (a few broken bonds, a slightly
 * different undrained stiffening): when the change is small CG converges in a handful of
 * iterations at the cost of a few solves, far cheaper than a new factorisation.
 *
 * Thread-safety: one pp_chol per thread of use; CHOLMOD and OpenBLAS thread internally.
 */
#ifndef PERIPORO_CHOLESKY_H
#define PERIPORO_CHOLESKY_H

#include <stdint.h>

#include "periporo/csr.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pp_chol pp_chol; /**< opaque */

/** Flops of a supernodal factorisation run about this many times faster than a triangular
 *  solve's (BLAS-3 against memory-bound solves: 25 against 6.9 GFlop/s on the 15k-DOF
 *  oblique-crack matrix, `periporo-bench --benchmark_filter=cholmod`).  The rent-or-buy
 *  rules of the mechanics and the flow stage price a factorisation with it. */
#define PP_CHOL_FACTOR_RATE 4.0

/** What a factorisation has cost so far (times are cumulative wall seconds). */
typedef struct {
  int64_t n;            /**< matrix order */
  int64_t nnz_matrix;   /**< upper-triangle nonzeros of the analysed pattern */
  int64_t nnz_factor;   /**< nonzeros of L */
  double flops_factor;  /**< floating-point operations of one numeric factorisation */
  int supernodal;       /**< 1 if CHOLMOD chose the supernodal method */
  int single;           /**< 1 if the factor is held in single precision (pp_chol_set_single
                             on a supernodal factor) */
  const char *ordering; /**< "amd", "metis", "nesdis", "natural", ... */
  int64_t grouped_rows; /**< rows the symmetric product takes three at a time (a 3D
                             point's unknowns sharing their columns) */
  int analyses, factorisations, solves, pcg_calls, pcg_iterations;
  double t_analyse, t_factorise, t_solve, t_pcg;
} pp_chol_stats;

/**
 * Run the dense kernels inside CHOLMOD (OpenBLAS's own thread pool, separate from OpenMP's)
 * on one thread, unless OPENBLAS_NUM_THREADS says otherwise.  Why: OpenBLAS's factor kernels
 * round differently with 1 and 2 threads, which made a run's steps depend on the thread
 * count; its idle threads spin in sched_yield against OpenMP's; and a run asked for one
 * thread then really uses one.  Process-wide: call it once, before the first factorisation.
 */
void pp_chol_serial_blas(void);

/** Create a solver.  @return 0, PP_ERR_NOMEM */
int pp_chol_create(pp_chol **out);

/** Free; accepts NULL and nulls *c. */
void pp_chol_destroy(pp_chol **c);

/**
 * Symbolic analysis of the pattern of `a` (upper triangle, square, checked with
 * pp_csr_check).  Replaces any previous analysis and factor.
 */
int pp_chol_analyse(pp_chol *c, const pp_csr *a);

/**
 * A fill-reducing elimination order of the pattern of `a` (upper triangle, as for
 * pp_chol_analyse): CHOLMOD's default strategy (AMD, METIS when AMD fills badly), combined
 * with the weighted postorder of its elimination tree.  perm[k] is the row eliminated k-th.
 * A caller that numbers its unknowns in this order (expanded to blocks when `a` is the
 * pattern of a block matrix) and then calls pp_chol_keep_order needs no permuted copy of
 * its matrix at any factorisation.
 * @param[out] name  the ordering chosen ("amd", "metis", ...); may be NULL
 */
int pp_chol_fill_order(const pp_csr *a, pp_idx *perm, const char **name);

/**
 * The factor that pp_chol_fill_order's order gives `a` (upper pattern): its nonzeros (the
 * diagonal included) and flops, from the symbolic analysis alone (nothing is factorised).
 */
int pp_chol_predict(const pp_csr *a, int64_t *nnz_factor, double *flops);

/**
 * Later analyses keep the matrix's own order (natural ordering, not postordered): for a
 * matrix already numbered in a fill-reducing, postordered order (pp_chol_fill_order).
 * CHOLMOD then factorises the caller's matrix in place; with any other order it builds a
 * permuted copy (two transposes for our lower-triangle storage) at every factorisation.
 * @param[in] name  the ordering to report in the statistics
 */
void pp_chol_keep_order(pp_chol *c, const char *name);

/**
 * Hold supernodal factors in single precision (call before pp_chol_analyse; simplicial
 * factors stay double).  Each factorisation is rounded to float in place, and solves then
 * stream half the bytes, in periporo's own supernodal solve (one thread, sums in double).
 * A solve is then exact to about 1e-7 × cond(A) instead of 1e-16 × cond(A): for a
 * preconditioner, or for Newton steps whose residual is computed in double.
 */
void pp_chol_set_single(pp_chol *c, int on);

/**
 * Numeric factorisation of `a` (same pattern as analysed).
 * @return 0; PP_ERR_NOT_SPD (pp_chol_minor tells the row); PP_ERR_INTERNAL for a pattern
 *         mismatch; PP_ERR_NOMEM
 */
int pp_chol_factorise(pp_chol *c, const pp_csr *a);

/** Row at which the last failed factorisation found a non-positive pivot (-1 if none). */
int64_t pp_chol_minor(const pp_chol *c);

/** x = A⁻¹ b with the current factor (b and x of length n; they may not alias). */
int pp_chol_solve(pp_chol *c, const double *b, double *x);

/**
 * Preconditioned CG on A x = b (A upper-triangular symmetric CSR of the analysed pattern)
 * with the current factor as preconditioner; x holds the initial guess on entry.  The
 * product takes a point's rows together when `a` has the analysed pattern; that is checked
 * in full the first time `a`'s column array is seen, and then by its offsets only: do not
 * rewrite a matrix's column indices in place between calls (its values may change).
 * @param[in]  rtol      stop when ‖b − A x‖₂ ≤ rtol ‖b‖₂
 * @param[in]  maxit     iteration cap
 * @param[out] iters     iterations done
 * @param[out] relres    final ‖b − A x‖₂ / ‖b‖₂
 * @return 0 when converged, PP_ERR_NUMERIC when not (x holds the last iterate)
 */
int pp_chol_pcg(pp_chol *c, const pp_csr *a, const double *b, double *x, double rtol, int maxit,
                int *iters, double *relres);

/** Statistics so far. */
pp_chol_stats pp_chol_get_stats(const pp_chol *c);

#define PP_SYMV_BLOCKS 8 /**< fixed row blocks of pp_csr_symv_upper */

/**
 * y = A x for a symmetric matrix stored as its upper triangle.  Rows are cut into
 * PP_SYMV_BLOCKS fixed blocks (not one per thread); each block accumulates the transposed
 * part in its own vector and the vectors are summed in block order, so y is bitwise the
 * same at any thread count.  OpenMP over blocks.  The three rows of a 3D point's unknowns
 * that share their columns are taken together (found entry by entry on each call here,
 * once per analysis inside pp_chol_pcg).
 */
int pp_csr_symv_upper(const pp_csr *a, const double *x, double *y);

#ifdef __cplusplus
}
#endif
#endif
