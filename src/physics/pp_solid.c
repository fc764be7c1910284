/*
 * pp_solid.c — LPS kernels, tangent rows, breakage and damage (see solid.h for the
 * equations and conventions).
 *
 * Kernel layout.  pp_solid_force runs two passes over the bond CSR, each owner-computes:
 *   pass 1: θ_i from the intact bonds of i, then s_i = a_i θ_i + c_i;
 *   pass 2: f_i = Σ_j ω β V_j [(s_i + s_j) ξ + (b_i + b_j)(ξ·η)/x² ξ],
 * which needs only the partner's s_j, b_j, position and displacement: no per-bond t_ij is
 * stored, no sqrt is taken (1/x² comes from the lattice length class).  Pass 2 depends on
 * s of neighbours, so the passes are separated by the implicit barrier of the first loop
 * (the double buffering of LAMMPS's s0/s0_new is not needed: θ is written in pass 1 only).
 *
 * Tangent.  K = −∂F/∂u with F_i = V_i f_i splits into the bond term (pairs i–j) and the
 * dilatation term, which couples i to every point within two bond steps:
 *   ∂F_i/∂u_k ∋ Σ_{l ∈ {i} ∪ N(i)} h_il ⊗ ∂θ_l/∂u_k,
 *   h_ii = V_i ∂s_i/∂θ_i G_i,  h_il = V_i β_il V_l ∂s_l/∂θ_l ξ_il,  G_i = Σ_j ω β V_j ξ_ij,
 *   ∂θ_l/∂u_k = (d/m_l) ω β_lk V_k ξ_lk  (k ∈ N(l)),  ∂θ_l/∂u_l = −(d/m_l) G_l.
 * Rows are filled independently (row-owned, no atomics).
 */
#include "periporo/solid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "pp_solid_inline.h"

#define MAXD 3

static void keep_free(pp_solid *s);

void pp_solid_destroy(pp_solid **ps) {
  if (!ps || !*ps) return;
  pp_solid *s = *ps;
  free(s->m);
  free(s->a);
  free(s->bcoef);
  free(s->c);
  free(s->q);
  free(s->theta);
  free(s->s);
  free(s->dsdt);
  free(s->kfac);
  free(s->G);
  free(s->wo);
  free(s->wr);
  free(s->hcr);
  free(s->state);
  keep_free(s);
  free(s);
  *ps = NULL;
}


/* m_i = Σ W_ij V_j x² over the formed bonds of the reference family (W = β, or the surface
 * correction's weights), and the coefficients that follow from it: a_i, b_i (with the point's
 * modulus factor), ∂s_i/∂θ_i and c_i of the current q. */
static void family_coefficients(pp_solid *s) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const pp_idx n = s->n;
  const int dim = s->dim;
  const double kap = s->kappa, alp = s->alpha;
#pragma omp parallel for default(none) shared(s, b, p, n, dim, kap, alp) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double m = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      double x2 = 1.0 / inv_x2(s, k);
      m += bw_own(s, k) * p->vol[b->j[k]] * x2;
    }
    s->m[i] = m;
    const double inv = m > 0 ? 1.0 / m : 0.0, f = s->kfac ? s->kfac[i] : 1.0;
    s->a[i] = f * (dim * kap - alp / dim) * inv;
    s->bcoef[i] = f * alp * inv;
    s->dsdt[i] = s->a[i];
    s->c[i] = dim * s->q[i] * inv;
  }
}

int pp_solid_create(const pp_points *p, const pp_bonds *b, double K, double mu, int fracture,
                    pp_solid **out) {
  int rc = 0;
  *out = NULL;
  pp_solid *s = calloc(1, sizeof *s);
  PP_CHECK(s != NULL, PP_ERR_NOMEM, "out of memory for the solid");
  s->dim = p->dim;
  s->n = p->n;
  s->p = p;
  s->b = b;
  /* MODEL.md: 3D κ = K, α = 15 μ; 2D plane strain κ = K + μ/3, α = 8 μ */
  s->kappa = p->dim == 3 ? K : K + mu / 3.0;
  s->alpha = p->dim == 3 ? 15.0 * mu : 8.0 * mu;
  const size_t cap = (size_t)p->cap;
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->m, "weighted volumes"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->a, "solid coefficients"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->bcoef, "solid coefficients"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->c, "solid coefficients"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->q, "constant stress"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->theta, "dilatation"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->s, "dilatation stress"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->dsdt, "tangent coefficients"));
  PP_TRY(rc, pp_alloc(cap * (size_t)p->dim, sizeof(double), (void **)&s->G, "family vectors"));
  if (fracture && b->nbonds > 0)
    PP_TRY(rc, pp_alloc((size_t)b->nbonds, 1, (void **)&s->state, "bond states"));
  for (int k = 0; k < PP_MAX_CLASS; ++k)
    s->inv_x2[k] = k > 0 ? 1.0 / (b->cls_len[k] * b->cls_len[k]) : 0.0;

  family_coefficients(s);
  *out = s;
  return 0;
