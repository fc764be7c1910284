/*
 * pp_record.c — what an accepted step leaves behind: a row of history.csv (appended and
 * flushed), the probe samples, the VTU fields and PNG maps at output times, the points of the
 * curves drawn at the end (reaction, water, cracks), the progress line on stderr.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/picture.h"
#include "pp_run.h"

/* ------------------------------------------------------------------ history */

int open_history(run *r) {
  char path[1200];
  snprintf(path, sizeof path, "%s/history.csv", r->dir);
  r->hist = fopen(path, "w");
  PP_CHECK(r->hist != NULL, PP_ERR_IO, "cannot write %s; check the output folder", path);
  fprintf(r->hist, "step,time,dt,newton_mech,newton_flow,resolves,bonds_broken,damage_max,"
                   "water_mass,wall_s");
  if (cracks_on(r)) fprintf(r->hist, ",cracks");
  const char *ax = "xyz";
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 0 && r->main_load < 0) continue;
    for (int q = 0; q < (pass == 0 ? 1 : r->nloaded); ++q) {
      const char *nm = pass == 0 ? "" : r->s->regions[r->loaded[q]].name;
      for (int a = 0; a < r->dim; ++a) fprintf(r->hist, ",reaction_%c%s%s", ax[a], pass ? "_" : "", nm);
      for (int a = 0; a < r->dim; ++a) fprintf(r->hist, ",load_disp_%c%s%s", ax[a], pass ? "_" : "", nm);
    }
  }
  fprintf(r->hist, "\n");
  fflush(r->hist);
  return 0;
}

/* Force the region's condition exerts on the body (N; a support's reaction, or the applied
 * traction force) and the region's mean displacement. */
static void region_reaction(const run *r, int g, double *react, double *disp) {
  const double *F = r->nw ? pp_newton_last_residual(r->nw) : NULL;
  int64_t cnt = 0;
  for (int a = 0; a < 3; ++a) react[a] = disp[a] = 0;
  for (pp_idx i = 0; i < r->n; ++i) {
    if (!(r->p->regions[i] >> g & 1u)) continue;
    ++cnt;
    for (int a = 0; a < r->dim; ++a) {
      size_t k = (size_t)i * r->dim + a;
      if (r->presc[k] && F) react[a] -= F[k];
      else if (r->s->regions[g].has & PP_BC_TRACTION) react[a] += r->traction_force[k];
      disp[a] += r->u[k];
    }
  }
  for (int a = 0; a < r->dim; ++a) disp[a] /= cnt > 0 ? (double)cnt : 1.0;
}

int write_history(run *r, int its, int resolves, int64_t broken, double dmax, double h) {
  const double wall = run_wall(r);
  fprintf(r->hist, "%lld,%.17g,%.17g,%d,%d,%d,%lld,%.17g,%.17g,%.6f", (long long)r->lp.step,
          r->lp.t, h, its, r->flow_its, resolves, (long long)broken, dmax, r->water_mass, wall);
  if (cracks_on(r)) fprintf(r->hist, ",%lld", (long long)r->res->cracks);
  double re[3], di[3];
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 0 && r->main_load < 0) continue;
    for (int q = 0; q < (pass == 0 ? 1 : r->nloaded); ++q) {
      region_reaction(r, pass == 0 ? r->main_load : r->loaded[q], re, di);
      for (int a = 0; a < r->dim; ++a) fprintf(r->hist, ",%.17g", re[a]);
      for (int a = 0; a < r->dim; ++a) fprintf(r->hist, ",%.17g", di[a]);
    }
  }
  fprintf(r->hist, "\n");
  PP_CHECK(fflush(r->hist) == 0 && !ferror(r->hist), PP_ERR_IO,
           "cannot append to %s/history.csv; free disk space", r->dir);
  return 0;
}

/* ------------------------------------------------------------------ probes */

/* Probe samples: every probe point, or `points` equally spaced points of a probe line, each
 * read at its nearest lattice point (the sample's own coordinates are written too). */
