/*
 * periporo/points.h — the point cloud: cache-blocked structure-of-arrays storage.
 *
 * Layout.  Every per-point array is a separate allocation aligned to PP_ALIGN bytes whose
 * length is `cap`, `n` rounded up to a whole number of PP_BLOCK points; the padding slots
 * hold copies that kernels may read but never use (positions are NaN-free, volumes 0).
 * Kernels schedule whole blocks, so a thread's slice of every array starts on a cache line
 * and no two threads write the same line.  Positions are `x[d][i]` (d = 0..dim-1; the unused
 * third component of 2D clouds is NULL).
 *
 * Order.  Points are generated on the lattice of spacing Δ that fills the bounding box of
 * the scene's boxes (centres at lo + (k + ½)Δ), kept when the centre lies in a box (closed,
 * tolerance 1e-9 Δ), then renumbered in cell order (see cells.h): cells of the neighbour
 * search in Morton order, and lattice order inside a cell, so that a point's neighbours sit
 * near it in memory and each cell is a contiguous index range.
 *
 * Units: m, m³ (2D: m² per metre of thickness).  Indices: `pp_idx` (int32); the count is
 * checked against INT32_MAX.
 *
 * Thread-safety: a built cloud is read-only; building uses OpenMP internally.
 */
#ifndef PERIPORO_POINTS_H
#define PERIPORO_POINTS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "periporo/error.h"
#include "periporo/index.h"
#include "periporo/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PP_BLOCK 64  /**< points per block: arrays are padded to a multiple of this */
#define PP_ALIGN 64  /**< byte alignment of every per-point and per-bond array */

/** Point flags (pp_points.flags). */
enum {
  PP_PT_POROUS = 1u << 0 /**< has a pore-pressure DOF (its box is porous) */
};

typedef struct {
  int dim;        /**< 2 or 3 */
  pp_idx n;       /**< number of points */
  pp_idx cap;     /**< allocated length of every array: n rounded up to PP_BLOCK */
  double *x[3];   /**< reference positions x[d][i], m */
  double *vol;    /**< volume V_i, m³ (2D: m² × unit thickness) */
  uint8_t *box;   /**< index of the scene box the point belongs to (first box containing it) */
  uint8_t *flags; /**< PP_PT_* bits */
  uint32_t *regions; /**< bit r set: the point belongs to boundary region r of the scene */

  /* lattice description (all clouds built from scenes are lattices, jittered or not) */
  bool lattice;   /**< true: every point sits on the lattice lo + (k + ½)Δ */
  double spacing; /**< Δ, m */
  double jitter;  /**< > 0: every point lies within `jitter` (≤ Δ/4) of its lattice site, per
                       axis (then `lattice` is false); 0 otherwise */
  double lo[3], hi[3]; /**< bounding box of the points' cells (lattice sites ± Δ/2), m */
} pp_points;

/**
 * Generate the lattice points of a scene's boxes, in lattice order, with volumes, box index
 * and flags, and select the boundary regions (an empty region is an input error citing the
 * scene).  With discretization.jitter j > 0 each point is then moved from its site by an
 * independent uniform shift in [−j, j] per axis, drawn from a hash of (seed, the site's
 * lattice index, axis): the same cloud at any thread count.  Boxes, regions and volumes
 * (Δ^d) are those of the sites.  Call pp_cells_renumber() afterwards to put them in cell
 * order.
 * @param[in]  scene  validated scene
 * @param[out] out    the cloud (pp_points_destroy)
 * @return 0, PP_ERR_INPUT (region selects no point, too many points), PP_ERR_NOMEM
 */
int pp_points_from_scene(const pp_scene *scene, pp_points **out);

/**
 * The lattice site of point i (its position when the cloud is an exact lattice; the site it
 * was shifted from when jittered): where pictures draw its cell.
 */
void pp_points_site(const pp_points *p, pp_idx i, double q[3]);

/**
 * A cloud from explicit positions (tests, benchmarks): xs is n × dim, row-major; every
 * point gets volume `vol`, box 0, flags PP_PT_POROUS, and `lattice` = false.
 */
int pp_points_from_array(int dim, pp_idx n, const double *xs, double vol, pp_points **out);

/**
 * A full lattice block of nx × ny (× nz) points of spacing h with lower corner at 0 (tests,
 * benchmarks); `lattice` = true.
 */
int pp_points_block(int dim, const pp_idx nside[3], double h, pp_points **out);

/** Allocate an empty cloud of n points (arrays of length cap, padding zeroed). */
int pp_points_alloc(int dim, pp_idx n, pp_points **out);

/**
 * Renumber: new point k is old point perm[k] (perm is a permutation of 0..n-1).
 * Every per-point array is permuted in place (through one scratch array).
 */
int pp_points_permute(pp_points *p, const pp_idx *perm);

/** Bytes held by the cloud's arrays. */
size_t pp_points_bytes(const pp_points *p);

/** Free a cloud; accepts NULL and nulls *p. */
void pp_points_destroy(pp_points **p);

#ifdef __cplusplus
}
#endif
#endif