fail:
  pp_solid_destroy(&s);
  return rc;
}

int pp_solid_set_weights(pp_solid *s, const double *w) {
  const pp_bonds *b = s->b;
  const int64_t nb = b->nbonds;
  int rc = 0;
  free(s->wo), free(s->wr);
  s->wo = s->wr = NULL;
  PP_TRY(rc, pp_alloc((size_t)nb + 1, sizeof(float), (void **)&s->wo, "bond weights"));
  PP_TRY(rc, pp_alloc((size_t)nb + 1, sizeof(float), (void **)&s->wr, "bond weights"));
  for (int64_t k = 0; k < nb; ++k) s->wo[k] = (float)w[k];
  for (int64_t k = 0; k < nb; ++k) s->wr[k] = (float)w[b->mirror[k]];
  family_coefficients(s); /* m_i with the weights */
  return 0;
fail:
  free(s->wo), free(s->wr);
  s->wo = s->wr = NULL;
  return rc;
}

int pp_solid_set_threshold(pp_solid *s, const double *h) {
  free(s->hcr);
  s->hcr = NULL;
  PP_CALL(pp_alloc((size_t)s->p->cap, sizeof(double), (void **)&s->hcr, "threshold field"));
  for (pp_idx i = 0; i < s->n; ++i) s->hcr[i] = h[i];
  return 0;
}

int pp_solid_scale_moduli(pp_solid *s, const double *f) {
  PP_CALL(pp_alloc((size_t)s->p->cap, sizeof(double), (void **)&s->kfac, "modulus factors"));
  for (pp_idx i = 0; i < s->n; ++i) {
    s->kfac[i] = f[i];
    s->a[i] *= f[i];
    s->bcoef[i] *= f[i];
    s->dsdt[i] = s->a[i];
  }
  return 0;
}

/* The kernels take `keep` from cw != NULL, so the four arrays exist together or not at all. */
static void keep_free(pp_solid *s) {
  free(s->p0), free(s->cw), free(s->dcw), free(s->Gb);
  s->p0 = s->cw = s->dcw = s->Gb = NULL;
}

int pp_solid_keep_fluid_force(pp_solid *s, const double *p0) {
  if (!s->state) return 0; /* nothing can break: `keep` and `drop` are the same physics */
  int rc = 0;
  const size_t cap = (size_t)s->p->cap;
  keep_free(s);
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->p0, "initial effective stress"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->cw, "broken-bond fluid force"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&s->dcw, "broken-bond fluid force"));
  PP_TRY(rc, pp_alloc(cap * (size_t)s->dim, sizeof(double), (void **)&s->Gb, "broken-bond vectors"));
  for (pp_idx i = 0; i < s->n; ++i) s->p0[i] = p0 ? p0[i] : 0.0;
  return 0;
fail:
  keep_free(s);
  return rc;
}

void pp_solid_set_q(pp_solid *s, const double *q) {
  const pp_idx n = s->n;
  const int dim = s->dim;
#pragma omp parallel for default(none) shared(s, q, n, dim) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    s->q[i] = q ? q[i] : 0.0;
    s->c[i] = s->m[i] > 0 ? dim * s->q[i] / s->m[i] : 0.0;
  }
}

