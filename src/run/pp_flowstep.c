/*
 * pp_flowstep.c — predictor and stage 2 of the fractional step (see flowstep.h).
 *
 * Arrays are per point (length n); the stage-2 unknowns are the free porous points, numbered
 * in point order (`dof`).  Points whose suction reached the evaporation limit stay unknowns
 * of the matrix but are held (identity rows), so the pattern and its analysis never change.
 */
#include "periporo/flowstep.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/cholesky.h"
#include "periporo/error.h"
#include "periporo/surface.h"

#define PICARD_MAX 60      /* stage-2 iterations before the step is cut */
#define PICARD_RTOL 1e-12  /* Σ|R| relative to the pore volume (m³ of water per step) */
#define BOUND_FACTOR 1e3   /* |p| beyond this many pressure scales of the scene: unstable */
#define STRAIN_REF 1e-3    /* volumetric strain behind the mechanical pressure scale */
#define GRAVITY 9.81       /* m/s² */
#define KRYLOV_M 30        /* GMRES basis (no restart: a failed GMRES falls back to Picard) */
#define KRYLOV_RTOL 1e-6   /* inexact Newton: ‖J δ + R‖ ≤ this × ‖R‖ */

struct pp_flowstep {
  const pp_scene *s;
  const pp_points *p;
  const pp_bonds *b;
  int dim;
  pp_idx n;
  pp_flow *flow;
  pp_retention ret;
  double phi, Kw, rhow, kappa, p0eff, zeta_fr, dt, pore_volume;
  double p_bound; /* |p| above which the step is refused as unstable (Pa) */
  const double *kfac; /* per-point factor on kappa (the solid's), or NULL */
  int fixed_stress;
  int fixed_p;      /* a fixed-stress pass after the first: stage 1 about the last p and θ */
  int32_t *dof;
  int64_t ndof;
  uint8_t *fixedp; /* prescribed pressure */
  uint8_t *held;   /* at the evaporation suction limit */
  double *smax;    /* suction limit per point (0: none) */
  double *sink;    /* r_i, 1/s */
  double *pr, *pn, *pstar, *Qn, *Qp, *Q, *thn, *th, *Srn, *chin, *Sr, *R, *dp;
  double *dn; /* d_i = −∂Q_i/∂p_i of step n (1/(Pa s)), for the stabilised predictor */
  pp_csr A, J;
  int64_t *diag_at; /* position of each DOF row's diagonal */
  uint8_t *hdof;    /* held flag per DOF */
  pp_chol *chol;
  int have_factor;
  double krylov_extra; /* what the Krylov iterations since the last factorisation cost beyond
                          those on the fresh factor, in solve-rate flops (see cost_factorise) */
  int fresh_iters;     /* GMRES iterations of the first solve on the current factor (-1: none yet) */
  /* Newton–Krylov (solver.flow: newton): GMRES on the full Jacobian, applied analytically
   * (jacobian_apply), right-preconditioned by the Picard matrix's factor; scratch made once */
  int newton;
  double *kv, *kz;              /* (KRYLOV_M+1) × ndof, KRYLOV_M × ndof */
  double *kdkr, *ksd, *kzp, *kdq; /* per point: dk_r/dp, storage derivative, z, (∂Q/∂p) z */
  pp_flowstep_stats st;
};

void pp_flowstep_destroy(pp_flowstep **pf) {
  if (!pf || !*pf) return;
  pp_flowstep *f = *pf;
  pp_flow_destroy(&f->flow);
  free(f->dof);
  free(f->fixedp);
  free(f->held);
  free(f->smax);
  free(f->sink);
  double **arr[] = {&f->pr, &f->pn, &f->pstar, &f->Qn, &f->Qp, &f->Q, &f->thn, &f->th,
                    &f->Srn, &f->chin, &f->Sr, &f->R, &f->dp, &f->dn};
  for (size_t k = 0; k < sizeof arr / sizeof arr[0]; ++k) free(*arr[k]);
  free(f->J.val); /* J shares A's pattern */
  pp_csr_free(&f->A);
  free(f->diag_at);
  free(f->kv);
  free(f->kz);
  free(f->kdkr);
  free(f->ksd);
  free(f->kzp);
  free(f->kdq);
  free(f->hdof);
  pp_chol_destroy(&f->chol);
  free(f);
  *pf = NULL;
}

static int porous(const pp_flowstep *f, pp_idx i) { return (f->p->flags[i] & PP_PT_POROUS) != 0; }

/* d_i = A_ii / V_i from the last assembled flow matrix: how fast point i alone drains. */
static void local_rates(pp_flowstep *f) {
  for (pp_idx i = 0; i < f->n; ++i) {
    const int32_t r = f->dof[i];
    f->dn[i] = r >= 0 ? f->A.val[f->diag_at[r]] / f->p->vol[i] : 0.0;
  }
}

