/*
 * pp_step_control.c — the length of each step: the next output time or the end shortens it,
 * a failed try halves it (up to solver.max_cuts), and an accepted step lets it grow again,
 * back towards the scene's step, or by the adaptive targets (pressure change, bonds per step,
 * approach to the critical stretch) within [min_step, max_step].  Every measure is a maximum
 * or a count, so the steps are the same at any thread count.
 */
#include <math.h>

#include "pp_run.h"

/* The end of the next step (an output time or the end may cut it short: *shortened). */
double step_target(run *r, int *shortened) {
  const pp_scene *s = r->s;
  pp_loop *lp = &r->lp;
  const double t = lp->t, tiny = lp->tiny;
  while (lp->next_out < s->output.ntimes && s->output.times[lp->next_out] <= t + tiny)
    ++lp->next_out;
  double target = fmin(t + lp->dt, s->time.end);
  *shortened = target < t + lp->dt; /* the end (or below: an output time) cuts the step */
  if (lp->next_out < s->output.ntimes && s->output.times[lp->next_out] < target + tiny) {
    *shortened |= s->output.times[lp->next_out] < target;
    target = s->output.times[lp->next_out];
  }
  return target;
}

/* A cascade that survives two halvings is a snap-back: follow it rather than keep halving
 * (each try re-solves max_resolves times before it is cut).  So is one in a step that halving
 * would take below min_step, the time resolution the scene asks for (the bar at 2 mm:
 * halvings to 0.42 s delayed a snap-back of 20,000 bonds by 7 s, after failed tries that cost
 * a quarter of an hour). */
int follow_cascade(const run *r, double h) {
  return r->lp.cuts >= r->s->solver.max_cuts || r->lp.cascade_cuts >= 2 ||
         0.5 * h < r->s->time.min_step;
}

/* A try of length h failed (and was undone): the next try is half as long. */
void cut_step(run *r, double h) {
  pp_loop *lp = &r->lp;
  lp->cascade_cuts = r->cascade ? lp->cascade_cuts + 1 : 0;
  lp->dt = 0.5 * h;
  ++lp->cuts;
  r->res->cuts++;
}

/* The next step after an accepted step of length h (the loop proposed `proposed`): the
 * step grows by at most 2 and shrinks by at most 4 per step towards the targets the scene
 * sets — the relative pressure change, the bonds broken per step, and, after a step that
 * broke none, the approach of the most stretched bond to the critical stretch (a step covers
 * at most that fraction of the time the bond needs at the last step's rate) — within
 * [min_step, max_step].  Every
 * measure is a maximum or a count, so the steps are the same at any thread count. */
static double next_step(run *r, double h, double proposed, int shortened, int64_t broken,
                        double dprel) {
  const pp_scene *s = r->s;
  double f = 2.0;
  if (s->time.pressure_change > 0 && dprel > 0) f = fmin(f, 0.9 * s->time.pressure_change / dprel);
  if (s->time.bonds_per_step > 0 && broken > 0)
    f = fmin(f, 0.9 * s->time.bonds_per_step / (double)broken);
  /* a step shortened to land on an output time (or the end) says nothing against the
   * proposal.  Whether it was shortened is the loop's flag, not h < proposed: h = (t + dt) − t
   * can fall an ulp short of dt, and that comparison then held every step at its size */
  double hn = f >= 1 && shortened ? proposed : h * fmax(f, 0.25);
  if (s->time.approach > 0 && r->solid && r->solid->state) {
    const double sm = pp_solid_max_stretch(r->solid, r->u, r->total);
    /* the approach guards the onset of breakage; once bonds break, bonds_per_step rules
     * (at a growing crack's tip a bond is always near its limit) */
    /* ... and only while the bond heads for its limit as predicted: after a shortened step
     * its margin should have fallen to 1 − approach of what it was; if it has not fallen by
     * half that much, the bond relaxes towards a stretch below the limit and would otherwise
     * hold the step down for ever */
    const double margin = r->s_cr - sm, margin_prev = r->s_cr - r->smax_prev;
    const int heading = !r->approached || margin <= (1.0 - 0.5 * s->time.approach) * margin_prev;
    r->approached = 0;
    if (broken == 0 && heading && r->have_smax && isfinite(sm) && sm > r->smax_prev) {
      const double tb = margin / ((sm - r->smax_prev) / h);
      const double ha = s->time.approach * fmax(tb, 0.0);
      if (ha < hn) hn = ha, r->approached = 1;
    }
    r->smax_prev = sm;
    r->have_smax = isfinite(sm);
  }
  return fmin(s->time.max_step, fmax(hn, s->time.min_step));
}

/* After an accepted step of length h (broken: directed bonds it broke; dprel: its relative
 * pressure change): the next step's length.  The halvings count towards a snap-back until a
 * step breaks bonds or is back at its size: the shorter steps accepted on the way (none breaks
 * a bond) must not restart the count, or each buys another max_resolves of re-solves (the
 * wing crack at 2 mm made four failed tries of 51 before its 67-re-solve snap-back). */
void next_step_length(run *r, double h, int shortened, int64_t broken, double dprel) {
  const pp_scene *s = r->s;
  pp_loop *lp = &r->lp;
  if (broken > 0 || lp->cuts == 0) lp->cascade_cuts = 0;
  if (s->time.adaptive) {
    lp->dt = next_step(r, h, lp->dt, shortened, broken, dprel);
    if (lp->cuts > 0) --lp->cuts;
  } else if (lp->cuts > 0) { /* grow back towards the scene's step */
    lp->dt = fmin(2 * lp->dt, s->time.step);
    if (lp->dt >= s->time.step) lp->cuts = 0;
    else --lp->cuts;
  }
}