/* `broken_bond_fluid_force: keep` (MODEL.md "Pore fluid force (effective force principle)"):
 * the total force state is t_ij = t'_ij − S_r,i t_w,ij with t_w,ij = ω (d p_i / m_i) x.  The
 * option keeps the capillary part on broken bonds (the paper's "a broken bond still transmits
 * the fluid force"), so there
 *   t_ij = −S_r,i (d p_i / m_i) x = cw_i x,   cw_i = d (q_i − p'_0,i) / m_i,
 * because q_i = p'_0 − S_r,i p_i splits into the initial effective stress p'_0, carried by
 * the skeleton's intact bonds only (it is part of t'), and the capillary term −S_r,i p_i.
 * m_i is the fixed reference weighted volume (broken bonds stay in it), and a broken bond
 * adds (t_ij + t_ji) ξ/x β V_j = (cw_i + cw_j) β V_j ξ to f_i.  Pre-crack bonds are never
 * formed, so they carry nothing under either option.  Called right after q_i is final. */
static inline void keep_coef(pp_solid *s, pp_idx i, int dim) {
  s->cw[i] = s->m[i] > 0 ? dim * (s->q[i] - s->p0[i]) / s->m[i] : 0.0;
}

/* Lattice fast path (length classes, 3D): per-class tables replace the per-bond branches,
 * a broken bond contributes with weight 0 instead of a branch (under `keep`, its capillary
 * force instead).  `has_state` and `keep` are constants at each call, so the compiler
 * specialises the loops and `drop` runs the same code as before the option existed. */
static inline __attribute__((always_inline)) void force3_lattice(pp_solid *s, const double *u,
                                                                 double *f, const int has_state,
                                                                 const int keep, const int wt) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const pp_idx n = s->n;
  const double *X = p->x[0], *Y = p->x[1], *Z = p->x[2], *V = p->vol;
  const uint8_t *cls = b->cls, *st = s->state;
  const float *WO = s->wo, *WR = s->wr;
  const double *IX2 = s->inv_x2;
  double vf[PP_MAX_CLASS], vfx2[PP_MAX_CLASS];
  for (int c = 0; c < PP_MAX_CLASS; ++c) vf[c] = b->cls_vfrac[c], vfx2[c] = b->cls_vfrac[c] * s->inv_x2[c];
  /* ---- pass 1: dilatation */
#pragma omp parallel for default(none) \
    shared(s, b, u, n, X, Y, Z, V, cls, st, vf, WO, has_state, keep, wt) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double acc = 0;
    const double xi = X[i], yi = Y[i], zi = Z[i];
    const double ux = u[3 * (size_t)i], uy = u[3 * (size_t)i + 1], uz = u[3 * (size_t)i + 2];
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      const double dot = (X[j] - xi) * (u[3 * (size_t)j] - ux) + (Y[j] - yi) * (u[3 * (size_t)j + 1] - uy) +
                         (Z[j] - zi) * (u[3 * (size_t)j + 2] - uz);
      double w = (wt ? (double)WO[k] : vf[cls[k]]) * V[j];
      if (has_state) w *= (double)(1 - (st[k] & PP_BOND_BROKEN));
      acc += w * dot;
    }
    const double th = s->m[i] > 0 ? 3.0 * acc / s->m[i] : 0.0;
    s->theta[i] = th;
    if (s->qhook) {
      double q, dq;
      s->qhook(s->qctx, i, th, &q, &dq);
      const double inv = s->m[i] > 0 ? 3.0 / s->m[i] : 0.0;
      s->q[i] = q;
      s->c[i] = q * inv;
      s->dsdt[i] = s->a[i] + dq * inv;
      if (keep) s->dcw[i] = dq * inv; /* p'_0 is constant: ∂w/∂θ = ∂q/∂θ */
    }
    s->s[i] = s->a[i] * th + s->c[i];
    if (keep) keep_coef(s, i, 3);
  }
  /* ---- pass 2: force density */
  const double *S = s->s, *B = s->bcoef, *CW = s->cw;
