/*
 * pp_solid_inline.h — bond helpers shared by the solid's kernels (pp_solid.c) and its tangent
 * rows (pp_solid_tangent.c): 1/x², ξ·η, the intact flag, and the bond weights of point i's own
 * sums and of its partner's (β, or β c with the surface correction: surface.h).
 */
#ifndef PERIPORO_PP_SOLID_INLINE_H
#define PERIPORO_PP_SOLID_INLINE_H

#include "periporo/solid.h"

/* 1/x² of bond k. */
static inline double inv_x2(const pp_solid *s, int64_t k) {
  if (s->b->cls) return s->inv_x2[s->b->cls[k]];
  double x = (double)s->b->len[k];
  return 1.0 / (x * x);
}

/* ξ·η of the bond i → j (ξ = x_j − x_i, η = u_j − u_i; u point-major). */
static inline double bond_dot(const double *X, const double *Y, const double *Z, const double *u,
                              pp_idx i, pp_idx j, int dim) {
  double dot = (X[j] - X[i]) * (u[(size_t)j * dim] - u[(size_t)i * dim]) +
               (Y[j] - Y[i]) * (u[(size_t)j * dim + 1] - u[(size_t)i * dim + 1]);
  if (Z) dot += (Z[j] - Z[i]) * (u[(size_t)j * 3 + 2] - u[(size_t)i * 3 + 2]);
  return dot;
}

static inline int intact(const pp_solid *s, int64_t k) {
  return !s->state || !(s->state[k] & PP_BOND_BROKEN);
}

/* W_ij: point i's weight of its bond k (β without the surface correction). */
static inline double bw_own(const pp_solid *s, int64_t k) {
  return s->wo ? (double)s->wo[k] : pp_bond_vfrac(s->b, k);
}

/* W_ji: the partner's weight of the same pair. */
static inline double bw_rev(const pp_solid *s, int64_t k) {
  return s->wr ? (double)s->wr[k] : pp_bond_vfrac(s->b, k);
}

#endif