/* Stiffness of the fixed-stress term, L_i = S_r,n² / κ (0 for the paper's scheme). */
static double Lterm(const pp_flowstep *f, pp_idx i) {
  if (!f->fixed_stress || !(f->kappa > 0)) return 0.0;
  return f->Srn[i] * f->Srn[i] / (f->kfac ? f->kfac[i] * f->kappa : f->kappa);
}

/* The scene's pressure scale: what its conditions can make of the pore water (the initial
 * suction, suction limits, prescribed pressures, tractions, and the undrained response of
 * skeleton and water to a volumetric strain of STRAIN_REF, or to the strain a prescribed
 * displacement imposes on the body, if larger).  A coupled step that ends far beyond it
 * has gone unstable (an instability of the splitting grows without bound while every
 * solve converges), so it is refused like any other failed step.  Returns the bound on |p|. */
static double pressure_bound(const pp_scene *s, double kappa, double Kw, double phi) {
  double scale = fmax(1e3, fabs(s->init.suction)), size = 0, disp = 0;
  for (int k = 0; k < s->nboxes; ++k)
    for (int d = 0; d < s->dim; ++d) size = fmax(size, s->boxes[k].max[d] - s->boxes[k].min[d]);
  for (int g = 0; g < s->nregions; ++g) {
    const pp_region_def *r = &s->regions[g];
    if (r->has & PP_BC_PRESSURE) scale = fmax(scale, fabs(r->pressure));
    if (r->has & PP_BC_EVAPORATION) scale = fmax(scale, r->evap_suction_limit);
    for (int d = 0; d < s->dim; ++d) {
      if (r->has & PP_BC_TRACTION) scale = fmax(scale, fabs(r->traction[d]));
      if (r->disp_comp[d]) disp = fmax(disp, fabs(r->disp[d]));
      if (r->vel_comp[d]) disp = fmax(disp, fabs(r->vel[d]) * s->time.end);
    }
  }
  const double strain = fmax(STRAIN_REF, size > 0 ? disp / size : 0.0);
  scale = fmax(scale, (kappa + Kw / phi) * strain);
  return BOUND_FACTOR * scale;
}

/* `discretization.surface_correction` with the flow: each end's half of the conductances
 * from the reference families of porous partners (surface.h). */
static int flow_weights(pp_flow *flow) {
  double *w = NULL;
  PP_CALL(pp_alloc((size_t)flow->b->nbonds + 1, sizeof(double), (void **)&w, "flow weights"));
  int rc = pp_surface_flow_weights(flow->p, flow->b, flow->mf, w, NULL);
  if (rc == 0) rc = pp_flow_set_weights(flow, w);
  free(w);
  return rc;
}

