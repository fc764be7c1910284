/*
 * t502-fluid-flow — the nonlocal Darcy flow state, fracture flow and the conductance matrix
 * (MODEL.md "Unsaturated flow"), on 2D and 3D lattice blocks of spacing Δ = 1 mm, δ = 3.05 Δ.
 *
 * (a) Oracle: pp_flow_rate equals the serial per-bond pp_flow_rate_ref (which recomputes
 *     m_f, x and c_ij from their definitions) to 1e-12 of max |Q| (summation order and
 *     table-vs-sqrt lengths differ: round-off only), with a random suction field, gravity,
 *     non-porous points, broken bonds, partial volumes and fracture flow; conductances and
 *     rates are bitwise identical at 1 and 2 threads; chat[b] == chat[mirror[b]] bitwise.
 * (b) Conservation: |Σ V_i Q_i| ≤ 1e-12 Σ |V_i Q_i| for that field (bond terms cancel
 *     exactly; only the final sums round).
 * (c) Exactness: saturated (p ≥ 0, k_r = 1), p = c0 + ½ xᵀA x + b·x with gravity on:
 *     Q_i = k̂ tr A at points ≥ 2δ from the boundary, to 1e-9 relative (p differences of
 *     O(10 Pa) taken from values of O(1e5 Pa) lose ~1e-11 relative; 1e-9 is a safe margin).
 * (d) Continuum value: at an interior bond chat·x = 2 d k̂ / m_f (1e-14 relative, the same
 *     arithmetic), m_f equals the lattice sum Σ √k Δ^(d+1) (1e-12), and the lattice/continuum
 *     ratio m_f / (π δ⁴) in 3D, m_f / (2π δ³/3) in 2D is printed and must lie within 10 %:
 *     at r = 3.05 the lattice quadrature of ∫ x dV over the ball is not exact (a one-point
 *     rule per cell, cells cut by the sphere counted whole or not at all) and does not
 *     improve as Δ → 0 at fixed r.
 * (e) Matrix: the DOF-level upper CSR passes pp_csr_check with the diagonal first in each
 *     row; a dense full A assembled column by column as −V (Q(s e_c) − Q(0)) / s is symmetric
 *     (1e-12 of max |A|) and equals the CSR in the upper triangle (1e-9 of max |A|: the
 *     difference quotient of Q loses ~ρ g Δ / s of the gravity term Q(0) to round-off);
 *     A p = −V (Q(p) − Q(0)) for random p (1e-10); with prescribed-pressure porous points
 *     A is positive definite (dense Cholesky succeeds, xᵀAx > 0 for random x); with every
 *     porous point a DOF its rows sum to zero (1e-12 of the diagonal); a second call with
 *     other conductances keeps the pattern and refreshes the values.
 * (g) Directional derivative: pp_flow_rate_jvp (the analytic (∂Q/∂p) z that the flow
 *     stage's GMRES applies) equals central differences [Q(p + εz) − Q(p − εz)] / 2ε with the
 *     conductances refreshed at p ± εz, on (a)'s field (gravity, fracture flow, broken
 *     bonds, non-porous points, saturated points) with a tenth of the points at 20–80 Pa of
 *     suction (k_r's regularised branch; the joint is at about 740 Pa) and z ∈ [−1, 1] kPa:
 *     at ε = 1e-4 (perturbations of at most 0.1 Pa, none crossing a kink of k_r) to 1e-6 of
 *     max |dQ| (measured 1.5e-8 in 2D, 2.6e-8 in 3D), and the difference must fall as ε², the
 *     truncation error of central differences, not stay put as a wrong derivative's would:
 *     at ε = 1e-3 at least 30 times larger (measured 100; at 1e-5 round-off sets in, 2e-9).
 *     The k_r term must matter: without it the product differs by more than 1e-3 of
 *     max |dQ| (measured 0.22–0.32).  1 and 2 threads give the same bits.
 * (f) Fracture flow: all bonds across a mid plane broken and the plane opened by w = 1e-4 m:
 *     the fracture points (ζ ≥ ζ_fr = 0.3, between the first layer's ζ ≈ 0.39 and the
 *     second's ≈ 0.2) are exactly the two layers beside the plane, a_f equals the mean of
 *     ξ·η/x = w cos ψ over each point's broken bonds (1e-12), chat of intact bonds between
 *     fracture points equals d k_r ā²/(12 μ_w) (1/m_f,i + 1/m_f,j)/x (1e-12) and has jumped by
 *     > 10⁴, and every other bond's chat (broken ones included) is bitwise unchanged.
 */
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/fluid.h"
#include "periporo/points.h"
#include "periporo/solid.h"

#define H 1e-3
#define DELTA (3.05 * H)
#define PI 3.14159265358979323846

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static void set_threads(int t) {
#ifdef _OPENMP
  omp_set_num_threads(t);
#else
  (void)t;
#endif
}

typedef struct {
  pp_points *p;
  pp_cells *c;
  pp_bonds *b;
  pp_flow *f;
  pp_flow_params par;
  double L;
} fixture;

