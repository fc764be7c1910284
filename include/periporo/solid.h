/*
 * periporo/solid.h — the linear peridynamic solid (ordinary state-based, LPS): dilatation,
 * force state, its tangent, bond breakage and damage (MODEL.md "Skeleton", "Bond breakage").
 *
 * Equations (small deformation, ξ = x_j − x_i, x = |ξ|, η = u_j − u_i, e = ξ·η / x,
 * β the partial-volume factor of the bond, ω ∈ {0, 1} its intact flag):
 *   m_i   = Σ_j ω β V_j x²                      (reference family, kept fixed)
 *   θ_i   = (d / m_i) Σ_j ω β V_j ξ·η
 *   t_ij  = ω [ (d κ θ_i / m_i) x + (α / m_i)(e − θ_i x / d) + (d q_i / m_i) x ]
 *   f_i   = Σ_j ω β V_j (t_ij + t_ji) ξ / x
 *         = Σ_j ω β V_j [ (s_i + s_j) ξ + (b_i + b_j) (ξ·η / x²) ξ ]
 * with b_i = α / m_i, s_i = a_i θ_i + c_i, a_i = (d κ − α / d) / m_i, c_i = d q_i / m_i.
 * 3D: κ = K, α = 15 μ; 2D plane strain: κ = K + μ/3, α = 8 μ.
 * q_i is the isotropic stress of the bond's constant part, tension positive: p'_0 − S_r,i p_i
 * (the initial effective stress and the capillary term; 0 when both cancel).
 *
 * Forces.  The kernels return the force density f_i (N/m³).  The mechanics residual is the
 * point force F_i = V_i (f_i + b_i) (N); its tangent K = −∂F/∂u is symmetric.
 *
 * Broken bonds (MODEL.md "Pore fluid force", "Bond breakage").  By default (`drop`) a broken
 * bond carries no force at all: ω = 0 multiplies t' and the capillary state t_w alike.  With
 * `broken_bond_fluid_force: keep` (pp_solid_keep_fluid_force) a broken bond keeps its
 * capillary part only:
 *   t_ij = −S_r,i t_w,ij = −S_r,i (d p_i / m_i) x = (d w_i / m_i) x,   w_i = q_i − p'_0,i,
 * the effective part t' (elastic and initial effective stress p'_0) being gone; m_i stays the
 * reference weighted volume.  θ still runs over intact bonds only.  w_i depends on u through
 * θ_i when the predictor hook is set (∂w_i/∂θ_i = ∂q_i/∂θ_i = g_i), which makes the exact
 * tangent unsymmetric (see pp_solid_tangent_row).
 *
 * Breakage.  Stretch s = ξ·η / x²; with the `total` measure the criterion reads
 * s − s_h ≥ s_cr, s_h = −(q_i + q_j) / (2 d κ) (MODEL.md); `kinematic` uses s.  Breaking is
 * irreversible and symmetric (both directions of a pair at once).
 *
 * Storage per bond: one state byte (bit 0 broken, bit 1 unbreakable), allocated only when
 * the scene enables fracture; without it every bond is intact and unbreakable.
 *
 * Determinism: every kernel is owner-computes over points (writes only point i), gathers in
 * CSR order, so results are bitwise identical at any thread count.  Each kernel has a serial
 * `_ref` twin written the obvious way (per-bond t_ij and t_ji), the oracle of the tests.
 *
 * Thread-safety: a pp_solid is used by one caller at a time; kernels use OpenMP inside.
 */
#ifndef PERIPORO_SOLID_H
#define PERIPORO_SOLID_H

#include <stdint.h>

#include "periporo/bonds.h"
#include "periporo/csr.h"
#include "periporo/points.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { PP_BOND_BROKEN = 1u, PP_BOND_UNBREAKABLE = 2u };