int pp_flowstep_create(const pp_scene *s, const pp_points *p, const pp_bonds *b, double kappa,
                       const double *kfac, pp_flowstep **out) {
  int rc = 0;
  *out = NULL;
  pp_flowstep *f = calloc(1, sizeof *f);
  PP_CHECK(f != NULL, PP_ERR_NOMEM, "out of memory for the flow stage");
  f->s = s;
  f->p = p;
  f->b = b;
  f->dim = p->dim;
  f->n = p->n;
  f->ret = (pp_retention){s->mat.retention.n, s->mat.retention.m, s->mat.retention.air_entry,
                          s->mat.retention.residual, s->mat.retention.maximum};
  f->phi = s->mat.porosity;
  f->Kw = s->mat.water_bulk_modulus;
  f->rhow = s->mat.water_density;
  f->kappa = kappa;
  f->kfac = kfac;
  f->p0eff = s->init.effective_stress;
  f->zeta_fr = s->mat.fracture.damage_threshold;
  f->fixed_stress = s->solver.coupling != PP_COUPLING_PAPER;
  f->p_bound = pressure_bound(s, kappa, f->Kw, f->phi);
  pp_flow_params par;
  memset(&par, 0, sizeof par);
  par.ret = f->ret;
  par.conductivity = s->mat.hydraulic_conductivity;
  par.water_density = f->rhow;
  par.gravity = GRAVITY;
  if (s->physics.gravity) par.gravity_vec[f->dim - 1] = -GRAVITY;
  par.viscosity = s->mat.water_viscosity;
  PP_TRY(rc, pp_flow_create(p, b, &par, s->physics.fracture_flow, &f->flow));
  if (s->disc.surface_correction & PP_SURFACE_FLOW) PP_TRY(rc, flow_weights(f->flow));
  const size_t n = (size_t)p->cap;
  PP_TRY(rc, pp_alloc(n, sizeof(int32_t), (void **)&f->dof, "flow DOF map"));
  PP_TRY(rc, pp_alloc(n, 1, (void **)&f->fixedp, "pressure conditions"));
  PP_TRY(rc, pp_alloc(n, 1, (void **)&f->held, "suction limits"));
  PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)&f->smax, "suction limits"));
  PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)&f->sink, "boundary fluxes"));
  double **arr[] = {&f->pr, &f->pn, &f->pstar, &f->Qn, &f->Qp, &f->Q, &f->thn, &f->th, &f->Srn, &f->chin, &f->Sr, &f->dn};
  for (size_t k = 0; k < sizeof arr / sizeof arr[0]; ++k)
    PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)arr[k], "flow state"));

  /* ---- initial state and boundary conditions */
  const double area = pow(p->spacing, f->dim - 1);
  for (pp_idx i = 0; i < p->n; ++i) {
    if (!porous(f, i)) continue;
    f->pr[i] = -s->init.suction;
    for (int g = 0; g < s->nregions; ++g) {
      if (!(p->regions[i] >> g & 1u)) continue;
      const pp_region_def *reg = &s->regions[g];
      if (reg->has & PP_BC_PRESSURE) f->fixedp[i] = 1, f->pr[i] = reg->pressure;
      if (reg->has & PP_BC_FLUX) f->sink[i] += reg->flux * area / p->vol[i];
      if (reg->has & PP_BC_EVAPORATION) {
        f->sink[i] -= reg->evap_flux * area / p->vol[i];
        f->smax[i] = reg->evap_suction_limit;
      }
    }
  }
  int64_t nd = 0;
  for (pp_idx i = 0; i < p->n; ++i) {
    f->dof[i] = porous(f, i) && !f->fixedp[i] ? (int32_t)nd++ : -1;
    if (porous(f, i)) f->pore_volume += f->phi * p->vol[i];
  }
  f->ndof = nd;
  PP_TRY(rc, pp_alloc((size_t)nd + 1, sizeof(double), (void **)&f->R, "flow residual"));
  PP_TRY(rc, pp_alloc((size_t)nd + 1, sizeof(double), (void **)&f->dp, "flow update"));
  f->newton = s->solver.flow_newton;
  if (f->newton) {
    const size_t nb = (size_t)nd + 1;
    PP_TRY(rc, pp_alloc(nb * (KRYLOV_M + 1), sizeof(double), (void **)&f->kv, "Krylov basis"));
    PP_TRY(rc, pp_alloc(nb * KRYLOV_M, sizeof(double), (void **)&f->kz, "Krylov basis"));
    PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)&f->kdkr, "Krylov scratch"));
    PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)&f->ksd, "Krylov scratch"));
    PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)&f->kzp, "Krylov scratch"));
    PP_TRY(rc, pp_alloc(n, sizeof(double), (void **)&f->kdq, "Krylov scratch"));
  }
  for (pp_idx i = 0; i < p->n; ++i) {
    if (!porous(f, i)) continue;
    f->pn[i] = f->pstar[i] = f->pr[i];
    f->Sr[i] = f->Srn[i] = pp_fluid_saturation(&f->ret, f->pr[i]);
    f->chin[i] = pp_fluid_storage(&f->ret, f->phi, f->Kw, f->pr[i]);
    f->st.water_mass += f->rhow * f->phi * f->Sr[i] * p->vol[i];
  }
  f->st.water_mass0 = f->st.water_mass;
  pp_flow_update_conductivity(f->flow, f->pr, NULL, NULL, NULL, f->zeta_fr);
  pp_flow_rate(f->flow, f->pr, f->Qn);
  memcpy(f->Qp, f->Qn, n * sizeof(double));
  if (nd > 0) {
    PP_TRY(rc, pp_flow_matrix(f->flow, f->dof, nd, &f->A));
    f->J = f->A;
    f->J.val = NULL;
    PP_TRY(rc, pp_alloc((size_t)f->A.nnz, sizeof(double), (void **)&f->J.val, "flow matrix"));
    PP_TRY(rc, pp_alloc((size_t)nd, sizeof(int64_t), (void **)&f->diag_at, "flow matrix"));
    PP_TRY(rc, pp_alloc((size_t)nd, 1, (void **)&f->hdof, "flow matrix"));
    for (int64_t r = 0; r < nd; ++r) f->diag_at[r] = f->A.ptr[r]; /* diagonal first */
    local_rates(f);
    PP_TRY(rc, pp_chol_create(&f->chol));
    /* the Picard factor only preconditions GMRES and CG (or gives a Picard update that the
     * next residual, in double, corrects): like the mechanics' factor, it may be float */
    pp_chol_set_single(f->chol, s->solver.factor_single);
    PP_TRY(rc, pp_chol_analyse(f->chol, &f->J));
  }
  *out = f;
  return 0;
fail:
  pp_flowstep_destroy(&f);
  return rc;
}

