/*
 * t401-solid-lps — the LPS kernels against their definitions.
 *
 * Patch tests (MODEL.md "Checks every build must pass"), 2D and 3D lattices:
 *  - homogeneous strain u = E x: θ = tr E and f = 0 at interior points (at least 2δ from
 *    the boundary; closer, both fail by O(1) by design of the method);
 *  - rigid motion u = c + W x (W antisymmetric): f = 0 everywhere.
 * Tolerances are round-off: 1e-10 relative to the force scale κ|E| Σ V_j x / m.
 * Kernel oracle: the OpenMP kernel equals the serial per-bond `_ref` kernel to 1e-12 relative
 * (different summation order) with broken bonds, partial volumes and a varying q, and is
 * bitwise identical at 1 and 2 threads.
 * Tangent: the assembled K is symmetric to 1e-12 relative and K v = −(F(u + v) − F(u)) for
 * random u, v (F is linear while the bond set is frozen, so the difference quotient is exact
 * up to round-off: 1e-9 relative).
 * The oracle and tangent checks run again with the surface correction's bond weights
 * (surface.h), whose W_ij ≠ W_ji exercise every term that weighs a pair by each end's family;
 * the patch tests run with them too (the interior keeps its weights, so it stays exact).
 */
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "solid_fixture.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/points.h"
#include "periporo/solid.h"
#include "periporo/surface.h"

static int corrected; /* the checks below run with the surface correction's weights */

/* A side^dim block at Δ = 1 mm, horizon 3.05 Δ (fx->s is NULL on failure). */
static void setup(fixture *fx, int dim, int side, pp_partial_volume pv) {
  const pp_idx ns[3] = {side, side, side};
  fixture_make(fx, dim, ns, 1e-3, 3.05e-3, pv, 1, NULL);
  if (!corrected || !fx->s) return;
  double *w = malloc((size_t)fx->b->nbonds * sizeof *w);
  pp_surface_stats st;
  CHECK(w && pp_surface_weights(fx->p, fx->b, w, &st) == 0, "surface weights");
  CHECK(st.corrected > 0 && st.cmin < 1 && st.cmax > 1, "weights: %lld points, [%g, %g]",
        (long long)st.corrected, st.cmin, st.cmax);
  CHECK(pp_solid_set_weights(fx->s, w) == 0, "set weights");
  free(w);
}

static int interior(const pp_points *p, pp_idx i, double margin, double L) {
  for (int d = 0; d < p->dim; ++d)
    if (p->x[d][i] < margin || p->x[d][i] > L - margin) return 0;
  return 1;
}

static void patch(int dim, int side) {
  fixture fx;
  setup(&fx, dim, side, PP_PARTIAL_NONE);
  if (!fx.s) {
    fixture_free(&fx);
    return;
  }
  const pp_points *p = fx.p;
  const size_t nd = (size_t)p->n * dim;
  double *u = calloc(nd, sizeof *u), *f = calloc(nd, sizeof *f);
  const double L = side * 1e-3, delta = 3.05e-3;
  double E[3][3] = {{1e-3, 2e-4, -3e-4}, {5e-4, -7e-4, 1e-4}, {-2e-4, 4e-4, 6e-4}};
  double trE = 0;
  for (int d = 0; d < dim; ++d) trE += E[d][d];
  for (pp_idx i = 0; i < p->n; ++i)
    for (int a = 0; a < dim; ++a) {
      double v = 0;
      for (int c = 0; c < dim; ++c) v += E[a][c] * p->x[c][i];
      u[(size_t)i * dim + a] = v;
    }
  pp_solid_set_q(fx.s, NULL);
  pp_solid_force(fx.s, u, f);
  /* force scale: κ |E| (Σ V_j x) / m ~ κ |E| d / x_mean; take κ 1e-3 / Δ */
  const double scale = fx.s->kappa * 1e-3 / 1e-3 * 10;
  int checked = 0, bad_theta = 0, bad_f = 0;
  for (pp_idx i = 0; i < p->n; ++i) {
    if (!interior(p, i, 2 * delta, L)) continue;
    ++checked;
    if (fabs(fx.s->theta[i] - trE) > 1e-10 * fabs(trE)) bad_theta++;
    for (int a = 0; a < dim; ++a)
      if (fabs(f[(size_t)i * dim + a]) > 1e-10 * scale) bad_f++;
  }
  CHECK(checked > 0, "no interior point");
  CHECK_EQ(bad_theta, 0);
  CHECK_EQ(bad_f, 0);
  /* rigid motion */
  double W[3][3] = {{0, 3e-4, -2e-4}, {-3e-4, 0, 5e-4}, {2e-4, -5e-4, 0}};
  double cvec[3] = {1e-4, -2e-4, 3e-4};
  for (pp_idx i = 0; i < p->n; ++i)
    for (int a = 0; a < dim; ++a) {
      double v = cvec[a];
      for (int c = 0; c < dim; ++c) v += W[a][c] * p->x[c][i];
      u[(size_t)i * dim + a] = v;
    }
  pp_solid_force(fx.s, u, f);
  double fbig = 0;
  for (size_t k = 0; k < nd; ++k) fbig = fmax(fbig, fabs(f[k]));
  CHECK(fbig <= 1e-10 * scale, "rigid motion gives force %g (scale %g)", fbig, scale);
  free(u);
  free(f);
  fixture_free(&fx);
}

