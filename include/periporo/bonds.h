/*
 * periporo/bonds.h — the bond family of every point, in CSR by owner point.
 *
 * A bond joins point i to a partner j with |x_j − x_i| ≤ R, where R = δ (the horizon), or
 * δ + Δ/2 with the linear partial-volume correction.  Bonds are stored in both directions:
 * row i is `j[ptr[i] .. ptr[i+1])`, sorted ascending, never containing i, and
 * `mirror[b]` is the slot of the reverse bond (j → i) in row j.  Bonds cut by a pre-crack
 * are never formed (MODEL.md); their volume still counts in `vol_all`, so damage counts
 * them as broken.  The CSR is never compacted afterwards: breaking a bond is a flag kept by
 * the physics, so matrix patterns built from it stay valid.
 *
 * Per-bond storage is 9 bytes on lattice clouds: j (int32), mirror (int32) and the
 * reference length as a length class (uint8) — on a lattice of spacing Δ the class is the
 * squared length in units of Δ², k = a² + b² (+ c²), so |ξ| = Δ √k exactly and the partial
 * volume factor β is a function of k (tables cls_len, cls_vfrac).  Other clouds store the
 * length (and β) as float per bond (13 or 17 bytes).
 *
 * Partial volumes (`linear`): β = 1 for |ξ| ≤ δ − Δ/2, (δ + Δ/2 − |ξ|)/Δ up to δ + Δ/2,
 * 0 beyond (the common linear scheme, where the factor is the fraction of a partner cell of
 * width Δ lying inside the horizon along the bond; it adds partners
 * between δ and δ + Δ/2, and so changes the neighbour count, m and the effective moduli).
 * Without it β = 1 for every bond.
 *
 * Determinism: each row is computed from its point alone and rows are concatenated in point
 * order, so the bond set, order and mirrors are identical at any thread count.
 *
 * Units: m, m³.  Thread-safety: read-only after build.
 */
#ifndef PERIPORO_BONDS_H
#define PERIPORO_BONDS_H

#include <stdint.h>

#include "periporo/cells.h"
#include "periporo/points.h"
#include "periporo/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PP_MAX_CLASS 256 /**< length classes: lattice squared lengths 0..255 (R/Δ < 16) */

typedef struct {
  int dim;
  pp_idx n;                       /**< points */
  double horizon;                 /**< δ, m */
  double radius;                  /**< search radius R, m */
  double spacing;                 /**< Δ, m */
  pp_partial_volume partial;      /**< partial-volume scheme */
  int64_t nbonds;                 /**< directed bonds (each pair twice) */
  int64_t ncut;                   /**< directed bonds not formed because a pre-crack cuts them */
  int64_t *ptr;                   /**< n + 1 row offsets */
  pp_idx *j;                      /**< partner of each bond */
  int32_t *mirror;                /**< slot of the reverse bond */
  uint8_t *cls;                   /**< length class per bond (lattice clouds), else NULL */
  double cls_len[PP_MAX_CLASS];   /**< |ξ| of each class, m */
  double cls_vfrac[PP_MAX_CLASS]; /**< β of each class */
  float *len;                     /**< |ξ| per bond (non-lattice clouds), else NULL */
  float *vfrac;                   /**< β per bond (non-lattice clouds with partial volumes), else NULL */
  double *vol_all;                /**< per point: Σ β V_j over formed and pre-crack-cut bonds, m³ */
} pp_bonds;

/** A pre-crack in the form the search uses (copied from the scene). */
typedef struct {
  int dim;
  double a[3], b[3], c[3]; /**< 2D: segment a→b; 3D: rectangle origin a, edges b, c */
} pp_crack;

/**
 * Build the bonds of a cloud.
 * @param[in] p        the cloud, renumbered in cell order by pp_cells_renumber(...,  radius)
 * @param[in] cells    its cell list for the same radius
 * @param[in] horizon  δ, m
 * @param[in] partial  partial-volume scheme
 * @param[in] cracks   pre-cracks (may be NULL when ncracks = 0)
 * @param[out] out     the bonds (pp_bonds_destroy)
 * @return 0, PP_ERR_OVERFLOW when the bond count exceeds the 32-bit mirror index, PP_ERR_NOMEM
 */
int pp_bonds_build(const pp_points *p, const pp_cells *cells, double horizon,
                   pp_partial_volume partial, const pp_crack *cracks, int ncracks,
                   pp_bonds **out);

/** Search radius for a horizon and scheme: δ, or δ + Δ/2 for linear partial volumes. */
double pp_bonds_radius(double horizon, double spacing, pp_partial_volume partial);

/** The same bonds by brute force over all pairs, serially (the test oracle). */
int pp_bonds_build_ref(const pp_points *p, double horizon, pp_partial_volume partial,
                       const pp_crack *cracks, int ncracks, pp_bonds **out);

/** Does the bond segment p→q cross the pre-crack (closed test, symmetric in p and q)? */
int pp_crack_cuts(const pp_crack *c, const double *p, const double *q);

/** Distance (m) from point x to the pre-crack (segment in 2D, rectangle in 3D). */
double pp_crack_distance(const pp_crack *c, const double *x);

/** Reference length |ξ| of bond b, m. */
static inline double pp_bond_len(const pp_bonds *b, int64_t k) {
  return b->cls ? b->cls_len[b->cls[k]] : (double)b->len[k];
}

/** Partial-volume factor β of bond b. */
static inline double pp_bond_vfrac(const pp_bonds *b, int64_t k) {
  return b->cls ? b->cls_vfrac[b->cls[k]] : (b->vfrac ? (double)b->vfrac[k] : 1.0);
}

/**
 * Check the CSR invariants: offsets monotone, partners in range and strictly ascending,
 * no self-bond, mirror[mirror[b]] == b and j[mirror[b]] == owner of b, equal lengths both ways.
 * @return 0, or PP_ERR_INTERNAL naming the first bad bond
 */
int pp_bonds_check(const pp_bonds *b);

/** Damage from pre-cracks alone: ζ_i = 1 − Σ_formed β V_j / vol_all_i (0 for no family). */
void pp_bonds_precrack_damage(const pp_bonds *b, const pp_points *p, double *zeta);

/** Bytes held per directed bond by the topology (j, mirror, length storage). */
double pp_bonds_bytes_per_bond(const pp_bonds *b);

/** Bytes held by the bond arrays. */
size_t pp_bonds_bytes(const pp_bonds *b);

/** Free; accepts NULL and nulls *b. */
void pp_bonds_destroy(pp_bonds **b);

#ifdef __cplusplus
}
#endif
#endif