void pp_flowstep_begin(pp_flowstep *f, double dt) {
  f->dt = dt;
  memcpy(f->Qp, f->Qn, (size_t)f->n * sizeof(double)); /* the predictor's inflow: Q_n */
  f->fixed_p = 0;
}

void pp_flowstep_iterate(pp_flowstep *f) { f->fixed_p = 1; }

void pp_flowstep_q(void *ctx, pp_idx i, double theta, double *q, double *dq) {
  pp_flowstep *f = ctx;
  if (!porous(f, i)) {
    *q = 0.0;
    *dq = 0.0;
    return;
  }
  double ps, g = 0.0;
  if (f->fixedp[i] || f->held[i]) {
    ps = f->pr[i];
  } else if (f->fixed_p) {
    /* a later pass: about the last stage 2's p and the θ it saw (f->th), with the first
     * pass's storage, so the tangent (and its factorisation) stays the first pass's; at
     * the fixed point θ = θ_last and p* = p */
    const double chi = f->chin[i] + f->dt * f->dn[i];
    ps = f->pr[i] - f->Srn[i] * (theta - f->th[i]) / chi;
    double sr = pp_fluid_saturation(&f->ret, ps), dsr = pp_fluid_dsaturation(&f->ret, ps);
    g = (sr + ps * dsr) * f->Srn[i] / chi;
  } else {
    /* The stabilised couplings take the point's own drainage implicitly, Q_i(p*) ≈ Q_n,i −
     * d_i (p* − p_n), so the storage becomes χ_n + Δt d_i (the paper's scheme: χ_n).  Pressure
     * patterns the skeleton cannot take up (a checkerboard along a lattice axis; any
     * pattern that only varies across a direction whose displacement is held) get no
     * volume change from the mechanics, so with χ_n alone the predictor's flux term grows
     * them by Δt λ/χ per step: ~1e2–1e6 in saturated soil with stiff water and at cubic-law
     * fracture points.  With Δt d_i they stay bounded for any step (λ ≤ 2 max d_i), and the
     * fixed-stress passes of stage 2 damp them.  Where χ_n ≫ Δt d_i (unsaturated soil) it
     * is the paper's predictor. */
    const double chi = f->chin[i] + (f->fixed_stress ? f->dt * f->dn[i] : 0.0);
    ps = f->pn[i] + (f->dt * (f->Qp[i] + f->sink[i]) - f->Srn[i] * (theta - f->thn[i])) / chi;
    double sr = pp_fluid_saturation(&f->ret, ps), dsr = pp_fluid_dsaturation(&f->ret, ps);
    g = (sr + ps * dsr) * f->Srn[i] / chi;
  }
  f->pstar[i] = ps;
  *q = f->p0eff - pp_fluid_saturation(&f->ret, ps) * ps;
  *dq = g;
}

void pp_flowstep_initial_q(const pp_flowstep *f, double *q) {
  for (pp_idx i = 0; i < f->n; ++i)
    q[i] = porous(f, i) ? f->p0eff - pp_fluid_saturation(&f->ret, f->pr[i]) * f->pr[i] : 0.0;
}

/* Stage-2 residual at the current pr, into R (free DOFs); returns Σ|R|. */
static double residual_into(pp_flowstep *f, double *R) {
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  /* per point in parallel (the retention curve's powers), summed in DOF order: the same sum
   * at any thread count */
#pragma omp parallel for default(none) shared(f, p, n, R) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    int32_t r = f->dof[i];
    if (r < 0) continue;
    f->Sr[i] = pp_fluid_saturation(&f->ret, f->pr[i]);
    if (f->held[i]) {
      R[r] = 0.0;
      continue;
    }
    R[r] = p->vol[i] * (f->phi * (f->Sr[i] - f->Srn[i]) +
                        f->phi * f->Srn[i] * (f->pr[i] - f->pn[i]) / f->Kw +
                        f->Srn[i] * (f->th[i] - f->thn[i]) + Lterm(f, i) * (f->pr[i] - f->pstar[i]) -
                        f->dt * (f->Q[i] + f->sink[i]));
  }
  double sum = 0;
  for (int64_t r = 0; r < f->ndof; ++r) sum += fabs(R[r]);
  return sum;
}

static double residual(pp_flowstep *f) { return residual_into(f, f->R); }

/* The pieces of J at the current p that the Krylov iterations share: dk_r/dp per point and
 * the storage derivative V (φ S_r'(p) + φ S_r,n / K_w + L).  Transcendental functions once
 * per Newton iteration, none per Krylov iteration. */
static void jacobian_prepare(pp_flowstep *f) {
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  pp_flow_dkr(f->flow, f->pr, f->kdkr);
#pragma omp parallel for default(none) shared(f, p, n) schedule(static)
  for (pp_idx i = 0; i < n; ++i)
    f->ksd[i] = f->dof[i] >= 0 ? p->vol[i] * (f->phi * pp_fluid_dsaturation(&f->ret, f->pr[i]) +
                                               f->phi * f->Srn[i] / f->Kw + Lterm(f, i))
                               : 0.0;
}

