/*
 * periporo/flowstep.h — the flow half of the fractional step (MODEL.md "Fractional-step time
 * integration"): the explicit pressure predictor that stage 1 (mechanics) uses, and stage 2,
 * the flow solve in the updated configuration.
 *
 * Stage 1.  For a porous point, p*_i = p_n,i + [Δt (Q_n,i + r_n,i) − S_r,n,i (θ_i − θ_n,i)] / χ'_i
 * with Q_n stored from step n's stage 2 and χ'_i = χ_n,i (coupling `paper`, MODEL.md) or
 * χ_n,i + Δt d_i (the stabilised couplings: the point's own drainage d_i = A_ii/V_i taken
 * implicitly, which keeps pressure patterns the skeleton cannot take up bounded); the bond's
 * constant stress is q_i = p'_0 − S_r(p*) p* and ∂q_i/∂θ_i = g_i = [S_r(p*) + p* S_r'(p*)]
 * S_r,n / χ'_i (the undrained stiffening).  A later fixed-stress pass (pp_flowstep_iterate)
 * predicts about the last stage 2 instead: p*_i = p_i − S_r,n (θ_i − θ_last,i) / χ'_i.
 * pp_flowstep_q is the per-point hook the solid calls after computing θ_i.
 *
 * Stage 2.  With u_{n+1} (so θ_{n+1}) frozen, solve for p_{n+1} at the free porous points
 *   V_i { φ [S_r(p) − S_r,n] + φ S_r,n (p − p_n)/K_w + S_r,n (θ_{n+1} − θ_n) + L (p − p*) }
 *     − Δt V_i (Q_i(p) + r_i) = 0,
 * L = 0 (coupling `paper`) or S_r,n² / κ (`fixed_stress`, default), by Newton (default:
 * GMRES on the full Jacobian, applied analytically — storage, conductances and their
 * dependence on p through k_r — right-preconditioned by the factor of the Picard matrix) or modified Picard (`solver.flow_solver: picard`):
 * the Picard matrix Δt A(k_r frozen) + diag(V (φ S_r'(p) + φ S_r,n / K_w + L)) is symmetric
 * positive definite and goes to CHOLMOD (a stale factor first, as for the mechanics).
 * Boundaries: prescribed pressure (no unknown), flux r_i = q A_i / V_i on a face's outer
 * layer, evaporation r_i = −q_e A_i / V_i switching to a held suction s_max once the point's
 * suction reaches it (the point then keeps p = −s_max).
 *
 * Water: water_mass (kg; per metre in 2D) is the initial water plus the stage-2 storage
 * increments ρ_w Σ V (φ ΔS_r + φ S_r,n Δp / K_w + S_r,n Δθ + L (p − p*)), the fixed-stress
 * term counted as storage (it stands for the volume change the split anticipates);
 * `boundary_water` accumulates
 * what entered through the boundaries, so water_mass − water_mass(0) − boundary_water
 * measures the balance error.
 *
 * Thread-safety: one per run.
 */
#ifndef PERIPORO_FLOWSTEP_H
#define PERIPORO_FLOWSTEP_H

#include <stdint.h>

#include "periporo/bonds.h"
#include "periporo/fluid.h"
#include "periporo/points.h"
#include "periporo/scene.h"
#include "periporo/state.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pp_flowstep pp_flowstep; /**< opaque */

typedef struct {
  double water_mass;     /**< kg (2D: per metre) */
  double water_mass0;    /**< at t = 0 */
  double boundary_water; /**< kg entered through the boundaries so far (negative: left) */
  int iterations;        /**< Picard iterations of the last stage 2 */
  int64_t total_iterations, factorisations, pcg_solves;
  int64_t krylov_iterations; /**< GMRES iterations of the Newton flow stage */
  double t_solve;
  int64_t limited;       /**< evaporating points held at the suction limit */
} pp_flowstep_stats;

/**
 * @param[in] kappa  the solid's κ (Pa), for the fixed-stress term; 0 without mechanics
 * @param[in] kfac   per-point factor on κ (pp_solid.kfac; kept, not copied), or NULL
 */
