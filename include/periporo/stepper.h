/*
 * periporo/stepper.h — the time loop of a run: load steps, the mechanics Newton solve,
 * bond breakage with re-solves, step cutting, histories and field output.
 *
 * Per step n → n+1 (MODEL.md "Bond breakage and damage"):
 *   1. prescribed components at t_{n+1} (displacement: its value; velocity: v t_{n+1});
 *   2. Newton with the bond set frozen (quasi-static, or implicit Newmark with average
 *      acceleration when the scene sets physics.dynamics);
 *   3. break every bond over its limit, hold points and fragments left without support,
 *      re-solve at the same load; repeat until no bond breaks;
 *   4. accept: one row of history.csv (appended and flushed), fields at output times.
 * A step whose Newton solve fails, or whose re-solves exceed `max_resolves`, is undone
 * (displacements and the bonds it broke restored) and retried at half the step, up to
 * `max_cuts` times; at the smallest step a cascade is followed to its end and reported as a
 * snap-back.  A step that still fails stops the run with the step, time and point named;
 * everything already written stays valid.
 *
 * Without flow the pore water is frozen at its initial state: each porous point keeps
 * q_i = p'_0 + S_r(s_0) s_0 (zero when p'_0 takes its default −S_r(s_0) s_0).  With flow,
 * step 2 uses the pressure predictor (flowstep.h) and the step ends with the flow stage in
 * the updated configuration; without mechanics the skeleton is rigid (θ = 0).
 *
 * Thread-safety: one run per process.
 */
#ifndef PERIPORO_STEPPER_H
#define PERIPORO_STEPPER_H

#include <signal.h>
#include <stdint.h>

#include "periporo/model.h"
#include "periporo/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

struct pp_checkpoint; /* output.h */

typedef struct {
  int quiet;          /**< no progress on stderr */
  int max_steps;      /**< stop after this many accepted steps (0: no limit; tests) */
  /** Continue from this checkpoint (read with pp_checkpoint_read from dir), or NULL. */
  const struct pp_checkpoint *restart;
  /** Set (by a signal handler) to stop after the current step with a checkpoint; or NULL. */
  volatile sig_atomic_t *stop;
} pp_run_opts;

typedef struct {
  int64_t steps, cuts, newton_iterations, resolves, bonds_broken, held_points, snapbacks;
  int64_t assemblies, factorisations, pcg_solves, pcg_iterations;
  int64_t nnz_matrix, nnz_factor;
  double t_end;       /**< simulated time reached, s */
  double damage_max;
  int64_t cracks;     /**< cracks at the end (pp_solid_cracks; 0 without fracture) */
  /** Wall seconds per phase.  A restarted run carries them on from its checkpoint, and
   *  wall_total with them: the run's wall so far, its earlier processes included up to the
   *  checkpoint it continued from (history.csv's wall_s counts the same way). */
  double wall_total, wall_assembly, wall_factorise, wall_solve, wall_residual, wall_output;
  int outputs;        /**< field files written */
  int started;        /**< the output folder was created and files written */
  int64_t flow_iterations, flow_factorisations;
  double water_mass;     /**< kg (2D: per metre) at the end */
  double boundary_water; /**< kg that entered through the boundaries */
  double water_balance;  /**< water_mass − initial − boundary_water: the balance error, kg */
  double wall_flow;      /**< wall seconds in the flow stage */
  int64_t checkpoints;   /**< checkpoints written */
  int restarted;         /**< the run continued from a checkpoint */
} pp_run_result;

/**
 * Run a scene's time loop, writing into `dir` (created once the run's set-up has found the
 * scene valid): history.csv, fields_NNNNN.vtu, fields.pvd.  The caller writes summary.json
 * from the result when res->started.
 * @return 0; PP_ERR_NUMERIC / PP_ERR_NOT_SPD when a step cannot be completed (message names
 *         step, time and point); PP_ERR_IO; PP_ERR_INPUT for scene errors found here
 */
int pp_run(const pp_scene *s, const pp_model *m, const char *dir, const pp_run_opts *opts,
           pp_run_result *res);

#ifdef __cplusplus
}
#endif
#endif
