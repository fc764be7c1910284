/*
 * pp_stepper.c — the time loop (see stepper.h) and one step's algorithm.
 *
 *   set up (pp_run_setup.c) → first output, or continue from a checkpoint (pp_checkpoint.c)
 *   → per step: its length (pp_step_control.c) → try_step: stage 1, the mechanics Newton
 *     solve with breakage and re-solves; stage 2, the flow; fixed-stress passes between them
 *     → accepted: the state moves on, history, probes and fields (pp_record.c), the next
 *     step's length, a checkpoint when due; failed: the step is undone and halved
 *   → the curves and the end state's checkpoint.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "pp_run.h"

#define CASCADE_CAP 100000 /* re-solves of a followed cascade */
#define ITER_MAX 100       /* fixed-stress passes per step before the step is cut */
#define ITER_TOL_PA 1e-3   /* |p − p*| below which the passes stop whatever the step's change, Pa */
#define SPLIT_ONE_FS 0.05  /* fixed_stress: one pass is enough when |p − p*| ≤ this × max |p − p_n| */
#define SPLIT_TOL_FS 1e-2  /* fixed_stress: otherwise passes until |p − p*| ≤ this × max |p − p_n| */
#define SPLIT_TOL_IT 1e-4  /* iterated: the same, tight */

/* ------------------------------------------------------------------ one step */

/* Break the bonds over the limit; only the tangent rows around them change. */
static int64_t break_bonds(run *r) {
  if (!r->bk) return 0;
  const int64_t nb = pp_breakage_break(r->bk, r->solid, r->u);
  if (nb > 0) {
    pp_idx *pts = (pp_idx *)r->work;
    pp_newton_invalidate_points(r->nw, pts, pp_breakage_rows(r->bk, nb, pts));
  }
  return nb;
}

/* Try the step to t; on failure leave everything as it was (caller restores u). */
static int try_step(run *r, double t, double fscale, int follow_cascade, int *its, int *resolves,
                    int64_t *broken) {
  *its = *resolves = 0;
  *broken = 0;
  if (r->bk) pp_breakage_begin(r->bk);
  /* predictor: linear extrapolation of the last step when the load ramps or the pore water
   * moves (consolidation follows the flux the predictor carries; exact for a
   * linear response under a steady load rate: an elastic step then needs no linear solve) */
  if (r->h_prev > 0 && !r->dyn && (r->ramp || r->fs)) {
    const double w = (t - r->t_now) / r->h_prev;
    for (size_t k = 0; k < r->nd; ++k) r->u[k] += w * (r->u[k] - r->u_prev[k]);
  }
  apply_prescribed(r, t);
  if (r->fs) pp_flowstep_begin(r->fs, t - r->t_now);
  const pp_coupling cpl = r->s->solver.coupling;
  const int passes = r->fs && r->solid && cpl != PP_COUPLING_PAPER;
  const double split_tol = cpl == PP_COUPLING_ITERATED ? SPLIT_TOL_IT : SPLIT_TOL_FS;
  r->passes = 0;
  for (int pass = 0;; ++pass) {
    /* ---- stage 1: mechanics (with the pressure predictor when flow is on), breakage */
    /* while bonds keep breaking, the equilibria in between are solved to the cascade
     * tolerance only: they decide which bonds break next, not the step's answer.  The first
     * that breaks none is finished to the scene's tolerance, and the bonds checked again */
    /* solver.cascade inside: within a cascade the bonds are checked after every Newton
     * iteration, not after each re-solve has converged; a state where none breaks is
     * converged to the cascade tolerance, then finished and checked as in strict */
    const double rtol = r->s->solver.tolerance;
    const double loose_tol = fmax(rtol, r->s->solver.cascade_tolerance);
    const int inside = r->s->solver.cascade == PP_CASCADE_INSIDE;
    for (int loose = 0; r->solid;) {
      pp_newton_set_tolerance(r->nw, loose ? loose_tol : rtol);
      int rc = inside && loose ? pp_newton_iterate(r->nw, r->u, fscale, 1)
                               : pp_newton_solve(r->nw, r->u, fscale);
      *its += pp_newton_get_stats(r->nw).iterations;
      if (rc < 0) return rc;
      int64_t nb = break_bonds(r);
      PP_CHECK(nb >= 0, PP_ERR_NOMEM, "out of memory recording broken bonds");
      if (nb == 0 && rc == 1) continue; /* inside: not converged yet, nothing broke */
      if (nb == 0 && loose) {
        loose = 0;
        continue;
      }
      if (nb == 0) break;
      loose = 1;
      *broken += nb;
      r->res->held_points += update_support(r, NULL);
      if (++*resolves > (follow_cascade ? CASCADE_CAP : r->s->solver.max_resolves)) {
        r->cascade = 1;
        return pp_error_set(PP_ERR_NUMERIC, __FILE__, __LINE__, __func__,
                            "bond breakage did not settle after %d re-solves", *resolves);
      }
    }
    if (!r->fs) return 0;
    /* ---- stage 2: flow in the updated configuration */
    const double *zeta = NULL;
    if (r->solid && r->solid->state) {
      pp_solid_damage(r->solid, r->zeta);
      zeta = r->zeta;
    }
    PP_CALL(pp_flowstep_solve(r->fs, r->solid ? r->solid->theta : NULL, r->u,
                              r->solid ? r->solid->state : NULL, zeta));
    r->passes = pass + 1;
    if (!passes) return 0;
    /* ---- fixed-stress passes: while stage 1 ran at a pressure too far from the solved one,
     * repeat both stages with stage 1 at the last p (one pass where the split is accurate) */
    double dpmax = 0;
    const double gap = pp_flowstep_split_gap(r->fs, &dpmax);
    /* one pass where the split is accurate (weakly coupled, unsaturated soil: the gap is a few
     * per cent of the step's change), passes to a tight gap where it is not (saturated soil
     * with stiff water: the first gap is most of the change) */
    const double tol = pass == 0 && cpl == PP_COUPLING_FIXED_STRESS ? SPLIT_ONE_FS : split_tol;
    /* no floor relative to the pressure level: where the passes contract slowly (Terzaghi
     * at 0.1 s steps, patterns the skeleton does not see) a small gap is not a small error */
    if (gap <= fmax(ITER_TOL_PA, tol * dpmax)) return 0;
    if (pass >= ITER_MAX)
      return pp_error_set(PP_ERR_NUMERIC, __FILE__, __LINE__, __func__,
                          "the fixed-stress passes did not converge in %d (|p - p*| = %.3g Pa, "
                          "%.3g of the step's pressure change)",
                          ITER_MAX, gap, gap / fmax(dpmax, 1e-300));
    pp_flowstep_iterate(r->fs);
  }
}