/* The bar scene's soil and water; gravity (when on) along −e_d. */
static pp_flow_params params(int dim, int gravity) {
  pp_flow_params par;
  memset(&par, 0, sizeof par);
  par.ret = (pp_retention){1.25, 0.45403, 100e3, 0.0, 1.0}; /* the bar scene's soil */
  par.conductivity = 1e-8;
  par.water_density = 1000.0;
  par.gravity = 9.81;
  if (gravity) par.gravity_vec[dim - 1] = -9.81;
  par.viscosity = 1.0e-3;
  return par;
}

/* Block of side³ (side²) points; points with x_0 < `mould` are made non-porous. */
static int setup(fixture *fx, int dim, int side, pp_partial_volume pv, int gravity, double mould,
                 int fracture) {
  pp_idx ns[3] = {side, side, side};
  memset(fx, 0, sizeof *fx);
  fx->L = side * H;
  fx->par = params(dim, gravity);
  CHECK(pp_points_block(dim, ns, H, &fx->p) == 0, "block");
  if (!fx->p) return 0;
  CHECK(pp_cells_renumber(fx->p, pp_bonds_radius(DELTA, H, pv), &fx->c) == 0, "cells");
  CHECK(pp_bonds_build(fx->p, fx->c, DELTA, pv, NULL, 0, &fx->b) == 0, "bonds");
  if (!fx->b) return 0;
  for (pp_idx i = 0; i < fx->p->n; ++i)
    if (fx->p->x[0][i] < mould) fx->p->flags[i] &= (uint8_t)~PP_PT_POROUS;
  CHECK(pp_flow_create(fx->p, fx->b, &fx->par, fracture, &fx->f) == 0, "flow: %s",
        pp_error_message());
  return fx->f != NULL;
}

static void teardown(fixture *fx) {
  pp_flow_destroy(&fx->f);
  pp_bonds_destroy(&fx->b);
  pp_cells_destroy(&fx->c);
  pp_points_destroy(&fx->p);
}

/* At least `margin` from every face of the block. */
static int interior(const fixture *fx, pp_idx i, double margin) {
  for (int d = 0; d < fx->p->dim; ++d)
    if (fx->p->x[d][i] < margin || fx->p->x[d][i] > fx->L - margin) return 0;
  return 1;
}

/* A suction field spanning k_r over orders of magnitude, some points saturated. */
static void random_pressure(const fixture *fx, double *p, unsigned long long *seed) {
  for (pp_idx i = 0; i < fx->p->n; ++i) {
    double r = urand(seed);
    p[i] = r > 0.8 ? 1e4 * r : -1e5 * exp(3.0 * r);
  }
}

/* Break every `every`-th pair (both directions). */
static void break_some(const fixture *fx, uint8_t *st, int every) {
  const pp_bonds *b = fx->b;
  for (pp_idx i = 0; i < fx->p->n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k)
      if (b->j[k] > i && (k % every) == 0) {
        st[k] |= PP_BOND_BROKEN;
        st[b->mirror[k]] |= PP_BOND_BROKEN;
      }
}

/* chat[b] and chat[mirror[b]] carry the same bits for every bond. */
static int chat_symmetric(const fixture *fx) {
  for (int64_t k = 0; k < fx->b->nbonds; ++k)
    if (memcmp(&fx->f->chat[k], &fx->f->chat[fx->b->mirror[k]], sizeof(double)) != 0) return 0;
  return 1;
}

/* (a)'s field: random suction, displacements of 1 µm (fracture widths), damage in [0, 1]
 * around the threshold 0.5 (about half the points are fracture points), every 7th pair
 * broken */
static void random_state(const fixture *fx, double *p, double *u, double *zeta, uint8_t *st,
                         unsigned long long *seed) {
  const pp_idx n = fx->p->n;
  random_pressure(fx, p, seed);
  for (size_t k = 0; k < (size_t)n * fx->p->dim; ++k) u[k] = 1e-6 * urand(seed);
  for (pp_idx i = 0; i < n; ++i) zeta[i] = 0.5 + 0.5 * urand(seed);
  break_some(fx, st, 7);
}

/* A random_state field in new arrays (the caller frees them). */
static void random_field(const fixture *fx, unsigned long long *seed, double **p, double **u,
                         double **zeta, uint8_t **st) {
  const size_t n = (size_t)fx->p->n;
  *p = calloc(n, sizeof **p);
  *u = calloc(n * fx->p->dim, sizeof **u);
  *zeta = calloc(n, sizeof **zeta);
  *st = calloc((size_t)fx->b->nbonds, 1);
  random_state(fx, *p, *u, *zeta, *st, seed);
}

