/*
 * pp_surface.c — bond weights that give every point the bulk family's fourth moment (see
 * surface.h).
 *
 * Per point i, with ν_k = β_k V_j / δ^d and q_k the distinct fourth-order monomials of the
 * bond, (x/δ)² n_a n_b n_c n_d (n = ξ/x; 15 in 3D, 5 in 2D), the weights c_k = exp(λ·q_k)
 * minimise the relative entropy Σ ν (c log c − c + 1) subject to Σ ν c q = T (the bulk
 * moments).  λ minimises the convex dual
 *     Φ(λ) = Σ_k ν_k exp(λ·q_k) − λ·T + (ρ/2) |λ|²,
 * by Newton's method with a backtracking line search: ∇Φ = Σ ν c q − T + ρ λ, ∇²Φ = Σ ν c q qᵀ
 * + ρ I (positive definite).  First with ρ → 0 (1e-14, only to keep ∇²Φ definite): the exact
 * moments, reached to round-off wherever positive weights can meet them (the faces).  Where
 * they cannot (edges, corners) Newton's λ runs off to infinity, the moments are not met or a
 * weight ends above EXACT_CAP, and the problem is solved again with the penalty ρ = PENALTY,
 * which bounds λ and with it the weights.
 */
#include "periporo/surface.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"

#define NQ_MAX 15
#define FULL_LATTICE (1 - 1e-9) /* points with m_i ≥ this × the largest m define the bulk moments
                                  on a lattice (the full families: identical to round-off) */
#define FULL_CLOUD 0.98 /* ... and on other clouds (jittered: no two families are the same) */
#define SAME_MOMENTS 1e-12 /* a family within this of the bulk moments (relative to their largest
                              entry) keeps c = 1: the interior of a lattice, to round-off */
#define PENALTY 1e-3 /* ρ over the bulk moments' largest entry, for the points whose exact
                        problem fails (edges, corners).  On t402's 3D bar (W = 8 Δ) E came out
                        0.87 / 0.85 / 0.71 / 0.16 % off the lattice's at ρ = 1e-5 / 1e-4 / 1e-3
                        / 1e-2, the weights in [0, 33] / [3e-42, 30] / [2e-4, 18] / [1e-3, 18];
                        the 2D bar (W = 10 Δ, only corners) 0.63 % at each: 1e-3 bounds the
                        weights without giving up much of the edges' moments */
#define EXACT 1e-11 /* moments met to this (relative) count as met */
#define EXACT_CAP 1e3 /* exact weights are given up for the penalised ones past this */
#define MAX_NEWTON 100
#define MAX_EXPONENT 40.0

/* The distinct index tuples a ≤ b (≤ c ≤ d) of a symmetric tensor of order 2 or 4. */
static int tuples(int dim, int order, int q[NQ_MAX][4]) {
  int n = 0;
  for (int a = 0; a < dim; ++a)
    for (int b = a; b < dim; ++b) {
      if (order == 2) {
        q[n][0] = a, q[n][1] = b, ++n;
        continue;
      }
      for (int c = b; c < dim; ++c)
        for (int d = c; d < dim; ++d) q[n][0] = a, q[n][1] = b, q[n][2] = c, q[n][3] = d, ++n;
    }
  return n;
}

typedef struct {
  const pp_points *p;
  const pp_bonds *b;
  int order;            /* 4: the solid's Σ W V ξ⊗ξ⊗ξ⊗ξ / x²; 2: the flow's Σ W V ξ⊗ξ / x */
  const uint8_t *which; /* a point flag both ends of a bond must have (NULL: every bond) */
  uint8_t flag;
  int nq;
  int qd[NQ_MAX][4];
  double inv_delta, inv_vol;
} family;

static inline int counts(const family *F, pp_idx i, pp_idx j) {
  return !F->which || ((F->which[i] & F->flag) && (F->which[j] & F->flag));
}

/* The monomials of bond k of point i, and its ν (0 for a bond that does not count). */
static double monomials(const family *F, pp_idx i, int64_t k, double *q) {
  const pp_points *p = F->p;
  const int dim = p->dim, nq = F->nq;
  const pp_idx j = F->b->j[k];
  double xi[3], x2 = 0;
  for (int d = 0; d < dim; ++d) xi[d] = p->x[d][j] - p->x[d][i], x2 += xi[d] * xi[d];
  if (F->order == 2) { /* (x/δ) n_a n_b = ξ_a ξ_b / (x δ) */
    const double sc = F->inv_delta / sqrt(x2);
    for (int a = 0; a < nq; ++a) q[a] = xi[F->qd[a][0]] * xi[F->qd[a][1]] * sc;
  } else { /* (x/δ)² n_a n_b n_c n_d = ξ_a ξ_b ξ_c ξ_d / (x² δ²) */
    const double sc = F->inv_delta * F->inv_delta / x2;
    for (int a = 0; a < nq; ++a)
      q[a] = xi[F->qd[a][0]] * xi[F->qd[a][1]] * xi[F->qd[a][2]] * xi[F->qd[a][3]] * sc;
  }
  if (!counts(F, i, j)) return 0.0;
  return pp_bond_vfrac(F->b, k) * p->vol[j] * F->inv_vol;
}

