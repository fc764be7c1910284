/*
 * pp_stepper.c — the time loop (see stepper.h).
 *
 * Layout: setup (solid, prescribed mask, loads, Newton solver) → initial output →
 * step loop { try_step (Newton, breakage, re-solves) → accept or undo and cut } → close.
 * The mechanics problem reaches the Newton solver only through the two callbacks below
 * (residual, tangent_row), which add the Newmark inertia terms when the scene asks.
 */
#define _POSIX_C_SOURCE 200809L
#include "periporo/stepper.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "periporo/error.h"
#include "periporo/flowstep.h"
#include "periporo/fluid.h"
#include "periporo/newton.h"
#include "periporo/output.h"
#include "periporo/picture.h"
#include "periporo/solid.h"
#include "pp_config.h"

#define CASCADE_CAP 100000 /* re-solves of a followed cascade */
#define ITER_MAX 100       /* fixed-stress passes per step before the step is cut */
#define ITER_TOL_PA 1e-3   /* |p − p*| below which the passes stop whatever the step's change, Pa */
#define SPLIT_ONE_FS 0.05  /* fixed_stress: one pass is enough when |p − p*| ≤ this × max |p − p_n| */
#define SPLIT_TOL_FS 1e-2  /* fixed_stress: otherwise passes until |p − p*| ≤ this × max |p − p_n| */
#define SPLIT_TOL_IT 1e-4  /* iterated: the same, tight */
#define GRAVITY 9.81       /* m/s² (MODEL.md constants) */

typedef struct {
  const pp_scene *s;
  const pp_model *m;
  const pp_points *p;
  const pp_bonds *b;
  int dim;
  pp_idx n;
  size_t nd;
  pp_solid *solid;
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
  int64_t *undo;
  size_t nundo, capundo;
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
} run;

/* Fracture on: the cracks are counted per step (history, curve, summary). */
static int cracks_on(const run *r) { return r->solid && r->solid->state; }

/* ------------------------------------------------------------------ callbacks */

static void cb_residual(void *ctx, const double *u, double *F) {
  run *r = ctx;
  pp_solid_force(r->solid, u, F);
  const int dim = r->dim;
  const double dt = r->dt;
  for (pp_idx i = 0; i < r->n; ++i)
    for (int a = 0; a < dim; ++a) {
      size_t k = (size_t)i * dim + a;
      double Fi = r->p->vol[i] * F[k] + r->fext[k];
      if (r->dyn) { /* − M a_{n+1}(u) */
        double acc = 4.0 / (dt * dt) * (u[k] - r->un[k] - dt * r->vn[k]) - r->an[k];
        Fi -= r->mass[i] * acc;
      }
      F[k] = Fi;
    }
}

static void cb_prepare(void *ctx) { pp_solid_prepare_tangent(((run *)ctx)->solid); }

static void cb_tangent_row(void *ctx, pp_idx i, const pp_idx *rank, int32_t *pos, double *blocks) {
  run *r = ctx;
  pp_solid_tangent_row(r->solid, &r->pattern, i, rank, pos, blocks);
  if (r->dyn) {
    double *B = blocks + (size_t)r->diag_at[i] * (size_t)(r->dim * r->dim);
    for (int a = 0; a < r->dim; ++a) B[a * r->dim + a] += 4.0 * r->mass[i] / (r->dt * r->dt);
  }
}

/* ------------------------------------------------------------------ setup */

/* Prescribed components at time t. */
static void apply_prescribed(run *r, double t) {
  const pp_scene *s = r->s;
  for (pp_idx i = 0; i < r->n; ++i) {
    uint32_t mask = r->p->regions[i];
    if (!mask) continue;
    for (int g = 0; g < s->nregions; ++g) {
      if (!(mask >> g & 1u)) continue;
      const pp_region_def *reg = &s->regions[g];
      for (int a = 0; a < r->dim; ++a) {
        if (reg->disp_comp[a]) r->u[(size_t)i * r->dim + a] = reg->disp[a];
        if (reg->vel_comp[a]) r->u[(size_t)i * r->dim + a] = reg->vel[a] * t;
      }
    }
  }
}

/* Initial constant stress q_i: p'_0 + S_r(s0) s0 on porous points (pore water frozen). */
static int setup_q(run *r) {
  const pp_scene *s = r->s;
  double *q = r->work;
  pp_retention ret = {s->mat.retention.n, s->mat.retention.m, s->mat.retention.air_entry,
                      s->mat.retention.residual, s->mat.retention.maximum};
  double sr0 = s->mat.retention.n > 1 && s->mat.retention.air_entry > 0
                   ? pp_fluid_saturation(&ret, -s->init.suction)
                   : 1.0;
  double phi = s->mat.porosity, rhow = s->mat.water_density;
  r->water_mass = 0;
  r->sr0 = sr0;
  for (pp_idx i = 0; i < r->n; ++i) {
    int por = (r->p->flags[i] & PP_PT_POROUS) != 0;
    q[i] = por ? s->init.effective_stress + sr0 * s->init.suction : 0.0;
    if (por) r->water_mass += rhow * phi * sr0 * r->p->vol[i];
  }
  if (r->fs) { /* coupled: the initial q from the initial pressures; water from the flow stage */
    pp_flowstep_initial_q(r->fs, q);
    r->water_mass = pp_flowstep_get_stats(r->fs).water_mass;
  }
  if (r->solid) pp_solid_set_q(r->solid, q);
  return 0;
}

