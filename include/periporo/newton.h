/*
 * periporo/newton.h — Newton's method for a point-based nonlinear system on CHOLMOD.
 *
 * The problem is given by callbacks only (this module knows no physics): the residual
 * F(u) (point-major, n × dim, F = 0 at equilibrium) and the rows of the tangent K = −∂F/∂u
 * as dense point blocks over a point-level pattern (row i lists points k, ascending).
 *
 * Unknowns.  Each point component is free, prescribed (its value is set by the caller
 * before a solve; `prescribed` mask) or held (a free component frozen at its current value
 * because its point cannot be restrained: an isolated point or a fragment without any
 * support).  The DOF-level matrix keeps every non-prescribed component, held ones as
 * identity rows, so holding a point never changes the pattern or its analysis.
 *
 * Matrix.  The upper triangle of K over the free DOFs (point-major numbering, the points in a
 * fill-reducing elimination order of the pattern, so CHOLMOD factorises K as it is), assembled
 * row-owned in parallel: row i of the point pattern is turned into dense blocks by the
 * callback, then copied into the DOF rows of point i.  The pattern and its CHOLMOD analysis
 * are built once; the values are refreshed when the caller says the tangent changed
 * (pp_newton_invalidate).  After a change the old factor first serves as a CG
 * preconditioner (`reuse`): when CG converges within `pcg_maxit` iterations no new
 * factorisation is done; otherwise the matrix is factorised again.  CG solves each Newton
 * system inexactly (its residual cut by 1e-3), and is kept while its cost beyond a direct
 * solve stays below a factorisation's (rent-or-buy).  A kept tangent that depends on u
 * (`refresh`) is renewed when an iteration contracts by less than 10x, or when the
 * iterations it needs beyond a solve's second have cost a factorisation.
 *
 * Ties (rigid plates).  A tie makes one component of a set of points move as one: the
 * residual gains the forces of the penalty energy (k/2) Σ (u_i,c − u_j,c)² over the pairs of
 * tied points that the pattern already couples (points within two bond steps), and the
 * tangent its Laplacian k (deg_i on the diagonal, −k off it).  The pairs are those of the
 * pattern, so a tie adds no nonzero to the matrix (the predicted pattern stays exact); the
 * pairs must connect the tie's points (pp_newton_tie_pieces).  k is TIE_STIFFNESS / deg_max
 * times the largest diagonal of the tie's rows of the tangent when the ties are set (the caller's state
 * then: the skeleton), so the penalty is fixed for the solver's life — the same in a
 * restarted run — and the spread of the tied displacements is the plate force's uneven part
 * over k: ~1e-6 of the plate's motion in the Mandel scene (tests/t507).  Combined with a load
 * on the points it is a force-controlled rigid frictionless plate.
 *
 * Convergence: ‖F_free‖₂ ≤ rtol · max(‖F_free‖₂ at the first iteration, ‖F_prescribed‖₂ at
 * the first iteration (the reactions: the force level of the state), fscale) + atol.  The
 * reactions matter when a good predictor leaves a first residual near round-off: the test
 * must not ask for less than the round-off of the forces the state carries (a region 1e4
 * times stiffer than `fscale` assumes did not converge otherwise).
 *
 * Thread-safety: one solver per problem; OpenMP inside assembly and callbacks.
 */
#ifndef PERIPORO_NEWTON_H
#define PERIPORO_NEWTON_H

#include <stdint.h>

#include "periporo/cholesky.h"
#include "periporo/csr.h"
#include "periporo/state.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Component `comp` of the points `pts` moves as one (a rigid plate in that direction). */
typedef struct {
  int comp;
  int64_t npts;
  const pp_idx *pts; /**< copied by pp_newton_set_ties */
} pp_newton_tie;

typedef struct {
  void *ctx;
  int dim;
  pp_idx n;
  const pp_csr *pattern; /**< point-level pattern of K (rows ascending, diagonal present) */
  /** F(u): point forces, n × dim, equilibrium at F = 0. */
  void (*residual)(void *ctx, const double *u, double *F);
  /** Called once before a round of tangent_row calls (may be NULL). */
  void (*prepare)(void *ctx);
  /** Dense blocks of K = −∂F/∂u for the columns k of pattern row i with rank[k] ≥ rank[i]
   *  (the solver's elimination order; see pp_solid_tangent_row). */
  void (*tangent_row)(void *ctx, pp_idx i, const pp_idx *rank, int32_t *pos, double *blocks);
} pp_newton_problem;

typedef struct {
  double rtol;    /**< relative residual tolerance (default 1e-8) */
  double atol;    /**< absolute residual tolerance, N (default 0) */
  int maxit;      /**< Newton iterations per solve (default 20) */
  int reuse;      /**< try CG with the stale factor before refactorising (default 1) */
  int pcg_maxit;  /**< CG iterations before giving up on the stale factor (default 40) */
  int refresh;    /**< the tangent depends on u (and the caller's state): reassemble it when an
                       iteration cut the residual by less than 10x, or when the iterations
                       beyond a solve's second have cost a factorisation (a solve starts with
                       the last tangent: modified Newton) (default 0) */
  int hold_mechanisms; /**< hold a point whose pivot is not positive and factorise again (0) */
  int single_factor;   /**< hold the tangent's factor in single precision (pp_chol_set_single):
                            CG's preconditioner and inexact Newton steps (0) */
} pp_newton_opts;

