/*
 * pp_fluid.c — unsaturated pore water: retention, relative conductivity, storage, the
 * nonlocal Darcy flow state, fracture flow and the conductance matrix (see fluid.h for the
 * interface, MODEL.md "Unsaturated flow" for the equations).
 *
 * Retention (van Genuchten), at suction s = −p > 0, with y = (s/s_a)^n:
 *   S_e = (1 + y)^(−m),  S_r = S_res + (S_sat − S_res) S_e,
 *   dS_e/dp = m n S_e t y / s,  t = 1/(1 + y)               (p = −s, so d/dp = −d/ds).
 * Mualem, written without cancellation.  Since S_e^(1/m) = t for every m (also m ≠ 1 − 1/n,
 * where the closed form is no longer Mualem's own: the bar scene uses that), the bracket is
 *   g = 1 − (1 − S_e^(1/m))^m = 1 − q^m,  q = y t = y/(1 + y),
 * evaluated as g = −expm1(−m log1p(1/y)), accurate to a few ulp for tiny and huge y alike;
 *   k_r = S_e^½ g²,  dk_r/dS_e = S_e^(−½) [½ g² + 2 g q^(m−1) t].
 * Regularisation (MODEL.md): exact for S_e ≤ S_j = 1 − 10⁻³; above, the straight line from
 * (S_j, k_r(S_j)) to (1, 1), whose slope replaces dk_r/dS_e there (the exact slope is
 * unbounded at S_e → 1).  k_r(S_j) is found through y_j = expm1(−log1p(−10⁻³)/m).
 *
 * Flow kernels.  Per-bond conductances ĉ = c_ij / x are computed once per step
 * (pp_flow_update_conductivity), each from an expression that is commutative in i and j, so
 * ĉ[b] == ĉ[mirror[b]] bitwise; the rate is then a gather in CSR order,
 *   Q_i = Σ_j ĉ_ij [(p_j − p_i) − ρ_w g·ξ] V_j β,
 * whose bond terms are exactly antisymmetric (a − b = −(b − a) in IEEE arithmetic), so
 * Σ V_i Q_i vanishes to round-off of the final sum.  Every loop is owner-computes over
 * points (writes only point i's entries or row i's bonds): bitwise identical at any thread
 * count.  pp_flow_rate_jvp, the rate's derivative along a pressure change (the flow stage's
 * GMRES applies it), reads the same conductances and the points' dk_r/dp (pp_flow_dkr, once
 * per Newton iteration), so it calls no transcendental function.  pp_flow_rate,
 * pp_flow_rate_jvp and pp_flow_update_conductivity allocate nothing.
 *
 * Matrix.  A = −∂(V Q)/∂p over the DOFs, upper triangle, diagonal first then ascending
 * columns.  The pattern (first call) holds every formed bond between two DOF points,
 * whatever its current conductance, so it stays valid as k_r changes or bonds break.  The
 * fill is row-owned: the point owning row r writes it alone, finding each partner's slot
 * by binary search in its (short, sorted) row.
 *
 * Failure modes: invalid parameters (PP_ERR_INPUT at create), a DOF map that is not a
 * bijection onto 0..ndof−1 of porous points (PP_ERR_INTERNAL at the first matrix call), or
 * a matrix whose size changed after its pattern was built (PP_ERR_INTERNAL).
 */
#include "periporo/fluid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/solid.h" /* PP_BOND_BROKEN */

/* Regularisation joint of Mualem's k_r (MODEL.md "Unsaturated flow"). */
#define SE_JOINT (1.0 - 1e-3)

/* Partials of pp_flow_total: fixed blocks summed in block order (STYLE.md §5). */
#define TOTAL_BLOCKS 256

/* ------------------------------------------------------------------ retention */

/* Van Genuchten pieces at suction s > 0: y = (s/s_a)^n, S_e, t = 1/(1 + y). */
typedef struct {
  double y, se, t;
} vg_state;

/* All retention functions share this evaluation; t is kept because S_e^(1/m) = t exactly
 * (whatever m is), which is what makes the Mualem bracket cancellation-free. */