/* Solve H x = r in place (H symmetric positive definite, n × n, row-major; overwritten). */
static int cholesky_solve(int n, double *H, double *r) {
  for (int c = 0; c < n; ++c) {
    double d = H[c * n + c];
    for (int k = 0; k < c; ++k) d -= H[c * n + k] * H[c * n + k];
    if (!(d > 0)) return -1;
    d = sqrt(d);
    H[c * n + c] = d;
    for (int r2 = c + 1; r2 < n; ++r2) {
      double v = H[r2 * n + c];
      for (int k = 0; k < c; ++k) v -= H[r2 * n + k] * H[c * n + k];
      H[r2 * n + c] = v / d;
    }
  }
  for (int c = 0; c < n; ++c) {
    double v = r[c];
    for (int k = 0; k < c; ++k) v -= H[c * n + k] * r[k];
    r[c] = v / H[c * n + c];
  }
  for (int c = n - 1; c >= 0; --c) {
    double v = r[c];
    for (int k = c + 1; k < n; ++k) v -= H[k * n + c] * r[k];
    r[c] = v / H[c * n + c];
  }
  return 0;
}

/* Φ(λ) and the moments Σ ν c q of point i's family. */
static double dual(const double *nu, const double *Q, int64_t nb, int nq, const double *T,
                   double rho, const double *lam, double *M) {
  double phi = 0;
  for (int a = 0; a < nq; ++a) M[a] = 0, phi += 0.5 * rho * lam[a] * lam[a] - lam[a] * T[a];
  for (int64_t k = 0; k < nb; ++k) {
    double ex = 0;
    for (int a = 0; a < nq; ++a) ex += lam[a] * Q[k * nq + a];
    const double c = nu[k] * exp(fmin(ex, MAX_EXPONENT));
    phi += c;
    for (int a = 0; a < nq; ++a) M[a] += c * Q[k * nq + a];
  }
  return phi;
}

/* Newton's method on Φ with penalty rho from λ = 0: the mismatch left, or −1 when the moments
 * were not met or a weight ended above cap (the constraints pull λ off to infinity: no
 * positive weights meet them). */
static double solve_dual(const double *nu, const double *Q, int64_t nb, int nq, const double *T,
                         double tscale, double rho, double cap, double *lam) {
  double M[NQ_MAX], g[NQ_MAX], d[NQ_MAX], H[NQ_MAX * NQ_MAX], lt[NQ_MAX], Mt[NQ_MAX];
  for (int a = 0; a < nq; ++a) lam[a] = 0;
  double phi = dual(nu, Q, nb, nq, T, rho, lam, M);
  double mis = 0;
  const double lcap = log(cap);
  for (int it = 0; it < MAX_NEWTON; ++it) {
    mis = 0;
    for (int a = 0; a < nq; ++a) {
      g[a] = M[a] - T[a] + rho * lam[a];
      mis = fmax(mis, fabs(M[a] - T[a]));
    }
    double gmax = 0;
    for (int a = 0; a < nq; ++a) gmax = fmax(gmax, fabs(g[a]));
    if (mis <= SAME_MOMENTS * tscale || gmax <= 1e-3 * SAME_MOMENTS * tscale) break;
    for (int a = 0; a < nq * nq; ++a) H[a] = 0;
    for (int a = 0; a < nq; ++a) H[a * nq + a] = rho;
    for (int64_t k = 0; k < nb; ++k) {
      double ex = 0;
      for (int a = 0; a < nq; ++a) ex += lam[a] * Q[k * nq + a];
      const double ck = nu[k] * exp(fmin(ex, MAX_EXPONENT));
      for (int a = 0; a < nq; ++a)
        for (int e = 0; e <= a; ++e) H[a * nq + e] += ck * Q[k * nq + a] * Q[k * nq + e];
    }
    for (int a = 0; a < nq; ++a)
      for (int e = a + 1; e < nq; ++e) H[a * nq + e] = H[e * nq + a];
    for (int a = 0; a < nq; ++a) d[a] = -g[a];
    if (cholesky_solve(nq, H, d) != 0) break;
    double slope = 0;
    for (int a = 0; a < nq; ++a) slope += g[a] * d[a];
    double t = 1, phit = phi;
    int ok = 0;
    for (int ls = 0; ls < 40; ++ls, t *= 0.5) {
      for (int a = 0; a < nq; ++a) lt[a] = lam[a] + t * d[a];
      phit = dual(nu, Q, nb, nq, T, rho, lt, Mt);
      if (phit <= phi + 1e-4 * t * slope) {
        ok = 1;
        break;
      }
      if (ls == 0) { /* near the minimum Φ stalls at its round-off: take a full step that
                        still shrinks the gradient (Newton converges quadratically there) */
        double gt = 0;
        for (int a = 0; a < nq; ++a) gt = fmax(gt, fabs(Mt[a] - T[a] + rho * lt[a]));
        if (gt < 0.5 * gmax) {
          ok = 1;
          break;
        }
      }
    }
    if (!ok) break; /* no descent left at round-off: λ is as good as it gets */
    memcpy(lam, lt, (size_t)nq * sizeof *lam);
    memcpy(M, Mt, sizeof M);
    phi = phit;
  }
  if (!(mis <= EXACT * tscale)) return -1;
  for (int64_t k = 0; k < nb; ++k) {
    double ex = 0;
    for (int a = 0; a < nq; ++a) ex += lam[a] * Q[k * nq + a];
    if (ex > lcap) return -1;
  }
  return mis;
}

