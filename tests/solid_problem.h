/*
 * tests/solid_problem.h — the Newton callbacks of a bare LPS solid (no loads: the residual
 * is the point force V_i f_i), shared by the elastic tests that solve with pp_newton.
 */
#ifndef PERIPORO_TESTS_SOLID_PROBLEM_H
#define PERIPORO_TESTS_SOLID_PROBLEM_H

#include "periporo/csr.h"
#include "periporo/points.h"
#include "periporo/solid.h"

typedef struct {
  pp_solid *s;
  const pp_points *p;
  pp_csr pat;
} ctx;

static void residual(void *c, const double *u, double *F) {
  ctx *x = c;
  pp_solid_force(x->s, u, F);
  for (pp_idx i = 0; i < x->p->n; ++i)
    for (int a = 0; a < x->p->dim; ++a) F[(size_t)i * x->p->dim + a] *= x->p->vol[i];
}
static void prepare(void *c) { pp_solid_prepare_tangent(((ctx *)c)->s); }
static void trow(void *c, pp_idx i, const pp_idx *rank, int32_t *pos, double *blocks) {
  ctx *x = c;
  pp_solid_tangent_row(x->s, &x->pat, i, rank, pos, blocks);
}

#endif