static vg_state vg_eval(const pp_retention *r, double s) {
  vg_state v;
  v.y = pow(s / r->air_entry, r->n);
  v.se = pow(1.0 + v.y, -r->m); /* the expression pp_fluid_saturation always used */
  v.t = 1.0 / (1.0 + v.y);
  return v;
}

/* dS_e/dp at suction s > 0 (≥ 0): −dS_e/ds with dy/ds = n y / s.  y/s (not n-1 powers) so
 * that y underflowing at tiny s gives 0 rather than 0 · ∞. */
static double vg_dse_dp(const pp_retention *r, double s, const vg_state *v) {
  return r->m * r->n * v->se * v->t * (v->y / s);
}

/* Mualem bracket g = 1 − q^m, q = y/(1 + y), without cancellation: log q = −log1p(1/y)
 * is accurate for y → 0 (q → 0, g → 1) and y → ∞ (q → 1, g ≈ m/y), and expm1 keeps the
 * small g of dry soil to full relative precision. */
static double mualem_g(double m, double y) {
  if (y <= 0) return 1.0; /* q = 0 */
  return -expm1(-m * log1p(1.0 / y));
}

/* Exact Mualem k_r at (y, S_e). */
static double mualem_exact(double m, double y, double se) {
  if (se <= 0) return 0.0;
  const double g = mualem_g(m, y);
  return sqrt(se) * g * g;
}

/* Exact dk_r/dS_e at (y, S_e, t); 0 where S_e underflowed.  From k = S_e^½ g² and
 * dg/dS_e = (1 − S_e^(1/m))^(m−1) S_e^(1/m − 1) = q^(m−1) t / S_e. */
static double mualem_dexact(double m, double y, double se, double t) {
  if (se <= 0 || y <= 0) return 0.0;
  const double g = mualem_g(m, y);
  const double qm1 = exp(-(m - 1.0) * log1p(1.0 / y)); /* q^(m−1) */
  return (0.5 * g * g + 2.0 * g * qm1 * t) / sqrt(se);
}

/* The joint: k_r(S_j) and the slope of the line from there to (1, 1).  Recomputed per
 * call (two transcendental functions, only on the near-saturated branch) because
 * pp_retention carries parameters only. */
static void mualem_joint(double m, double *kj, double *slope) {
  const double yj = expm1(-log1p(SE_JOINT - 1.0) / m); /* (1 + y_j)^(−m) = S_j */
  *kj = mualem_exact(m, yj, SE_JOINT);
  *slope = (1.0 - *kj) / (1.0 - SE_JOINT);
}

double pp_fluid_effective_saturation(const pp_retention *r, double p) {
  if (p >= 0) return 1.0;
  return vg_eval(r, -p).se;
}

double pp_fluid_saturation(const pp_retention *r, double p) {
  if (p >= 0) return r->maximum;
  const double se = vg_eval(r, -p).se;
  return r->residual + (r->maximum - r->residual) * se;
}

double pp_fluid_dsaturation(const pp_retention *r, double p) {
  if (p >= 0) return 0.0;
  const double s = -p;
  const vg_state v = vg_eval(r, s);
  return (r->maximum - r->residual) * vg_dse_dp(r, s, &v);
}

double pp_fluid_relative_conductivity(const pp_retention *r, double p) {
  if (p >= 0) return 1.0; /* saturated */
  const vg_state v = vg_eval(r, -p);
  if (v.se <= SE_JOINT) return mualem_exact(r->m, v.y, v.se);
  /* regularised: linear in S_e from the joint to k_r(1) = 1 */
  double kj, slope;
  mualem_joint(r->m, &kj, &slope);
  return kj + slope * (v.se - SE_JOINT);
}

double pp_fluid_drelative_conductivity(const pp_retention *r, double p) {
  if (p >= 0) return 0.0;
  const double s = -p;
  const vg_state v = vg_eval(r, s);
  double dk_dse;
  if (v.se <= SE_JOINT) {
    dk_dse = mualem_dexact(r->m, v.y, v.se, v.t);
  } else {
    double kj;
    mualem_joint(r->m, &kj, &dk_dse); /* the constant slope of the linear part */
  }
  return dk_dse * vg_dse_dp(r, s, &v);
}