int pp_flowstep_create(const pp_scene *s, const pp_points *p, const pp_bonds *b, double kappa,
                       const double *kfac,
                       pp_flowstep **out);
void pp_flowstep_destroy(pp_flowstep **f);

/** Start a step of length dt (s). */
void pp_flowstep_begin(pp_flowstep *f, double dt);

/** The solid's per-point hook (ctx = the pp_flowstep): q_i and ∂q_i/∂θ_i from θ_i. */
void pp_flowstep_q(void *ctx, pp_idx i, double theta, double *q, double *dq);

/**
 * Stage 2 at θ_{n+1} (n), displacements u (n × dim, for fracture widths; may be NULL),
 * bond states (may be NULL) and damage ζ (may be NULL).
 * @return 0, PP_ERR_NUMERIC when Picard does not converge or a value is not finite
 */
int pp_flowstep_solve(pp_flowstep *f, const double *theta, const double *u, const uint8_t *state,
                      const double *zeta);

/** Fixed-stress passes: the next stage 1 of this step runs at p* = the last stage 2's p (no
 *  prediction, no undrained stiffening), and the next stage 2 keeps L (p − p*) (the
 *  fixed-stress iteration, which converges for every pressure pattern, seen by the skeleton
 *  or not, to the fully implicit step). */
void pp_flowstep_iterate(pp_flowstep *f);

/**
 * The step's largest |p − p_n| / max(|p_n|, 1 kPa) over porous points (before accepting),
 * leaving out fracture points (ζ ≥ ζ_fr, when zeta is given): their pressure follows the
 * crack's opening, not the drying the step should resolve.
 * @param[in] where  optional: the point of the largest change
 */
double pp_flowstep_change(const pp_flowstep *f, const double *zeta, pp_idx *where);

/** Accept the step: p_n ← p, θ_n ← θ, refresh S_r,n, χ_n, Q_n; add to the water balance. */
void pp_flowstep_accept(pp_flowstep *f);

/** Undo the step being tried (p ← p_n; points it held at their suction limit are released). */
void pp_flowstep_undo(pp_flowstep *f);

/** Current pressure p (n; 0 at non-porous points) and saturation S_r (n). */
const double *pp_flowstep_pressure(const pp_flowstep *f);
const double *pp_flowstep_saturation(const pp_flowstep *f);

/** Initial constant stress q_i (before any step): p'_0 − S_r(p_0) p_0 on porous points. */
void pp_flowstep_initial_q(const pp_flowstep *f, double *q);

/**
 * Largest |p − p*| over porous points of the step (the split's gap: zero once stage 1 ran at
 * the pressure stage 2 found); dpmax (optional) gets the largest |p − p_n|.
 */
double pp_flowstep_split_gap(const pp_flowstep *f, double *dpmax);

pp_flowstep_stats pp_flowstep_get_stats(const pp_flowstep *f);

/**
 * w = J z: the stage-2 Jacobian of the mass residual over the free DOFs at the current
 * pressures, as GMRES applies it (the conductances are first refreshed at the current p with
 * u, state and zeta, as pp_flowstep_solve gets them).  With eps > 0, forward differences of
 * the residual instead, [R(p + ε z) − R(p)] / ε: the check of the analytic product (it
 * allocates; tests).  Held and fixed points are not varied, held rows are 0.
 * @return 0; PP_ERR_INPUT without solver.flow: newton; PP_ERR_NOMEM
 */
int pp_flowstep_jacobian(pp_flowstep *f, const double *u, const uint8_t *state,
                         const double *zeta, const double *z, double *w, double eps);

/** Forget the factorisation of the flow matrix (see pp_newton_reset). */
void pp_flowstep_reset(pp_flowstep *f);

/** The state of accepted steps for a checkpoint; returns the part count (≤ 16). */
int pp_flowstep_state(pp_flowstep *f, pp_state_part *parts);

#ifdef __cplusplus
}
#endif
#endif