#pragma omp parallel for default(none) \
    shared(b, u, f, n, X, Y, Z, V, cls, st, vf, vfx2, WO, WR, IX2, S, B, CW, has_state, keep, wt) \
    schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double fx = 0, fy = 0, fz = 0;
    const double xi = X[i], yi = Y[i], zi = Z[i], si = S[i], bi = B[i];
    const double cwi = keep ? CW[i] : 0.0;
    const double ux = u[3 * (size_t)i], uy = u[3 * (size_t)i + 1], uz = u[3 * (size_t)i + 2];
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      const double ex = X[j] - xi, ey = Y[j] - yi, ez = Z[j] - zi;
      const double dot = ex * (u[3 * (size_t)j] - ux) + ey * (u[3 * (size_t)j + 1] - uy) +
                         ez * (u[3 * (size_t)j + 2] - uz);
      const int c = cls[k];
      const double wo = wt ? (double)WO[k] : 0.0, wr = wt ? (double)WR[k] : 0.0;
      double coef = wt ? V[j] * ((wo * si + wr * S[j]) + IX2[c] * (wo * bi + wr * B[j]) * dot)
                       : V[j] * (vf[c] * (si + S[j]) + vfx2[c] * (bi + B[j]) * dot);
      if (keep) { /* a broken bond keeps t_ij + t_ji = (cw_i + cw_j) x (see keep_coef) */
        if (st[k] & PP_BOND_BROKEN)
          coef = wt ? V[j] * (wo * cwi + wr * CW[j]) : V[j] * vf[c] * (cwi + CW[j]);
      } else if (has_state) {
        coef *= (double)(1 - (st[k] & PP_BOND_BROKEN));
      }
      fx += coef * ex;
      fy += coef * ey;
      fz += coef * ez;
    }
    f[3 * (size_t)i] = fx;
    f[3 * (size_t)i + 1] = fy;
    f[3 * (size_t)i + 2] = fz;
  }
}

/* Any cloud, 2D or 3D; `keep` is a constant at each call (specialised like the lattice path). */
static inline __attribute__((always_inline)) void force_generic(pp_solid *s, const double *u,
                                                                double *f, const int keep) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const pp_idx n = s->n;
  const int dim = s->dim;
  const double *X = p->x[0], *Y = p->x[1], *Z = dim == 3 ? p->x[2] : NULL;
  /* ---- pass 1: dilatation */
#pragma omp parallel for default(none) shared(s, b, p, u, n, dim, X, Y, Z, keep) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double acc = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (!intact(s, k)) continue;
      const pp_idx j = b->j[k];
      acc += bw_own(s, k) * p->vol[j] * bond_dot(X, Y, Z, u, i, j, dim);
    }
    double th = s->m[i] > 0 ? dim * acc / s->m[i] : 0.0;
    s->theta[i] = th;
    if (s->qhook) { /* coupled: the constant stress follows the predicted pressure */
      double q, dq;
      s->qhook(s->qctx, i, th, &q, &dq);
      double inv = s->m[i] > 0 ? dim / s->m[i] : 0.0;
      s->q[i] = q;
      s->c[i] = q * inv;
      s->dsdt[i] = s->a[i] + dq * inv;
      if (keep) s->dcw[i] = dq * inv; /* p'_0 is constant: ∂w/∂θ = ∂q/∂θ */
    }
    s->s[i] = s->a[i] * th + s->c[i];
    if (keep) keep_coef(s, i, dim);
  }
  /* ---- pass 2: force density */
#pragma omp parallel for default(none) shared(s, b, p, u, f, n, dim, X, Y, Z, keep) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double fx = 0, fy = 0, fz = 0;
    const double si = s->s[i], bi = s->bcoef[i];
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (!intact(s, k)) {
        if (keep) { /* (cw_i + cw_j) β V_j ξ, see keep_coef */
          const pp_idx j = b->j[k];
          const double coef = p->vol[j] * (bw_own(s, k) * s->cw[i] + bw_rev(s, k) * s->cw[j]);
          fx += coef * (X[j] - X[i]);
          fy += coef * (Y[j] - Y[i]);
          if (Z) fz += coef * (Z[j] - Z[i]);
        }
        continue;
      }
      const pp_idx j = b->j[k];
      const double ex = X[j] - X[i], ey = Y[j] - Y[i], ez = Z ? Z[j] - Z[i] : 0.0;
      const double dot = bond_dot(X, Y, Z, u, i, j, dim);
      const double wo = bw_own(s, k), wr = bw_rev(s, k);
      const double coef =
          p->vol[j] * ((wo * si + wr * s->s[j]) + (wo * bi + wr * s->bcoef[j]) * dot * inv_x2(s, k));
      fx += coef * ex;
      fy += coef * ey;
      fz += coef * ez;
    }
    f[(size_t)i * dim] = fx;
    f[(size_t)i * dim + 1] = fy;
    if (Z) f[(size_t)i * 3 + 2] = fz;
  }
}

