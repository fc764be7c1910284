/*
 * periporo/model.h — a scene turned into its discrete model: points in cell order, the cell
 * list and the bonds, plus the sizes a user checks before running (DOFs, predicted matrix
 * nonzeros, memory).
 *
 * Build order: scene → lattice points → cell renumbering (radius R) → bonds (pre-cracks cut)
 * → sizes.  Nothing here solves anything; `periporo check` stops after this.
 *
 * Sizes.  Mechanics: d unknowns per point when mechanics is on, less the components that a
 * region prescribes (displacement or velocity).  Flow: one unknown per porous point when
 * flow is on, less points with a prescribed pressure.  Predicted nonzeros are those of the
 * upper triangle (diagonal included) handed to the Cholesky factorisation: the LPS tangent
 * couples points within two bond steps (neighbours of neighbours), the flow matrix within
 * one.  `memory_bytes` counts points, bonds, both matrices (values, columns, offsets) and
 * the solver vectors.  The Cholesky factors are sized by the symbolic analysis of the point
 * pattern in the order the solvers factorise in (pp_csr_upper_pattern, pp_chol_predict): the
 * mechanics' d unknowns per point make each point entry of the factor a d × d block, so its
 * nonzeros are d² (L_p − m) + m d(d + 1)/2 for a point factor of L_p nonzeros over m points
 * (an upper bound where a region prescribes some of a point's components) and its flops d³
 * times the point factor's; the flow factor is the point factor of its 1-hop pattern.
 *
 * Thread-safety: read-only after build.
 */
#ifndef PERIPORO_MODEL_H
#define PERIPORO_MODEL_H

#include <stdint.h>

#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/points.h"
#include "periporo/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int64_t points;         /**< every point, boundary layers included */
  int64_t bonds;          /**< directed bonds formed */
  int64_t bonds_cut;      /**< directed bonds not formed because of pre-cracks */
  int64_t dofs_mechanics; /**< free displacement unknowns */
  int64_t dofs_flow;      /**< free pressure unknowns */
  int64_t nnz_mechanics;  /**< predicted upper-triangle nonzeros of the tangent */
  int64_t nnz_flow;       /**< predicted upper-triangle nonzeros of the flow matrix */
  int64_t memory_bytes;   /**< predicted memory without the Cholesky factors */
  int64_t nnz_factor_mechanics; /**< predicted nonzeros of the tangent's Cholesky factor */
  int64_t nnz_factor_flow;      /**< ... of the flow matrix's */
  double flops_factor_mechanics, flops_factor_flow; /**< predicted flops per factorisation */
  int64_t memory_factors_bytes; /**< the factors' values and indices */
  int64_t memory_total_bytes;   /**< what a run needs: memory_bytes, the factors, the program */
  double bytes_per_bond;  /**< bond topology storage */
  double time_points_s, time_cells_s, time_bonds_s, time_predict_s; /**< wall time per phase */
} pp_model_sizes;

typedef struct {
  const pp_scene *scene; /**< not owned */
  pp_points *points;
  pp_cells *cells;
  pp_bonds *bonds;
  uint8_t *ndof_mech;    /**< free displacement components per point (NULL without mechanics) */
  uint8_t *ndof_flow;    /**< 1 if the point has a free pressure unknown (NULL without flow) */
  pp_model_sizes sizes;
} pp_model;

/**
 * Build the discrete model of a validated scene.
 * @param[in]  scene    the scene (must outlive the model)
 * @param[in]  predict  also predict matrix nonzeros and memory (costs a pass over 2-hop sets)
 * @param[out] out      the model (pp_model_destroy)
 * @return 0, PP_ERR_INPUT (an error of the scene found on the cloud: region with no point,
 *         pre-crack that cuts no bond), PP_ERR_NOMEM, PP_ERR_OVERFLOW
 */
int pp_model_build(const pp_scene *scene, int predict, pp_model **out);

/** Free; accepts NULL and nulls *m. */
void pp_model_destroy(pp_model **m);

#ifdef __cplusplus
}
#endif
#endif