/* w = J z over the free DOFs, J = ∂R/∂p of residual_into at the current p (conductances
 * updated there): held rows give 0 and held or fixed points are not varied, as the
 * residual does not vary them. */
static void jacobian_apply(pp_flowstep *f, const double *z, double *w) {
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  for (pp_idx i = 0; i < n; ++i) {
    const int32_t r = f->dof[i];
    f->kzp[i] = r >= 0 && !f->held[i] ? z[r] : 0.0;
  }
  pp_flow_rate_jvp(f->flow, f->pr, f->kdkr, f->kzp, f->kdq);
#pragma omp parallel for default(none) shared(f, p, n, w) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    const int32_t r = f->dof[i];
    if (r < 0) continue;
    w[r] = f->held[i] ? 0.0 : f->ksd[i] * f->kzp[i] - f->dt * p->vol[i] * f->kdq[i];
  }
}

int pp_flowstep_jacobian(pp_flowstep *f, const double *u, const uint8_t *state,
                         const double *zeta, const double *z, double *w, double eps) {
  PP_CHECK(f->newton, PP_ERR_INPUT, "the flow stage's Jacobian needs solver.flow: newton");
  pp_flow_update_conductivity(f->flow, f->pr, u, state, zeta, f->zeta_fr);
  if (!(eps > 0)) {
    jacobian_prepare(f);
    jacobian_apply(f, z, w);
    return 0;
  }
  /* forward differences of the residual: R(p + ε z) − R(p), over ε */
  const size_t nb = (size_t)f->n * sizeof(double), rb = ((size_t)f->ndof + 1) * sizeof(double);
  double *p0 = malloc(nb), *r0 = malloc(rb), *r1 = malloc(rb);
  if (!p0 || !r0 || !r1) {
    free(p0), free(r0), free(r1);
    return pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__, "out of memory");
  }
  memcpy(p0, f->pr, nb);
  pp_flow_rate(f->flow, f->pr, f->Q);
  residual_into(f, r0);
  for (pp_idx i = 0; i < f->n; ++i) {
    const int32_t r = f->dof[i];
    if (r >= 0 && !f->held[i]) f->pr[i] += eps * z[r];
  }
  pp_flow_update_conductivity(f->flow, f->pr, u, state, zeta, f->zeta_fr);
  pp_flow_rate(f->flow, f->pr, f->Q);
  residual_into(f, r1);
  for (int64_t r = 0; r < f->ndof; ++r) w[r] = (r1[r] - r0[r]) / eps;
  memcpy(f->pr, p0, nb); /* and the state at p again */
  pp_flow_update_conductivity(f->flow, f->pr, u, state, zeta, f->zeta_fr);
  pp_flow_rate(f->flow, f->pr, f->Q);
  residual_into(f, r0);
  free(p0), free(r0), free(r1);
  return 0;
}

static double dot(const double *a, const double *b, int64_t n) {
  double s = 0;
  for (int64_t k = 0; k < n; ++k) s += a[k] * b[k];
  return s;
}

/*
 * Newton step by GMRES: J δ = −R0 with J applied analytically (jacobian_apply), right-
 * preconditioned by the Picard matrix's factor (M⁻¹ = a solve with it).  On entry f->R holds
 * −R0 and the conductances are those at the current p.
 * Returns 0 and δ in f->dp when ‖J δ + R0‖ ≤ KRYLOV_RTOL ‖R0‖ within KRYLOV_M iterations.
 */