double pp_fluid_storage(const pp_retention *r, double porosity, double Kw, double p) {
  return porosity * pp_fluid_dsaturation(r, p) + porosity * pp_fluid_saturation(r, p) / Kw;
}

/* ------------------------------------------------------------------ flow state */

static inline int porous(const pp_points *p, pp_idx i) {
  return (p->flags[i] & PP_PT_POROUS) != 0;
}

static inline int intact(const uint8_t *broken, int64_t k) {
  return !broken || !(broken[k] & PP_BOND_BROKEN);
}

/* ---- lifecycle */

void pp_flow_destroy(pp_flow **pf) {
  if (!pf || !*pf) return;
  pp_flow *f = *pf;
  free(f->mf);
  free(f->kr);
  free(f->aperture);
  free(f->fracpt);
  free(f->chat);
  free(f->geo);
  free(f->fw);
  free(f);
  *pf = NULL;
}

/* The cubic law applies to intact bonds between two fracture points (fracture flow on). */
static inline int cubic_law(const pp_flow *f, pp_idx i, pp_idx j, int64_t k) {
  return f->aperture && f->fracpt[i] && f->fracpt[j] && intact(f->broken, k);
}

/*
 * Per-bond conductances ĉ = c_ij / x from kr, aperture, fracpt and f->broken.  Every factor
 * is symmetric in (i, j) and combined in a fixed order, so ĉ[b] == ĉ[mirror[b]] bitwise.
 */
static void conductances(pp_flow *f) {
  const pp_bonds *b = f->b;
  const pp_idx n = f->n;
  const double kw_rg = f->par.conductivity / (f->par.water_density * f->par.gravity);
  const double inv12mu = f->aperture ? 1.0 / (12.0 * f->par.viscosity) : 0.0;
  const double *kr = f->kr, *ap = f->aperture, *geo = f->geo;
  double *chat = f->chat;
#pragma omp parallel for default(none) shared(f, b, n, kw_rg, inv12mu, kr, ap, geo, chat) \
    schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (geo[k] == 0.0) { /* no flow: a non-porous end, or one without porous partners */
        chat[k] = 0.0;
        continue;
      }
      const pp_idx j = b->j[k];
      /* harmonic mean of the two ends, 0 if both are 0; 2 (k_i k_j) is commutative */
      const double ksum = kr[i] + kr[j];
      const double krij = ksum > 0 ? 2.0 * (kr[i] * kr[j]) / ksum : 0.0;
      double kh = kw_rg * krij;
      if (cubic_law(f, i, j, k)) {
        const double abar = 0.5 * (ap[i] + ap[j]);
        kh = fmax(kh, krij * abar * abar * inv12mu);
      }
      chat[k] = kh * geo[k];
    }
  }
}

/* The fixed part of ĉ: c_ij / x = d k̂ (1/m_f,i + 1/m_f,j) / x; the sum commutes and x is the
 * same both ways, so geo[b] == geo[mirror[b]]. */
static void geometry(pp_flow *f) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  const double dim = (double)f->dim;
  const double *mf = f->mf, *fw = f->fw;
  double *geo = f->geo;
#pragma omp parallel for default(none) shared(b, p, n, dim, mf, fw, geo) schedule(static)
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      const int flows = porous(p, i) && mf[i] > 0 && porous(p, j) && mf[j] > 0;
      if (!flows) {
        geo[k] = 0.0;
      } else if (fw) { /* the surface correction: each end's own half (surface.h) */
        geo[k] = dim * (fw[k] / mf[i] + fw[b->mirror[k]] / mf[j]) / pp_bond_len(b, k);
      } else {
        geo[k] = dim * (1.0 / mf[i] + 1.0 / mf[j]) / pp_bond_len(b, k);
      }
    }
}

int pp_flow_set_weights(pp_flow *f, const double *w) {
  free(f->fw);
  f->fw = NULL;
  PP_CALL(pp_alloc((size_t)f->b->nbonds + 1, sizeof(double), (void **)&f->fw, "flow weights"));
  memcpy(f->fw, w, (size_t)f->b->nbonds * sizeof *w);
  geometry(f);
  conductances(f);
  return 0;
}