typedef struct {
  int iterations;     /**< Newton iterations of the last solve */
  double residual;    /**< final ‖F_free‖₂ of the last solve */
  int64_t worst_dof;  /**< DOF of the largest residual entry of the last solve */
  int64_t total_iterations, assemblies, factorisations, pcg_solves, pcg_iterations, direct_solves;
  int64_t mechanisms_held; /**< points held because their pivot was not positive */
  int64_t refreshes; /**< tangents refreshed because the kept one cost more in iterations than
                          a factorisation */
  double t_assembly, t_factorise, t_solve, t_residual;
} pp_newton_stats;

typedef struct pp_newton pp_newton; /**< opaque */

/**
 * @param[in] prob        the problem (copied; ctx and pattern must outlive the solver)
 * @param[in] prescribed  n × dim bytes: 1 where the component is prescribed
 */
int pp_newton_create(const pp_newton_problem *prob, const uint8_t *prescribed,
                     const pp_newton_opts *opts, pp_newton **out);
void pp_newton_destroy(pp_newton **nw);

/** The tangent changed (bonds broke, held set changed, coefficients changed). */
void pp_newton_invalidate(pp_newton *nw);

/**
 * The tangent changed only in the rows of points `pts` (e.g. the endpoints of broken bonds
 * and their neighbours: every block that a broken bond changes couples two such points, and
 * the upper triangle stores it in the lower one's row).  The next assembly refills only
 * those rows.  Falls back to a full refill when one is already pending.
 */
void pp_newton_invalidate_points(pp_newton *nw, const pp_idx *pts, int64_t npts);

/** Hold (1) or release (0) every free component of point i; invalidates the tangent. */
void pp_newton_hold(pp_newton *nw, pp_idx i, int hold);
int pp_newton_is_held(const pp_newton *nw, pp_idx i);

/**
 * Solve F(u) = 0 for the free components of u (in/out, n × dim); prescribed and held
 * components are left as given.  `fscale` (N) is a force scale for the relative test.
 * @return 0 converged; PP_ERR_NUMERIC (no convergence, NaN; message names the DOF's point
 *         and component); PP_ERR_NOT_SPD (message names the point)
 */
int pp_newton_solve(pp_newton *nw, double *u, double fscale);

/**
 * As pp_newton_solve, but stop after at most `cap` iterations (cap ≥ 1): a caller that acts
 * between iterations (breakage inside a cascade) calls it again.
 * @return 0 converged; 1 not yet converged after `cap` iterations; errors as pp_newton_solve
 */
int pp_newton_iterate(pp_newton *nw, double *u, double fscale, int cap);

/** Change the relative residual tolerance of the next solves. */
void pp_newton_set_tolerance(pp_newton *nw, double rtol);

/** F at the last residual evaluation (n × dim), valid after a solve. */
const double *pp_newton_last_residual(const pp_newton *nw);

pp_newton_stats pp_newton_get_stats(const pp_newton *nw);
pp_chol_stats pp_newton_chol_stats(const pp_newton *nw);

/**
 * Forget the factorisation (the next solve assembles and factorises afresh): the state a
 * new solver starts in, so that a run continued from a checkpoint taken here follows the
 * same path as the run that wrote it.
 */
void pp_newton_reset(pp_newton *nw);

/** The solver's state for a checkpoint (held bits, statistics); returns the part count. */
int pp_newton_state(pp_newton *nw, pp_state_part *parts);

/**
 * Tie point components (at most once, right after pp_newton_create; a point component belongs
 * to at most one tie).  Calls the problem's prepare and tangent_row on the tied points to fix
 * the penalty (see "Ties" above), so the caller's state must be the one to scale it by.
 * @return 0; PP_ERR_INPUT if a component is in two ties; PP_ERR_NOMEM
 */
int pp_newton_set_ties(pp_newton *nw, const pp_newton_tie *ties, int nties);

/**
 * Pieces into which the pattern's couplings split the points `pts` (1: a tie over them is
 * rigid; more: the pieces would move apart), or −1 when out of memory.
 */
int64_t pp_newton_tie_pieces(const pp_csr *pattern, const pp_idx *pts, int64_t npts);

/** The penalty stiffness of tie t (N/m, per pair), fixed at creation. */
double pp_newton_tie_stiffness(const pp_newton *nw, int t);

/** Number of free (non-prescribed) DOFs, held ones included. */
int64_t pp_newton_ndof(const pp_newton *nw);

#ifdef __cplusplus
}
#endif
#endif