/* ---------------------------------------------------------------- (a), (b) */
static void oracle(int dim, int side, pp_partial_volume pv) {
  fixture fx;
  if (!setup(&fx, dim, side, pv, 1, 1.6 * H, 1)) {
    teardown(&fx);
    return;
  }
  const pp_idx n = fx.p->n;
  const int64_t nb = fx.b->nbonds;
  unsigned long long seed = 2024 + dim;
  double *p, *u, *zeta;
  uint8_t *st;
  random_field(&fx, &seed, &p, &u, &zeta, &st);
  double *q1 = calloc((size_t)n, sizeof *q1), *q2 = calloc((size_t)n, sizeof *q2);
  double *qr = calloc((size_t)n, sizeof *qr), *chat1 = malloc((size_t)nb * sizeof *chat1);
  double *kr1 = malloc((size_t)n * sizeof *kr1), *ap1 = malloc((size_t)n * sizeof *ap1);

  /* the same update and rate at 1 and 2 threads: identical bits */
  set_threads(1);
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.5);
  memcpy(chat1, fx.f->chat, (size_t)nb * sizeof *chat1);
  memcpy(kr1, fx.f->kr, (size_t)n * sizeof *kr1);
  memcpy(ap1, fx.f->aperture, (size_t)n * sizeof *ap1);
  pp_flow_rate(fx.f, p, q1);
  set_threads(2);
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.5);
  pp_flow_rate(fx.f, p, q2);
  CHECK(memcmp(chat1, fx.f->chat, (size_t)nb * sizeof *chat1) == 0, "chat: 1 vs 2 threads");
  CHECK(memcmp(kr1, fx.f->kr, (size_t)n * sizeof *kr1) == 0, "k_r: 1 vs 2 threads");
  CHECK(memcmp(ap1, fx.f->aperture, (size_t)n * sizeof *ap1) == 0, "a_f: 1 vs 2 threads");
  CHECK(memcmp(q1, q2, (size_t)n * sizeof *q1) == 0, "Q: 1 vs 2 threads");
  CHECK(chat_symmetric(&fx), "chat[b] != chat[mirror[b]]");

  /* the field really exercises what it should */
  int64_t nfrac = 0, nzero = 0;
  double krmin = 1, krmax = 0;
  const double kmat = fx.par.conductivity / (fx.par.water_density * fx.par.gravity);
  for (pp_idx i = 0; i < n; ++i) {
    if (fx.p->flags[i] & PP_PT_POROUS) krmin = fmin(krmin, fx.f->kr[i]), krmax = fmax(krmax, fx.f->kr[i]);
    for (int64_t k = fx.b->ptr[i]; k < fx.b->ptr[i + 1]; ++k) {
      const pp_idx j = fx.b->j[k];
      const int both = (fx.p->flags[i] & fx.p->flags[j] & PP_PT_POROUS) != 0;
      if (!both) nzero += fx.f->chat[k] != 0.0;
      if (both && fx.f->chat[k] * pp_bond_len(fx.b, k) >
                      1.01 * dim * kmat * (1 / fx.f->mf[i] + 1 / fx.f->mf[j]))
        ++nfrac;
    }
    if (!(fx.p->flags[i] & PP_PT_POROUS)) {
      CHECK(fx.f->mf[i] == 0.0 && q1[i] == 0.0, "non-porous point %d has m_f or Q", (int)i);
    }
  }
  CHECK(nzero == 0, "%lld bonds to non-porous points conduct", (long long)nzero);
  CHECK(nfrac > 0, "no bond carries fracture flow");
  CHECK(krmin < 1e-3 * krmax, "k_r varies too little: %g .. %g", krmin, krmax);

  pp_flow_rate_ref(fx.f, p, qr);
  double qbig = 0, err = 0;
  for (pp_idx i = 0; i < n; ++i) {
    qbig = fmax(qbig, fabs(qr[i]));
    err = fmax(err, fabs(q1[i] - qr[i]));
  }
  printf("%dD rate vs _ref: %.2g of max |Q|\n", dim, err / qbig);
  CHECK(qbig > 0, "zero reference rate");
  CHECK(err <= 1e-12 * qbig, "%dD rate vs _ref: %g of %g", dim, err, qbig);

  /* (b) conservation: pair terms cancel exactly, only the sums round */
  double total = pp_flow_total(fx.f, q1), absum = 0;
  for (pp_idx i = 0; i < n; ++i) absum += fabs(fx.p->vol[i] * q1[i]);
  printf("%dD conservation: |sum V Q| = %.3g of sum |V Q| = %.3g (%lld fracture bonds)\n", dim,
         fabs(total), absum, (long long)nfrac);
  CHECK(fabs(total) <= 1e-12 * absum, "%dD water not conserved: %g of %g", dim, total, absum);
  set_threads(2);
  CHECK(pp_flow_total(fx.f, q1) == total, "total depends on the thread count");

  free(p), free(u), free(zeta), free(q1), free(q2), free(qr), free(chat1), free(kr1), free(ap1);
  free(st);
  teardown(&fx);
}