/* Random u and q, some broken bonds, partial volumes: fast vs _ref, 1 vs 2 threads. */
static void oracle(int dim, int side) {
  fixture fx;
  setup(&fx, dim, side, PP_PARTIAL_LINEAR);
  if (!fx.s) {
    fixture_free(&fx);
    return;
  }
  const pp_points *p = fx.p;
  const size_t nd = (size_t)p->n * dim;
  unsigned long long seed = 99;
  double *u = calloc(nd, sizeof *u), *f1 = calloc(nd, sizeof *f1), *f2 = calloc(nd, sizeof *f2);
  double *fr = calloc(nd, sizeof *fr), *th = calloc((size_t)p->n, sizeof *th);
  double *q = calloc((size_t)p->n, sizeof *q);
  for (size_t k = 0; k < nd; ++k) u[k] = 1e-6 * urand(&seed);
  for (pp_idx i = 0; i < p->n; ++i) q[i] = 1e4 * urand(&seed);
  for (pp_idx i = 0; i < p->n; ++i) /* break every 7th pair */
    for (int64_t k = fx.b->ptr[i]; k < fx.b->ptr[i + 1]; ++k)
      if (fx.b->j[k] > i && (k % 7) == 0) {
        fx.s->state[k] |= PP_BOND_BROKEN;
        fx.s->state[fx.b->mirror[k]] |= PP_BOND_BROKEN;
      }
  pp_solid_set_q(fx.s, q);
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  pp_solid_force(fx.s, u, f1);
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  pp_solid_force(fx.s, u, f2);
  pp_solid_force_ref(fx.s, u, fr, th);
  CHECK(memcmp(f1, f2, nd * sizeof *f1) == 0, "1 vs 2 threads differ");
  double fbig = 0, err = 0, terr = 0;
  for (size_t k = 0; k < nd; ++k) {
    fbig = fmax(fbig, fabs(fr[k]));
    err = fmax(err, fabs(f1[k] - fr[k]));
  }
  for (pp_idx i = 0; i < p->n; ++i) terr = fmax(terr, fabs(th[i] - fx.s->theta[i]));
  CHECK(fbig > 0, "zero reference force");
  CHECK(err <= 1e-12 * fbig, "kernel vs _ref: %g of %g", err, fbig);
  CHECK(terr <= 1e-12 * 1e-3, "dilatation vs _ref: %g", terr);
  free(u), free(f1), free(f2), free(fr), free(th), free(q);
  fixture_free(&fx);
}