/*
 * m_f is fixed for the run (reference configuration, formed bonds, broken or not, to porous
 * partners: a mould point adds nothing since no flow crosses that bond).
 */
int pp_flow_create(const pp_points *p, const pp_bonds *b, const pp_flow_params *par,
                   int fracture_flow, pp_flow **out) {
  int rc = 0;
  *out = NULL;
  /* ---- check inputs (the scene validates them first; these catch direct callers) */
  PP_CHECK(p->n == b->n && p->dim == b->dim, PP_ERR_INTERNAL,
           "flow: the bonds (%d points, %dD) do not belong to the cloud (%d points, %dD)",
           (int)b->n, b->dim, (int)p->n, p->dim);
  PP_CHECK(par->conductivity >= 0, PP_ERR_INPUT,
           "flow: hydraulic conductivity %g m/s must be >= 0", par->conductivity);
  PP_CHECK(par->water_density > 0 && par->gravity > 0, PP_ERR_INPUT,
           "flow: water density %g kg/m^3 and gravity %g m/s^2 must be > 0",
           par->water_density, par->gravity);
  PP_CHECK(!fracture_flow || par->viscosity > 0, PP_ERR_INPUT,
           "flow: fracture flow needs a water viscosity > 0 (got %g Pa s)", par->viscosity);
  PP_CHECK(par->ret.n > 0 && par->ret.m > 0 && par->ret.air_entry > 0, PP_ERR_INPUT,
           "flow: retention n = %g, m = %g and air-entry suction %g Pa must be > 0",
           par->ret.n, par->ret.m, par->ret.air_entry);

  /* ---- allocate: per point m_f, k_r (+ a_f, fracture flag), per bond ĉ */
  pp_flow *f = calloc(1, sizeof *f);
  PP_CHECK(f != NULL, PP_ERR_NOMEM, "out of memory for the flow state");
  f->dim = p->dim;
  f->n = p->n;
  f->p = p;
  f->b = b;
  f->par = *par;
  const size_t cap = (size_t)p->cap;
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&f->mf, "flow weighted volumes"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&f->kr, "relative conductivities"));
  PP_TRY(rc, pp_alloc((size_t)b->nbonds, sizeof(double), (void **)&f->chat, "bond conductances"));
  PP_TRY(rc, pp_alloc((size_t)b->nbonds, sizeof(double), (void **)&f->geo, "bond conductances"));
  if (fracture_flow) {
    PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&f->aperture, "fracture widths"));
    PP_TRY(rc, pp_alloc(cap, 1, (void **)&f->fracpt, "fracture points"));
  }

  /* ---- m_f,i = Σ_j x V_j β over formed bonds to porous partners; k_r = 1 (saturated) */
  const pp_idx n = p->n;
  double *mf = f->mf, *kr = f->kr;
#pragma omp parallel for default(none) shared(p, b, n, mf, kr) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double m = 0;
    if (porous(p, i))
      for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
        const pp_idx j = b->j[k];
        if (porous(p, j)) m += pp_bond_len(b, k) * p->vol[j] * pp_bond_vfrac(b, k);
      }
    mf[i] = m;
    kr[i] = porous(p, i) ? 1.0 : 0.0;
  }
  geometry(f);
  conductances(f); /* a usable state before the first update: saturated, no fracture */
  *out = f;
  return 0;
fail:
  pp_flow_destroy(&f);
  return rc;
}

/*
 * Two owner-computes phases: point values first (k_r, a_f, fracture flag), then the bond
 * conductances, which read both ends' point values and so wait for the whole first phase
 * (the implicit barrier between the two parallel loops).  Allocation-free: called every
 * step.  Broken bonds still conduct with their matrix value; they only feed a_f.
 */
void pp_flow_update_conductivity(pp_flow *f, const double *pr, const double *u,
                                 const uint8_t *broken, const double *zeta, double zeta_fr) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  const int dim = f->dim;
  const pp_retention *ret = &f->par.ret;
  double *kr = f->kr, *ap = f->aperture;
  uint8_t *fp = f->fracpt;
  f->broken = broken; /* kept for the oracle's fracture condition */
  /* ---- phase 1: point values (k_r; fracture width and fracture flag when on) */