/* ---------------------------------------------------------------- (c), (d) */
static void exactness(int dim, int side, pp_partial_volume pv) {
  fixture fx;
  if (!setup(&fx, dim, side, pv, 1, -1.0, 0)) {
    teardown(&fx);
    return;
  }
  const pp_idx n = fx.p->n;
  double *p = calloc((size_t)n, sizeof *p), *q = calloc((size_t)n, sizeof *q);
  const double A[3][3] = {{3e6, 1e6, -5e5}, {1e6, -2e6, 7e5}, {-5e5, 7e5, 4e6}};
  const double bv[3] = {2e4, -1e4, 3e4};
  double trA = 0;
  for (int d = 0; d < dim; ++d) trA += A[d][d];
  for (pp_idx i = 0; i < n; ++i) {
    double v = 1e5; /* keeps p ≥ 0: saturated, k_r = 1 */
    for (int a = 0; a < dim; ++a) {
      v += bv[a] * fx.p->x[a][i];
      for (int c = 0; c < dim; ++c) v += 0.5 * A[a][c] * fx.p->x[a][i] * fx.p->x[c][i];
    }
    p[i] = v;
    CHECK(v >= 0, "pressure went negative");
  }
  /* no fracture data: pure matrix flow with k_r = 1 everywhere */
  pp_flow_update_conductivity(fx.f, p, NULL, NULL, NULL, 0.5);
  pp_flow_rate(fx.f, p, q);
  const double khat = fx.par.conductivity / (fx.par.water_density * fx.par.gravity);
  const double want = khat * trA;
  int checked = 0, bad = 0;
  double worst = 0;
  for (pp_idx i = 0; i < n; ++i) {
    if (!interior(&fx, i, 2 * DELTA)) continue;
    ++checked;
    worst = fmax(worst, fabs(q[i] - want) / fabs(want));
    bad += fabs(q[i] - want) > 1e-9 * fabs(want);
  }
  printf("%dD quadratic (%s partial volumes): %d interior points, worst relative error %.2g\n",
         dim, pv == PP_PARTIAL_NONE ? "no" : "linear", checked, worst);
  CHECK(checked > 0, "no interior point");
  CHECK(bad == 0, "%dD quadratic: %d of %d interior points off (worst %g relative)", dim, bad,
        checked, worst);

  /* (d) continuum value, on the family without partial volumes */
  if (pv == PP_PARTIAL_NONE) {
    pp_idx i0 = -1;
    for (pp_idx i = 0; i < n && i0 < 0; ++i)
      if (interior(&fx, i, 2 * DELTA)) i0 = i;
    double lat = 0; /* Σ √k Δ^(d+1) over the lattice family, k = |offset|² ≤ r² */
    const int R = 4;
    for (int a = -R; a <= R; ++a)
      for (int c = -R; c <= R; ++c)
        for (int e = (dim == 3 ? -R : 0); e <= (dim == 3 ? R : 0); ++e) {
          const int k = a * a + c * c + e * e;
          if (k > 0 && k <= 9.3025 + 1e-9) lat += sqrt((double)k);
        }
    lat *= pow(H, dim + 1);
    const double mf = fx.f->mf[i0];
    const double cont = dim == 3 ? PI * pow(DELTA, 4) : 2 * PI * pow(DELTA, 3) / 3;
    const double c_cont = dim == 3 ? 6 * khat / (PI * pow(DELTA, 4))
                                   : 6 * khat / (PI * pow(DELTA, 3));
    CHECK(fabs(mf - lat) <= 1e-12 * lat, "m_f %.17g vs lattice sum %.17g", mf, lat);
    int bad_c = 0;
    double c_lat = 0;
    for (int64_t k = fx.b->ptr[i0]; k < fx.b->ptr[i0 + 1]; ++k) {
      c_lat = fx.f->chat[k] * pp_bond_len(fx.b, k);
      bad_c += fabs(c_lat - 2 * dim * khat / mf) > 1e-14 * c_lat;
    }
    CHECK(bad_c == 0, "%d interior bonds with c != 2 d khat / m_f", bad_c);
    printf("%dD continuum: m_f lattice/continuum = %.4f, c lattice/continuum = %.4f\n", dim,
           mf / cont, c_lat / c_cont);
    CHECK(fabs(mf / cont - 1) < 0.10, "%dD m_f lattice/continuum %g not within 10 %%", dim,
          mf / cont);
  }
  free(p), free(q);
  teardown(&fx);
}

/* ---------------------------------------------------------------- (e) */

/* y = A x for the upper-stored symmetric CSR. */
static void sym_mul(const pp_csr *a, const double *x, double *y) {
  for (pp_idx r = 0; r < a->nrows; ++r) y[r] = 0;
  for (pp_idx r = 0; r < a->nrows; ++r)
    for (int64_t e = a->ptr[r]; e < a->ptr[r + 1]; ++e) {
      const pp_idx c = a->col[e];
      y[r] += a->val[e] * x[c];
      if (c != r) y[c] += a->val[e] * x[r];
    }
}

/* −V (Q(p) − Q(0)) on the DOFs of a point field p. */
static void minus_vdq(const fixture *fx, const int32_t *dof, const double *p, const double *q0,
                      double *q, double *out) {
  pp_flow_rate(fx->f, p, q);
  for (pp_idx i = 0; i < fx->p->n; ++i)
    if (dof[i] >= 0) out[dof[i]] = -fx->p->vol[i] * (q[i] - q0[i]);
}