/* The weights of one point's family (nb bonds: nu, Q) into c; returns the mismatch left.
 * First the exact constraints (a vanishing penalty, only to keep the Hessian definite); where
 * they cannot be met within bounded weights, the penalised problem. */
static double point_weights(const double *nu, const double *Q, int64_t nb, int nq,
                            const double *T, double tscale, double *c) {
  double lam[NQ_MAX];
  double mis = solve_dual(nu, Q, nb, nq, T, tscale, 1e-14 * tscale, EXACT_CAP, lam);
  if (mis < 0) {
    solve_dual(nu, Q, nb, nq, T, tscale, PENALTY * tscale, INFINITY, lam);
    double M[NQ_MAX];
    dual(nu, Q, nb, nq, T, 0, lam, M);
    mis = 0;
    for (int a = 0; a < nq; ++a) mis = fmax(mis, fabs(M[a] - T[a]));
  }
  for (int64_t k = 0; k < nb; ++k) {
    double ex = 0;
    for (int a = 0; a < nq; ++a) ex += lam[a] * Q[k * nq + a];
    c[k] = exp(fmin(ex, MAX_EXPONENT));
  }
  return mis;
}

/* The weights c per bond into w: 1 exactly where the family already has the bulk moments, 0
 * for bonds that do not count.  mb_out (may be NULL): the bulk families' mean trace measure,
 * Σ ν (x/δ)² for order 4 (m / δ^(d+2)), Σ ν (x/δ) for order 2 (m_f / δ^(d+1)). */
static int family_weights(const family *F, double *w, double *mb_out, pp_surface_stats *st) {
  const pp_points *p = F->p;
  const pp_bonds *b = F->b;
  const pp_idx n = p->n;
  const int nq = F->nq;
  int rc = 0;
  double *M = NULL, *m = NULL;
  PP_TRY(rc, pp_alloc((size_t)n * nq + 1, sizeof(double), (void **)&M, "surface moments"));
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof(double), (void **)&m, "surface moments"));
  /* each point's moments, and its trace (m in units of δ^(d+2), m_f in δ^(d+1)) */
#pragma omp parallel for default(none) shared(F, b, n, nq, M, m) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double q[NQ_MAX], acc[NQ_MAX] = {0}, mm = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const double nu = monomials(F, i, k, q);
      for (int a = 0; a < nq; ++a) acc[a] += nu * q[a];
      const double x = pp_bond_len(b, k) * F->inv_delta;
      mm += nu * (F->order == 2 ? x : x * x);
    }
    for (int a = 0; a < nq; ++a) M[(size_t)i * nq + a] = acc[a];
    m[i] = mm;
  }
  /* the bulk: the mean over the fullest families, in point order */
  double mmax = 0, T[NQ_MAX] = {0}, cnt = 0, tscale = 0, mb = 0;
  for (pp_idx i = 0; i < n; ++i) mmax = fmax(mmax, m[i]);
  const double full = (b->cls ? FULL_LATTICE : FULL_CLOUD) * mmax;
  for (pp_idx i = 0; i < n; ++i)
    if (m[i] >= full && mmax > 0) {
      for (int a = 0; a < nq; ++a) T[a] += M[(size_t)i * nq + a];
      mb += m[i];
      cnt += 1;
    }
  for (int a = 0; a < nq; ++a) T[a] = cnt > 0 ? T[a] / cnt : 0, tscale = fmax(tscale, fabs(T[a]));
  if (mb_out) *mb_out = cnt > 0 ? mb / cnt : 0;
  int64_t corrected = 0;
  double worst = 0, cmin = 1, cmax = 1;
  pp_idx worst_point = -1;
  int err = 0;
