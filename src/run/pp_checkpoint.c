/*
 * pp_checkpoint.c — checkpoints of a run: what one belongs to (the fingerprint), the parts of
 * the state it carries (the loop's, the run's and every module's, state.h), writing it after
 * an accepted step, and putting a new run in its state (--restart), results files cut back to
 * where the checkpoint left them.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "periporo/error.h"
#include "pp_config.h"
#include "pp_run.h"

/* ------------------------------------------------------------------ checkpoints */

/* The run's scalars a checkpoint carries under the same name (the loop's own come from
 * r->lp; counts of arrays are below). */
#define RUN_SCALARS(X) \
  X(water_mass) X(smax_prev) X(have_smax) X(approached) X(flow_its) X(h_prev) X(t_now)
#define TO_CK(f) cr->f = r->f;
#define FROM_CK(f) r->f = cr->f;

/* What the step loop carries besides the modules' arrays. */
typedef struct {
  double t, dt, h_prev, t_now, newmark_dt, water_mass, smax_prev;
  int64_t step, ncv, hist_bytes, probe_bytes, nbroken;
  int32_t next_out, cuts, cascade_cuts, flow_its, nout, exact, have_smax, approached;
} ck_run;

/* What a checkpoint belongs to: the version, the model's sizes and a hash of the resolved
 * scene without what may change on a restart (the file's path, the output folder, pictures,
 * checkpoint settings, time.end and output.times: a restart may extend a run; the step
 * controls, which follow the fingerprint in plain words so that a restart can say what it
 * changed; solver.factor_precision, which moves the answer within the solver's tolerance
 * only; and solver.cascade, so that a run may go on with another cascade solver: their
 * entries are cut from the text hashed).  `steps` gets the step controls. */
static int fingerprint(const run *r, char *buf, size_t len, char *steps, size_t slen) {
  const pp_scene *s = r->s;
  pp_scene *c = malloc(sizeof *c);
  PP_CHECK(c != NULL, PP_ERR_NOMEM, "out of memory");
  *c = *s;
  c->path[0] = '\0';
  c->output.directory[0] = '\0';
  c->output.pictures = 0;
  c->output.checkpoint_every = 0;
  c->output.checkpoint_interval = 0;
  c->output.ntimes = 0;
  c->time.end = 0;
  c->time.step = c->time.max_step = c->time.min_step = 0;
  c->time.pressure_change = c->time.approach = 0;
  c->time.bonds_per_step = 0;
  char *json = pp_scene_to_json(c);
  free(c);
  PP_CHECK(json != NULL, PP_ERR_NOMEM, "out of memory");
  static const char *const cut[] = {",\"factor_precision\":\"", ",\"cascade\":\""};
  for (int k = 0; k < 2; ++k) {
    char *fp = strstr(json, cut[k]);
    const char *end = fp ? strchr(fp + strlen(cut[k]), '"') : NULL; /* the value's closing quote */
    if (end) memmove(fp, end + 1, strlen(end + 1) + 1);
  }
  uint64_t h = 14695981039346656037ull;
  for (const char *q = json; *q; ++q) h = (h ^ (unsigned char)*q) * 1099511628211ull;
  free(json);
  snprintf(steps, slen,
           "step controls: step %.9g s, max_step %.9g s, min_step %.9g s, pressure_change %.9g, "
           "bonds_per_step %d, approach %.9g",
           s->time.step, s->time.max_step, s->time.min_step, s->time.pressure_change,
           s->time.bonds_per_step, s->time.approach);
  snprintf(buf, len, "periporo %s; scene %s; %dD; %lld points; %lld bonds; model hash %016llx; %s",
           PP_VERSION, s->name, r->dim, (long long)r->n, (long long)r->b->nbonds,
           (unsigned long long)h, steps);
  return 0;
}