typedef struct {
  int dim;
  pp_idx n;
  const pp_points *p; /**< not owned */
  const pp_bonds *b;  /**< not owned */
  double kappa, alpha; /**< κ, α (Pa) of the base material */
  double *kfac;  /**< per-point factor on κ and α (a stiffer or softer box), or NULL: all 1 */
  double *m;     /**< weighted volume m_i, m⁵ (2D: m⁴) */
  double *a;     /**< (d κ − α/d) / m_i */
  double *bcoef; /**< α / m_i */
  double *c;     /**< d q_i / m_i (zero if no constant stress) */
  double *q;     /**< q_i, Pa */
  double *theta; /**< dilatation of the last pp_solid_force call */
  double *s;     /**< a_i θ_i + c_i of the last call */
  double *dsdt;  /**< ∂s_i/∂θ_i used by the tangent (= a_i unless a coupling adds to it) */
  double *G;     /**< G_i = Σ_j ω β V_j ξ_ij (n × dim), refreshed by pp_solid_prepare_tangent */
  uint8_t *state; /**< per-bond PP_BOND_* bits, or NULL (no fracture) */
  double inv_x2[PP_MAX_CLASS]; /**< 1/x² per length class (lattice clouds) */
  int64_t nbroken; /**< directed bonds broken so far (pre-cracks excluded) */
  /** Optional: q_i and ∂q_i/∂θ_i as functions of θ_i (the coupled predictor), called for
   *  every point right after its dilatation; then c_i and ∂s_i/∂θ_i follow.  NULL: q fixed. */
  void (*qhook)(void *ctx, pp_idx i, double theta, double *q, double *dq);
  void *qctx;
  /* `broken_bond_fluid_force: keep` only (all NULL otherwise: `drop` costs nothing) */
  double *p0;  /**< p'_0,i: the effective part of q_i, which broken bonds lose (Pa) */
  double *cw;  /**< d (q_i − p'_0,i) / m_i of the last pp_solid_force call */
  double *dcw; /**< ∂cw_i/∂θ_i = d g_i / m_i (0 without the hook) */
  double *Gb;  /**< Gb_i = Σ_broken β V_j ξ_ij (n × dim), refreshed by pp_solid_prepare_tangent */
  /** Heterogeneity of the threshold (breakage.h), or NULL: per point h_i, bond i–j breaking at
   *  s_cr (h_i + h_j)/2 (pp_solid_break, pp_solid_max_stretch's normalised stretch) */
  double *hcr;
  /* the surface correction (surface.h) only (NULL otherwise: `none` costs nothing) */
  float *wo;   /**< per directed bond i → j: point i's weight W_ij = β c_ij, in place of β
                    (float: the force pass streams both weights; in double it took 1.13 times
                    the uncorrected pass on the bar, in float 1.05 (2 threads); the 6e-8
                    rounding is far below what the weights correct) */
  float *wr;   /**< per directed bond i → j: the partner's weight W_ji of the same pair */
} pp_solid;

/**
 * Create the solid of a cloud and its bonds.
 * @param[in] K, mu      bulk and shear modulus (Pa)
 * @param[in] fracture   allocate breakage state
 * @return 0, PP_ERR_INPUT if a point has an empty family (isolated point), PP_ERR_NOMEM
 */
int pp_solid_create(const pp_points *p, const pp_bonds *b, double K, double mu, int fracture,
                    pp_solid **out);
void pp_solid_destroy(pp_solid **s);

/**
 * Scale the moduli point by point: κ_i = f_i κ, α_i = f_i α (the force state of point i
 * uses its own constants; the energy Σ V_i W_i(κ_i, α_i) keeps the tangent symmetric).
 * Call before any kernel.  @return 0, PP_ERR_NOMEM
 */
int pp_solid_scale_moduli(pp_solid *s, const double *f);

/**
 * Bond weights (surface.h): point i's sums run over W_ij = w[k] instead of β, and
 *   m_i = Σ_j ω W_ij V_j x²,  θ_i = (d/m_i) Σ_j ω W_ij V_j ξ·η,
 *   f_i = Σ_j ω V_j [ (W_ij s_i + W_ji s_j) ξ + (W_ij b_i + W_ji b_j) (ξ·η / x²) ξ ]
 * (W_ij ≠ W_ji: each end weighs the pair by its own family; the energy Σ V_i W_i stays the
 * LPS one with those weights, so the tangent stays symmetric).  Damage keeps β.  Call after
 * pp_solid_create, before pp_solid_scale_moduli and any kernel.  @return 0, PP_ERR_NOMEM
 */
int pp_solid_set_weights(pp_solid *s, const double *w);

/** κ_i (Pa). */
static inline double pp_solid_kappa(const pp_solid *s, pp_idx i) {
  return s->kfac ? s->kfac[i] * s->kappa : s->kappa;
}

/** Set q_i (Pa) for every point (NULL: all zero) and refresh c_i. */
void pp_solid_set_q(pp_solid *s, const double *q);

/**
 * `broken_bond_fluid_force: keep`: broken bonds keep the capillary force −S_r,i t_w,ij.
 * @param[in] p0  per point p'_0,i (Pa), the part of q_i that is initial effective stress
 *                (the scene's p'_0 on porous points, 0 elsewhere); NULL: all 0
 * Call after pp_solid_create; without breakage state (no fracture) it does nothing.
 * @return 0, PP_ERR_NOMEM
 */
int pp_solid_keep_fluid_force(pp_solid *s, const double *p0);