void pp_solid_force(pp_solid *s, const double *u, double *f) {
  const int keep = s->cw != NULL; /* set only with breakage state */
  if (s->dim == 3 && s->b->cls) { /* the common case: a 3D lattice */
    if (s->wo) { /* the surface correction's weights */
      if (keep) force3_lattice(s, u, f, 1, 1, 1);
      else if (s->state) force3_lattice(s, u, f, 1, 0, 1);
      else force3_lattice(s, u, f, 0, 0, 1);
    } else if (keep) {
      force3_lattice(s, u, f, 1, 1, 0);
    } else if (s->state) {
      force3_lattice(s, u, f, 1, 0, 0);
    } else {
      force3_lattice(s, u, f, 0, 0, 0);
    }
    return;
  }
  if (keep) force_generic(s, u, f, 1);
  else force_generic(s, u, f, 0);
}

/* The oracle's bond geometry from its definition: ξ, x = |ξ| and the extension e = M0·η. */
static double ref_extension(const pp_points *p, const double *u, pp_idx i, pp_idx j, double *xi,
                            double *x) {
  const int dim = p->dim;
  double x2 = 0, e = 0;
  for (int d = 0; d < dim; ++d) xi[d] = p->x[d][j] - p->x[d][i], x2 += xi[d] * xi[d];
  *x = sqrt(x2);
  for (int d = 0; d < dim; ++d) e += xi[d] / *x * (u[(size_t)j * dim + d] - u[(size_t)i * dim + d]);
  return e;
}

void pp_solid_force_ref(const pp_solid *s, const double *u, double *f, double *theta) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const int dim = s->dim;
  /* dilatation, straight from the definition θ_i = (d/m_i) Σ ω β V_j x e */
  for (pp_idx i = 0; i < s->n; ++i) {
    double acc = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (s->state && (s->state[k] & PP_BOND_BROKEN)) continue;
      pp_idx j = b->j[k];
      double xi[MAXD], x;
      const double e = ref_extension(p, u, i, j, xi, &x);
      acc += bw_own(s, k) * p->vol[j] * x * e;
    }
    theta[i] = s->m[i] > 0 ? dim * acc / s->m[i] : 0.0;
  }
  /* t_ij and t_ji bond by bond, then f_i = Σ (t_ij + t_ji) M0 β V_j */
  for (pp_idx i = 0; i < s->n; ++i) {
    double acc[MAXD] = {0, 0, 0};
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const int broken = s->state && (s->state[k] & PP_BOND_BROKEN);
      if (broken && !s->p0) continue; /* `drop`: no force at all */
      pp_idx j = b->j[k];
      double xi[MAXD], x;
      const double e = ref_extension(p, u, i, j, xi, &x);
      double tij = 0, tji = 0;
      if (broken) { /* `keep`: t_ij = −S_r,i (d p_i / m_i) x with −S_r,i p_i = q_i − p'_0,i */
        if (s->m[i] > 0) tij = dim * (s->q[i] - s->p0[i]) / s->m[i] * x;
        if (s->m[j] > 0) tji = dim * (s->q[j] - s->p0[j]) / s->m[j] * x;
        for (int d = 0; d < dim; ++d)
          acc[d] += (bw_own(s, k) * tij + bw_rev(s, k) * tji) * xi[d] / x * p->vol[j];
        continue;
      }
      const double fi = s->kfac ? s->kfac[i] : 1.0, fj = s->kfac ? s->kfac[j] : 1.0;
      if (s->m[i] > 0)
        tij = fi * (dim * s->kappa * theta[i] / s->m[i] * x +
                    s->alpha / s->m[i] * (e - theta[i] * x / dim)) +
              dim * s->q[i] / s->m[i] * x;
      if (s->m[j] > 0)
        tji = fj * (dim * s->kappa * theta[j] / s->m[j] * x +
                    s->alpha / s->m[j] * (e - theta[j] * x / dim)) +
              dim * s->q[j] / s->m[j] * x;
      for (int d = 0; d < dim; ++d)
        acc[d] += (bw_own(s, k) * tij + bw_rev(s, k) * tji) * xi[d] / x * p->vol[j];
    }
    for (int d = 0; d < dim; ++d) f[(size_t)i * dim + d] = acc[d];
  }
}

/* ------------------------------------------------------------------ breakage, damage */