int open_probes(run *r, int fresh) {
  const pp_scene *s = r->s;
  if (s->nprobes == 0) return 0;
  int total = 0;
  for (int q = 0; q < s->nprobes; ++q) total += s->probes[q].points;
  PP_CALL(pp_alloc((size_t)total + 1, sizeof(pp_idx), (void **)&r->probe_pt, "probes"));
  int at = 0;
  for (int q = 0; q < s->nprobes; ++q) {
    const pp_probe_def *pr = &s->probes[q];
    for (int k = 0; k < pr->points; ++k, ++at) {
      double w = pr->points > 1 ? (double)k / (pr->points - 1) : 0.0, c[3];
      for (int d = 0; d < 3; ++d) c[d] = pr->a[d] + w * (pr->b[d] - pr->a[d]);
      double best = INFINITY;
      for (pp_idx i = 0; i < r->n; ++i) {
        double d2 = 0;
        for (int d = 0; d < r->dim; ++d) d2 += (r->p->x[d][i] - c[d]) * (r->p->x[d][i] - c[d]);
        if (d2 < best) best = d2, r->probe_pt[at] = i;
      }
    }
  }
  r->nsamples = total;
  if (!fresh) return 0; /* a restart reopens the file where the checkpoint left it */
  char path[1200];
  snprintf(path, sizeof path, "%s/probes.csv", r->dir);
  r->probes = fopen(path, "w");
  PP_CHECK(r->probes != NULL, PP_ERR_IO, "cannot write %s; check the output folder", path);
  fprintf(r->probes, "time,probe,x,y%s,p,suction,S_r,u_x,u_y%s,damage\n", r->dim == 3 ? ",z" : "",
          r->dim == 3 ? ",u_z" : "");
  return 0;
}

int write_probes(run *r, double t) {
  if (!r->probes) return 0;
  const double *fp = r->fs ? pp_flowstep_pressure(r->fs) : NULL;
  const double *fs = r->fs ? pp_flowstep_saturation(r->fs) : NULL;
  int at = 0;
  for (int q = 0; q < r->s->nprobes; ++q)
    for (int k = 0; k < r->s->probes[q].points; ++k, ++at) {
      pp_idx i = r->probe_pt[at];
      int por = fp && (r->p->flags[i] & PP_PT_POROUS);
      double pv = por ? fp[i] : 0.0;
      fprintf(r->probes, "%.17g,%s", t, r->s->probes[q].name);
      for (int d = 0; d < r->dim; ++d) fprintf(r->probes, ",%.17g", r->p->x[d][i]);
      fprintf(r->probes, ",%.17g,%.17g,%.17g", pv, pv < 0 ? -pv : 0.0, por ? fs[i] : 0.0);
      for (int d = 0; d < r->dim; ++d) fprintf(r->probes, ",%.17g", r->u[(size_t)i * r->dim + d]);
      fprintf(r->probes, ",%.17g\n", r->zeta[i]);
    }
  PP_CHECK(fflush(r->probes) == 0 && !ferror(r->probes), PP_ERR_IO,
           "cannot append to %s/probes.csv; free disk space", r->dir);
  return 0;
}

/* ------------------------------------------------------------------ fields and pictures */

/* Damage and pressure maps at an output (2D: plan; 3D: top and isometric views, damage on the
 * deformed configuration).  `disp` is the displacement field n × dim (point-major). */
static int write_maps(run *r, double t, int k, const double *unused, const double *pr) {
  (void)unused;
  char path[1200], title[256];
  const int views = r->dim == 3 ? 2 : 1;
  const char *vname[2] = {"top", "iso"};
  for (int v = 0; v < views; ++v) {
    pp_map_style st;
    memset(&st, 0, sizeof st);
    st.view = v == 0 ? PP_VIEW_PLAN : PP_VIEW_ISO;
    if (r->solid) {
      st.title = title;
      st.unit = "-";
      st.vmin = 0.0;
      st.vmax = 1.0;
      st.disp = r->u;
      st.disp_scale = 1.0;
      snprintf(title, sizeof title, "damage at t = %.6g s", t);
      if (r->dim == 3) snprintf(path, sizeof path, "%s/damage_%s_%05d.png", r->dir, vname[v], k);
      else snprintf(path, sizeof path, "%s/damage_%05d.png", r->dir, k);
      PP_CALL(pp_picture_map(path, r->p, r->zeta, &st));
    }
    if (r->fs) {
      pp_map_style sp;
      memset(&sp, 0, sizeof sp);
      sp.view = st.view;
      sp.title = title;
      sp.unit = "kPa";
      sp.scale = 1e-3;
      sp.mask = r->porous_mask;
      snprintf(title, sizeof title, "pore-water pressure at t = %.6g s", t);
      if (r->dim == 3) snprintf(path, sizeof path, "%s/pressure_%s_%05d.png", r->dir, vname[v], k);
      else snprintf(path, sizeof path, "%s/pressure_%05d.png", r->dir, k);
      PP_CALL(pp_picture_map(path, r->p, pr, &sp));
    }
  }
  return 0;
}