static int gmres_step(pp_flowstep *f, int *iters) {
  const int64_t n = f->ndof;
  const int m = KRYLOV_M;
  double H[(KRYLOV_M + 1) * KRYLOV_M], cs[KRYLOV_M], sn[KRYLOV_M], g[KRYLOV_M + 1], y[KRYLOV_M];
  const double beta = sqrt(dot(f->R, f->R, n));
  *iters = 0;
  memset(f->dp, 0, (size_t)n * sizeof(double));
  if (!(beta > 0)) return 0;
  for (int64_t k = 0; k < n; ++k) f->kv[k] = f->R[k] / beta;
  memset(g, 0, sizeof g);
  g[0] = beta;
  int j = 0, ok = 0;
  for (; j < m; ++j) {
    double *vj = f->kv + (size_t)j * n, *zj = f->kz + (size_t)j * n, *w = f->kv + (size_t)(j + 1) * n;
    PP_CALL(pp_chol_solve(f->chol, vj, zj));
    double zmax = 0;
    for (int64_t k = 0; k < n; ++k) zmax = fmax(zmax, fabs(zj[k]));
    if (!(zmax > 0)) break;
    jacobian_apply(f, zj, w);
    for (int i = 0; i <= j; ++i) { /* modified Gram–Schmidt */
      const double *vi = f->kv + (size_t)i * n;
      const double h = dot(w, vi, n);
      H[i * m + j] = h;
      for (int64_t k = 0; k < n; ++k) w[k] -= h * vi[k];
    }
    const double hn = sqrt(dot(w, w, n));
    H[(j + 1) * m + j] = hn;
    for (int i = 0; i < j; ++i) { /* earlier rotations */
      const double a = H[i * m + j], b = H[(i + 1) * m + j];
      H[i * m + j] = cs[i] * a + sn[i] * b;
      H[(i + 1) * m + j] = -sn[i] * a + cs[i] * b;
    }
    const double a = H[j * m + j], r = hypot(a, hn);
    cs[j] = r > 0 ? a / r : 1.0;
    sn[j] = r > 0 ? hn / r : 0.0;
    H[j * m + j] = r;
    H[(j + 1) * m + j] = 0.0;
    g[j + 1] = -sn[j] * g[j];
    g[j] = cs[j] * g[j];
    *iters = j + 1;
    if (fabs(g[j + 1]) <= KRYLOV_RTOL * beta) {
      ok = 1;
      ++j;
      break;
    }
    if (!(hn > 0)) {
      ok = 1;
      ++j;
      break;
    }
    for (int64_t k = 0; k < n; ++k) w[k] /= hn;
  }
  if (!ok) return PP_ERR_NUMERIC;
  for (int i = j - 1; i >= 0; --i) { /* back substitution */
    double t = g[i];
    for (int l = i + 1; l < j; ++l) t -= H[i * m + l] * y[l];
    y[i] = t / H[i * m + i];
  }
  for (int i = 0; i < j; ++i) {
    const double *zi = f->kz + (size_t)i * n;
    for (int64_t k = 0; k < n; ++k) f->dp[k] += y[i] * zi[k];
  }
  return 0;
}

/* J = Δt A + diag(V (φ S_r' + φ S_r,n / K_w + L)); rows and columns of held points keep only
 * their diagonal (their update is zero). */
static void matrix(pp_flowstep *f) {
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  for (int64_t k = 0; k < f->A.nnz; ++k) f->J.val[k] = f->dt * f->A.val[k];
#pragma omp parallel for default(none) shared(f, p, n) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    int32_t r = f->dof[i];
    if (r < 0) continue;
    f->hdof[r] = f->held[i];
    double d = p->vol[i] * (f->phi * pp_fluid_dsaturation(&f->ret, f->pr[i]) +
                            f->phi * f->Srn[i] / f->Kw + Lterm(f, i));
    f->J.val[f->diag_at[r]] += d;
  }
  for (int64_t r = 0; r < f->ndof; ++r)
    for (int64_t k = f->J.ptr[r]; k < f->J.ptr[r + 1]; ++k)
      if (k != f->diag_at[r] && (f->hdof[r] || f->hdof[f->J.col[k]])) f->J.val[k] = 0.0;
}

/* Rent-or-buy for the preconditioner (as the mechanics' stale-factor CG, newton.c): GMRES
 * keeps the held Picard factor while the iterations it took since the factorisation beyond
 * what the first solve on it took (the rent: a fresh factor needs a few too, the Picard
 * matrix not being the Jacobian) cost less than one factorisation, counted in flops at the
 * rate of a triangular solve (a factorisation runs about PP_CHOL_FACTOR_RATE times faster
 * per flop).  The held factor goes stale as the step
 * changes (the matrix is storage + Δt × conductance): in the wing crack's adaptive steps
 * GMRES took up to 30 iterations a solve on it, 4 on a fresh one.  The cost model matches
 * the machine: a factorisation costs 14 (wing, 2D) and 16 (bar, 3D) Krylov iterations by
 * it, 12 and about 13 measured.  Counted, not timed: the same in every run. */
static double cost_factorise(const pp_flowstep *f) {
  return pp_chol_get_stats(f->chol).flops_factor / PP_CHOL_FACTOR_RATE;
}
static double cost_krylov(const pp_flowstep *f) {
  /* one preconditioner solve, one residual (a pass over the bonds, a retention curve per
   * point), the basis vectors */
  const pp_chol_stats cs = pp_chol_get_stats(f->chol);
  return 4.0 * (double)cs.nnz_factor + 10.0 * (double)f->A.nnz + 100.0 * (double)f->n;
}

/* A new factor of the Picard matrix, its rent starting afresh. */
static int refactorise(pp_flowstep *f) {
  PP_CALL(pp_chol_factorise(f->chol, &f->J));
  f->have_factor = 1;
  f->krylov_extra = 0;
  f->fresh_iters = -1;
  f->st.factorisations++;
  return 0;
}

