/*
 * pp_cells.c — cell list by counting sort, with Morton-ranked cells.
 *
 * Phases: (1) grid from the cloud's bounding box and the radius; (2) Morton code of every
 * cell, sorted once to give each cell its rank (the grid is small: about n/28 cells in 3D);
 * (3) each point's cell rank, in parallel; (4) stable counting sort of points by rank:
 * histogram, exclusive scan, scatter in point order, so the result does not depend on the
 * thread count.
 */
#include "periporo/cells.h"

#include <math.h>
#include <stdlib.h>

#include "periporo/error.h"

/* Spread the low 21 bits of v so there are two zero bits between each (3D Morton). */
static uint64_t spread3(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

/* Spread the low 32 bits of v with one zero bit between each (2D Morton). */
static uint64_t spread2(uint64_t v) {
  v &= 0xffffffffULL;
  v = (v | v << 16) & 0x0000ffff0000ffffULL;
  v = (v | v << 8) & 0x00ff00ff00ff00ffULL;
  v = (v | v << 4) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | v << 2) & 0x3333333333333333ULL;
  v = (v | v << 1) & 0x5555555555555555ULL;
  return v;
}

typedef struct {
  uint64_t code;
  int32_t cell;
} keyed;

static int cmp_keyed(const void *a, const void *b) {
  const keyed *x = a, *y = b;
  if (x->code != y->code) return x->code < y->code ? -1 : 1;
  return (x->cell > y->cell) - (x->cell < y->cell);
}

void pp_cells_locate(const pp_cells *cl, const double *c, int64_t ijk[3]) {
  for (int d = 0; d < 3; ++d) {
    ijk[d] = 0;
    if (d >= cl->dim) continue;
    int64_t k = (int64_t)floor((c[d] - cl->lo[d]) / cl->edge[d]);
    if (k < 0) k = 0;
    if (k >= cl->nc[d]) k = cl->nc[d] - 1;
    ijk[d] = k;
  }
}

void pp_cells_destroy(pp_cells **pc) {
  if (!pc || !*pc) return;
  pp_cells *c = *pc;
  free(c->rank);
  free(c->cell_of_rank);
  free(c->start);
  free(c->order);
  free(c);
  *pc = NULL;
}

int pp_cells_build(const pp_points *p, double radius, pp_cells **out) {
  int rc = 0;
  int32_t *pt_rank = NULL;
  keyed *keys = NULL;
  *out = NULL;
  PP_CHECK(radius > 0, PP_ERR_INTERNAL, "cell radius %g must be positive", radius);
  pp_cells *c = calloc(1, sizeof *c);
  PP_CHECK(c != NULL, PP_ERR_NOMEM, "out of memory for the cell list");
  c->dim = p->dim;

  /* ---- grid: cells of edge >= radius */
  c->ncells = 1;
  for (int d = 0; d < 3; ++d) {
    c->nc[d] = 1;
    c->lo[d] = p->lo[d];
    c->edge[d] = radius;
    if (d >= p->dim) continue;
    double len = p->hi[d] - p->lo[d];
    int64_t k = (int64_t)floor(len / radius);
    if (k < 1) k = 1;
    if (k > (1 << 20)) k = 1 << 20;
    c->nc[d] = k;
    c->edge[d] = len / (double)k;
    if (!(c->edge[d] >= radius)) c->edge[d] = radius; /* round-off, or a degenerate extent */
    c->ncells *= k;
  }
  if (c->ncells > INT32_MAX - 1)
    PP_FAIL(rc, PP_ERR_INPUT, "the neighbour grid would need %lld cells; the body is too large "
            "for its spacing", (long long)c->ncells);

  /* ---- Morton rank of each cell */
  const int64_t nc0 = c->nc[0], nc1 = c->nc[1], ncells = c->ncells;
  const int dim = p->dim;
  PP_TRY(rc, pp_alloc((size_t)ncells, sizeof(keyed), (void **)&keys, "cell keys"));
  for (int64_t id = 0; id < ncells; ++id) {
    uint64_t ix = (uint64_t)(id % nc0), iy = (uint64_t)((id / nc0) % nc1), iz = (uint64_t)(id / (nc0 * nc1));
    keys[id].code = dim == 3 ? spread3(ix) | spread3(iy) << 1 | spread3(iz) << 2
                             : spread2(ix) | spread2(iy) << 1;
    keys[id].cell = (int32_t)id;
  }
  qsort(keys, (size_t)ncells, sizeof(keyed), cmp_keyed);
  PP_TRY(rc, pp_alloc((size_t)ncells, sizeof(int32_t), (void **)&c->rank, "cell ranks"));
  PP_TRY(rc, pp_alloc((size_t)ncells, sizeof(int32_t), (void **)&c->cell_of_rank, "cell ranks"));
  for (int64_t r = 0; r < ncells; ++r) {
    c->rank[keys[r].cell] = (int32_t)r;
    c->cell_of_rank[r] = keys[r].cell;
  }
  free(keys);
  keys = NULL;

  /* ---- each point's cell rank (parallel), then a stable counting sort (serial, O(n)) */
  const pp_idx n = p->n;
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof(int32_t), (void **)&pt_rank, "point cell ranks"));
  PP_TRY(rc, pp_alloc((size_t)ncells + 1, sizeof(int64_t), (void **)&c->start, "cell offsets"));
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof(pp_idx), (void **)&c->order, "cell order"));
#pragma omp parallel for default(none) shared(p, c, pt_rank, n, nc0, nc1, dim) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double pos[3] = {p->x[0][i], p->x[1][i], dim == 3 ? p->x[2][i] : 0.0};
    int64_t ijk[3];
    pp_cells_locate(c, pos, ijk);
    pt_rank[i] = c->rank[ijk[0] + nc0 * (ijk[1] + nc1 * ijk[2])];
  }
  for (pp_idx i = 0; i < n; ++i) c->start[pt_rank[i] + 1]++;
  for (int64_t r = 0; r < ncells; ++r) c->start[r + 1] += c->start[r];
  {
    int64_t *fill = NULL;
    PP_TRY(rc, pp_alloc((size_t)ncells, sizeof(int64_t), (void **)&fill, "cell cursors"));
    for (int64_t r = 0; r < ncells; ++r) fill[r] = c->start[r];
    for (pp_idx i = 0; i < n; ++i) c->order[fill[pt_rank[i]]++] = i;
    free(fill);
  }
  free(pt_rank);
  *out = c;
  return 0;
fail:
  free(keys);
  free(pt_rank);
  pp_cells_destroy(&c);
  return rc;
}

int pp_cells_renumber(pp_points *p, double radius, pp_cells **out) {
  PP_CALL(pp_cells_build(p, radius, out));
  pp_cells *c = *out;
  int rc = pp_points_permute(p, c->order);
  if (rc < 0) {
    pp_cells_destroy(out);
    return pp_error_trace(rc, __FILE__, __LINE__, __func__);
  }
  for (pp_idx k = 0; k < p->n; ++k) c->order[k] = k;
  return 0;
}
