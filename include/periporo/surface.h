/*
 * periporo/surface.h — the surface correction of the solid (`discretization.surface_correction:
 * moments`, MODEL.md "Additions beyond the paper").
 *
 * Near a free surface, a pre-crack or the edge of a region a point's family is cut, and the
 * LPS constants, calibrated on a full family, give it the wrong energy for a homogeneous
 * strain (on the elastic bar its skin is up to 20 % too stiff along the surface).  The
 * correction gives each directed bond i → j of point i's family a weight c_ij on its volume
 * (point i's own sums then run over ω β c_ij V_j, and m_i = Σ ω β c_ij V_j x² with them), chosen
 * so that the family's fourth moment
 *     M4_i = Σ_j β c_ij V_j ξ⊗ξ⊗ξ⊗ξ / x²
 * equals that of a full family of the same lattice.  M4 fixes M2 (a trace of it) and m (two),
 * so for every homogeneous strain each point then has the full family's dilatation θ = tr ε,
 * its deviatoric energy and its isotropic stress (p I from a uniform pressure): the energy of
 * every point is the bulk lattice's.  The weights are the nearest to 1 in relative entropy
 * (c = exp(λ·q), q the fourth-order monomials of the bond, λ the multipliers of the moment
 * constraints, found by Newton's method on the convex dual), so they stay positive; points whose
 * family already has the bulk moments (the interior, to round-off) keep c = 1 exactly, so every
 * interior patch test is unchanged.  Where no positive weights match (an edge or corner, whose
 * quarter or octant family cannot make the odd moments vanish) a small penalty bounds λ, and
 * the moments match as closely as bounded weights allow (the stats say how closely).
 *
 * The bulk moments are the mean over the points with the largest families (m_i within 2 % of
 * the largest, in point order): on a lattice those are identical; on a jittered cloud the
 * correction also evens out the jitter's moments.  The weights are computed once, from the
 * reference configuration; bonds that break later keep their weights in m_i (frozen).
 *
 * Determinism: each point's weights come from its own family alone, so they are the same at
 * any thread count and after a restart.
 */
#ifndef PERIPORO_SURFACE_H
#define PERIPORO_SURFACE_H

#include <stdint.h>

#include "periporo/bonds.h"
#include "periporo/points.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int64_t corrected;   /**< points whose weights differ from 1 */
  double worst;        /**< largest relative moment mismatch left, max_α |M4 − M4_bulk| / max |M4_bulk| */
  pp_idx worst_point;  /**< where it is */
  double cmin, cmax;   /**< the smallest and largest weight c_ij */
} pp_surface_stats;

/**
 * Bond weights w[k] = β_k c_k for every directed bond (nbonds), to be given to
 * pp_solid_set_weights.  Points with an empty family keep none.
 * @param[out] st  may be NULL
 * @return 0, PP_ERR_NOMEM
 */
int pp_surface_weights(const pp_points *p, const pp_bonds *b, double *w, pp_surface_stats *st);

/**
 * The flow's correction: per directed bond a factor f[k] on the conductance's own half, the
 * bond's conductance becoming c_ij = d k̂ (f_ij / m_f,i + f_ji / m_f,j) (fluid.h; 1 without the
 * correction).  f = c m_f,i / m_f,bulk, with c the weights that give the family of porous
 * partners the bulk's second flow moment Σ c V ξ⊗ξ / x (by the same entropy method as the
 * solid's): then each end's half of the conductances carries a linear pressure's Darcy flux
 * exactly, (d / m_f,bulk) Σ_j c_ij V_j ξ⊗ξ / x = I, at every face point as in the interior,
 * and the conductance stays symmetric (water is conserved).  Bonds to non-porous partners get
 * 0; full families exactly 1.
 * @param[in] mf  the flow's m_f,i per point (fluid.h's pp_flow.mf), which the factors scale by
 * @return 0, PP_ERR_NOMEM
 */
int pp_surface_flow_weights(const pp_points *p, const pp_bonds *b, const double *mf, double *w,
                            pp_surface_stats *st);

#ifdef __cplusplus
}
#endif

#endif