/** θ and the force density f (n × dim, point-major f[i*dim + d]) of displacements u (same layout). */
void pp_solid_force(pp_solid *s, const double *u, double *f);
/** Serial oracle of pp_solid_force: t_ij and t_ji bond by bond. */
void pp_solid_force_ref(const pp_solid *s, const double *u, double *f, double *theta);

/**
 * The point-level pattern of the tangent: row i lists every point within two bond steps
 * (i included), ascending.  Built from all formed bonds (broken bonds keep their slots).
 */
int pp_solid_pattern(const pp_solid *s, pp_csr *pattern);

/** Refresh G (after bonds break, before filling tangent rows). */
void pp_solid_prepare_tangent(pp_solid *s);

/**
 * Tangent K = −∂F/∂u as dense 3×3 (2×2) point blocks for row i: blocks[k·dim² + a·dim + b] is
 * ∂(−F_i,a)/∂u_k,b for the k-th entry of row i of `pattern`.  `pos` is a caller-owned
 * scratch of n ints, all −1 on entry and on return.
 * With `rank` (an elimination order: rank[k] < 0 for points outside it) only the upper
 * columns, rank[k] ≥ rank[i], are filled (the others are left zero); NULL fills the row.
 * With `keep` and the predictor hook the exact K has an unsymmetric part (the capillary
 * force of broken bonds depends on θ, which does not see them): a full row (`rank` NULL)
 * is the exact −∂F/∂u; upper rows are those of the symmetric part (K + Kᵀ)/2, which is
 * all a Cholesky-based Newton can use (the antisymmetric rest slows it to linear
 * convergence, at a rate of its size against K).
 */
void pp_solid_tangent_row(const pp_solid *s, const pp_csr *pattern, pp_idx i,
                          const pp_idx *rank, int32_t *pos, double *blocks);

/**
 * Stretch of bond k (owned by i, partner j), the measure the criterion compares.
 * @param[in] total  use s − s_h (needs q), else the kinematic stretch
 */
double pp_solid_stretch(const pp_solid *s, const double *u, pp_idx i, int64_t k, int total);

/** The threshold factor of bond k from i: (h_i + h_j)/2 with a heterogeneity field, else 1. */
static inline double pp_solid_threshold(const pp_solid *s, pp_idx i, int64_t k) {
  return s->hcr ? 0.5 * (s->hcr[i] + s->hcr[s->b->j[k]]) : 1.0;
}

/**
 * Break every breakable intact bond whose stretch reaches s_cr times its threshold factor
 * (both directions).
 * @return the number of directed bonds broken now (≥ 0)
 */
int64_t pp_solid_break(pp_solid *s, const double *u, double s_cr, int total);

/** The largest stretch over threshold factor (measure as pp_solid_break) of the intact
 *  breakable bonds: a bond breaks when this reaches s_cr; −∞ if none. */
double pp_solid_max_stretch(const pp_solid *s, const double *u, int total);

/** Keep a copy of the threshold factors h (n, all > 0; see breakage.h).  @return 0, PP_ERR_NOMEM */
int pp_solid_set_threshold(pp_solid *s, const double *h);

/** Mark bonds with an end within `dist` (m) of a point of `mask` as unbreakable. */
void pp_solid_protect(pp_solid *s, const uint8_t *mask, double dist);

/** Damage ζ_i = 1 − Σ_intact β V_j / Σ_all β V_j (pre-crack bonds count as broken). */
void pp_solid_damage(const pp_solid *s, double *zeta);

/**
 * The lattice's effective moduli seen from point i's family (MODEL.md: the family is not
 * isotropic): the elastic energy density of a homogeneous strain,
 * W(ε) = κ/2 (tr ε)² + α/(2 m_i) Σ_j ω β V_j x² (n·ε_dev·n)², gives the stiffness C; E and ν
 * are those of uniaxial stress along x (plane strain in 2D): E = 1/S_xx, ν = −S_yx/S_xx.
 */
void pp_solid_uniaxial_moduli(const pp_solid *s, pp_idx i, double *E, double *nu);

/** Intact-bond count of point i. */
int64_t pp_solid_intact(const pp_solid *s, pp_idx i);

/**
 * Cracks: the connected sets of fracture points (ζ_i ≥ threshold), two fracture points being
 * connected when a bond no longer than the lattice's cell diagonal (√d Δ, within 1 %) joins
 * them.  `lab` is n entries of scratch; on return it holds each fracture point's crack label
 * (a point index, the same for the whole crack) and −1 elsewhere.  Serial and in point order:
 * the same count at any thread count.
 */
int64_t pp_solid_cracks(const pp_solid *s, const double *zeta, double threshold, pp_idx *lab);

#ifdef __cplusplus
}
#endif
#endif
