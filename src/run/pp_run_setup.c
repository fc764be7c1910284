/*
 * pp_run_setup.c — a run set up from its scene and model: the solid (moduli, kept fluid
 * forces, protected zones, breakage), the flow stage, prescribed components and loads, the
 * initial stress, the Newton solver with its callbacks and rigid ties; and freed again.
 *
 * The mechanics problem reaches the Newton solver only through the callbacks below
 * (residual, tangent_row), which add the Newmark inertia terms when the scene asks.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/surface.h"
#include "pp_run.h"

#define GRAVITY 9.81 /* m/s² (MODEL.md constants) */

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
void apply_prescribed(run *r, double t) {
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

/* Force scale of the convergence test: a strain of 1e-6 on one point's bonds, of the softest
 * material (a stiff box must not loosen the test on a soft one). */
double force_scale(const run *r) {
  if (!r->solid) return 0.0;
  double kmin = r->solid->kappa;
  if (r->solid->kfac)
    for (pp_idx i = 0; i < r->n; ++i) kmin = fmin(kmin, pp_solid_kappa(r->solid, i));
  return 1e-6 * kmin * pow(r->p->spacing, r->dim - 1);
}

/* `discretization.surface_correction: moments`: the solid's bond weights, from the reference
 * families (surface.h). */
static int surface_weights(run *r) {
  double *w = NULL;
  PP_CALL(pp_alloc((size_t)r->b->nbonds + 1, sizeof(double), (void **)&w, "bond weights"));
  int rc = pp_surface_weights(r->p, r->b, w, NULL);
  if (rc == 0) rc = pp_solid_set_weights(r->solid, w);
  free(w);
  return rc;
}

/* material.fracture.heterogeneity: the threshold's random field (breakage.h). */
static int threshold_field(run *r) {
  const pp_scene *s = r->s;
  double *h = NULL;
  PP_CALL(pp_alloc((size_t)r->n + 1, sizeof(double), (void **)&h, "threshold field"));
  int rc = pp_breakage_field(r->p, s->mat.fracture.heterogeneity.spread,
                             s->mat.fracture.heterogeneity.correlation,
                             s->mat.fracture.heterogeneity.seed, h);
  if (rc == 0) rc = pp_solid_set_threshold(r->solid, h);
  free(h);
  return rc;
}

int run_setup(run *r) {
  const pp_scene *s = r->s;
  const size_t nd = r->nd, n = (size_t)r->n;
  if (s->physics.mechanics) {
    PP_CALL(pp_solid_create(r->p, r->b, s->mat.bulk_modulus, s->mat.shear_modulus,
                            s->physics.fracture, &r->solid));
    if (s->disc.surface_correction & PP_SURFACE_SOLID) PP_CALL(surface_weights(r));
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
  r->s_cr = s->physics.fracture ? pp_breakage_critical_stretch(s, r->dim) : INFINITY;
  r->total = s->mat.fracture.stretch == PP_STRETCH_TOTAL;
  if (r->solid->state) PP_CALL(pp_breakage_create(r->b, r->s_cr, r->total, &r->bk));
  if (r->solid->state && s->mat.fracture.heterogeneity.spread > 0) PP_CALL(threshold_field(r));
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

void run_free(run *r) {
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
  pp_breakage_destroy(&r->bk);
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