#pragma omp parallel for default(none) \
    shared(b, p, n, dim, ret, kr, ap, fp, pr, u, broken, zeta, zeta_fr) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    /* p of non-porous points is undefined: never read it */
    kr[i] = porous(p, i) ? pp_fluid_relative_conductivity(ret, pr[i]) : 0.0;
    if (!ap) continue; /* fracture flow off */
    /* a_f,i = mean over broken bonds of max(0, ξ·η/x); 0 without any (or without u) */
    double acc = 0;
    int64_t cnt = 0;
    if (u && broken)
      for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
        if (intact(broken, k)) continue;
        const pp_idx j = b->j[k];
        double dot = 0;
        for (int d = 0; d < dim; ++d)
          dot += (p->x[d][j] - p->x[d][i]) * (u[(size_t)j * dim + d] - u[(size_t)i * dim + d]);
        acc += fmax(0.0, dot / pp_bond_len(b, k)); /* opening M0·η, closing counts 0 */
        ++cnt;
      }
    ap[i] = cnt ? acc / (double)cnt : 0.0;
    fp[i] = (uint8_t)(u && zeta && zeta[i] >= zeta_fr);
  }
  /* ---- phase 2: per-bond conductances (read neighbours' phase-1 values: after the barrier) */
  conductances(f);
}

void pp_flow_rate(const pp_flow *f, const double *pr, double *Q) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  const int dim = f->dim;
  const double *chat = f->chat, *V = p->vol;
  const double *X = p->x[0], *Y = p->x[1], *Z = dim == 3 ? p->x[2] : NULL;
  /* ρ_w g, the potential gradient of gravity (Φ = p − ρ_w g·x) */
  const double rg0 = f->par.water_density * f->par.gravity_vec[0];
  const double rg1 = f->par.water_density * f->par.gravity_vec[1];
  const double rg2 = Z ? f->par.water_density * f->par.gravity_vec[2] : 0.0;
  const int grav = rg0 != 0 || rg1 != 0 || rg2 != 0; /* skip the dot product without gravity */
#pragma omp parallel for default(none) \
    shared(b, p, n, chat, V, X, Y, Z, rg0, rg1, rg2, grav, pr, Q) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    if (!porous(p, i)) {
      Q[i] = 0.0;
      continue;
    }
    /* gather over i's row in CSR order; every term is exactly minus its mirror's */
    double acc = 0;
    const double pi = pr[i];
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!porous(p, j)) continue; /* its pressure is not defined */
      double dphi = pr[j] - pi;
      if (grav) {
        double gx = rg0 * (X[j] - X[i]) + rg1 * (Y[j] - Y[i]);
        if (Z) gx += rg2 * (Z[j] - Z[i]);
        dphi -= gx;
      }
      acc += chat[k] * dphi * V[j] * pp_bond_vfrac(b, k);
    }
    Q[i] = acc;
  }
}

void pp_flow_dkr(const pp_flow *f, const double *pr, double *dkr) {
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  const pp_retention *ret = &f->par.ret;
#pragma omp parallel for default(none) shared(p, n, ret, pr, dkr) schedule(static)
  for (pp_idx i = 0; i < n; ++i)
    dkr[i] = porous(p, i) ? pp_fluid_drelative_conductivity(ret, pr[i]) : 0.0;
}

/*
 * dQ_i = Σ_j [ĉ_ij (z_j − z_i) + dĉ_ij (Φ_j − Φ_i)] V_j β, where ĉ_ij = k_r,ij M_ij with
 * k_r,ij = 2 k_i k_j / (k_i + k_j) and M_ij = geo × (k_w/(ρ_w g), or its maximum with
 * ā²/(12 μ_w) on the cubic-law bonds: kh = max(a k_r,ij, b k_r,ij) = k_r,ij max(a, b)), so
 * dĉ_ij = M_ij [2 k_j² dk_i z_i + 2 k_i² dk_j z_j] / (k_i + k_j)².  The same terms in the same
 * order as pp_flow_rate, with the same gravity potential.
 */