/* ------------------------------------------------------------------ the loop */

/* A fresh run: the files, the state at t = 0; or the state of the checkpoint to continue. */
static int begin(run *r, const pp_checkpoint *ck) {
  if (ck) {
    PP_CALL(restore_checkpoint(r, ck));
    PP_CALL(open_probes(r, 0));
    r->res->restarted = 1;
    return 0;
  }
  PP_CALL(open_history(r));
  PP_CALL(open_probes(r, 1));
  const double t0 = pp_wtime();
  PP_CALL(write_fields(r, 0.0));
  PP_CALL(write_probes(r, 0.0));
  r->res->wall_output += pp_wtime() - t0;
  if (cracks_on(r)) { /* pre-cracks count from the start */
    pp_solid_damage(r->solid, r->zeta);
    count_cracks(r);
  }
  return 0;
}

/* Keep the accepted state for an undo; dynamics: the Newmark state at the step's start. */
static void save_state(run *r, double h) {
  memcpy(r->u_save, r->u, r->nd * sizeof(double));
  if (!r->dyn) return;
  if (h != r->dt) pp_newton_invalidate(r->nw);
  r->dt = h;
  memcpy(r->un, r->u, r->nd * sizeof(double));
  memcpy(r->vn, r->v, r->nd * sizeof(double));
  memcpy(r->an, r->a, r->nd * sizeof(double));
}

/* The try to `target` failed with rc: undo it and halve the step; after max_cuts halvings
 * stop, with the last accepted state in a checkpoint (returns the error). */
static int undo_and_cut(run *r, int rc, double target, double h) {
  memcpy(r->u, r->u_save, r->nd * sizeof(double));
  if (r->bk && pp_breakage_undo(r->bk, r->solid)) pp_newton_invalidate(r->nw);
  if (r->solid) update_support(r, NULL);
  if (r->fs) pp_flowstep_undo(r->fs);
  if (r->lp.cuts >= r->s->solver.max_cuts) {
    rc = pp_error_trace(rc, __FILE__, __LINE__, __func__);
    char msg[2048], why[1500];
    snprintf(why, sizeof why, "%s", pp_error_message());
    /* the last accepted state is kept for a look (and a restart with other settings) */
    const int wrc = write_checkpoint(r, 0);
    snprintf(msg, sizeof msg, "step %lld at t = %.6g s (dt = %.3g s) failed after %d cuts: %s; %s",
             (long long)r->lp.step + 1, target, h, r->lp.cuts, why,
             wrc == 0 ? "the last accepted step is in checkpoint.bin"
                      : "no checkpoint could be written");
    return pp_error_set(rc, __FILE__, __LINE__, __func__, "%s", msg);
  }
  if (r->lp.debug_steps)
    fprintf(stderr, "periporo: step to t = %.9g s (dt = %.3g s) cut: %s\n", target, h,
            pp_error_message());
  pp_error_clear();
  cut_step(r, h);
  return 0;
}