static void matrix(int dim, int side, int prescribed) {
  fixture fx;
  if (!setup(&fx, dim, side, PP_PARTIAL_LINEAR, 1, 1.6 * H, 1)) {
    teardown(&fx);
    return;
  }
  const pp_idx n = fx.p->n;
  const int64_t nb = fx.b->nbonds;
  unsigned long long seed = 77 + dim + prescribed;
  double *p = calloc((size_t)n, sizeof *p), *u = calloc((size_t)n * dim, sizeof *u);
  double *zeta = calloc((size_t)n, sizeof *zeta), *q0 = calloc((size_t)n, sizeof *q0);
  double *q = calloc((size_t)n, sizeof *q), *e = calloc((size_t)n, sizeof *e);
  int32_t *dof = malloc((size_t)n * sizeof *dof);
  uint8_t *st = calloc((size_t)nb, 1);
  random_pressure(&fx, p, &seed);
  for (size_t k = 0; k < (size_t)n * dim; ++k) u[k] = 1e-6 * urand(&seed);
  for (pp_idx i = 0; i < n; ++i) zeta[i] = 0.5 + 0.5 * urand(&seed);
  break_some(&fx, st, 5);
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.5);
  /* DOFs: porous points, numbered in reverse point order (columns must be sorted), except a
   * prescribed-pressure layer at the top when asked */
  int64_t ndof = 0;
  for (pp_idx i = n - 1; i >= 0; --i) {
    const int fixed = prescribed && fx.p->x[dim - 1][i] > fx.L - 1.6 * H;
    dof[i] = (fx.p->flags[i] & PP_PT_POROUS) && !fixed ? (int32_t)ndof++ : -1;
  }
  pp_csr a;
  memset(&a, 0, sizeof a);
  CHECK(pp_flow_matrix(fx.f, dof, ndof, &a) == 0, "matrix: %s", pp_error_message());
  if (!a.ptr) goto done;
  CHECK(pp_csr_check(&a, true) == 0, "CSR invariants: %s", pp_error_message());
  CHECK(a.nrows == ndof, "rows %d vs %lld DOFs", (int)a.nrows, (long long)ndof);
  int diag_first = 1;
  for (pp_idx r = 0; r < a.nrows; ++r) diag_first &= a.ptr[r + 1] > a.ptr[r] && a.col[a.ptr[r]] == r;
  CHECK(diag_first, "diagonal not first in every row");

  /* dense full A, column by column from the rate: A e_c = −V (Q(s e_c) − Q(0)) / s */
  const size_t nd = (size_t)ndof;
  double *F = calloc(nd * nd, sizeof *F), *col = calloc(nd, sizeof *col);
  const double sc = 1e4; /* Pa */
  memset(e, 0, (size_t)n * sizeof *e);
  pp_flow_rate(fx.f, e, q0); /* Q(0): gravity alone */
  for (pp_idx i = 0; i < n; ++i) {
    if (dof[i] < 0) continue;
    e[i] = sc;
    minus_vdq(&fx, dof, e, q0, q, col);
    e[i] = 0;
    for (size_t r = 0; r < nd; ++r) F[r * nd + (size_t)dof[i]] = col[r] / sc;
  }
  double fmaxabs = 0, asym = 0, diff = 0;
  for (size_t r = 0; r < nd; ++r)
    for (size_t c = 0; c < nd; ++c) {
      fmaxabs = fmax(fmaxabs, fabs(F[r * nd + c]));
      asym = fmax(asym, fabs(F[r * nd + c] - F[c * nd + r]));
    }
  /* the CSR upper triangle vs the dense matrix (entries outside the pattern must be 0) */
  double *U = calloc(nd * nd, sizeof *U);
  for (pp_idx r = 0; r < a.nrows; ++r)
    for (int64_t k = a.ptr[r]; k < a.ptr[r + 1]; ++k) U[(size_t)r * nd + (size_t)a.col[k]] = a.val[k];
  for (size_t r = 0; r < nd; ++r)
    for (size_t c = r; c < nd; ++c) diff = fmax(diff, fabs(U[r * nd + c] - F[r * nd + c]));
  printf("%dD matrix (%s): %lld DOFs, %lld entries; asymmetry %.2g, CSR vs dense %.2g\n", dim,
         prescribed ? "prescribed layer" : "all DOFs", (long long)ndof, (long long)a.nnz,
         asym / fmaxabs, diff / fmaxabs);
  CHECK(fmaxabs > 0, "zero matrix");
  CHECK(asym <= 1e-12 * fmaxabs, "dense A asymmetric: %g of %g", asym, fmaxabs);
  CHECK(diff <= 1e-9 * fmaxabs, "CSR vs dense A: %g of %g", diff, fmaxabs);

  /* A p = −V (Q(p) − Q(0)) for random p on the DOFs (0 at prescribed points) */
  double *x = calloc(nd, sizeof *x), *y = calloc(nd, sizeof *y), *z = calloc(nd, sizeof *z);
  memset(e, 0, (size_t)n * sizeof *e);
  for (pp_idx i = 0; i < n; ++i)
    if (dof[i] >= 0) e[i] = x[dof[i]] = 1e4 * urand(&seed);
  sym_mul(&a, x, y);
  minus_vdq(&fx, dof, e, q0, q, z);
  double err = 0, ref = 0;
  for (size_t r = 0; r < nd; ++r) err = fmax(err, fabs(y[r] - z[r])), ref = fmax(ref, fabs(z[r]));
  CHECK(ref > 0 && err <= 1e-10 * ref, "A p vs -V dQ: %g of %g", err, ref);

  if (prescribed) {
    /* positive definite: dense Cholesky of the full matrix, and xᵀAx > 0 */
    int spd = 1;
    for (size_t k = 0; k < nd && spd; ++k) {
      double d = U[k * nd + k];
      for (size_t m = 0; m < k; ++m) d -= F[k * nd + m] * F[k * nd + m];
      if (!(d > 0)) {
        spd = 0;
        break;
      }
      d = sqrt(d);
      F[k * nd + k] = d;
      for (size_t r = k + 1; r < nd; ++r) {
        double v = U[k * nd + r];
        for (size_t m = 0; m < k; ++m) v -= F[r * nd + m] * F[k * nd + m];
        F[r * nd + k] = v / d;
      }
    }
    CHECK(spd, "%dD matrix with prescribed pressures is not positive definite", dim);
    int npos = 0;
    for (int t = 0; t < 20; ++t) {
      for (size_t r = 0; r < nd; ++r) x[r] = urand(&seed);
      sym_mul(&a, x, y);
      double xax = 0;
      for (size_t r = 0; r < nd; ++r) xax += x[r] * y[r];
      npos += xax > 0;
    }
    CHECK_EQ(npos, 20);
  } else {
    /* no prescribed pressure: the constant is in the null space (rows sum to zero) */
    for (size_t r = 0; r < nd; ++r) x[r] = 1.0;
    sym_mul(&a, x, y);
    double rs = 0, dmax = 0;
    for (size_t r = 0; r < nd; ++r) rs = fmax(rs, fabs(y[r])), dmax = fmax(dmax, U[r * nd + r]);
    CHECK(rs <= 1e-12 * dmax, "row sums %g of diagonal %g", rs, dmax);
  }

  /* a second call: same pattern, values of the new conductances */
  int64_t *ptr0 = a.ptr;
  random_pressure(&fx, p, &seed);
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.5);
  CHECK(pp_flow_matrix(fx.f, dof, ndof, &a) == 0, "second matrix call: %s", pp_error_message());
  CHECK(a.ptr == ptr0, "pattern rebuilt");
  memset(e, 0, (size_t)n * sizeof *e);
  pp_flow_rate(fx.f, e, q0);
  for (pp_idx i = 0; i < n; ++i)
    if (dof[i] >= 0) e[i] = x[dof[i]] = 1e4 * urand(&seed);
  sym_mul(&a, x, y);
  minus_vdq(&fx, dof, e, q0, q, z);
  err = 0, ref = 0;
  for (size_t r = 0; r < nd; ++r) err = fmax(err, fabs(y[r] - z[r])), ref = fmax(ref, fabs(z[r]));
  CHECK(ref > 0 && err <= 1e-10 * ref, "refreshed A p vs -V dQ: %g of %g", err, ref);
  /* a wrong size is refused */
  CHECK(pp_flow_matrix(fx.f, dof, ndof + 1, &a) == PP_ERR_INTERNAL, "size change accepted");

  free(F), free(col), free(U), free(x), free(y), free(z);
