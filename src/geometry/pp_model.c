/*
 * pp_model.c — scene → points → cells → bonds → sizes (see model.h).
 */
#include "periporo/model.h"

#include <stdio.h>
#include <stdlib.h>

#include "periporo/cholesky.h"
#include "periporo/csr.h"
#include "periporo/error.h"

/* Bytes a factor nonzero costs: its value, with the explicit zeros of CHOLMOD's relaxed
 * supernodes (18-31 % more values than nonzeros on the shipped scenes: 92.1 M values for
 * 78.0 M nonzeros, the bar at 2 mm) and its row indices (under 1 %). */
#define FACTOR_BYTES 10.0
/* The program with its libraries, before any model: the peak of the drying column's run
 * (9.5 MB: OpenBLAS, cairo, fontconfig, CHOLMOD's workspace). */
#define PROCESS_BYTES 10000000

void pp_model_destroy(pp_model **pm) {
  if (!pm || !*pm) return;
  pp_model *m = *pm;
  pp_points_destroy(&m->points);
  pp_cells_destroy(&m->cells);
  pp_bonds_destroy(&m->bonds);
  free(m->ndof_mech);
  free(m->ndof_flow);
  free(m);
  *pm = NULL;
}

/* Unknowns per point: mechanics d minus prescribed components; flow 1 on free porous points. */
static int count_dofs(pp_model *m) {
  const pp_scene *s = m->scene;
  const pp_points *p = m->points;
  if (s->physics.mechanics) {
    PP_CALL(pp_alloc((size_t)p->cap, 1, (void **)&m->ndof_mech, "mechanics DOF map"));
    for (pp_idx i = 0; i < p->n; ++i) {
      int fixed = 0;
      for (int d = 0; d < s->dim; ++d) {
        int pres = 0;
        for (int r = 0; r < s->nregions; ++r) {
          const pp_region_def *g = &s->regions[r];
          if ((p->regions[i] >> r & 1u) && (g->has & (PP_BC_DISPLACEMENT | PP_BC_VELOCITY)) &&
              g->comp[d])
            pres = 1;
        }
        fixed += pres;
      }
      m->ndof_mech[i] = (uint8_t)(s->dim - fixed);
      m->sizes.dofs_mechanics += s->dim - fixed;
    }
  }
  if (s->physics.flow) {
    PP_CALL(pp_alloc((size_t)p->cap, 1, (void **)&m->ndof_flow, "flow DOF map"));
    for (pp_idx i = 0; i < p->n; ++i) {
      int free_p = (p->flags[i] & PP_PT_POROUS) != 0;
      for (int r = 0; r < s->nregions; ++r)
        if ((p->regions[i] >> r & 1u) && (s->regions[r].has & PP_BC_PRESSURE)) free_p = 0;
      m->ndof_flow[i] = (uint8_t)free_p;
      m->sizes.dofs_flow += free_p;
    }
  }
  return 0;
}

/* The factor of the point pattern within `hops` of the points with unknowns (ndof), expanded
 * to d × d blocks (d = 1: the scalar flow). */
static int predict_factor(const pp_bonds *b, const uint8_t *ndof, int hops, int d, int64_t *nnz,
                          double *flops) {
  pp_csr P;
  PP_CALL(pp_csr_upper_pattern(b->n, b->ptr, b->j, ndof, hops, &P));
  int64_t lnz = 0;
  double fl = 0;
  const int rc = P.nrows > 0 ? pp_chol_predict(&P, &lnz, &fl) : 0;
  const int64_t m = P.nrows;
  pp_csr_free(&P);
  PP_CALL(rc);
  *nnz = (int64_t)d * d * (lnz - m) + m * d * (d + 1) / 2;
  *flops = (double)d * d * d * fl;
  return 0;
}

/* The flow graph joins porous points only: drop bonds to non-porous partners by giving
 * them no unknowns (ndof_flow = 0), which the predictor already skips. */