/* The step to `target` converged: move the state on (Newmark, flow stage, the predictor's
 * last step, time and counts).  Returns the step's relative pressure change. */
static double accept_state(run *r, double target, double h, int resolves, int64_t broken) {
  pp_run_result *res = r->res;
  if (r->dyn) { /* Newmark update of a, v */
    for (size_t k = 0; k < r->nd; ++k) {
      r->a[k] = 4.0 / (h * h) * (r->u[k] - r->un[k] - h * r->vn[k]) - r->an[k];
      r->v[k] = r->vn[k] + 0.5 * h * (r->an[k] + r->a[k]);
    }
  }
  pp_idx dp_at = -1;
  if (r->solid) pp_solid_damage(r->solid, r->zeta);
  const double dprel = r->fs ? pp_flowstep_change(r->fs, r->solid ? r->zeta : NULL, &dp_at) : 0.0;
  if (r->lp.debug_steps && dp_at >= 0) {
    const pp_flowstep_stats fs = pp_flowstep_get_stats(r->fs);
    fprintf(stderr,
            "periporo: step %lld: pressure change %.3g at point %lld, %d passes, flow %lld "
            "iterations, %lld Krylov in all\n",
            (long long)r->lp.step + 1, dprel, (long long)dp_at, r->passes,
            (long long)fs.total_iterations, (long long)fs.krylov_iterations);
  }
  if (r->fs) {
    pp_flowstep_accept(r->fs);
    pp_flowstep_stats fst = pp_flowstep_get_stats(r->fs);
    r->water_mass = fst.water_mass;
    r->flow_its = fst.iterations;
    res->flow_iterations += fst.iterations;
  }
  memcpy(r->u_prev, r->u_save, r->nd * sizeof(double));
  r->h_prev = resolves == 0 ? h : 0.0; /* after breakage the old rate is no guide */
  r->lp.t = r->t_now = target;
  res->steps = ++r->lp.step;
  res->resolves += resolves;
  res->bonds_broken += broken;
  return dprel;
}

/* What an accepted step leaves: damage, cracks, history row, curves, fields at output times. */
static int record_step(run *r, double h, int its, int resolves, int64_t broken, double *dmax) {
  pp_loop *lp = &r->lp;
  if (r->solid) pp_solid_damage(r->solid, r->zeta);
  *dmax = 0;
  for (pp_idx i = 0; i < r->n; ++i) *dmax = fmax(*dmax, r->zeta[i]);
  r->res->damage_max = *dmax;
  if (cracks_on(r) && broken > 0) count_cracks(r);
  PP_CALL(write_history(r, its, resolves, broken, *dmax, h));
  PP_CALL(record_curves(r, lp->t));
  const pp_scene *s = r->s;
  if (lp->next_out < s->output.ntimes && fabs(s->output.times[lp->next_out] - lp->t) <= lp->tiny) {
    const double t0 = pp_wtime();
    PP_CALL(write_fields(r, lp->t));
    PP_CALL(write_probes(r, lp->t));
    r->res->wall_output += pp_wtime() - t0;
    ++lp->next_out;
  }
  return 0;
}

/* Checkpoints: every checkpoint_every steps (sync points: exact restarts), every
 * checkpoint_interval of wall time, and on request (a signal) before stopping. */
static int checkpoint_when_due(run *r) {
  const pp_scene *s = r->s;
  pp_loop *lp = &r->lp;
  const int every = s->output.checkpoint_every > 0 && lp->step % s->output.checkpoint_every == 0;
  const int clock = s->output.checkpoint_interval > 0 &&
                    pp_wtime() - lp->last_ckpt >= s->output.checkpoint_interval;
  const int stop = r->opts && r->opts->stop && *r->opts->stop;
  if (every || clock || stop) {
    PP_CALL(write_checkpoint(r, every));
    lp->last_ckpt = pp_wtime();
    lp->ck_step = lp->step;
  }
  if (stop && lp->t < s->time.end - lp->tiny)
    return pp_error_set(PP_ERR_INTERRUPTED, __FILE__, __LINE__, __func__,
                        "stopped on request at t = %.6g s after step %lld; the checkpoint is "
                        "%s/checkpoint.bin: continue with 'periporo run SCENE --restart %s'",
                        lp->t, (long long)lp->step, r->dir, r->dir);
  return 0;
}