done:
  pp_csr_free(&a);
  free(p), free(u), free(zeta), free(q0), free(q), free(e), free(dof), free(st);
  teardown(&fx);
}

/* ---------------------------------------------------------------- (f) */
static void fracture(int dim, int side) {
  fixture fx;
  if (!setup(&fx, dim, side, PP_PARTIAL_NONE, 0, -1.0, 1)) {
    teardown(&fx);
    return;
  }
  const pp_points *P = fx.p;
  const pp_bonds *b = fx.b;
  const pp_idx n = P->n;
  const int64_t nb = b->nbonds;
  const int ax = dim - 1;                /* the crack plane is normal to the last axis */
  const double zmid = 0.5 * fx.L, w = 1e-4; /* plane between two lattice layers; opening */
  double *p = malloc((size_t)n * sizeof *p), *u = calloc((size_t)n * dim, sizeof *u);
  double *zeta = calloc((size_t)n, sizeof *zeta), *chat0 = malloc((size_t)nb * sizeof *chat0);
  double *q = calloc((size_t)n, sizeof *q);
  uint8_t *st = calloc((size_t)nb, 1);
  /* reference: the intact body under a uniform suction (k_r < 1, tested as a factor) */
  for (pp_idx i = 0; i < n; ++i) p[i] = -10e3;
  pp_flow_update_conductivity(fx.f, p, NULL, NULL, NULL, 0.3);
  memcpy(chat0, fx.f->chat, (size_t)nb * sizeof *chat0);

  /* the crack: break every bond crossing the plane, open it by w */
  for (pp_idx i = 0; i < n; ++i) {
    if (P->x[ax][i] > zmid) u[(size_t)i * dim + ax] = w;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k)
      if ((P->x[ax][i] - zmid) * (P->x[ax][b->j[k]] - zmid) < 0) st[k] |= PP_BOND_BROKEN;
  }
  for (pp_idx i = 0; i < n; ++i) { /* damage, as pp_solid_damage defines it */
    double v = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k)
      if (!st[k]) v += pp_bond_vfrac(b, k) * P->vol[b->j[k]];
    zeta[i] = 1.0 - v / b->vol_all[i];
  }
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.3);
  CHECK(chat_symmetric(&fx), "chat not symmetric with the crack");

  /* fracture points and widths */
  int bad_fp = 0, bad_ap = 0, nfp = 0;
  double ap_mean = 0;
  for (pp_idx i = 0; i < n; ++i) {
    const int beside = fabs(P->x[ax][i] - zmid) < H;
    bad_fp += fx.f->fracpt[i] != beside;
    double acc = 0;
    int cnt = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (!st[k]) continue;
      const pp_idx j = b->j[k];
      acc += fabs(P->x[ax][j] - P->x[ax][i]) * w / pp_bond_len(b, k); /* w cos ψ */
      ++cnt;
    }
    const double want = cnt ? acc / cnt : 0.0;
    bad_ap += fabs(fx.f->aperture[i] - want) > 1e-12 * w;
    if (beside) {
      ++nfp;
      ap_mean += fx.f->aperture[i];
      bad_ap += !(fx.f->aperture[i] > 0 && fx.f->aperture[i] <= w);
    }
  }
  CHECK(nfp > 0, "no fracture point");
  CHECK(bad_fp == 0, "%dD: %d points misclassified as (non-)fracture points", dim, bad_fp);
  CHECK(bad_ap == 0, "%dD: %d fracture widths off", dim, bad_ap);
  printf("%dD crack: %d fracture points, mean a_f / opening = %.4f\n", dim, nfp,
         ap_mean / nfp / w);

  /* conductances: cubic law between fracture points, unchanged elsewhere */
  const double kr = pp_fluid_relative_conductivity(&fx.par.ret, -10e3);
  const double kmat = fx.par.conductivity * kr / (fx.par.water_density * fx.par.gravity);
  int bad_frac = 0, bad_same = 0, nfrac = 0;
  double jump = INFINITY;
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!st[k] && fx.f->fracpt[i] && fx.f->fracpt[j]) {
        ++nfrac;
        const double abar = 0.5 * (fx.f->aperture[i] + fx.f->aperture[j]);
        const double kf = fmax(kmat, kr * abar * abar / (12 * fx.par.viscosity));
        const double want = dim * kf * (1 / fx.f->mf[i] + 1 / fx.f->mf[j]) / pp_bond_len(b, k);
        bad_frac += fabs(fx.f->chat[k] - want) > 1e-12 * want;
        jump = fmin(jump, fx.f->chat[k] / chat0[k]);
      } else {
        bad_same += memcmp(&fx.f->chat[k], &chat0[k], sizeof(double)) != 0;
      }
    }
  CHECK(nfrac > 0, "no intact bond between fracture points");
  CHECK(bad_frac == 0, "%dD: %d fracture conductances off", dim, bad_frac);
  CHECK(bad_same == 0, "%dD: %d other conductances changed", dim, bad_same);
  CHECK(jump > 1e4, "%dD: fracture conductance jumped only %gx", dim, jump);
  printf("%dD crack: %d fracture bonds, conductance jump >= %.3g\n", dim, nfrac, jump);

  /* water is still conserved across the open crack */
  unsigned long long seed = 5;
  random_pressure(&fx, p, &seed);
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.3);
  pp_flow_rate(fx.f, p, q);
  double absum = 0;
  for (pp_idx i = 0; i < n; ++i) absum += fabs(P->vol[i] * q[i]);
  CHECK(fabs(pp_flow_total(fx.f, q)) <= 1e-12 * absum, "cracked: water not conserved");

  free(p), free(u), free(zeta), free(chat0), free(q), free(st);
  teardown(&fx);
}