/* Every part of the run's state; the curve parts are sized by cr->ncv. */
static int state_parts(run *r, ck_run *cr, pp_run_result *res, pp_state_part *pt) {
  int k = 0;
  const size_t vd = r->nd * sizeof(double);
  pt[k++] = (pp_state_part){"run", cr, sizeof *cr};
  pt[k++] = (pp_state_part){"run.result", res, sizeof *res};
  pt[k++] = (pp_state_part){"run.u", r->u, vd};
  pt[k++] = (pp_state_part){"run.u_prev", r->u_prev, vd};
  pt[k++] = (pp_state_part){"out.times", r->out_t, (PP_MAX_TIMES + 2) * sizeof(double)};
  pt[k++] = (pp_state_part){"out.names", r->out_name, (PP_MAX_TIMES + 2) * sizeof r->out_name[0]};
  if (r->dyn) {
    pt[k++] = (pp_state_part){"newmark.v", r->v, vd};
    pt[k++] = (pp_state_part){"newmark.a", r->a, vd};
  }
  if (r->s->output.pictures) {
    const size_t cb = (size_t)cr->ncv * sizeof(double);
    pt[k++] = (pp_state_part){"curves.t", r->cv_t, cb};
    pt[k++] = (pp_state_part){"curves.r", r->cv_r, cb};
    pt[k++] = (pp_state_part){"curves.d", r->cv_d, cb};
    pt[k++] = (pp_state_part){"curves.w", r->cv_w, cb};
    pt[k++] = (pp_state_part){"curves.c", r->cv_c, cb};
  }
  if (r->solid) {
    pt[k++] = (pp_state_part){"solid.q", r->solid->q, (size_t)r->n * sizeof(double)};
    if (r->solid->state) pt[k++] = (pp_state_part){"solid.state", r->solid->state, (size_t)r->b->nbonds};
  }
  if (r->nw) k += pp_newton_state(r->nw, pt + k);
  if (r->fs) k += pp_flowstep_state(r->fs, pt + k);
  return k;
}

static void ckpt_path(const run *r, char *buf, size_t len) {
  snprintf(buf, len, "%s/checkpoint.bin", r->dir);
}

/* Write the checkpoint of the state after an accepted step.  `exact`: a sync point — the
 * solvers then forget their factorisations, as a restarted run starts without any, so the
 * two continue identically. */
int write_checkpoint(run *r, int exact) {
  const double t0 = pp_wtime();
  char fp[1024], steps[400], path[1200];
  PP_CALL(fingerprint(r, fp, sizeof fp, steps, sizeof steps));
  ck_run ck, *cr = &ck;
  memset(cr, 0, sizeof *cr);
  const pp_loop *lp = &r->lp;
  cr->t = lp->t, cr->dt = lp->dt, cr->step = lp->step, cr->next_out = lp->next_out;
  cr->cuts = lp->cuts, cr->cascade_cuts = lp->cascade_cuts;
  RUN_SCALARS(TO_CK)
  cr->newmark_dt = r->dt;
  cr->ncv = (int64_t)r->ncv;
  cr->nout = r->nout;
  cr->nbroken = r->solid ? r->solid->nbroken : 0;
  cr->exact = exact;
  cr->hist_bytes = r->hist ? ftell(r->hist) : 0;
  cr->probe_bytes = r->probes ? ftell(r->probes) : 0;
  pp_run_result res = *r->res;
  res.wall_total = run_wall(r); /* so far: a restart carries on from it */
  pp_state_part pt[PP_STATE_MAX_PARTS];
  int np = state_parts(r, cr, &res, pt);
  ckpt_path(r, path, sizeof path);
  PP_CALL(pp_checkpoint_write(path, fp, pt, np));
  if (exact) {
    if (r->nw) pp_newton_reset(r->nw);
    if (r->fs) pp_flowstep_reset(r->fs);
  }
  r->res->checkpoints++;
  r->res->wall_output += pp_wtime() - t0;
  return 0;
}

/* Cut a results file back to what it held at the checkpoint and reopen it for appending. */
static int reopen_at(const run *r, const char *name, int64_t bytes, FILE **out) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s", r->dir, name);
  FILE *f = fopen(path, "r+");
  PP_CHECK(f != NULL, PP_ERR_IO, "cannot reopen %s to continue the run: %s; restart needs the "
           "results folder as the checkpoint left it", path, strerror(errno));
  if (fseek(f, 0, SEEK_END) != 0 || ftell(f) < bytes || ftruncate(fileno(f), bytes) != 0 ||
      fseek(f, 0, SEEK_END) != 0) {
    fclose(f);
    return pp_error_set(PP_ERR_IO, __FILE__, __LINE__, __func__,
                        "%s is shorter than the checkpoint says (%lld bytes); restart needs the "
                        "results folder as the checkpoint left it", path, (long long)bytes);
  }
  *out = f;
  return 0;
}