/* The run's counts and phase times from the modules, into the result. */
static void collect_result(run *r) {
  pp_run_result *res = r->res;
  if (r->nw) {
    pp_newton_stats ns = pp_newton_get_stats(r->nw);
    pp_chol_stats cs = pp_newton_chol_stats(r->nw);
    res->assemblies = ns.assemblies;
    res->held_points += ns.mechanisms_held;
    res->factorisations = ns.factorisations;
    res->pcg_solves = ns.pcg_solves;
    res->pcg_iterations = ns.pcg_iterations;
    res->wall_assembly = ns.t_assembly;
    res->wall_factorise = ns.t_factorise;
    res->wall_solve = ns.t_solve;
    res->wall_residual = ns.t_residual;
    res->nnz_matrix = cs.nnz_matrix;
    res->nnz_factor = cs.nnz_factor;
  }
  res->t_end = r->lp.t;
  if (r->fs) {
    pp_flowstep_stats fst = pp_flowstep_get_stats(r->fs);
    res->water_mass = fst.water_mass;
    res->water_balance = fst.water_mass - fst.water_mass0 - fst.boundary_water;
    res->boundary_water = fst.boundary_water;
    res->flow_factorisations = fst.factorisations;
    res->wall_flow = fst.t_solve;
  }
  res->wall_total = run_wall(r);
}

int pp_run(const pp_scene *s, const pp_model *m, const char *dir, const pp_run_opts *opts,
           pp_run_result *res) {
  run R;
  memset(res, 0, sizeof *res);
  run *r = &R;
  pp_loop *lp = &r->lp;
  *r = (run){.s = s, .m = m, .p = m->points, .b = m->bonds, .opts = opts, .dim = s->dim,
             .n = m->points->n, .res = res, .dt = s->time.step, .quiet = opts && opts->quiet};
  r->nd = (size_t)r->n * (size_t)r->dim;
  snprintf(r->dir, sizeof r->dir, "%s", dir);
  lp->w0 = pp_wtime();
  int rc = 0;
  PP_TRY(rc, run_setup(r));
  PP_TRY(rc, pp_output_mkdir(r->dir)); /* the scene's model is valid: only now touch the folder */
  res->started = 1;
  lp->dt = s->time.step;
  lp->last_report = lp->last_ckpt = pp_wtime();
  lp->ck_step = -1;
  PP_TRY(rc, begin(r, opts ? opts->restart : NULL));
  lp->fscale = force_scale(r);
  lp->tiny = 1e-9 * s->time.step;
  lp->debug_steps = getenv("PERIPORO_DEBUG_STEPS") != NULL;
  pace_sample(r, pp_wtime());
  while (lp->t < s->time.end - lp->tiny && (!opts || !opts->max_steps || lp->step < opts->max_steps)) {
    int shortened = 0, its = 0, resolves = 0;
    const double target = step_target(r, &shortened), h = target - lp->t;
    save_state(r, h);
    const int follow = follow_cascade(r, h);
    int64_t broken = 0;
    r->cascade = 0;
    rc = try_step(r, target, lp->fscale, follow, &its, &resolves, &broken);
    res->newton_iterations += its;
    if (rc < 0) {
      PP_TRY(rc, undo_and_cut(r, rc, target, h));
      continue;
    }
    if (follow && resolves > s->solver.max_resolves) {
      res->snapbacks++;
      if (!r->quiet)
        fprintf(stderr, "periporo: snap-back at t = %.6g s: %d re-solves, %lld bonds broke\n",
                target, resolves, (long long)broken);
    }
    const double dprel = accept_state(r, target, h, resolves, broken);
    double dmax = 0;
    PP_TRY(rc, record_step(r, h, its, resolves, broken, &dmax));
    next_step_length(r, h, shortened, broken, dprel);
    PP_TRY(rc, checkpoint_when_due(r));
    report_progress(r, h, its, dmax);
  }
  res->t_end = lp->t;
  {
    const double t0 = pp_wtime();
    PP_TRY(rc, write_curves(r));
    res->wall_output += pp_wtime() - t0;
  }
  /* the end state (a restart with a later time.end extends the run), unless the last
   * checkpoint already holds it */
  if (lp->ck_step != lp->step || lp->step == 0) PP_TRY(rc, write_checkpoint(r, 0));
fail:
  collect_result(r);
  run_free(r);
  return rc;
}
