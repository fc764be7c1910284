/*
 * pp_run.h — the state of one run and the pieces of the time loop, shared by the files of
 * src/run/ (private; the public entry is pp_run in periporo/stepper.h).
 *
 *   pp_stepper.c       the loop (pp_run) and one step's algorithm (try_step)
 *   pp_run_setup.c     set-up from the scene: solid, flow stage, loads, Newton, ties; free
 *   pp_fragments.c     fragments without support held in place (union-find over intact bonds)
 *   pp_step_control.c  the next step's length: output times, halving, growth, adaptivity
 *   pp_record.c        history.csv, probes.csv, fields and pictures of accepted steps
 *   pp_checkpoint.c    the fingerprint, writing a checkpoint and continuing from one
 *   pp_flowstep.c      the flow stage of the fractional step (periporo/flowstep.h)
 */
#ifndef PERIPORO_RUN_INTERNAL_H
#define PERIPORO_RUN_INTERNAL_H

#include <stdint.h>
#include <stdio.h>

#include "periporo/breakage.h"
#include "periporo/csr.h"
#include "periporo/flowstep.h"
#include "periporo/newton.h"
#include "periporo/output.h"
#include "periporo/solid.h"
#include "periporo/stepper.h"

#define RATE_STEPS 32 /* accepted steps over which the progress line measures the pace */

/* What the step loop carries from step to step (a checkpoint holds it). */
typedef struct {
  double t;       /* time of the accepted state */
  double dt;      /* length of the next step to try */
  int64_t step;   /* accepted steps */
  int64_t ck_step; /* the step of the last checkpoint (-1: none) */
  int next_out;   /* the next output time */
  int cuts;       /* halvings not yet grown back */
  int cascade_cuts; /* halvings in a row that a breakage cascade caused */
  double w0, last_report, last_ckpt; /* wall clock: start, last progress line, checkpoint */
  double wall_before; /* wall seconds of the run's earlier processes, up to the checkpoint */
  /* the progress line's pace: (wall, t) of the last RATE_STEPS accepted steps */
  double pace_wall[RATE_STEPS], pace_t[RATE_STEPS];
  int pace_n, pace_at;
  double fscale;  /* force scale of the convergence test (force_scale) */
  double tiny;    /* time tolerance: 1e-9 of the scene's step */
  int debug_steps; /* PERIPORO_DEBUG_STEPS: say why steps are cut */
} pp_loop;

typedef struct {
  const pp_scene *s;
  const pp_model *m;
  const pp_points *p;
  const pp_bonds *b;
  const pp_run_opts *opts; /* may be NULL */
  int dim;
  pp_idx n;
  size_t nd;
  pp_solid *solid;
  pp_breakage *bk; /* NULL without fracture */
  pp_csr pattern;
  pp_newton *nw;
  uint8_t *presc; /* nd: prescribed component */
  double *u, *u_save, *u_prev, *fext, *traction_force, *zeta, *work;
  double h_prev; /* length of the last accepted step (0 before the first) */
  double t_now;  /* time of the current accepted state */
  int ramp;      /* some prescribed displacement grows with time (velocity conditions) */
  /* dynamics (Newmark, average acceleration) */
  int dyn;
  double dt;
  double *mass, *un, *vn, *an, *v, *a;
  int32_t *diag_at; /* position of column i in pattern row i */
  /* breakage */
  double s_cr;
  int total;
  double smax_prev; /* adaptive approach: the largest stretch after the last step */
  int have_smax;
  int approached;   /* the last step was shortened by the approach target */
  int passes;       /* stage 1–2 passes of the last step */
  /* histories */
  FILE *hist;
  int nloaded, loaded[PP_MAX_ITEMS], main_load;
  double water_mass;
  int flow_its;
  double sr0; /* initial degree of saturation */
  /* output series */
  int nout;
  double *out_t;
  char (*out_name)[32];
  char dir[1100];
  pp_run_result *res;
  int quiet;
  pp_flowstep *fs; /* the flow stage (NULL without flow) */
  int cascade;      /* the last failed try was a breakage cascade over the cap */
  int steps_changed; /* restarted with other step controls than the checkpoint's */
  FILE *probes;     /* probes.csv, or NULL without probes */
  pp_idx *probe_pt; /* nearest point of every probe sample */
  int nsamples;
  uint8_t *porous_mask;
  /* curves for the pictures: time, main region's reaction and displacement along the load,
   * water mass; grown per accepted step */
  double *cv_t, *cv_r, *cv_d, *cv_w, *cv_c; /* cv_c: cracks (with fracture) */
  size_t ncv, capcv;
  pp_loop lp;
} run;

/* Fracture on: the cracks are counted per step (history, curve, summary). */
static inline int cracks_on(const run *r) { return r->solid && r->solid->state; }

/* pp_run_setup.c */
int run_setup(run *r);
void run_free(run *r);
void apply_prescribed(run *r, double t);
double force_scale(const run *r);

/* pp_fragments.c: hold every connected piece without a prescribed component; returns the
 * points held now, *unsupported (if not NULL) the pieces of two points or more */
int64_t update_support(run *r, int64_t *unsupported);

/* pp_step_control.c */
double step_target(run *r, int *shortened);
int follow_cascade(const run *r, double h);
void cut_step(run *r, double h);
void next_step_length(run *r, double h, int shortened, int64_t broken, double dprel);

/* pp_record.c */
int open_history(run *r);
int open_probes(run *r, int fresh);
int write_history(run *r, int its, int resolves, int64_t broken, double dmax, double h);
int record_curves(run *r, double t);
int write_fields(run *r, double t);
int write_probes(run *r, double t);
int write_curves(run *r);
void count_cracks(run *r);
void report_progress(run *r, double h, int its, double dmax);
double run_wall(const run *r);
void pace_sample(run *r, double now);

/* pp_checkpoint.c */
int write_checkpoint(run *r, int exact);
int restore_checkpoint(run *r, const pp_checkpoint *ck);

#endif
