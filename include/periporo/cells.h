/*
 * periporo/cells.h — the cell list of the neighbour search, and cell-order renumbering.
 *
 * The bounding box of the cloud is cut into nc[0] × nc[1] (× nc[2]) cells of edge ≥ the
 * search radius R, so every neighbour of a point lies in its own cell or one of the 3^d − 1
 * around it.  Cells are ranked in Morton (Z-curve) order of their integer coordinates;
 * points are bucketed by a stable counting sort on that rank (O(n), no fixed per-cell
 * capacity).  After pp_cells_renumber() the points themselves are stored in that order, so
 * cell c holds the contiguous point range [start[c], start[c+1]).
 *
 * Thread-safety: read-only after build.
 */
#ifndef PERIPORO_CELLS_H
#define PERIPORO_CELLS_H

#include <stdint.h>

#include "periporo/points.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int dim;
  int64_t nc[3];      /**< cells per axis (1 for an unused axis) */
  int64_t ncells;     /**< nc[0] nc[1] nc[2] */
  double lo[3];       /**< lower corner of cell (0,0,0), m */
  double edge[3];     /**< cell edge per axis (≥ R), m */
  int32_t *rank;      /**< rank[c] = Morton rank of the cell with linear id c = ix + nc0 (iy + nc1 iz) */
  int32_t *cell_of_rank; /**< inverse of rank */
  int64_t *start;     /**< ncells + 1 offsets into the point order, indexed by rank */
  pp_idx *order;      /**< order[k] = point at position k (identity after pp_cells_renumber) */
} pp_cells;

/**
 * Build the cell list of `p` for search radius `radius` (m).
 * @return 0, PP_ERR_INPUT if the grid would have more than INT32_MAX cells, PP_ERR_NOMEM
 */
int pp_cells_build(const pp_points *p, double radius, pp_cells **out);

/**
 * Build the cell list and renumber the points in cell order (the cells' `order` becomes the
 * identity).  Use this once, right after generating a cloud.
 */
int pp_cells_renumber(pp_points *p, double radius, pp_cells **out);

/** Integer cell coordinates of position c. */
void pp_cells_locate(const pp_cells *cl, const double *c, int64_t ijk[3]);

/** Free; accepts NULL and nulls *c. */
void pp_cells_destroy(pp_cells **c);

#ifdef __cplusplus
}
#endif
#endif