/* Put the run in the state of the checkpoint (after setup; the files are reopened). */
int restore_checkpoint(run *r, const pp_checkpoint *ck) {
  char fp[1024], steps[400];
  ck_run ckr, *cr = &ckr;
  PP_CALL(fingerprint(r, fp, sizeof fp, steps, sizeof steps));
  /* the same model with other step controls: the fingerprints agree up to the controls */
  const size_t model = strlen(fp) - strlen(steps);
  r->steps_changed = strcmp(fp, ck->fingerprint) != 0;
  if (r->steps_changed && (strncmp(fp, ck->fingerprint, model) != 0 ||
                           strncmp(ck->fingerprint + model, "step controls: ", 15) != 0))
    return pp_error_set(PP_ERR_INPUT, __FILE__, __LINE__, __func__,
                        "%s:1:1: the checkpoint belongs to another scene or version (it says "
                        "'%s'; this run is '%s'); restart with the scene file and --set options "
                        "the run was started with (only time.end, output settings, the step "
                        "controls, solver.factor_precision and solver.cascade may change)",
                        ck->path, ck->fingerprint, fp);
  if (r->steps_changed && !r->quiet)
    fprintf(stderr, "periporo: the checkpoint's %s; this run continues with %s\n",
            ck->fingerprint + model, steps);
  size_t n = 0;
  const void *d = pp_checkpoint_find(ck, "run", &n);
  PP_CHECK(d && n == sizeof *cr, PP_ERR_INPUT, "%s:1:1: the checkpoint has no run state; start "
           "the run again without --restart", ck->path);
  memcpy(cr, d, sizeof *cr);
  /* the curves are grown to the checkpoint's length before their parts are copied */
  if (r->s->output.pictures && cr->ncv > 0) {
    double **a[5] = {&r->cv_t, &r->cv_r, &r->cv_d, &r->cv_w, &r->cv_c};
    for (int k = 0; k < 5; ++k)
      PP_CALL(pp_alloc((size_t)cr->ncv + 1024, sizeof(double), (void **)a[k], "curves"));
    r->capcv = (size_t)cr->ncv + 1024;
  }
  pp_run_result res;
  pp_state_part pt[PP_STATE_MAX_PARTS];
  int np = state_parts(r, cr, &res, pt);
  PP_CALL(pp_checkpoint_restore(ck, pt, np));
  *r->res = res;
  r->lp.wall_before = res.wall_total;
  RUN_SCALARS(FROM_CK)
  r->dt = cr->newmark_dt;
  r->ncv = (size_t)cr->ncv;
  r->nout = cr->nout;
  if (r->solid) {
    r->solid->nbroken = cr->nbroken;
    pp_solid_set_q(r->solid, r->solid->q);
    update_support(r, NULL);
    pp_solid_damage(r->solid, r->zeta);
  }
  if (r->nw) pp_newton_reset(r->nw);
  PP_CALL(reopen_at(r, "history.csv", cr->hist_bytes, &r->hist));
  if (r->s->nprobes) PP_CALL(reopen_at(r, "probes.csv", cr->probe_bytes, &r->probes));
  /* the loop where the checkpoint left it */
  const pp_scene *s = r->s;
  pp_loop *lp = &r->lp;
  lp->t = cr->t;
  lp->dt = cr->dt;
  lp->step = cr->step;
  lp->next_out = 0; /* the loop skips the times already passed (output.times may differ) */
  lp->cuts = cr->cuts;
  lp->cascade_cuts = cr->cascade_cuts;
  lp->ck_step = lp->step;
  if (r->steps_changed) { /* the next step obeys this run's controls */
    if (s->time.adaptive) {
      lp->dt = fmin(s->time.max_step, fmax(lp->dt, s->time.min_step));
    } else {
      lp->dt = s->time.step;
      lp->cuts = 0;
    }
  }
  if (!r->quiet)
    fprintf(stderr, "periporo: continuing from %s/checkpoint.bin at t = %.6g s, step %lld%s\n",
            r->dir, lp->t, (long long)lp->step,
            r->steps_changed ? " (with other step controls: the rest of the run follows them)"
            : cr->exact      ? ""
                             : " (taken between sync points: the rest of the run matches an "
                               "uninterrupted one to the solver tolerance, not bitwise)");
  return 0;
}