static int predict(pp_model *m) {
  const pp_bonds *b = m->bonds;
  int64_t nnz = 0;
  if (m->ndof_mech) {
    PP_CALL(pp_csr_predict_upper(b->n, b->ptr, b->j, m->ndof_mech, 2, &nnz));
    m->sizes.nnz_mechanics = nnz;
  }
  if (m->ndof_flow) {
    PP_CALL(pp_csr_predict_upper(b->n, b->ptr, b->j, m->ndof_flow, 1, &nnz));
    m->sizes.nnz_flow = nnz;
  }
  /* matrices: value + column per entry, one offset per row; vectors: ~8 per unknown */
  const int64_t per_nz = (int64_t)(sizeof(double) + sizeof(pp_idx));
  int64_t mem = (int64_t)pp_points_bytes(m->points) + (int64_t)pp_bonds_bytes(b);
  mem += m->sizes.nnz_mechanics * per_nz + (m->sizes.dofs_mechanics + 1) * 8;
  mem += m->sizes.nnz_flow * per_nz + (m->sizes.dofs_flow + 1) * 8;
  mem += 8 * (int64_t)sizeof(double) * (m->sizes.dofs_mechanics + m->sizes.dofs_flow);
  /* the surface correction's bond weights: the solid's both ends (2 × 4 a bond) and the 8
   * they come from; the flow's own (8) and the 8 they come from */
  if ((m->scene->disc.surface_correction & PP_SURFACE_SOLID) && m->ndof_mech) mem += 16 * b->nbonds;
  if ((m->scene->disc.surface_correction & PP_SURFACE_FLOW) && m->ndof_flow) mem += 16 * b->nbonds;
  m->sizes.memory_bytes = mem;
  /* the factors: 8 bytes a value, and the supernodal factor's row indices and padding */
  if (m->ndof_mech)
    PP_CALL(predict_factor(b, m->ndof_mech, 2, m->scene->dim, &m->sizes.nnz_factor_mechanics,
                           &m->sizes.flops_factor_mechanics));
  if (m->ndof_flow)
    PP_CALL(predict_factor(b, m->ndof_flow, 1, 1, &m->sizes.nnz_factor_flow,
                           &m->sizes.flops_factor_flow));
  m->sizes.memory_factors_bytes =
      (int64_t)(FACTOR_BYTES * (double)(m->sizes.nnz_factor_mechanics + m->sizes.nnz_factor_flow));
  m->sizes.memory_total_bytes = PROCESS_BYTES + mem + m->sizes.memory_factors_bytes;
  return 0;
}

int pp_model_build(const pp_scene *s, int want_sizes, pp_model **out) {
  int rc = 0;
  pp_crack cracks[PP_MAX_ITEMS];
  *out = NULL;
  pp_model *m = calloc(1, sizeof *m);
  PP_CHECK(m != NULL, PP_ERR_NOMEM, "out of memory for the model");
  m->scene = s;

  double t0 = pp_wtime();
  PP_TRY(rc, pp_points_from_scene(s, &m->points));
  double t1 = pp_wtime();
  const double horizon = s->disc.horizon_ratio * s->disc.spacing;
  const double radius = pp_bonds_radius(horizon, s->disc.spacing, s->disc.partial_volume);
  PP_TRY(rc, pp_cells_renumber(m->points, radius, &m->cells));
  double t2 = pp_wtime();
  for (int c = 0; c < s->ncracks; ++c) {
    cracks[c].dim = s->dim;
    for (int d = 0; d < 3; ++d) {
      cracks[c].a[d] = s->cracks[c].a[d];
      cracks[c].b[d] = s->cracks[c].b[d];
      cracks[c].c[d] = s->cracks[c].c[d];
    }
  }
  PP_TRY(rc, pp_bonds_build(m->points, m->cells, horizon, s->disc.partial_volume, cracks,
                            s->ncracks, &m->bonds));
  double t3 = pp_wtime();
  /* a pre-crack through a lattice point would cut all of that point's bonds across it */
  for (int c = 0; c < s->ncracks; ++c)
    for (pp_idx i = 0; i < m->points->n; ++i) {
      double x[3] = {m->points->x[0][i], m->points->x[1][i],
                     s->dim == 3 ? m->points->x[2][i] : 0.0};
      if (pp_crack_distance(&cracks[c], x) <= 1e-6 * s->disc.spacing) {
        char at[96];
        if (s->dim == 3) snprintf(at, sizeof at, "(%g, %g, %g)", x[0], x[1], x[2]);
        else snprintf(at, sizeof at, "(%g, %g)", x[0], x[1]);
        rc = pp_scene_error_at(s->cracks[c].src,
                               "pre-crack '%s' passes through the lattice point %s m; move it "
                               "off the lattice, e.g. by half a spacing",
                               s->cracks[c].name, at);
        goto fail;
      }
    }
  if (s->ncracks > 0 && m->bonds->ncut == 0) {
    rc = pp_scene_error_at(s->cracks[0].src,
                           "pre-crack '%s' cuts no bond; make it longer than the spacing or move "
                           "it into the body",
                           s->cracks[0].name);
    goto fail;
  }
  PP_TRY(rc, count_dofs(m));
  m->sizes.points = m->points->n;
  m->sizes.bonds = m->bonds->nbonds;
  m->sizes.bonds_cut = m->bonds->ncut;
  m->sizes.bytes_per_bond = pp_bonds_bytes_per_bond(m->bonds);
  if (want_sizes) PP_TRY(rc, predict(m));
  double t4 = pp_wtime();
  m->sizes.time_points_s = t1 - t0;
  m->sizes.time_cells_s = t2 - t1;
  m->sizes.time_bonds_s = t3 - t2;
  m->sizes.time_predict_s = t4 - t3;
  *out = m;
  return 0;
fail:
  pp_model_destroy(&m);
  return rc;
}
