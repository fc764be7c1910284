/*
 * pp_cholesky_internal.h — private interface between the files of the Cholesky module.
 *
 *   pp_cholesky.c         analyse / factorise / solve / PCG on CHOLMOD
 *   pp_symv.c             the symmetric (upper-triangle) product, in fixed blocks
 *   pp_cholesky_single.c  a supernodal factor rounded to single precision, and its solves
 *
 * Not part of the public interface: nothing outside src/solve/ includes it.
 */
#ifndef PERIPORO_CHOLESKY_INTERNAL_H
#define PERIPORO_CHOLESKY_INTERNAL_H

#include <stddef.h>

#include <suitesparse/cholmod.h>

#include "periporo/cholesky.h"

/* Below this many nonzeros OpenMP costs more than it saves (cf. cholmod_nthreads' chunk); it
 * only switches threads on or off: the block structure, hence the result, is the same. */
#define SYMV_OMP_MIN 20000

/* Fixed blocks of the upper-triangle product: block b owns rows r0[b] .. r0[b+1] (groups
 * g0[b] .. g0[b+1] when gs is set) and puts its transposed products for rows r0[b] .. hi[b]
 * into scratch[off[b] ..]. */
typedef struct {
  int64_t r0[PP_SYMV_BLOCKS + 1];
  int64_t g0[PP_SYMV_BLOCKS + 1];
  int64_t hi[PP_SYMV_BLOCKS];
  size_t off[PP_SYMV_BLOCKS + 1];
  const int32_t *gs; /* row groups of a, or NULL: rows one by one */
} pp_symv_plan;

/** The row groups of a (groups of three rows of one point; see pp_symv.c), *gs malloc'ed. */
int pp_symv_groups(const pp_csr *a, int32_t **gs, int64_t *ng);
/** Rows that fall in groups of more than one. */
int64_t pp_symv_grouped_count(const int32_t *gs, int64_t ng);
/** Cut the rows at about equal nonzeros, at group starts (gs may be NULL); O(n). */
int pp_symv_plan_make(const pp_csr *a, const int32_t *gs, int64_t ng, pp_symv_plan *pl);
/** y = A x by the plan; scratch holds pl->off[PP_SYMV_BLOCKS] doubles. */
void pp_symv_run(const pp_csr *a, const pp_symv_plan *pl, const double *x, double *y,
                 double *scratch);

/** Round the numeric supernodal factor L to float, in place (the first half of L->x).
 *  Afterwards only pp_chol_single_solve may read it, until the next factorisation. */
void pp_chol_single_round(cholmod_factor *L);

/** x ← L⁻ᵀ L⁻¹ x with a rounded factor, in its own (permuted) order; `work` holds
 *  pp_chol_single_work(L) doubles. */
void pp_chol_single_solve(const cholmod_factor *L, double *x, double *work);

/** Doubles of scratch pp_chol_single_solve needs for L's structure. */
size_t pp_chol_single_work(const cholmod_factor *L);

#endif
