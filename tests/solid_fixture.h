/*
 * tests/solid_fixture.h — a block of lattice points with its cells, bonds and an LPS solid
 * (K = 2.2 MPa, μ = 1.67 MPa, fracture on), and the small random generator the solid tests
 * perturb displacements with; shared by the tests that call the solid module directly.
 */
#ifndef PERIPORO_TESTS_SOLID_FIXTURE_H
#define PERIPORO_TESTS_SOLID_FIXTURE_H

#include <stdbool.h>
#include <string.h>

#include "check.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/points.h"
#include "periporo/solid.h"

typedef struct {
  pp_points *p;
  pp_cells *c;
  pp_bonds *b;
  pp_solid *s;
} fixture;

/* A uniform number in [-1, 1) from a 64-bit LCG state. */
static inline double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

/* ns points at spacing h, horizon `horizon`; `lattice` = 0 gives a cloud without length
 * classes (the generic path); `crack` (or NULL) one pre-crack.  0 when the solid exists. */
static inline int fixture_make(fixture *fx, int dim, const pp_idx ns[3], double h,
                               double horizon, pp_partial_volume pv, int lattice,
                               const pp_crack *crack) {
  memset(fx, 0, sizeof *fx);
  CHECK(pp_points_block(dim, ns, h, &fx->p) == 0, "block");
  if (!fx->p) return 1;
  if (!lattice) fx->p->lattice = false;
  CHECK(pp_cells_renumber(fx->p, pp_bonds_radius(horizon, h, pv), &fx->c) == 0, "cells");
  CHECK(pp_bonds_build(fx->p, fx->c, horizon, pv, crack, crack ? 1 : 0, &fx->b) == 0, "bonds");
  if (!fx->b) return 1;
  CHECK(pp_solid_create(fx->p, fx->b, 2.2e6, 1.67e6, 1, &fx->s) == 0, "solid");
  return fx->s ? 0 : 1;
}

static inline void fixture_free(fixture *fx) {
  pp_solid_destroy(&fx->s);
  pp_bonds_destroy(&fx->b);
  pp_cells_destroy(&fx->c);
  pp_points_destroy(&fx->p);
}

#endif