/* ---------------------------------------------------------------- errors */
static void errors(void) {
  fixture fx;
  if (!setup(&fx, 2, 8, PP_PARTIAL_NONE, 0, -1.0, 0)) {
    teardown(&fx);
    return;
  }
  pp_flow *g = NULL;
  pp_flow_params bad = fx.par;
  bad.water_density = 0;
  CHECK(pp_flow_create(fx.p, fx.b, &bad, 0, &g) == PP_ERR_INPUT && g == NULL, "rho_w = 0");
  bad = fx.par;
  bad.viscosity = 0;
  CHECK(pp_flow_create(fx.p, fx.b, &bad, 1, &g) == PP_ERR_INPUT && g == NULL, "mu_w = 0");
  /* a DOF map that is not a bijection is refused */
  int32_t *dof = malloc((size_t)fx.p->n * sizeof *dof);
  for (pp_idx i = 0; i < fx.p->n; ++i) dof[i] = i;
  dof[3] = 2;
  pp_csr a;
  memset(&a, 0, sizeof a);
  CHECK(pp_flow_matrix(fx.f, dof, fx.p->n, &a) == PP_ERR_INTERNAL && a.ptr == NULL,
        "repeated DOF accepted");
  pp_flow_destroy(&g);
  pp_flow_destroy(NULL);
  free(dof);
  teardown(&fx);
}

