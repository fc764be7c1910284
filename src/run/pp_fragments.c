/*
 * pp_fragments.c — pieces of the body that breakage (or the scene) leaves without any
 * displacement constraint are held in place, so that the tangent stays definite: a
 * union-find over the intact bonds finds the connected pieces, and a piece none of whose
 * points has a prescribed component is held (newton.h, pp_newton_hold).  Dynamics holds
 * nothing: inertia keeps a free piece's tangent definite.
 */
#include <string.h>

#include "pp_run.h"

/* ------------------------------------------------------------------ support, holding */

static pp_idx find(pp_idx *par, pp_idx x) {
  while (par[x] != x) {
    par[x] = par[par[x]];
    x = par[x];
  }
  return x;
}

/* Hold every point of a connected piece (intact bonds) that has no prescribed component.
 * Returns the number of points held now; *unsupported counts pieces of ≥ 2 points. */
int64_t update_support(run *r, int64_t *unsupported) {
  pp_idx *par = (pp_idx *)r->work; /* n ints fit in n doubles */
  uint8_t *sup = (uint8_t *)(par + r->n);
  const pp_bonds *b = r->b;
  for (pp_idx i = 0; i < r->n; ++i) par[i] = i;
  for (pp_idx i = 0; i < r->n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (b->j[k] < i || (r->solid->state && (r->solid->state[k] & PP_BOND_BROKEN))) continue;
      pp_idx x = find(par, i), y = find(par, b->j[k]);
      if (x != y) par[x > y ? x : y] = x < y ? x : y;
    }
  memset(sup, 0, (size_t)r->n);
  for (pp_idx i = 0; i < r->n; ++i)
    for (int a = 0; a < r->dim; ++a)
      if (r->presc[(size_t)i * r->dim + a]) sup[find(par, i)] = 1;
  int64_t held = 0, pieces = 0;
  for (pp_idx i = 0; i < r->n; ++i) {
    pp_idx root = find(par, i);
    int hold = !sup[root] && !r->dyn;
    if (hold && root == i && pp_solid_intact(r->solid, i) > 0) pieces++;
    if (hold != pp_newton_is_held(r->nw, i)) {
      pp_newton_hold(r->nw, i, hold);
      held += hold;
    }
  }
  if (unsupported) *unsupported = pieces;
  return held;
}