/* Body forces (gravity) and tractions as point forces (N). */
static int setup_loads(run *r) {
  const pp_scene *s = r->s;
  const double h = r->p->spacing;
  memset(r->fext, 0, r->nd * sizeof(double));
  for (pp_idx i = 0; i < r->n; ++i) {
    /* mixture density (1 − φ) ρ_s + S_r φ ρ_w; mould points carry no water */
    const int por = (r->p->flags[i] & PP_PT_POROUS) != 0;
    const double rho = (1 - s->mat.porosity) * s->mat.density +
                       (por ? r->sr0 * s->mat.porosity * s->mat.water_density : 0.0);
    if (s->physics.gravity) r->fext[(size_t)i * r->dim + (r->dim - 1)] -= rho * GRAVITY * r->p->vol[i];
    if (r->mass) r->mass[i] = rho * r->p->vol[i];
  }
  for (int g = 0; g < s->nregions; ++g) {
    const pp_region_def *reg = &s->regions[g];
    if (!(reg->has & PP_BC_TRACTION)) continue;
    if (reg->face == PP_FACE_NONE)
      return pp_scene_error_at(reg->src, "a traction on region '%s' needs a face (face: x+, ...) "
                                         "to give it an area", reg->name);
    const double area = pow(h, r->dim - 1); /* face area per point of the outer layer */
    for (pp_idx i = 0; i < r->n; ++i)
      if (r->p->regions[i] >> g & 1u)
        for (int a = 0; a < r->dim; ++a) {
          r->fext[(size_t)i * r->dim + a] += reg->traction[a] * area;
          r->traction_force[(size_t)i * r->dim + a] += reg->traction[a] * area;
        }
  }
  return 0;
}

/* Critical stretch: given, or from G0 with the LPS relations of MODEL.md. */
static double critical_stretch(const run *r) {
  const pp_scene *s = r->s;
  if (s->mat.fracture.critical_stretch > 0) return s->mat.fracture.critical_stretch;
  const double G0 = s->mat.fracture.fracture_energy, mu = s->mat.shear_modulus;
  const double K = s->mat.bulk_modulus, delta = s->disc.horizon_ratio * s->disc.spacing;
  const double pi = 3.14159265358979323846;
  if (r->dim == 3) return sqrt(G0 / ((3 * mu + pow(0.75, 4) * (K - 5 * mu / 3)) * delta));
  const double kap = K + mu / 3;
  return sqrt(G0 / ((6 * mu / pi + 16 / (9 * pi * pi) * (kap - 2 * mu)) * delta));
}

/* Rigid regions (`rigid: [~, true]`): one Newton tie per region and component (newton.h).
 * A tie's points must hang together through the tangent's couplings, and a point component
 * may belong to one rigid region only; both are scene errors located at the region. */
static int setup_ties(run *r) {
  const pp_scene *s = r->s;
  const int dim = r->dim;
  int64_t total = 0;
  for (int g = 0; g < s->nregions; ++g) {
    if (!(s->regions[g].has & PP_BC_RIGID)) continue;
    int64_t cnt = 0;
    for (pp_idx i = 0; i < r->n; ++i) cnt += r->p->regions[i] >> g & 1u;
    for (int a = 0; a < dim; ++a) total += s->regions[g].rigid_comp[a] ? cnt : 0;
  }
  if (total == 0) return 0;
  pp_newton_tie ties[PP_MAX_ITEMS * 3];
  int nt = 0, rc = 0;
  int64_t at = 0;
  pp_idx *pts = NULL;
  int32_t *owner = (int32_t *)r->work; /* nd ints fit in the 6 n doubles of work */
  PP_TRY(rc, pp_alloc((size_t)total, sizeof(pp_idx), (void **)&pts, "rigid regions"));
  for (size_t k = 0; k < r->nd; ++k) owner[k] = -1;
  for (int g = 0; g < s->nregions; ++g) {
    const pp_region_def *reg = &s->regions[g];
    for (int a = 0; a < dim && (reg->has & PP_BC_RIGID); ++a) {
      if (!reg->rigid_comp[a]) continue;
      const int64_t start = at;
      for (pp_idx i = 0; i < r->n; ++i) {
        if (!(r->p->regions[i] >> g & 1u)) continue;
        const size_t k = (size_t)i * dim + a;
        if (owner[k] >= 0) {
          rc = pp_scene_error_at(reg->src,
                                 "regions '%s' and '%s' are both rigid in %c and share points; "
                                 "merge them into one region",
                                 s->regions[owner[k]].name, reg->name, "xyz"[a]);
          goto fail;
        }
        owner[k] = g;
        pts[at++] = i;
      }
      const int64_t pieces = pp_newton_tie_pieces(&r->pattern, pts + start, at - start);
      if (pieces < 0) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory for the rigid regions");
      if (pieces > 1) {
        rc = pp_scene_error_at(reg->src,
                               "region '%s' is rigid in %c but its points fall into %lld pieces "
                               "more than two horizons apart; select one connected set of points "
                               "(e.g. a face), or one region per piece",
                               reg->name, "xyz"[a], (long long)pieces);
        goto fail;
      }
      ties[nt++] = (pp_newton_tie){a, at - start, pts + start};
    }
  }
  PP_TRY(rc, pp_newton_set_ties(r->nw, ties, nt));
fail:
  free(pts);
  return rc;
}

