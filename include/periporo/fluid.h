/*
 * periporo/fluid.h — unsaturated pore water (MODEL.md "Unsaturated flow"): water retention,
 * relative conductivity, storage, the nonlocal Darcy flow state, fracture flow and the
 * conductance matrix of the flow stage.
 *
 * Conventions: pore-water pressure p is positive in compression, suction s = max(0, −p);
 * pressures in Pa, lengths in m, time in s.
 *   van Genuchten:  S_r = S_res + (S_sat − S_res) S_e,  S_e = [1 + (s/s_a)^n]^(−m);  S_r = S_sat
 *                   for p ≥ 0.
 *   Mualem:         k_r = S_e^½ [1 − (1 − S_e^(1/m))^m]², exact for S_e ≤ 1 − 10⁻³, linear from
 *                   there to k_r(1) = 1 (the exact slope at S_e → 1 is unbounded).
 *   Storage:        χ = φ dS_r/dp + φ S_r / K_w.
 *   Flow state:     Q_i = Σ_j ω_f c_ij (Φ_j − Φ_i) / x V_j β   (1/s), Φ = p − ρ_w g·x,
 *                   c_ij = d k̂_ij (1/m_f,i + 1/m_f,j),  m_f,i = Σ_j x V_j β (formed bonds to
 *                   porous partners; broken bonds included),
 *                   k̂_ij = k_w k_r,ij / (ρ_w g), k_r,ij the harmonic mean of the two ends.
 *                   Symmetric in i, j, so Σ_i V_i Q_i = 0: water is conserved to round-off.
 *   Fracture flow:  on intact bonds whose ends are both fracture points,
 *                   k̂_ij = max(k̂_matrix,ij, k_r,ij ā² / (12 μ_w)), ā = ½ (a_f,i + a_f,j);
 *                   a_f,i = mean over the broken bonds of i of max(0, ξ·η / x) (0 without any).
 *                   Broken bonds keep their matrix conductance (mass transport continues).
 *
 * Flow points: only points with a pressure unknown take part (pp_points PP_PT_POROUS); bonds
 * to non-porous points carry no flow (an impermeable mould).  `ω_f` is 1 for every formed
 * bond between two porous points.
 *
 * Determinism: owner-computes over points, gathers in CSR order: bitwise identical at any
 * thread count.  Every kernel has a serial `_ref` twin.
 *
 * Thread-safety: pure functions are reentrant; a pp_flow is used by one caller at a time.
 */
#ifndef PERIPORO_FLUID_H
#define PERIPORO_FLUID_H

#include <stdint.h>

#include "periporo/bonds.h"
#include "periporo/csr.h"
#include "periporo/points.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Water retention and conductivity parameters. */
typedef struct {
  double n, m, air_entry, residual, maximum; /**< van Genuchten n, m, s_a (Pa), S_res, S_sat */
} pp_retention;

/** Degree of saturation S_r(p). */
double pp_fluid_saturation(const pp_retention *r, double p);

/** dS_r/dp (1/Pa; ≥ 0 because S_r grows with p; 0 for p ≥ 0). */
double pp_fluid_dsaturation(const pp_retention *r, double p);

/** Effective saturation S_e(p) in [0, 1]. */
double pp_fluid_effective_saturation(const pp_retention *r, double p);

/** Mualem relative conductivity k_r(p), regularised above S_e = 1 − 10⁻³ (see above). */
double pp_fluid_relative_conductivity(const pp_retention *r, double p);

/** dk_r/dp (1/Pa), consistent with the regularisation. */
double pp_fluid_drelative_conductivity(const pp_retention *r, double p);

/** Storage χ = φ dS_r/dp + φ S_r / K_w (1/Pa). */
double pp_fluid_storage(const pp_retention *r, double porosity, double Kw, double p);

/** Flow-state parameters. */
typedef struct {
  pp_retention ret;
  double conductivity;   /**< saturated hydraulic conductivity k_w, m/s */
  double water_density;  /**< ρ_w, kg/m³ */
  double gravity;        /**< g (m/s²) used in k̂ = k_w k_r / (ρ_w g); always 9.81 */
  double gravity_vec[3]; /**< g·x potential term: zero unless the scene asks for gravity */
  double viscosity;      /**< μ_w, Pa s (cubic law) */
} pp_flow_params;