/* ---------------------------------------------------------------- (g) */
static void jvp(int dim, int side, pp_partial_volume pv) {
  fixture fx;
  if (!setup(&fx, dim, side, pv, 1, 1.6 * H, 1)) {
    teardown(&fx);
    return;
  }
  const pp_idx n = fx.p->n;
  unsigned long long seed = 77 + dim;
  double *p, *u, *zeta;
  uint8_t *st;
  random_field(&fx, &seed, &p, &u, &zeta, &st);
  double *z = calloc((size_t)n, sizeof *z);
  double *pq = calloc((size_t)n, sizeof *pq), *dkr = calloc((size_t)n, sizeof *dkr);
  double *dq1 = calloc((size_t)n, sizeof *dq1), *dq2 = calloc((size_t)n, sizeof *dq2);
  double *qp = calloc((size_t)n, sizeof *qp), *qm = calloc((size_t)n, sizeof *qm);
  double *dq0 = calloc((size_t)n, sizeof *dq0), *zero = calloc((size_t)n, sizeof *zero);
  int nlin = 0;
  for (pp_idx i = 0; i < n; ++i)
    if (i % 10 == 3 && p[i] < 0) p[i] = -(20.0 + 60.0 * fabs(urand(&seed))), ++nlin;
  for (pp_idx i = 0; i < n; ++i) z[i] = (fx.p->flags[i] & PP_PT_POROUS) ? 1e3 * urand(&seed) : 0.0;
  pp_flow_update_conductivity(fx.f, p, u, st, zeta, 0.5);
  set_threads(1);
  pp_flow_dkr(fx.f, p, dkr);
  pp_flow_rate_jvp(fx.f, p, dkr, z, dq1);
  set_threads(2);
  pp_flow_dkr(fx.f, p, pq);
  pp_flow_rate_jvp(fx.f, p, pq, z, dq2);
  CHECK(memcmp(dkr, pq, (size_t)n * sizeof *dkr) == 0, "dk_r: 1 vs 2 threads");
  CHECK(memcmp(dq1, dq2, (size_t)n * sizeof *dq1) == 0, "(dQ/dp) z: 1 vs 2 threads");
  pp_flow_rate_jvp(fx.f, p, zero, z, dq0); /* the frozen-conductance part alone */

  double errs[2] = {0, 0}, big = 0, krpart = 0;
  for (int e = 0; e < 2; ++e) {
    const double eps = e == 0 ? 1e-3 : 1e-4;
    for (pp_idx i = 0; i < n; ++i) pq[i] = p[i] + eps * z[i];
    pp_flow_update_conductivity(fx.f, pq, u, st, zeta, 0.5);
    pp_flow_rate(fx.f, pq, qp);
    for (pp_idx i = 0; i < n; ++i) pq[i] = p[i] - eps * z[i];
    pp_flow_update_conductivity(fx.f, pq, u, st, zeta, 0.5);
    pp_flow_rate(fx.f, pq, qm);
    for (pp_idx i = 0; i < n; ++i) {
      const double fd = (qp[i] - qm[i]) / (2 * eps);
      big = fmax(big, fabs(fd));
      errs[e] = fmax(errs[e], fabs(dq1[i] - fd));
      krpart = fmax(krpart, fabs(dq1[i] - dq0[i]));
    }
  }
  printf("%dD (dQ/dp) z against central differences: %.2g and %.2g of max |dQ| at eps = 1e-3 "
         "and 1e-4 (%d points on k_r's linear branch; the k_r term %.2g of it)\n",
         dim, errs[0] / big, errs[1] / big, nlin, krpart / big);
  CHECK(big > 0 && nlin > 0, "nothing to compare");
  CHECK(errs[1] <= 1e-6 * big, "%dD jvp vs differences: %g of %g", dim, errs[1], big);
  CHECK(errs[0] >= 30 * errs[1], "%dD the difference does not fall as eps^2 (%g, %g): the "
        "product is not the derivative", dim, errs[0], errs[1]);
  CHECK(krpart > 1e-3 * big, "%dD the k_r term is negligible (%g of %g): not tested", dim, krpart,
        big);
  free(p), free(u), free(zeta), free(z), free(pq), free(dkr), free(dq1), free(dq2), free(qp);
  free(qm), free(dq0), free(zero), free(st);
  teardown(&fx);
}

int main(void) {
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
#endif
  oracle(2, 40, PP_PARTIAL_NONE);
  oracle(3, 14, PP_PARTIAL_LINEAR);
  exactness(2, 30, PP_PARTIAL_NONE);
  exactness(3, 16, PP_PARTIAL_NONE);
  exactness(3, 16, PP_PARTIAL_LINEAR);
  matrix(2, 12, 1);
  matrix(2, 12, 0);
  matrix(3, 7, 1);
  matrix(3, 7, 0);
  fracture(2, 20);
  fracture(3, 10);
  jvp(2, 40, PP_PARTIAL_NONE);
  jvp(3, 14, PP_PARTIAL_LINEAR);
  errors();
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  return check_status("t502-fluid-flow");
}