void pp_flow_rate_jvp(const pp_flow *f, const double *pr, const double *dkr, const double *z,
                      double *dQ) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  const int dim = f->dim;
  const double *chat = f->chat, *geo = f->geo, *kr = f->kr, *ap = f->aperture, *V = p->vol;
  const double kw_rg = f->par.conductivity / (f->par.water_density * f->par.gravity);
  const double inv12mu = ap ? 1.0 / (12.0 * f->par.viscosity) : 0.0;
  const double *X = p->x[0], *Y = p->x[1], *Z = dim == 3 ? p->x[2] : NULL;
  const double rg0 = f->par.water_density * f->par.gravity_vec[0];
  const double rg1 = f->par.water_density * f->par.gravity_vec[1];
  const double rg2 = Z ? f->par.water_density * f->par.gravity_vec[2] : 0.0;
  const int grav = rg0 != 0 || rg1 != 0 || rg2 != 0;
#pragma omp parallel for default(none)                                                       \
    shared(f, b, p, n, chat, geo, kr, ap, V, kw_rg, inv12mu, X, Y, Z, rg0, rg1, rg2, grav, pr, \
           dkr, z, dQ) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    if (!porous(p, i)) {
      dQ[i] = 0.0;
      continue;
    }
    double acc = 0;
    const double pi = pr[i], zi = z[i], gi = dkr[i] * zi, ki = kr[i];
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!porous(p, j)) continue;
      double term = chat[k] * (z[j] - zi);
      const double gj = dkr[j] * z[j], kj = kr[j], ks = ki + kj;
      if ((gi != 0 || gj != 0) && geo[k] != 0 && ks > 0) {
        double dphi = pr[j] - pi;
        if (grav) {
          double gx = rg0 * (X[j] - X[i]) + rg1 * (Y[j] - Y[i]);
          if (Z) gx += rg2 * (Z[j] - Z[i]);
          dphi -= gx;
        }
        double law = kw_rg; /* dĉ/dk_r,ij over geo */
        if (cubic_law(f, i, j, k)) {
          const double abar = 0.5 * (ap[i] + ap[j]);
          law = fmax(kw_rg, abar * abar * inv12mu);
        }
        term += law * geo[k] * 2.0 * (kj * kj * gi + ki * ki * gj) / (ks * ks) * dphi;
      }
      acc += term * V[j] * pp_bond_vfrac(b, k);
    }
    dQ[i] = acc;
  }
}

/* m_f,i from its definition (the oracle does not trust f->mf). */
static double mf_ref(const pp_flow *f, pp_idx i) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  double m = 0;
  if (!porous(p, i)) return 0.0;
  for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
    const pp_idx j = b->j[k];
    if (!porous(p, j)) continue;
    double x2 = 0;
    for (int d = 0; d < f->dim; ++d) x2 += (p->x[d][j] - p->x[d][i]) * (p->x[d][j] - p->x[d][i]);
    m += sqrt(x2) * p->vol[j] * pp_bond_vfrac(b, k);
  }
  return m;
}

/*
 * The oracle: serial, bond by bond, straight from MODEL.md — m_f of both ends summed anew,
 * x from the positions, Φ per point, c_ij = d k̂ (1/m_f,i + 1/m_f,j).  Only k_r, a_f and the
 * fracture flags are taken from the state (they are inputs of the conductance, not parts of
 * the kernel).  O(bonds × family): tests only.
 */