/* ------------------------------------------------------------------ support, holding */

static pp_idx find(pp_idx *par, pp_idx x) {
  while (par[x] != x) {
    par[x] = par[par[x]];
    x = par[x];
  }
  return x;
}

/* Hold every point of a connected piece (intact bonds) that has no prescribed component.
 * Returns the number of points held now; *unsupported counts pieces of ≥ 2 points. */
static int64_t update_support(run *r, int64_t *unsupported) {
  pp_idx *par = (pp_idx *)r->work; /* n ints fit in n doubles */
  uint8_t *sup = (uint8_t *)(par + r->n);
  const pp_bonds *b = r->b;
  for (pp_idx i = 0; i < r->n; ++i) par[i] = i;
  for (pp_idx i = 0; i < r->n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (b->j[k] < i || (r->solid->state && (r->solid->state[k] & PP_BOND_BROKEN))) continue;
      pp_idx x = find(par, i), y = find(par, b->j[k]);
      if (x != y) par[x > y ? x : y] = x < y ? x : y;
    }
  memset(sup, 0, (size_t)r->n);
  for (pp_idx i = 0; i < r->n; ++i)
    for (int a = 0; a < r->dim; ++a)
      if (r->presc[(size_t)i * r->dim + a]) sup[find(par, i)] = 1;
  int64_t held = 0, pieces = 0;
  for (pp_idx i = 0; i < r->n; ++i) {
    pp_idx root = find(par, i);
    int hold = !sup[root] && !r->dyn;
    if (hold && root == i && pp_solid_intact(r->solid, i) > 0) pieces++;
    if (hold != pp_newton_is_held(r->nw, i)) {
      pp_newton_hold(r->nw, i, hold);
      held += hold;
    }
  }
  if (unsupported) *unsupported = pieces;
  return held;
}

/* ------------------------------------------------------------------ output */

static void region_reaction(const run *r, int g, double *react, double *disp);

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