/** The flow state over a cloud's bonds. */
typedef struct {
  int dim;
  pp_idx n;
  const pp_points *p; /**< not owned */
  const pp_bonds *b;  /**< not owned */
  pp_flow_params par;
  double *mf;      /**< m_f,i = Σ_j x V_j β over bonds to porous partners (0 for non-porous i) */
  double *kr;      /**< k_r at each point (refreshed by pp_flow_update_conductivity) */
  double *aperture;/**< fracture width a_f,i, m (NULL unless fracture flow is on) */
  uint8_t *fracpt; /**< 1 for a fracture point (NULL unless fracture flow is on) */
  double *chat;    /**< per bond: c_ij / x, 0 where no flow; chat[b] == chat[mirror[b]] */
  double *geo;     /**< per bond: d (1/m_f,i + 1/m_f,j) / x, the part of ĉ fixed for the run
                        (0 where no flow); geo[b] == geo[mirror[b]]; with the surface
                        correction d (f_ij/m_f,i + f_ji/m_f,j) / x */
  double *fw;      /**< per bond: the surface correction's factor f_ij (surface.h), or NULL */
  const uint8_t *broken; /**< bond states given to the last update (not owned; the fracture
                              condition of pp_flow_rate_ref reads it), NULL if none */
} pp_flow;

/**
 * Create the flow state: m_f, and per-bond storage for conductances.  The conductances start
 * saturated (k_r = 1 at every porous point, no fracture) until the first update.
 * @param[in] fracture_flow  allocate aperture and fracture-point arrays
 */
int pp_flow_create(const pp_points *p, const pp_bonds *b, const pp_flow_params *par,
                   int fracture_flow, pp_flow **out);
void pp_flow_destroy(pp_flow **f);

/**
 * The surface correction (pp_surface_flow_weights): c_ij = d k̂ (f_ij / m_f,i + f_ji / m_f,j).
 * Call after pp_flow_create, before any kernel.  @return 0, PP_ERR_NOMEM
 */
int pp_flow_set_weights(pp_flow *f, const double *w);

/**
 * Refresh k_r at every point from p, fracture widths and fracture points (when on) from the
 * displacements u (n × dim, may be NULL: no fracture flow) and the damage ζ with threshold
 * ζ_fr, and the per-bond conductances c_ij / x.
 * @param[in] broken  per-bond broken flag (PP_BOND_BROKEN bit), NULL if none can break
 */
void pp_flow_update_conductivity(pp_flow *f, const double *p, const double *u,
                                 const uint8_t *broken, const double *zeta, double zeta_fr);

/** Q_i (1/s) for pressures p with the current conductances; Q of non-porous points is 0. */
void pp_flow_rate(const pp_flow *f, const double *p, double *Q);

/** dk_r/dp at each porous point for pressures p (0 elsewhere), into dkr (n). */
void pp_flow_dkr(const pp_flow *f, const double *p, double *dkr);

/**
 * The directional derivative dQ = (∂Q/∂p) z of pp_flow_rate at p, the conductances of the
 * last pp_flow_update_conductivity (which must have been at p, with the same displacements):
 * the conductance term ĉ (z_j − z_i) and the change of ĉ through k_r (the harmonic mean's
 * derivative times dkr = pp_flow_dkr(p)), the fracture widths held.  No transcendental
 * function: one pass over the bonds.  z (n) is 0 where p is not varied.  Owner-computes
 * over points, OpenMP: bitwise the same at any thread count.
 */
void pp_flow_rate_jvp(const pp_flow *f, const double *p, const double *dkr, const double *z,
                      double *dQ);

/** Serial oracle of pp_flow_rate, computing c_ij from its definition bond by bond. */
void pp_flow_rate_ref(const pp_flow *f, const double *p, double *Q);

/**
 * The symmetric conductance matrix A = −∂(V Q)/∂p at frozen conductances over the flow
 * DOFs (`dof[i]` ≥ 0 for points with a free pressure, −1 otherwise), upper triangle in CSR:
 * A_ij = −V_i (c_ij / x) V_j β for bonds i–j, A_ii = Σ_j V_i (c_ij / x) V_j β (bonds to
 * points without a DOF still count on the diagonal: they are prescribed pressures).
 * @param[in,out] a  on first call (a->ptr == NULL) the pattern is built; later calls only
 *                   refresh the values.  Row-owned, OpenMP.
 */
int pp_flow_matrix(const pp_flow *f, const int32_t *dof, int64_t ndof, pp_csr *a);

/** Σ_i V_i Q_i (m³/s; 2D per metre): zero to round-off for impermeable boundaries. */
double pp_flow_total(const pp_flow *f, const double *Q);

#ifdef __cplusplus
}
#endif
#endif