void pp_flow_rate_ref(const pp_flow *f, const double *pr, double *Q) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const int dim = f->dim;
  const pp_flow_params *par = &f->par;
  for (pp_idx i = 0; i < f->n; ++i) {
    Q[i] = 0.0;
    if (!porous(p, i)) continue;
    const double mfi = mf_ref(f, i);
    double phi_i = pr[i];
    for (int d = 0; d < dim; ++d) phi_i -= par->water_density * par->gravity_vec[d] * p->x[d][i];
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!porous(p, j)) continue;
      double phi_j = pr[j], x2 = 0;
      for (int d = 0; d < dim; ++d) {
        phi_j -= par->water_density * par->gravity_vec[d] * p->x[d][j];
        x2 += (p->x[d][j] - p->x[d][i]) * (p->x[d][j] - p->x[d][i]);
      }
      const double x = sqrt(x2), mfj = mf_ref(f, j);
      /* k̂_ij = k_w k_r,ij / (ρ_w g), k_r,ij the harmonic mean */
      const double ki = f->kr[i], kj = f->kr[j];
      const double krij = ki + kj > 0 ? 2.0 * ki * kj / (ki + kj) : 0.0;
      double khat = par->conductivity * krij / (par->water_density * par->gravity);
      if (f->aperture && f->fracpt[i] && f->fracpt[j] &&
          !(f->broken && (f->broken[k] & PP_BOND_BROKEN))) {
        const double abar = 0.5 * (f->aperture[i] + f->aperture[j]);
        const double kf = krij * abar * abar / (12.0 * par->viscosity);
        if (kf > khat) khat = kf;
      }
      const double fi = f->fw ? f->fw[k] : 1.0, fj = f->fw ? f->fw[b->mirror[k]] : 1.0;
      const double c = dim * khat * (fi / mfi + fj / mfj);
      Q[i] += c * (phi_j - phi_i) / x * p->vol[j] * pp_bond_vfrac(b, k);
    }
  }
}

/* Fixed blocks of ⌈n / 256⌉ points, partials summed in block order: the same bits at any
 * thread count, and no allocation (the partials live on the stack). */
double pp_flow_total(const pp_flow *f, const double *Q) {
  double part[TOTAL_BLOCKS];
  const pp_points *p = f->p;
  const int64_t n = f->n, bs = (n + TOTAL_BLOCKS - 1) / TOTAL_BLOCKS;
#pragma omp parallel for default(none) shared(part, p, Q, n, bs) schedule(static)
  for (int c = 0; c < TOTAL_BLOCKS; ++c) {
    double s = 0;
    const int64_t i1 = (c + 1) * bs < n ? (c + 1) * bs : n;
    for (int64_t i = c * bs; i < i1; ++i)
      if (porous(p, (pp_idx)i)) s += p->vol[i] * Q[i];
    part[c] = s;
  }
  double total = 0;
  for (int c = 0; c < TOTAL_BLOCKS; ++c) total += part[c];
  return total;
}

/* ------------------------------------------------------------------ matrix */

/* Slot of column c in the sorted range col[lo, hi), or −1. */
static inline int64_t find_col(const pp_idx *col, int64_t lo, int64_t hi, pp_idx c) {
  const int64_t end = hi;
  while (lo < hi) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (col[mid] < c)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < end && col[lo] == c ? lo : -1;
}

/*
 * Build the upper-triangle pattern: check the DOF map → count → scan → fill → sort, each
 * row filled by its point alone.  Entries: the diagonal, then every bond to a DOF partner
 * with a larger DOF number (the mirror bond supplies the lower triangle, not stored).
 * Rows follow the DOF numbering, which need not follow the point order: hence the sort.
 */
static int matrix_pattern(const pp_flow *f, const int32_t *dof, int64_t ndof, pp_csr *a) {
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  int rc = 0;
  uint8_t *seen = NULL;
  /* ---- the DOF map must be a bijection of the porous DOF points onto 0..ndof−1 */
  PP_CHECK(ndof >= 0 && ndof <= INT32_MAX, PP_ERR_OVERFLOW, "flow matrix: %lld DOFs",
           (long long)ndof);
  PP_TRY(rc, pp_alloc((size_t)ndof, 1, (void **)&seen, "flow DOF check"));
  for (pp_idx i = 0; i < n; ++i) {
    if (dof[i] < 0) continue;
    if (dof[i] >= ndof || seen[dof[i]] || !porous(p, i))
      PP_FAIL(rc, PP_ERR_INTERNAL,
              "flow matrix: point %d has DOF %d (of %lld), repeated or out of range, or the "
              "point is not porous", (int)i, dof[i], (long long)ndof);
    seen[dof[i]] = 1;
  }
  for (int64_t r = 0; r < ndof; ++r)
    if (!seen[r]) PP_FAIL(rc, PP_ERR_INTERNAL, "flow matrix: DOF %lld has no point", (long long)r);
  free(seen);
  seen = NULL;

  /* ---- offsets: row r belongs to the one point with dof = r */
  memset(a, 0, sizeof *a);
  a->nrows = a->ncols = (pp_idx)ndof;
  PP_TRY(rc, pp_alloc((size_t)ndof + 1, sizeof(int64_t), (void **)&a->ptr, "flow matrix"));
  int64_t *ptr = a->ptr;
  /* ---- count: the diagonal and each bond to a DOF partner with a larger DOF */
#pragma omp parallel for default(none) shared(b, n, dof, ptr) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    const int32_t r = dof[i];
    if (r < 0) continue;
    int64_t cnt = 1;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) cnt += dof[b->j[k]] > r;
    ptr[r + 1] = cnt;
  }
  for (int64_t r = 0; r < ndof; ++r) ptr[r + 1] += ptr[r]; /* exclusive scan */
  a->nnz = ptr[ndof];
  PP_TRY(rc, pp_alloc((size_t)a->nnz, sizeof(pp_idx), (void **)&a->col, "flow matrix"));
  PP_TRY(rc, pp_alloc((size_t)a->nnz, sizeof(double), (void **)&a->val, "flow matrix"));
  pp_idx *col = a->col;
  /* ---- fill and sort each row (insertion sort: rows are short and nearly ordered) */