#pragma omp parallel default(none) shared(F, b, n, nq, M, m, T, tscale, w, err) \
    reduction(+ : corrected) reduction(min : cmin) reduction(max : cmax)
  {
    int64_t cap = 0;
    double *nu = NULL, *Q = NULL, *c = NULL;
#pragma omp for schedule(dynamic, 64)
    for (pp_idx i = 0; i < n; ++i) {
      const int64_t nb = b->ptr[i + 1] - b->ptr[i];
      double mis = 0;
      for (int a = 0; a < nq; ++a) mis = fmax(mis, fabs(M[(size_t)i * nq + a] - T[a]));
      if (nb == 0 || m[i] == 0 || mis <= SAME_MOMENTS * tscale) {
        for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) w[k] = counts(F, i, b->j[k]) ? 1.0 : 0.0;
        M[(size_t)i * nq] = 0; /* reused below as the mismatch left */
        continue;
      }
      if (nb > cap) {
        free(nu), free(Q), free(c);
        cap = nb;
        nu = malloc((size_t)cap * sizeof *nu);
        Q = malloc((size_t)cap * nq * sizeof *Q);
        c = malloc((size_t)cap * sizeof *c);
        if (!nu || !Q || !c) {
#pragma omp atomic write
          err = 1;
          cap = 0;
          continue;
        }
      }
      for (int64_t k = 0; k < nb; ++k) nu[k] = monomials(F, i, b->ptr[i] + k, Q + k * nq);
      M[(size_t)i * nq] = point_weights(nu, Q, nb, nq, T, tscale, c) / tscale;
      for (int64_t k = 0; k < nb; ++k) {
        if (nu[k] == 0) {
          w[b->ptr[i] + k] = 0.0;
          continue;
        }
        w[b->ptr[i] + k] = c[k];
        cmin = fmin(cmin, c[k]);
        cmax = fmax(cmax, c[k]);
      }
      corrected++;
    }
    free(nu), free(Q), free(c);
  }
  if (err) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory for the surface weights");
  for (pp_idx i = 0; i < n; ++i)
    if (M[(size_t)i * nq] > worst) worst = M[(size_t)i * nq], worst_point = i;
  if (st) *st = (pp_surface_stats){corrected, worst, worst_point, cmin, cmax};
fail:
  free(M);
  free(m);
  return rc;
}

static void family_init(family *F, const pp_points *p, const pp_bonds *b, int order) {
  memset(F, 0, sizeof *F);
  F->p = p, F->b = b, F->order = order;
  F->nq = tuples(p->dim, order, F->qd);
  F->inv_delta = 1.0 / b->horizon;
  F->inv_vol = pow(F->inv_delta, p->dim);
}

int pp_surface_weights(const pp_points *p, const pp_bonds *b, double *w, pp_surface_stats *st) {
  family F;
  family_init(&F, p, b, 4);
  PP_CALL(family_weights(&F, w, NULL, st));
  for (int64_t k = 0; k < b->nbonds; ++k) w[k] *= pp_bond_vfrac(b, k); /* W = β c */
  return 0;
}

int pp_surface_flow_weights(const pp_points *p, const pp_bonds *b, const double *mf, double *w,
                            pp_surface_stats *st) {
  family F;
  family_init(&F, p, b, 2);
  F.which = p->flags;
  F.flag = PP_PT_POROUS;
  double mb = 0;
  PP_CALL(family_weights(&F, w, &mb, st));
  if (!(mb > 0)) return 0; /* no porous family: no flow, nothing to scale */
  /* f = c m_f,i / m_f,bulk, so that d f_ij / m_f,i = d c_ij / m_f,bulk; 1 where c is 1 and the
   * family is full (the interior keeps its conductances bitwise) */
  const pp_idx n = p->n;
#pragma omp parallel for default(none) shared(p, b, n, mf, w, mb, F) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    int all1 = 1;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k)
      if (counts(&F, i, b->j[k])) all1 &= w[k] == 1.0;
    const double r = mf[i] * F.inv_vol * F.inv_delta / mb;
    if (all1 && fabs(r - 1) <= SAME_MOMENTS) continue;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) w[k] *= r;
  }
  return 0;
}