/* Dense tangent from full rows; symmetry and K v = −(F(u+v) − F(u)). */
static void tangent(int dim, int side, pp_partial_volume pv) {
  fixture fx;
  setup(&fx, dim, side, pv);
  if (!fx.s) {
    fixture_free(&fx);
    return;
  }
  const pp_points *p = fx.p;
  const pp_idx n = p->n;
  const size_t nd = (size_t)n * dim;
  unsigned long long seed = 7;
  double *q = calloc((size_t)n, sizeof *q);
  for (pp_idx i = 0; i < n; ++i) q[i] = 1e4 * urand(&seed);
  pp_solid_set_q(fx.s, q);
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = fx.b->ptr[i]; k < fx.b->ptr[i + 1]; ++k)
      if (fx.b->j[k] > i && (k % 5) == 0) {
        fx.s->state[k] |= PP_BOND_BROKEN;
        fx.s->state[fx.b->mirror[k]] |= PP_BOND_BROKEN;
      }
  for (pp_idx i = 0; i < n; ++i) fx.s->dsdt[i] = fx.s->a[i];
  pp_csr pat;
  CHECK(pp_solid_pattern(fx.s, &pat) == 0, "pattern");
  CHECK(pp_csr_check(&pat, true) == 0, "pattern invariants");
  pp_solid_prepare_tangent(fx.s);
  double *K = calloc(nd * nd, sizeof *K);
  int32_t *pos = malloc((size_t)n * sizeof *pos);
  for (pp_idx i = 0; i < n; ++i) pos[i] = -1;
  int64_t maxrow = 0;
  for (pp_idx i = 0; i < n; ++i) maxrow = fmax(maxrow, pat.ptr[i + 1] - pat.ptr[i]);
  double *blocks = malloc((size_t)maxrow * dim * dim * sizeof *blocks);
  for (pp_idx i = 0; i < n; ++i) {
    pp_solid_tangent_row(fx.s, &pat, i, NULL, pos, blocks);
    for (int64_t e = pat.ptr[i]; e < pat.ptr[i + 1]; ++e)
      for (int a = 0; a < dim; ++a)
        for (int c = 0; c < dim; ++c)
          K[((size_t)i * dim + a) * nd + (size_t)pat.col[e] * dim + c] =
              blocks[(e - pat.ptr[i]) * dim * dim + a * dim + c];
  }
  int pos_ok = 1;
  for (pp_idx i = 0; i < n; ++i) pos_ok &= pos[i] == -1;
  CHECK(pos_ok, "pos scratch not restored");
  double kmax = 0, asym = 0;
  for (size_t r = 0; r < nd; ++r)
    for (size_t c = 0; c < nd; ++c) {
      kmax = fmax(kmax, fabs(K[r * nd + c]));
      asym = fmax(asym, fabs(K[r * nd + c] - K[c * nd + r]));
    }
  CHECK(asym <= 1e-12 * kmax, "asymmetry %g of %g", asym, kmax);
  /* difference quotient */
  double *u = calloc(nd, sizeof *u), *v = calloc(nd, sizeof *v), *w = calloc(nd, sizeof *w);
  double *f0 = calloc(nd, sizeof *f0), *f1 = calloc(nd, sizeof *f1);
  for (size_t k = 0; k < nd; ++k) u[k] = 1e-6 * urand(&seed), v[k] = 1e-7 * urand(&seed);
  pp_solid_force(fx.s, u, f0);
  for (size_t k = 0; k < nd; ++k) w[k] = u[k] + v[k];
  pp_solid_force(fx.s, w, f1);
  double err = 0, ref = 0;
  for (size_t r = 0; r < nd; ++r) {
    double kv = 0;
    for (size_t c = 0; c < nd; ++c) kv += K[r * nd + c] * v[c];
    double dF = -(f1[r] - f0[r]) * p->vol[r / (size_t)dim];
    err = fmax(err, fabs(kv - dF));
    ref = fmax(ref, fabs(dF));
  }
  CHECK(ref > 0, "zero force difference");
  CHECK(err <= 1e-9 * ref, "K v vs -(F(u+v) - F(u)): %g of %g", err, ref);
  free(u), free(v), free(w), free(f0), free(f1), free(K), free(pos), free(blocks), free(q);
  pp_csr_free(&pat);
  fixture_free(&fx);
}

int main(void) {
  for (corrected = 0; corrected < 2; ++corrected) {
    patch(2, 40);
    patch(3, 16);
    oracle(2, 50);
    oracle(3, 18);
    tangent(2, 9, PP_PARTIAL_NONE);
    tangent(3, 6, PP_PARTIAL_NONE);
    tangent(3, 6, PP_PARTIAL_LINEAR);
  }
  return check_status("t401-solid-lps");
}