int pp_flowstep_solve(pp_flowstep *f, const double *theta, const double *u, const uint8_t *state,
                      const double *zeta) {
  const double t0 = pp_wtime();
  for (pp_idx i = 0; i < f->n; ++i) {
    f->th[i] = theta ? theta[i] : 0.0;
    if (f->dof[i] >= 0 && !f->held[i]) f->pr[i] = f->pstar[i];
  }
  const double ref = f->pore_volume;
  for (int it = 0;; ++it) {
    pp_flow_update_conductivity(f->flow, f->pr, u, state, zeta, f->zeta_fr);
    pp_flow_rate(f->flow, f->pr, f->Q);
    double res = residual(f);
    if (!isfinite(res))
      return pp_error_set(PP_ERR_NUMERIC, __FILE__, __LINE__, __func__,
                          "the flow residual is not finite");
    /* evaporation limit: a point past its suction limit is held there */
    int switched = 0;
    for (pp_idx i = 0; i < f->n; ++i)
      if (f->smax[i] > 0 && !f->held[i] && f->dof[i] >= 0 && -f->pr[i] >= f->smax[i]) {
        f->held[i] = 1;
        f->pr[i] = -f->smax[i];
        switched = 1;
        f->st.limited++;
      }
    if (switched) continue;
    if (res <= PICARD_RTOL * ref || f->ndof == 0) {
      f->st.iterations = it;
      break;
    }
    if (it == PICARD_MAX)
      return pp_error_set(PP_ERR_NUMERIC, __FILE__, __LINE__, __func__,
                          "the flow stage did not converge in %d iterations (mass residual %.3g "
                          "of the pore volume)",
                          PICARD_MAX, res / ref);
    PP_CALL(pp_flow_matrix(f->flow, f->dof, f->ndof, &f->A));
    matrix(f);
    int rc = -1, iters = 0;
    double rel = 0;
    for (int64_t r = 0; r < f->ndof; ++r) f->R[r] = -f->R[r];
    if (f->newton) {
      /* a Picard matrix's factor preconditions GMRES on the full Jacobian: the one held
       * (stale) first, as Picard's CG does; refactorised when GMRES does not converge */
      jacobian_prepare(f);
      for (int attempt = 0; attempt < 2 && rc != 0; ++attempt) {
        if (!f->have_factor || attempt == 1 || f->krylov_extra >= cost_factorise(f))
          PP_CALL(refactorise(f));
        rc = gmres_step(f, &iters);
        f->st.krylov_iterations += iters;
        if (f->fresh_iters < 0) f->fresh_iters = iters;
        f->krylov_extra += (iters > f->fresh_iters ? iters - f->fresh_iters : 0) * cost_krylov(f);
        if (rc != 0) pp_error_clear(); /* then the Picard update below */
      }
    }
    if (rc != 0) { /* the Picard update: CG on the held factor, else refactorise */
      if (f->have_factor) {
        memset(f->dp, 0, (size_t)f->ndof * sizeof(double));
        rc = pp_chol_pcg(f->chol, &f->J, f->R, f->dp, 1e-13, 30, &iters, &rel);
        if (rc == 0) f->st.pcg_solves++;
        else pp_error_clear();
      }
      if (rc != 0) {
        PP_CALL(refactorise(f));
        PP_CALL(pp_chol_solve(f->chol, f->R, f->dp));
      }
    }
    for (pp_idx i = 0; i < f->n; ++i) {
      int32_t r = f->dof[i];
      if (r >= 0 && !f->held[i]) f->pr[i] += f->dp[r];
    }
    f->st.total_iterations++;
  }
  f->st.t_solve += pp_wtime() - t0;
  for (pp_idx i = 0; i < f->n; ++i)
    if (porous(f, i) && !(fabs(f->pr[i]) <= f->p_bound))
      return pp_error_set(PP_ERR_NUMERIC, __FILE__, __LINE__, __func__,
                          "the pore pressure at point %lld (%.4g, %.4g m) reached %.3g Pa, beyond "
                          "%.3g Pa (%g times what the scene's loads and suctions can make): the "
                          "coupled step is unstable; shorten time.step or try solver.coupling: paper",
                          (long long)i, f->p->x[0][i], f->p->x[1][i], f->pr[i], f->p_bound,
                          BOUND_FACTOR);
  return 0;
}

double pp_flowstep_change(const pp_flowstep *f, const double *zeta, pp_idx *where) {
  double c = 0;
  for (pp_idx i = 0; i < f->n; ++i) {
    if (!porous(f, i) || (zeta && zeta[i] >= f->zeta_fr)) continue;
    const double d = fabs(f->pr[i] - f->pn[i]) / fmax(fabs(f->pn[i]), 1e3);
    if (d > c) {
      c = d;
      if (where) *where = i;
    }
  }
  return c;
}