/* Curves at the end: reaction against displacement of the loading region, water mass. */
static int write_curves(run *r) {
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

/* Record one point of the curves (after an accepted step). */
static int record_curves(run *r, double t) {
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

static int write_fields(run *r, double t) {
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

/* Probe samples: every probe point, or `points` equally spaced points of a probe line, each
 * read at its nearest lattice point (the sample's own coordinates are written too). */
static int open_probes(run *r, int fresh) {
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

static int write_probes(run *r, double t) {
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

static int open_history(run *r) {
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

static int write_history(run *r, int64_t step, double t, double dt, int its, int resolves,
                         int64_t broken, double dmax, double wall) {
  fprintf(r->hist, "%lld,%.17g,%.17g,%d,%d,%d,%lld,%.17g,%.17g,%.6f", (long long)step, t, dt, its,
          r->flow_its, resolves, (long long)broken, dmax, r->water_mass, wall);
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

/* ------------------------------------------------------------------ adaptive steps */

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

/* ------------------------------------------------------------------ one step */

/* Undo the bonds broken during the step being cut. */
static void undo_breaks(run *r) {
  if (!r->solid) return;
  for (size_t k = 0; k < r->nundo; ++k) r->solid->state[r->undo[k]] &= (uint8_t)~PP_BOND_BROKEN;
  r->solid->nbroken -= (int64_t)r->nundo;
  if (r->nundo) pp_newton_invalidate(r->nw);
  r->nundo = 0;
}

/* Break bonds over the limit and remember them for an undo; returns how many broke. */
static int64_t break_bonds(run *r) {
  if (!r->solid || !r->solid->state) return 0;
  const pp_bonds *b = r->b;
  /* snapshot broken bits of candidates: record the bonds that flip */
  int64_t nb = 0;
  for (pp_idx i = 0; i < r->n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (b->j[k] < i || r->solid->state[k]) continue;
      if (pp_solid_stretch(r->solid, r->u, i, k, r->total) < r->s_cr) continue;
      if (r->nundo + 2 > r->capundo) {
        size_t cap = r->capundo ? 2 * r->capundo : 4096;
        int64_t *nu = realloc(r->undo, cap * sizeof *nu);
        if (!nu) return -1;
        r->undo = nu;
        r->capundo = cap;
      }
      r->solid->state[k] |= PP_BOND_BROKEN;
      r->solid->state[b->mirror[k]] |= PP_BOND_BROKEN;
      r->undo[r->nundo++] = k;
      r->undo[r->nundo++] = b->mirror[k];
      nb += 2;
    }
  r->solid->nbroken += nb;
  if (nb) { /* only the rows around the broken bonds change */
    pp_idx *pts = (pp_idx *)r->work;
    uint8_t *seen = (uint8_t *)(pts + r->n);
    memset(seen, 0, (size_t)r->n);
    int64_t np = 0;
    for (size_t q = r->nundo - (size_t)nb; q < r->nundo; ++q) {
      const int64_t k = r->undo[q];
      /* owner of bond k: the row whose range holds it */
      int64_t lo = 0, hi = r->n;
      while (hi - lo > 1) {
        int64_t mid = (lo + hi) / 2;
        if (b->ptr[mid] <= k) lo = mid;
        else hi = mid;
      }
      const pp_idx ends[2] = {(pp_idx)lo, b->j[k]};
      for (int e = 0; e < 2; ++e) {
        const pp_idx a = ends[e];
        if (!seen[a]) seen[a] = 1, pts[np++] = a;
        for (int64_t m = b->ptr[a]; m < b->ptr[a + 1]; ++m)
          if (!seen[b->j[m]]) seen[b->j[m]] = 1, pts[np++] = b->j[m];
      }
    }
    pp_newton_invalidate_points(r->nw, pts, np);
  }
  return nb;
}

/* Force scale of the convergence test: a strain of 1e-6 on one point's bonds, of the softest
 * material (a stiff box must not loosen the test on a soft one). */
static double force_scale(const run *r) {
  if (!r->solid) return 0.0;
  double kmin = r->solid->kappa;
  if (r->solid->kfac)
    for (pp_idx i = 0; i < r->n; ++i) kmin = fmin(kmin, pp_solid_kappa(r->solid, i));
  return 1e-6 * kmin * pow(r->p->spacing, r->dim - 1);
}

/* Cracks from the current damage (r->zeta), into the run's result; r->work is the scratch. */
static void count_cracks(run *r) {
  r->res->cracks = pp_solid_cracks(r->solid, r->zeta, r->s->mat.fracture.damage_threshold,
                                   (pp_idx *)r->work);
}

/* Try the step to t; on failure leave everything as it was (caller restores u). */
static int try_step(run *r, double t, double fscale, int follow_cascade, int *its, int *resolves,
                    int64_t *broken) {
  *its = *resolves = 0;
  *broken = 0;
  r->nundo = 0;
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
    const double rtol = r->s->solver.tolerance;
    const double loose_tol = fmax(rtol, r->s->solver.cascade_tolerance);
    for (int loose = 0; r->solid;) {
      pp_newton_set_tolerance(r->nw, loose ? loose_tol : rtol);
      int rc = pp_newton_solve(r->nw, r->u, fscale);
      *its += pp_newton_get_stats(r->nw).iterations;
      if (rc < 0) return rc;
      int64_t nb = break_bonds(r);
      PP_CHECK(nb >= 0, PP_ERR_NOMEM, "out of memory recording broken bonds");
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

/* ------------------------------------------------------------------ checkpoints */

/* The run's scalars a checkpoint carries under the same name (the loop's own are set by
 * LOOP_STATE in pp_run; counts of arrays are below). */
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
 * changed; and solver.factor_precision, which moves the answer within the solver's tolerance
 * only: its entry is cut from the text hashed).  `steps` gets the step controls. */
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
  static const char fkey[] = ",\"factor_precision\":\"";
  char *fp = strstr(json, fkey);
  if (fp) {
    const char *end = strchr(fp + sizeof fkey - 1, '"'); /* the closing quote of the value */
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
static int write_checkpoint(run *r, ck_run *cr, int exact) {
  const double t0 = pp_wtime();
  char fp[1024], steps[400], path[1200];
  PP_CALL(fingerprint(r, fp, sizeof fp, steps, sizeof steps));
  RUN_SCALARS(TO_CK)
  cr->newmark_dt = r->dt;
  cr->ncv = (int64_t)r->ncv;
  cr->nout = r->nout;
  cr->nbroken = r->solid ? r->solid->nbroken : 0;
  cr->exact = exact;
  cr->hist_bytes = r->hist ? ftell(r->hist) : 0;
  cr->probe_bytes = r->probes ? ftell(r->probes) : 0;
  pp_run_result res = *r->res;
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
static int restore_checkpoint(run *r, const pp_checkpoint *ck, ck_run *cr) {
  char fp[1024], steps[400];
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
                        "controls and solver.factor_precision may change)",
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
  return 0;
}

/* ------------------------------------------------------------------ the run */

static void run_free(run *r) {
  pp_newton_destroy(&r->nw);
  pp_flowstep_destroy(&r->fs);
  pp_csr_free(&r->pattern);
  pp_solid_destroy(&r->solid);
  free(r->presc);
  free(r->u);
  free(r->u_save);
  free(r->u_prev);
  free(r->fext);
  free(r->traction_force);
  free(r->zeta);
  free(r->work);
  free(r->mass);
  free(r->un);
  free(r->vn);
  free(r->an);
  free(r->v);
  free(r->a);
  free(r->diag_at);
  free(r->undo);
  free(r->out_t);
  free(r->out_name);
  if (r->hist) fclose(r->hist);
  if (r->probes) fclose(r->probes);
  free(r->probe_pt);
  free(r->porous_mask);
  free(r->cv_t);
  free(r->cv_r);
  free(r->cv_d);
  free(r->cv_w);
  free(r->cv_c);
}

static int setup(run *r) {
  const pp_scene *s = r->s;
  const size_t nd = r->nd, n = (size_t)r->n;
  if (s->physics.mechanics) {
    PP_CALL(pp_solid_create(r->p, r->b, s->mat.bulk_modulus, s->mat.shear_modulus,
                            s->physics.fracture, &r->solid));
    int scaled = 0;
    for (int k = 0; k < s->nboxes; ++k) scaled |= s->boxes[k].stiffness_factor != 1.0;
    if (scaled) { /* only then: a uniform body keeps no factors */
      double *f = NULL;
      PP_CALL(pp_alloc(n, sizeof(double), (void **)&f, "modulus factors"));
      for (pp_idx i = 0; i < r->n; ++i) f[i] = s->boxes[r->p->box[i]].stiffness_factor;
      int rc = pp_solid_scale_moduli(r->solid, f);
      free(f);
      PP_CALL(rc);
    }
    if (s->mat.fracture.keep_broken_fluid_force) { /* the paper's literal text (MODEL.md) */
      double *p0 = NULL;
      PP_CALL(pp_alloc(n, sizeof(double), (void **)&p0, "initial effective stress"));
      for (pp_idx i = 0; i < r->n; ++i)
        p0[i] = (r->p->flags[i] & PP_PT_POROUS) ? s->init.effective_stress : 0.0;
      int rc = pp_solid_keep_fluid_force(r->solid, p0);
      free(p0);
      PP_CALL(rc);
    }
  }
  if (s->physics.flow) {
    PP_CALL(pp_alloc(n, 1, (void **)&r->porous_mask, "porous mask"));
    for (pp_idx i = 0; i < r->n; ++i) r->porous_mask[i] = (r->p->flags[i] & PP_PT_POROUS) != 0;
    PP_CALL(pp_flowstep_create(s, r->p, r->b, r->solid ? r->solid->kappa : 0.0,
                               r->solid ? r->solid->kfac : NULL, &r->fs));
    if (r->solid) {
      r->solid->qhook = pp_flowstep_q;
      r->solid->qctx = r->fs;
    }
  }
  PP_CALL(pp_alloc(nd, 1, (void **)&r->presc, "prescribed mask"));
  PP_CALL(pp_alloc(nd, sizeof(double), (void **)&r->u, "displacements"));
  PP_CALL(pp_alloc(nd, sizeof(double), (void **)&r->u_save, "displacements"));
  PP_CALL(pp_alloc(nd, sizeof(double), (void **)&r->u_prev, "displacements"));
  PP_CALL(pp_alloc(nd, sizeof(double), (void **)&r->fext, "loads"));
  PP_CALL(pp_alloc(nd, sizeof(double), (void **)&r->traction_force, "loads"));
  PP_CALL(pp_alloc(n, sizeof(double), (void **)&r->zeta, "damage"));
  PP_CALL(pp_alloc(6 * n + 8, sizeof(double), (void **)&r->work, "scratch"));
  PP_CALL(pp_alloc(PP_MAX_TIMES + 2, sizeof(double), (void **)&r->out_t, "output times"));
  PP_CALL(pp_alloc(PP_MAX_TIMES + 2, 32, (void **)&r->out_name, "output names"));
  r->dyn = s->physics.dynamics;
  if (r->dyn) {
    PP_CALL(pp_alloc(n, sizeof(double), (void **)&r->mass, "masses"));
    double **vecs[5] = {&r->un, &r->vn, &r->an, &r->v, &r->a};
    for (int k = 0; k < 5; ++k) PP_CALL(pp_alloc(nd, sizeof(double), (void **)vecs[k], "Newmark state"));
  }
  /* prescribed components, loaded regions */
  r->main_load = -1;
  for (int g = 0; g < s->nregions; ++g) {
    const pp_region_def *reg = &s->regions[g];
    if (!(reg->has & (PP_BC_DISPLACEMENT | PP_BC_VELOCITY | PP_BC_TRACTION))) continue;
    r->loaded[r->nloaded++] = g;
    int moving = 0;
    for (int a = 0; a < r->dim; ++a)
      moving |= (reg->vel_comp[a] && reg->vel[a] != 0) || (reg->disp_comp[a] && reg->disp[a] != 0) ||
              ((reg->has & PP_BC_TRACTION) && reg->traction[a] != 0);
    if (moving && r->main_load < 0) r->main_load = g;
    for (int a = 0; a < r->dim; ++a) r->ramp |= reg->vel_comp[a] && reg->vel[a] != 0;
    for (pp_idx i = 0; i < r->n; ++i)
      if (r->p->regions[i] >> g & 1u)
        for (int a = 0; a < r->dim; ++a)
          if (reg->comp[a]) r->presc[(size_t)i * r->dim + a] = 1;
  }
  if (r->main_load < 0 && r->nloaded > 0) r->main_load = r->loaded[0];
  PP_CALL(setup_q(r));
  PP_CALL(setup_loads(r));
  if (!r->solid) return 0; /* flow only: a rigid skeleton */
  /* unbreakable zones */
  if (r->solid->state) {
    uint8_t *mask = (uint8_t *)r->work;
    for (int g = 0; g < s->nregions; ++g) {
      if (s->regions[g].unbreakable <= 0) continue;
      for (pp_idx i = 0; i < r->n; ++i) mask[i] = (uint8_t)(r->p->regions[i] >> g & 1u);
      pp_solid_protect(r->solid, mask, s->regions[g].unbreakable);
    }
  }
  r->s_cr = s->physics.fracture ? critical_stretch(r) : INFINITY;
  r->total = s->mat.fracture.stretch == PP_STRETCH_TOTAL;
  /* the tangent and its solver */
  PP_CALL(pp_solid_pattern(r->solid, &r->pattern));
  if (r->dyn) {
    PP_CALL(pp_alloc(n, sizeof(int32_t), (void **)&r->diag_at, "diagonal positions"));
    for (pp_idx i = 0; i < r->n; ++i)
      for (int64_t e = r->pattern.ptr[i]; e < r->pattern.ptr[i + 1]; ++e)
        if (r->pattern.col[e] == i) r->diag_at[i] = (int32_t)(e - r->pattern.ptr[i]);
  }
  pp_newton_problem prob = {r, r->dim, r->n, &r->pattern, cb_residual, cb_prepare, cb_tangent_row};
  /* with flow the undrained stiffening makes the tangent depend on u (and on the step) */
  /* absolute floor: a residual below the force of a 1e-9 strain on one point's bonds is
   * converged whatever the first residual was (a step whose load changed by a few Pa would
   * otherwise ask for round-off; what is left is a lag, not a drift: the next step's Newton
   * starts from the exact residual, this one's remainder included) */
  pp_newton_opts opts = {s->solver.tolerance, 1e-3 * force_scale(r), s->solver.max_iterations,
                         s->solver.reuse_factor, s->solver.pcg_max_iterations, r->fs != NULL,
                         s->physics.fracture, s->solver.factor_single};
  PP_CALL(pp_newton_create(&prob, r->presc, &opts, &r->nw));
  PP_CALL(setup_ties(r)); /* rigid regions: before any hold changes the tangent */
  int64_t pieces = 0, held = update_support(r, &pieces);
  PP_CHECK(held < r->n || r->n == 0, PP_ERR_INPUT,
           "%s: the body has no displacement constraint; add a boundary region with displacement "
           "or velocity (or set physics.dynamics)", s->path);
  r->res->held_points += held;
  if (held > 0 && !r->quiet)
    fprintf(stderr, "periporo: %lld point(s) in %lld piece(s) without any displacement constraint "
                    "are held in place\n", (long long)held, (long long)pieces);
  return 0;
}

int pp_run(const pp_scene *s, const pp_model *m, const char *dir, const pp_run_opts *opts,
           pp_run_result *res) {
  run R;
  memset(&R, 0, sizeof R);
  memset(res, 0, sizeof *res);
  run *r = &R;
  r->s = s;
  r->m = m;
  r->p = m->points;
  r->b = m->bonds;
  r->dim = s->dim;
  r->n = m->points->n;
  r->nd = (size_t)r->n * (size_t)r->dim;
  r->res = res;
  r->dt = s->time.step;
  snprintf(r->dir, sizeof r->dir, "%s", dir);
  const double w0 = pp_wtime();
  double t = 0;
  int rc = 0;
  r->quiet = opts && opts->quiet;
  PP_TRY(rc, setup(r));
  /* the scene's model is valid: only now touch the output folder */
  PP_TRY(rc, pp_output_mkdir(r->dir));
  res->started = 1;
  const pp_checkpoint *ck = opts ? opts->restart : NULL;
  double dt = s->time.step, last_report = pp_wtime(), last_ckpt = pp_wtime();
  int next_out = 0, cuts = 0, cascade_cuts = 0;
  int64_t step = 0, ck_step = -1;
  ck_run cr;
  memset(&cr, 0, sizeof cr);
  if (ck) { /* continue: the state, the loop and the files as the checkpoint left them */
    PP_TRY(rc, restore_checkpoint(r, ck, &cr));
    PP_TRY(rc, open_probes(r, 0));
    res->started = 1;
    res->restarted = 1;
    t = cr.t;
    dt = cr.dt;
    step = cr.step;
    next_out = 0; /* the loop skips the times already passed (output.times may differ) */
    cuts = cr.cuts;
    cascade_cuts = cr.cascade_cuts;
    ck_step = step;
    if (r->steps_changed) { /* the next step obeys this run's controls */
      if (s->time.adaptive) {
        dt = fmin(s->time.max_step, fmax(dt, s->time.min_step));
      } else {
        dt = s->time.step;
        cuts = 0;
      }
    }
    if (!r->quiet)
      fprintf(stderr, "periporo: continuing from %s/checkpoint.bin at t = %.6g s, step %lld%s\n",
              r->dir, t, (long long)step,
              r->steps_changed ? " (with other step controls: the rest of the run follows them)"
              : cr.exact       ? ""
                               : " (taken between sync points: the rest of the run matches an "
                                 "uninterrupted one to the solver tolerance, not bitwise)");
  } else {
    PP_TRY(rc, open_history(r));
    PP_TRY(rc, open_probes(r, 1));
    double t0 = pp_wtime();
    PP_TRY(rc, write_fields(r, 0.0));
    PP_TRY(rc, write_probes(r, 0.0));
    res->wall_output += pp_wtime() - t0;
    if (cracks_on(r)) { /* pre-cracks count from the start */
      pp_solid_damage(r->solid, r->zeta);
      count_cracks(r);
    }
  }
  const double fscale = force_scale(r);
  const double tiny = 1e-9 * s->time.step;
  const int debug_steps = getenv("PERIPORO_DEBUG_STEPS") != NULL; /* say why steps are cut */
#define LOOP_STATE()                                                                     \
  (cr.t = t, cr.dt = dt, cr.step = step, cr.next_out = next_out, cr.cuts = cuts,        \
   cr.cascade_cuts = cascade_cuts)
  while (t < s->time.end - tiny && (!opts || !opts->max_steps || step < opts->max_steps)) {
    while (next_out < s->output.ntimes && s->output.times[next_out] <= t + tiny) ++next_out;
    double target = fmin(t + dt, s->time.end);
    int shortened = target < t + dt; /* the end (or below: an output time) cuts the step */
    if (next_out < s->output.ntimes && s->output.times[next_out] < target + tiny) {
      shortened |= s->output.times[next_out] < target;
      target = s->output.times[next_out];
    }
    double h = target - t;
    memcpy(r->u_save, r->u, r->nd * sizeof(double));
    if (r->dyn) {
      if (h != r->dt) pp_newton_invalidate(r->nw);
      r->dt = h;
      memcpy(r->un, r->u, r->nd * sizeof(double));
      memcpy(r->vn, r->v, r->nd * sizeof(double));
      memcpy(r->an, r->a, r->nd * sizeof(double));
    }
    int its = 0, resolves = 0;
    int64_t broken = 0;
    /* a cascade that survives two halvings is a snap-back: follow it rather than keep
     * halving (each try re-solves max_resolves times before it is cut).  So is one in a step
     * that halving would take below min_step, the time resolution the scene asks for (the
     * bar at 2 mm: halvings to 0.42 s delayed a snap-back of 20,000 bonds by 7 s, after
     * failed tries that cost a quarter of an hour) */
    int follow =
        cuts >= s->solver.max_cuts || cascade_cuts >= 2 || 0.5 * h < s->time.min_step;
    r->cascade = 0;
    rc = try_step(r, target, fscale, follow, &its, &resolves, &broken);
    res->newton_iterations += its;
    if (rc < 0) {
      /* undo and cut */
      memcpy(r->u, r->u_save, r->nd * sizeof(double));
      undo_breaks(r);
      if (r->solid) update_support(r, NULL);
      if (r->fs) pp_flowstep_undo(r->fs);
      if (cuts >= s->solver.max_cuts) {
        rc = pp_error_trace(rc, __FILE__, __LINE__, __func__);
        char msg[2048], why[1500];
        snprintf(why, sizeof why, "%s", pp_error_message());
        /* the last accepted state is kept for a look (and a restart with other settings) */
        LOOP_STATE();
        int wrc = write_checkpoint(r, &cr, 0);
        snprintf(msg, sizeof msg, "step %lld at t = %.6g s (dt = %.3g s) failed after %d cuts: %s; %s",
                 (long long)step + 1, target, h, cuts, why,
                 wrc == 0 ? "the last accepted step is in checkpoint.bin"
                          : "no checkpoint could be written");
        rc = pp_error_set(rc, __FILE__, __LINE__, __func__, "%s", msg);
        goto fail;
      }
      if (debug_steps)
        fprintf(stderr, "periporo: step to t = %.9g s (dt = %.3g s) cut: %s\n", target, h,
                pp_error_message());
      pp_error_clear();
      cascade_cuts = r->cascade ? cascade_cuts + 1 : 0;
      dt = 0.5 * h;
      ++cuts;
      res->cuts++;
      continue;
    }
    if (follow && resolves > s->solver.max_resolves) {
      res->snapbacks++;
      if (!opts || !opts->quiet)
        fprintf(stderr, "periporo: snap-back at t = %.6g s: %d re-solves, %lld bonds broke\n",
                target, resolves, (long long)broken);
    }
    if (r->dyn) { /* Newmark update of a, v */
      for (size_t k = 0; k < r->nd; ++k) {
        r->a[k] = 4.0 / (h * h) * (r->u[k] - r->un[k] - h * r->vn[k]) - r->an[k];
        r->v[k] = r->vn[k] + 0.5 * h * (r->an[k] + r->a[k]);
      }
    }
    /* accept.  The halvings count towards a snap-back until a step breaks bonds or is back at
     * its size: the shorter steps accepted on the way (none breaks a bond) must not restart
     * the count, or each buys another max_resolves of re-solves (the wing crack at 2 mm made
     * four failed tries of 51 before its 67-re-solve snap-back) */
    if (broken > 0 || cuts == 0) cascade_cuts = 0;
    pp_idx dp_at = -1;
    if (r->solid) pp_solid_damage(r->solid, r->zeta);
    const double dprel = r->fs ? pp_flowstep_change(r->fs, r->solid ? r->zeta : NULL, &dp_at) : 0.0;
    if (debug_steps && dp_at >= 0) {
      const pp_flowstep_stats fs = pp_flowstep_get_stats(r->fs);
      fprintf(stderr,
              "periporo: step %lld: pressure change %.3g at point %lld, %d passes, flow %lld "
              "iterations, %lld Krylov in all\n",
              (long long)step + 1, dprel, (long long)dp_at, r->passes,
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
    t = target;
    r->t_now = t;
    ++step;
    res->steps = step;
    res->resolves += resolves;
    res->bonds_broken += broken;
    if (r->solid) pp_solid_damage(r->solid, r->zeta);
    double dmax = 0;
    for (pp_idx i = 0; i < r->n; ++i) dmax = fmax(dmax, r->zeta[i]);
    res->damage_max = dmax;
    if (cracks_on(r) && broken > 0) count_cracks(r);
    PP_TRY(rc, write_history(r, step, t, h, its, resolves, broken, dmax, pp_wtime() - w0));
    PP_TRY(rc, record_curves(r, t));
    if (next_out < s->output.ntimes && fabs(s->output.times[next_out] - t) <= tiny) {
      double t0 = pp_wtime();
      PP_TRY(rc, write_fields(r, t));
      PP_TRY(rc, write_probes(r, t));
      res->wall_output += pp_wtime() - t0;
      ++next_out;
    }
    if (s->time.adaptive) {
      dt = next_step(r, h, dt, shortened, broken, dprel);
      if (cuts > 0) --cuts;
    } else if (cuts > 0) { /* grow back towards the scene's step */
      dt = fmin(2 * dt, s->time.step);
      if (dt >= s->time.step) cuts = 0;
      else --cuts;
    }
    /* checkpoints: every checkpoint_every steps (sync points: exact restarts), every
     * checkpoint_interval of wall time, and on request (a signal) before stopping */
    {
      const int every = s->output.checkpoint_every > 0 && step % s->output.checkpoint_every == 0;
      const int clock = s->output.checkpoint_interval > 0 &&
                        pp_wtime() - last_ckpt >= s->output.checkpoint_interval;
      const int stop = opts && opts->stop && *opts->stop;
      if (every || clock || stop) {
        LOOP_STATE();
        PP_TRY(rc, write_checkpoint(r, &cr, every));
        last_ckpt = pp_wtime();
        ck_step = step;
      }
      if (stop && t < s->time.end - tiny) {
        rc = pp_error_set(PP_ERR_INTERRUPTED, __FILE__, __LINE__, __func__,
                          "stopped on request at t = %.6g s after step %lld; the checkpoint is "
                          "%s/checkpoint.bin: continue with 'periporo run SCENE --restart %s'",
                          t, (long long)step, r->dir, r->dir);
        goto fail;
      }
    }
    double now = pp_wtime();
    if ((!opts || !opts->quiet) && now - last_report > 2.0) {
      double eta = (now - w0) / t * (s->time.end - t);
      fprintf(stderr, "periporo: t = %.6g s  step %lld  dt %.3g s  newton %d  broken %lld  "
                      "damage %.3f  ETA %.0f s\n",
              t, (long long)step, h, its, (long long)(r->solid ? r->solid->nbroken : 0), dmax, eta);
      last_report = now;
    }
  }
  res->t_end = t;
  {
    double t0 = pp_wtime();
    PP_TRY(rc, write_curves(r));
    res->wall_output += pp_wtime() - t0;
  }
  /* the end state (a restart with a later time.end extends the run), unless the last
   * checkpoint already holds it */
  if (ck_step != step || step == 0) {
    LOOP_STATE();
    PP_TRY(rc, write_checkpoint(r, &cr, 0));
  }
#undef LOOP_STATE
fail:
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
  res->t_end = t;
  if (r->fs) {
    pp_flowstep_stats fst = pp_flowstep_get_stats(r->fs);
    res->water_mass = fst.water_mass;
    res->water_balance = fst.water_mass - fst.water_mass0 - fst.boundary_water;
    res->boundary_water = fst.boundary_water;
    res->flow_factorisations = fst.factorisations;
    res->wall_flow = fst.t_solve;
  }
  res->wall_total = pp_wtime() - w0;
  run_free(r);
  return rc;
}