int write_fields(run *r, double t) {
  char name[32], path[1200];
  snprintf(name, sizeof name, "fields_%05d.vtu", r->nout);
  snprintf(path, sizeof path, "%s/%s", r->dir, name);
  const pp_scene *s = r->s;
  const int dim = r->dim;
  double *ux = r->work, *uy = ux + r->n, *uz = uy + r->n, *pr = uz + r->n, *su = pr + r->n;
  for (pp_idx i = 0; i < r->n; ++i) {
    ux[i] = r->u[(size_t)i * dim];
    uy[i] = r->u[(size_t)i * dim + 1];
    uz[i] = dim == 3 ? r->u[(size_t)i * dim + 2] : 0.0;
    int por = (r->p->flags[i] & PP_PT_POROUS) && s->physics.flow;
    pr[i] = por ? -s->init.suction : 0.0;
    su[i] = por ? s->init.suction : 0.0;
  }
  if (r->solid) pp_solid_damage(r->solid, r->zeta);
  double *sat = su + r->n;
  const double *fp = r->fs ? pp_flowstep_pressure(r->fs) : NULL;
  const double *fsat = r->fs ? pp_flowstep_saturation(r->fs) : NULL;
  for (pp_idx i = 0; i < r->n; ++i) {
    int por = (r->p->flags[i] & PP_PT_POROUS) && fp;
    if (por) pr[i] = fp[i], su[i] = fp[i] < 0 ? -fp[i] : 0.0;
    sat[i] = por ? fsat[i] : 0.0;
  }
  /* no NaN is ever written: a state that reached output with one is a bug upstream */
  const double *chk[6] = {ux, uy, uz, pr, sat, r->zeta};
  static const char *const chk_name[6] = {"displacement x", "displacement y", "displacement z",
                                          "pressure", "saturation", "damage"};
  for (int c = 0; c < 6; ++c)
    for (pp_idx i = 0; i < r->n; ++i)
      if (!isfinite(chk[c][i]))
        return pp_error_set(PP_ERR_NUMERIC, __FILE__, __LINE__, __func__,
                            "the %s at point %lld (%.4g, %.4g, %.4g m) is not finite at t = %.6g s; "
                            "nothing was written for this time",
                            chk_name[c], (long long)i, r->p->x[0][i], r->p->x[1][i],
                            r->dim == 3 ? r->p->x[2][i] : 0.0, t);
  pp_field f[5] = {{"displacement", 3, {ux, uy, uz}},
                   {"damage", 1, {r->zeta, NULL, NULL}},
                   {"pressure", 1, {pr, NULL, NULL}},
                   {"suction", 1, {su, NULL, NULL}},
                   {"saturation", 1, {sat, NULL, NULL}}};
  PP_CALL(pp_output_vtu(path, r->p, f, 5));
  if (s->output.pictures) PP_CALL(write_maps(r, t, r->nout, ux, pr));
  r->out_t[r->nout] = t;
  snprintf(r->out_name[r->nout], sizeof r->out_name[0], "%s", name);
  r->nout++;
  const char *names[PP_MAX_TIMES + 1];
  for (int k = 0; k < r->nout; ++k) names[k] = r->out_name[k];
  snprintf(path, sizeof path, "%s/fields.pvd", r->dir);
  PP_CALL(pp_output_pvd(path, r->nout, r->out_t, names));
  r->res->outputs = r->nout;
  return 0;
}