void pp_flowstep_accept(pp_flowstep *f) {
  const pp_points *p = f->p;
  double dw = 0, bw = 0;
  for (pp_idx i = 0; i < f->n; ++i) {
    if (!porous(f, i)) continue;
    /* storage increment, the fixed-stress term counted with it (it stands for the volume
     * change the split anticipates) */
    double incr = p->vol[i] * (f->phi * (f->Sr[i] - f->Srn[i]) +
                               f->phi * f->Srn[i] * (f->pr[i] - f->pn[i]) / f->Kw +
                               f->Srn[i] * (f->th[i] - f->thn[i]) +
                               Lterm(f, i) * (f->pr[i] - f->pstar[i]));
    dw += incr;
    /* boundary water: Δt Σ V r, plus what a point without an equation exchanged */
    bw += f->dt * p->vol[i] * f->sink[i];
    if (f->dof[i] < 0 || f->held[i]) bw += incr - f->dt * p->vol[i] * (f->Q[i] + f->sink[i]);
  }
  f->st.water_mass += f->rhow * dw;
  f->st.boundary_water += f->rhow * bw;
  for (pp_idx i = 0; i < f->n; ++i) {
    if (!porous(f, i)) continue;
    f->pn[i] = f->pr[i];
    f->thn[i] = f->th[i];
    f->Srn[i] = f->Sr[i];
    f->chin[i] = pp_fluid_storage(&f->ret, f->phi, f->Kw, f->pr[i]);
    f->Qn[i] = f->Q[i];
  }
  if (f->ndof > 0) local_rates(f);
}

/* Also release the points the undone step held at their suction limit.  A point held at the
 * last accepted step sits at p_n = −s_max; one the undone step held has −p_n < s_max (at an
 * accept, −p ≥ s_max always switches the point to held).  Left held, such a point would keep
 * the wetter p_n as a prescribed pressure for the rest of the run: a spring that fed its
 * drying neighbours and all but stopped the bar's evaporation after its cracking steps. */
void pp_flowstep_undo(pp_flowstep *f) {
  for (pp_idx i = 0; i < f->n; ++i) {
    if (!porous(f, i)) continue;
    f->pr[i] = f->pn[i], f->pstar[i] = f->pn[i];
    if (f->held[i] && -f->pn[i] < f->smax[i]) f->held[i] = 0;
  }
}

const double *pp_flowstep_pressure(const pp_flowstep *f) { return f->pr; }
const double *pp_flowstep_saturation(const pp_flowstep *f) { return f->Sr; }
pp_flowstep_stats pp_flowstep_get_stats(const pp_flowstep *f) { return f->st; }

void pp_flowstep_reset(pp_flowstep *f) {
  f->have_factor = 0;
  f->krylov_extra = 0;
  f->fresh_iters = -1;
}

int pp_flowstep_state(pp_flowstep *f, pp_state_part *parts) {
  const size_t nb = (size_t)f->n * sizeof(double);
  int k = 0;
  parts[k++] = (pp_state_part){"flow.p", f->pr, nb};
  parts[k++] = (pp_state_part){"flow.p_n", f->pn, nb};
  parts[k++] = (pp_state_part){"flow.p_star", f->pstar, nb};
  parts[k++] = (pp_state_part){"flow.Q_n", f->Qn, nb};
  parts[k++] = (pp_state_part){"flow.Q_pred", f->Qp, nb};
  parts[k++] = (pp_state_part){"flow.Q", f->Q, nb};
  parts[k++] = (pp_state_part){"flow.theta_n", f->thn, nb};
  parts[k++] = (pp_state_part){"flow.theta", f->th, nb};
  parts[k++] = (pp_state_part){"flow.Sr_n", f->Srn, nb};
  parts[k++] = (pp_state_part){"flow.chi_n", f->chin, nb};
  parts[k++] = (pp_state_part){"flow.Sr", f->Sr, nb};
  parts[k++] = (pp_state_part){"flow.d_n", f->dn, nb};
  parts[k++] = (pp_state_part){"flow.fixed_p", &f->fixed_p, sizeof f->fixed_p};
  parts[k++] = (pp_state_part){"flow.held", f->held, (size_t)f->n};
  parts[k++] = (pp_state_part){"flow.dt", &f->dt, sizeof f->dt};
  parts[k++] = (pp_state_part){"flow.stats", &f->st, sizeof f->st};
  return k;
}

double pp_flowstep_split_gap(const pp_flowstep *f, double *dpmax) {
  double g = 0, c = 0;
  for (pp_idx i = 0; i < f->n; ++i)
    if (porous(f, i)) {
      g = fmax(g, fabs(f->pr[i] - f->pstar[i]));
      c = fmax(c, fabs(f->pr[i] - f->pn[i]));
    }
  if (dpmax) *dpmax = c;
  return g;
}
