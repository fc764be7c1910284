/*
 * pp_cholesky_internal.h — private interface between the files of the Cholesky module.
 *
 *   pp_cholesky.c         analyse / factorise / solve / PCG on CHOLMOD, the symmetric product
 *   pp_cholesky_single.c  a supernodal factor rounded to single precision, and its solves
 *
 * Not part of the public interface: nothing outside src/solve/pp_cholesky*.c includes it.
 */
#ifndef PERIPORO_CHOLESKY_INTERNAL_H
#define PERIPORO_CHOLESKY_INTERNAL_H

#include <stddef.h>

#include <suitesparse/cholmod.h>

/** Round the numeric supernodal factor L to float, in place (the first half of L->x).
 *  Afterwards only pp_chol_single_solve may read it, until the next factorisation. */
void pp_chol_single_round(cholmod_factor *L);

/** x ← L⁻ᵀ L⁻¹ x with a rounded factor, in its own (permuted) order; `work` holds
 *  pp_chol_single_work(L) doubles. */
void pp_chol_single_solve(const cholmod_factor *L, double *x, double *work);

/** Doubles of scratch pp_chol_single_solve needs for L's structure. */
size_t pp_chol_single_work(const cholmod_factor *L);

#endif