/* Record one point of the curves (after an accepted step). */
int record_curves(run *r, double t) {
  if (!r->s->output.pictures) return 0;
  if (r->ncv == r->capcv) {
    size_t cap = r->capcv ? 2 * r->capcv : 1024;
    double **a[5] = {&r->cv_t, &r->cv_r, &r->cv_d, &r->cv_w, &r->cv_c};
    for (int k = 0; k < 5; ++k) {
      double *nv = realloc(*a[k], cap * sizeof(double));
      PP_CHECK(nv != NULL, PP_ERR_NOMEM, "out of memory recording the curves");
      *a[k] = nv;
    }
    r->capcv = cap;
  }
  double re[3] = {0, 0, 0}, di[3] = {0, 0, 0}, along = 0, rr = 0, nn = 0;
  if (r->main_load >= 0 && r->solid) {
    region_reaction(r, r->main_load, re, di);
    /* project on the direction of the region's displacement (its velocity or displacement) */
    const pp_region_def *g = &r->s->regions[r->main_load];
    double dir[3] = {0, 0, 0};
    for (int a = 0; a < r->dim; ++a) {
      dir[a] = g->vel_comp[a] ? g->vel[a] : (g->disp_comp[a] ? g->disp[a] : g->traction[a]);
      nn += dir[a] * dir[a];
    }
    nn = sqrt(nn);
    for (int a = 0; a < r->dim && nn > 0; ++a) along += di[a] * dir[a] / nn, rr += re[a] * dir[a] / nn;
  }
  r->cv_t[r->ncv] = t;
  r->cv_r[r->ncv] = rr;
  r->cv_d[r->ncv] = 1e3 * along;
  r->cv_w[r->ncv] = r->water_mass;
  r->cv_c[r->ncv] = (double)r->res->cracks;
  r->ncv++;
  return 0;
}

/* Curves at the end: reaction against displacement of the loading region, water mass. */
int write_curves(run *r) {
  if (!r->s->output.pictures || r->ncv < 2) return 0;
  char path[1200];
  if (r->main_load >= 0 && r->solid) {
    pp_series sr = {r->cv_d, r->cv_r, (int)r->ncv, r->s->regions[r->main_load].name};
    snprintf(path, sizeof path, "%s/reaction.png", r->dir);
    PP_CALL(pp_picture_curves(path, &sr, 1, "reaction force against load displacement",
                              "displacement along the load (mm)", r->dim == 2 ? "reaction (N/m)" : "reaction (N)"));
  }
  if (r->fs) {
    pp_series sw = {r->cv_t, r->cv_w, (int)r->ncv, "water"};
    snprintf(path, sizeof path, "%s/water_mass.png", r->dir);
    PP_CALL(pp_picture_curves(path, &sw, 1, "water mass", "time (s)",
                              r->dim == 2 ? "water (kg/m)" : "water (kg)"));
  }
  if (cracks_on(r)) {
    pp_series sc = {r->cv_t, r->cv_c, (int)r->ncv, "cracks"};
    snprintf(path, sizeof path, "%s/cracks.png", r->dir);
    PP_CALL(pp_picture_curves(path, &sc, 1, "cracks (connected fracture points)", "time (s)",
                              "cracks"));
  }
  return 0;
}

/* Cracks from the current damage (r->zeta), into the run's result; r->work is the scratch. */
void count_cracks(run *r) {
  r->res->cracks = pp_solid_cracks(r->solid, r->zeta, r->s->mat.fracture.damage_threshold,
                                   (pp_idx *)r->work);
}

/* Record the pace: the wall clock `now` at the current time (pp_run's first call: the start). */
void pace_sample(run *r, double now) {
  pp_loop *lp = &r->lp;
  lp->pace_wall[lp->pace_at] = now, lp->pace_t[lp->pace_at] = lp->t;
  lp->pace_at = (lp->pace_at + 1) % RATE_STEPS;
  if (lp->pace_n < RATE_STEPS) ++lp->pace_n;
}

/* Wall seconds of the whole run so far, the processes before a restart included. */
double run_wall(const run *r) { return r->lp.wall_before + (pp_wtime() - r->lp.w0); }

/* The progress line, every 2 s of wall at most (not with --quiet).  Its ETA is the time left
 * at the pace of the last RATE_STEPS accepted steps, re-solves and failed tries included (the
 * run's average pace since its start hid a cracking bar's cascades behind its cheap first
 * hour: "ETA 6 s" with ten minutes left). */
void report_progress(run *r, double h, int its, double dmax) {
  pp_loop *lp = &r->lp;
  const double now = pp_wtime();
  const int oldest = lp->pace_n < RATE_STEPS ? 0 : lp->pace_at;
  const double w_old = lp->pace_wall[oldest], t_old = lp->pace_t[oldest];
  pace_sample(r, now);
  if (r->quiet || now - lp->last_report <= 2.0) return;
  const double t = lp->t, span = t - t_old;
  const double eta = span > 0 ? (now - w_old) / span * (r->s->time.end - t) : 0.0;
  fprintf(stderr, "periporo: t = %.6g s  step %lld  dt %.3g s  newton %d  broken %lld  "
                  "damage %.3f  ETA %.0f s\n",
          t, (long long)r->lp.step, h, its, (long long)(r->solid ? r->solid->nbroken : 0), dmax, eta);
  lp->last_report = now;
}