#pragma omp parallel for default(none) shared(b, n, dof, ptr, col) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    const int32_t r = dof[i];
    if (r < 0) continue;
    int64_t at = ptr[r];
    col[at++] = r;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k)
      if (dof[b->j[k]] > r) col[at++] = dof[b->j[k]];
    /* sort the off-diagonal part; the diagonal (the smallest column) stays first */
    pp_idx *c = col + ptr[r] + 1;
    const int64_t len = at - ptr[r] - 1;
    for (int64_t x = 1; x < len; ++x) {
      const pp_idx v = c[x];
      int64_t y = x - 1;
      while (y >= 0 && c[y] > v) c[y + 1] = c[y], --y;
      c[y + 1] = v;
    }
  }
  return 0;
fail:
  free(seen);
  pp_csr_free(a);
  return rc;
}

/*
 * Values at frozen conductances: row-owned, so no atomics and the same bits at any thread
 * count.  Allocation-free after the first call.
 */
int pp_flow_matrix(const pp_flow *f, const int32_t *dof, int64_t ndof, pp_csr *a) {
  if (!a->ptr) PP_CALL(matrix_pattern(f, dof, ndof, a)); /* first call: the pattern */
  PP_CHECK(a->nrows == ndof && a->val != NULL, PP_ERR_INTERNAL,
           "flow matrix: pattern built for %d DOFs (values %s), called with %lld", (int)a->nrows,
           a->val ? "present" : "missing", (long long)ndof);
  const pp_bonds *b = f->b;
  const pp_points *p = f->p;
  const pp_idx n = f->n;
  const double *chat = f->chat, *V = p->vol;
  const int64_t *ptr = a->ptr;
  const pp_idx *col = a->col;
  double *val = a->val;
  int64_t missing = -1;
  /* ---- values: A_ij = −V_i ĉ V_j β, A_ii = Σ_j V_i ĉ V_j β over porous partners */
#pragma omp parallel for default(none) shared(b, p, n, chat, V, dof, ptr, col, val) \
    reduction(max : missing) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    const int32_t r = dof[i];
    if (r < 0) continue;
    const int64_t r0 = ptr[r], r1 = ptr[r + 1];
    /* the diagonal sums over every porous partner, prescribed ones included; only
     * partners with a larger DOF have a slot of their own in this (upper) row */
    double diag = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!porous(p, j)) continue; /* impermeable partner */
      const double w = V[i] * chat[k] * V[j] * pp_bond_vfrac(b, k);
      diag += w;
      if (dof[j] <= r) continue; /* lower triangle, or a prescribed pressure */
      const int64_t at = find_col(col, r0 + 1, r1, dof[j]);
      if (at < 0) { /* the pattern was built for another DOF map: report after the loop */
        missing = i;
        continue;
      }
      val[at] = -w;
    }
    val[r0] = diag;
  }
  PP_CHECK(missing < 0, PP_ERR_INTERNAL,
           "flow matrix: a bond of point %lld is not in the pattern (the DOF map changed)",
           (long long)missing);
  return 0;
}