double pp_solid_stretch(const pp_solid *s, const double *u, pp_idx i, int64_t k, int total) {
  const pp_points *p = s->p;
  const int dim = s->dim;
  pp_idx j = s->b->j[k];
  double dot = 0;
  for (int d = 0; d < dim; ++d)
    dot += (p->x[d][j] - p->x[d][i]) * (u[(size_t)j * dim + d] - u[(size_t)i * dim + d]);
  double st = dot * inv_x2(s, k);
  if (total) /* s − s_h */
    st += (s->q[i] / pp_solid_kappa(s, i) + s->q[j] / pp_solid_kappa(s, j)) / (2.0 * dim);
  return st;
}

int64_t pp_solid_break(pp_solid *s, const double *u, double s_cr, int total) {
  if (!s->state) return 0;
  const pp_bonds *b = s->b;
  const pp_idx n = s->n;
  int64_t broken = 0;
#pragma omp parallel for default(none) shared(s, b, u, n, s_cr, total) reduction(+ : broken) \
    schedule(static)
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (b->j[k] < i || s->state[k]) continue; /* each pair once, from its lower end */
      if (pp_solid_stretch(s, u, i, k, total) >= s_cr * pp_solid_threshold(s, i, k)) {
        s->state[k] |= PP_BOND_BROKEN;
        s->state[b->mirror[k]] |= PP_BOND_BROKEN;
        broken += 2;
      }
    }
  s->nbroken += broken;
  return broken;
}

double pp_solid_max_stretch(const pp_solid *s, const double *u, int total) {
  double m = -INFINITY;
  if (!s->state) return m;
  const pp_bonds *b = s->b;
  const pp_idx n = s->n;
#pragma omp parallel for default(none) shared(s, b, u, n, total) reduction(max : m) schedule(static)
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (b->j[k] < i || s->state[k]) continue;
      const double st = pp_solid_stretch(s, u, i, k, total) / pp_solid_threshold(s, i, k);
      if (st > m) m = st;
    }
  return m;
}

void pp_solid_protect(pp_solid *s, const uint8_t *mask, double dist) {
  if (!s->state) return;
  const pp_points *p = s->p;
  const pp_bonds *b = s->b;
  const int dim = s->dim;
  const double d2 = dist * dist * (1 + 1e-10);
  for (pp_idx i = 0; i < s->n; ++i) {
    int near = 0;
    for (pp_idx j = 0; j < s->n && !near; ++j) {
      if (!mask[j]) continue;
      double r2 = 0;
      for (int d = 0; d < dim; ++d) r2 += (p->x[d][j] - p->x[d][i]) * (p->x[d][j] - p->x[d][i]);
      near = r2 <= d2;
    }
    if (!near) continue;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      s->state[k] |= PP_BOND_UNBREAKABLE;
      s->state[b->mirror[k]] |= PP_BOND_UNBREAKABLE;
    }
  }
}

void pp_solid_damage(const pp_solid *s, double *zeta) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const pp_idx n = s->n;
#pragma omp parallel for default(none) shared(s, b, p, zeta, n) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double v = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k)
      if (intact(s, k)) v += pp_bond_vfrac(b, k) * p->vol[b->j[k]];
    zeta[i] = b->vol_all[i] > 0 ? 1.0 - v / b->vol_all[i] : 0.0;
  }
}

/* Union–find root with path halving. */
static pp_idx crack_root(pp_idx *lab, pp_idx i) {
  while (lab[i] != i) {
    lab[i] = lab[lab[i]];
    i = lab[i];
  }
  return i;
}

int64_t pp_solid_cracks(const pp_solid *s, const double *zeta, double threshold, pp_idx *lab) {
  const pp_bonds *b = s->b;
  const pp_idx n = s->n;
  const double reach = 1.01 * sqrt((double)s->dim) * b->spacing;
  for (pp_idx i = 0; i < n; ++i) lab[i] = zeta[i] >= threshold ? i : -1;
  for (pp_idx i = 0; i < n; ++i) {
    if (lab[i] < 0) continue;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (j < i || lab[j] < 0 || pp_bond_len(b, k) > reach) continue;
      const pp_idx ri = crack_root(lab, i), rj = crack_root(lab, j);
      if (ri != rj) lab[ri > rj ? ri : rj] = ri < rj ? ri : rj; /* the smaller index leads */
    }
  }
  int64_t count = 0;
  for (pp_idx i = 0; i < n; ++i)
    if (lab[i] >= 0) {
      lab[i] = crack_root(lab, i);
      count += lab[i] == i;
    }
  return count;
}

int64_t pp_solid_intact(const pp_solid *s, pp_idx i) {
  int64_t c = 0;
  for (int64_t k = s->b->ptr[i]; k < s->b->ptr[i + 1]; ++k) c += intact(s, k);
  return c;
}

/* C from W at unit strains and pairs of them (W is quadratic), then the normal block solved
 * for uniaxial stress (shears decouple on a cubic lattice). */
void pp_solid_uniaxial_moduli(const pp_solid *s, pp_idx i, double *E, double *nu) {
  const pp_points *p = s->p;
  const pp_bonds *b = s->b;
  const int dim = s->dim;
  const int nv = dim == 2 ? 3 : 6; /* Voigt: xx yy (zz) ; shears */
  static const int vi[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  static const int vi2[3][2] = {{0, 0}, {1, 1}, {0, 1}};
  double C[6][6] = {{0}};
  /* W of a strain given in Voigt form (engineering shears) */
  double unitW[6], pairW[6][6];
  for (int pass = 0; pass < 2; ++pass)
    for (int A = 0; A < nv; ++A)
      for (int B = pass ? A + 1 : A; B < (pass ? nv : A + 1); ++B) {
        double eps[3][3] = {{0}};
        for (int q = 0; q < (A == B ? 1 : 2); ++q) {
          int K = q ? B : A;
          int r = dim == 2 ? vi2[K][0] : vi[K][0], c = dim == 2 ? vi2[K][1] : vi[K][1];
          double v = (r == c) ? 1.0 : 0.5;
          eps[r][c] += v;
          if (r != c) eps[c][r] += v;
        }
        double tr = 0;
        for (int d = 0; d < dim; ++d) tr += eps[d][d];
        double dev[3][3];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) dev[r][c] = eps[r][c] - (r == c && r < dim ? tr / dim : 0);
        double w = 0.5 * pp_solid_kappa(s, i) * tr * tr, acc = 0;
        for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
          if (!intact(s, k)) continue;
          pp_idx j = b->j[k];
          double n[3] = {0, 0, 0}, x2 = 0;
          for (int d = 0; d < dim; ++d) n[d] = p->x[d][j] - p->x[d][i], x2 += n[d] * n[d];
          double x = sqrt(x2), q = 0;
          for (int r = 0; r < dim; ++r)
            for (int c = 0; c < dim; ++c) q += n[r] / x * dev[r][c] * n[c] / x;
          acc += bw_own(s, k) * p->vol[j] * x2 * q * q;
        }
        w += 0.5 * (s->kfac ? s->kfac[i] : 1.0) * s->alpha / s->m[i] * acc;
        if (!pass) unitW[A] = w;
        else pairW[A][B] = w;
      }
  for (int A = 0; A < nv; ++A) C[A][A] = 2 * unitW[A];
  for (int A = 0; A < nv; ++A)
    for (int B = A + 1; B < nv; ++B) C[A][B] = C[B][A] = pairW[A][B] - unitW[A] - unitW[B];
  /* uniaxial stress along x: solve C ε = e_x σ for the normal block (shears decouple on a
   * cubic lattice); S11 = ε_xx / σ, ν = −ε_yy / ε_xx */
  int nn = dim; /* normal components */
  double M[3][4];
  for (int r = 0; r < nn; ++r) {
    for (int c = 0; c < nn; ++c) M[r][c] = C[r][c];
    M[r][nn] = r == 0 ? 1.0 : 0.0;
  }
  for (int c = 0; c < nn; ++c) /* Gauss elimination, small and well conditioned */
    for (int r = c + 1; r < nn; ++r) {
      double f = M[r][c] / M[c][c];
      for (int k = c; k <= nn; ++k) M[r][k] -= f * M[c][k];
    }
  double e[3];
  for (int r = nn - 1; r >= 0; --r) {
    double v = M[r][nn];
    for (int k = r + 1; k < nn; ++k) v -= M[r][k] * e[k];
    e[r] = v / M[r][r];
  }
  *E = 1.0 / e[0];
  *nu = -e[1] / e[0];
}

