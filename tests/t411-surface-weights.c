/*
 * t411-surface-weights — the surface correction's bond weights (surface.h) against what they
 * promise, computed here independently from the weights alone.
 *
 * On a 2D and a 3D block, on a 3D block with a pre-crack through half of it, and on a
 * jittered 3D cloud (the generic path, no length classes):
 *  - every point away from edges and corners (at most one coordinate within δ of the block's
 *    sides or the pre-crack: the interior and the faces, which positive weights can serve) has the bulk
 *    family's fourth moment Σ W V ξ⊗ξ⊗ξ⊗ξ / x² to 1e-9 of its largest entry (Newton's method
 *    converges quadratically, so this is round-off, not a tuning), and from it the bulk m and
 *    (on the lattices, whose bulk family is isotropic in M2) θ = tr ε for a random
 *    homogeneous strain to 1e-9;
 *  - points whose family is full keep W = β bitwise (the interior model is unchanged);
 *  - on the lattice, each such point's uniaxial modulus and Poisson ratio from its weighted
 *    family (pp_solid_uniaxial_moduli) equal a bulk point's to 1e-6 (the solid holds the
 *    weights in float, 6e-8 each): the energy is the bulk's for every homogeneous strain, not
 *    only its moments;
 *  - every weight is positive and finite, and the weights are bitwise the same at 1 and 2
 *    threads.
 * The pre-crack's faces are surfaces like any other: the points beside it are corrected, and
 * where it meets a side of the block it makes an edge.
 *
 * The flow's factors (pp_surface_flow_weights), on a 2D and a 3D block whose lowest layers
 * are not porous (a mould floor: the flow's family ends there, the solid's does not):
 *  - each end's half of the conductances carries a linear pressure's Darcy flux exactly at
 *    every face and interior point, d Σ_j (f_ij / m_f,i) V_j ξ⊗ξ / x = I to 1e-9;
 *  - full families keep f = 1 bitwise, bonds to the floor get 0;
 *  - through pp_flow: the conductances are symmetric bitwise, Σ V_i Q_i = 0 to 1e-13 of
 *    Σ V |Q| for random pressures (water is conserved), the kernel equals its serial oracle
 *    to 1e-12, and a quadratic pressure gives Q = k̂ tr H at points 2δ inside (to 1e-9);
 *  - the whole two-sided flux tensor ½ Σ_j (c_ij / k̂) V_j ξ⊗ξ / x, which the partners' halves
 *    also enter, is printed against I with and without the correction (not asserted: only
 *    each point's own half is matched).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "solid_fixture.h"
#include "periporo/fluid.h"
#include "periporo/surface.h"

static const pp_crack *crack_now; /* the block's pre-crack, or NULL */

/* How many surfaces are within δ of point i: the block's sides and the pre-crack. */
static int edge_count(const pp_points *p, pp_idx i, const double *lo, const double *hi,
                      double delta) {
  int c = 0;
  for (int d = 0; d < p->dim; ++d) c += p->x[d][i] < lo[d] + delta || p->x[d][i] > hi[d] - delta;
  if (crack_now) {
    const double x[3] = {p->x[0][i], p->x[1][i], p->x[2][i]};
    c += pp_crack_distance(crack_now, x) < delta;
  }
  return c;
}

/* M4 (15 or 5 distinct entries, the order of a ≤ b ≤ c ≤ d) and m of point i under weights w. */
static double moments(const pp_points *p, const pp_bonds *b, const double *w, pp_idx i,
                      double *M4) {
  const int dim = p->dim;
  int n = 0;
  double m = 0;
  for (int a = 0; a < dim; ++a)
    for (int bb = a; bb < dim; ++bb)
      for (int c = bb; c < dim; ++c)
        for (int d = c; d < dim; ++d) {
          double acc = 0;
          for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
            const pp_idx j = b->j[k];
            double xi[3], x2 = 0;
            for (int e = 0; e < dim; ++e) xi[e] = p->x[e][j] - p->x[e][i], x2 += xi[e] * xi[e];
            acc += w[k] * p->vol[j] * xi[a] * xi[bb] * xi[c] * xi[d] / x2;
          }
          M4[n++] = acc;
        }
  for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) { /* from the positions: a cloud's stored
                                                           lengths are floats */
    const pp_idx j = b->j[k];
    double x2 = 0;
    for (int e = 0; e < dim; ++e) x2 += (p->x[e][j] - p->x[e][i]) * (p->x[e][j] - p->x[e][i]);
    m += w[k] * p->vol[j] * x2;
  }
  return m;
}

static void check_block(fixture *fx, const char *what, const double *lo, const double *hi,
                        int lattice) {
  const pp_points *p = fx->p;
  const pp_bonds *b = fx->b;
  const int dim = p->dim;
  const double delta = b->horizon;
  double *w1 = malloc((size_t)b->nbonds * sizeof *w1), *w2 = malloc((size_t)b->nbonds * sizeof *w2);
  double *ones = malloc((size_t)b->nbonds * sizeof *ones);
  if (!w1 || !w2 || !ones) {
    CHECK(0, "out of memory");
    free(w1), free(w2), free(ones);
    return;
  }
  pp_surface_stats st;
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  CHECK(pp_surface_weights(p, b, w1, &st) == 0, "%s: weights", what);
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  CHECK(pp_surface_weights(p, b, w2, NULL) == 0, "%s: weights", what);
  CHECK(memcmp(w1, w2, (size_t)b->nbonds * sizeof *w1) == 0, "%s: 1 vs 2 threads differ", what);
  for (int64_t k = 0; k < b->nbonds; ++k) ones[k] = pp_bond_vfrac(b, k);
  /* the bulk (surface.h): a full family on a lattice; on a cloud the mean over the families
   * within 2 % of the largest m, in point order */
  pp_idx full = 0;
  double mfull = 0, M4b[15] = {0}, M4i[15], mb = 0, cnt = 0;
  const int nq = dim == 3 ? 15 : 5;
  for (pp_idx i = 0; i < p->n; ++i) {
    double mm = moments(p, b, ones, i, M4i);
    if (mm > mfull * (1 + 1e-9)) mfull = mm, full = i;
  }
  for (pp_idx i = 0; i < p->n; ++i) {
    double mm = moments(p, b, ones, i, M4i);
    if (lattice ? i != full : mm < 0.98 * mfull) continue;
    for (int a = 0; a < nq; ++a) M4b[a] += M4i[a];
    mb += mm, cnt += 1;
  }
  for (int a = 0; a < nq; ++a) M4b[a] /= cnt;
  mb /= cnt;
  double scale = 0;
  for (int a = 0; a < nq; ++a) scale = fmax(scale, fabs(M4b[a]));
  /* a random strain */
  unsigned long long seed = 5;
  double E[3][3];
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) E[a][c] = 1e-3 * urand(&seed);
  double trE = 0;
  for (int d = 0; d < dim; ++d) trE += E[d][d];
  double Eb = 0, nub = 0;
  if (lattice) {
    CHECK(pp_solid_set_weights(fx->s, w1) == 0, "%s: set weights", what);
    pp_solid_uniaxial_moduli(fx->s, full, &Eb, &nub);
  }
  int served = 0, bad_m4 = 0, bad_m = 0, bad_theta = 0, bad_energy = 0, kept_full = 1, bad_w = 0;
  double worst = 0, worst_edge = 0;
  for (int64_t k = 0; k < b->nbonds; ++k) bad_w += !(w1[k] > 0 && isfinite(w1[k]));
  for (pp_idx i = 0; i < p->n; ++i) {
    const double mi = moments(p, b, w1, i, M4i);
    double mis = 0;
    for (int a = 0; a < nq; ++a) mis = fmax(mis, fabs(M4i[a] - M4b[a]) / scale);
    double m0 = moments(p, b, ones, i, M4i);
    if (fabs(m0 - mb) <= 1e-12 * mb && lattice)
      for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) kept_full &= w1[k] == ones[k];
    if (edge_count(p, i, lo, hi, delta) > 1) {
      worst_edge = fmax(worst_edge, mis);
      continue;
    }
    ++served;
    worst = fmax(worst, mis);
    bad_m4 += mis > 1e-9;
    if (mis > 1e-9 && getenv("T411_DEBUG"))
      fprintf(stderr, "%s: point %d at (%g, %g, %g) mm: mismatch %.2e\n", what, (int)i,
              1e3 * p->x[0][i], 1e3 * p->x[1][i], dim == 3 ? 1e3 * p->x[2][i] : 0.0, mis);
    bad_m += fabs(mi - mb) > 1e-9 * mb;
    /* θ = (d/m_i) Σ W V ξ·E·ξ */
    double acc = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      double xi[3];
      for (int e = 0; e < dim; ++e) xi[e] = p->x[e][j] - p->x[e][i];
      double q = 0;
      for (int a = 0; a < dim; ++a)
        for (int c = 0; c < dim; ++c) q += xi[a] * E[a][c] * xi[c];
      acc += w1[k] * p->vol[j] * q;
    }
    if (lattice) bad_theta += fabs(dim * acc / mi - trE) > 1e-9 * fabs(trE);
    if (lattice) {
      double Ei, nui;
      pp_solid_uniaxial_moduli(fx->s, i, &Ei, &nui);
      bad_energy += fabs(Ei - Eb) > 1e-6 * Eb || fabs(nui - nub) > 1e-6;
    }
  }
  printf("%s: %lld points corrected of %lld; faces and interior: %d points, worst moment "
         "mismatch %.1e; edges and corners: worst %.2f; weights in [%.2e, %.3g]\n",
         what, (long long)st.corrected, (long long)p->n, served, worst, worst_edge, st.cmin,
         st.cmax);
  CHECK(st.corrected > 0, "%s: nothing corrected", what);
  CHECK(served > 0, "%s: no face points", what);
  CHECK_EQ(bad_w, 0);
  CHECK_EQ(bad_m4, 0);
  CHECK_EQ(bad_m, 0);
  CHECK_EQ(bad_theta, 0);
  CHECK_EQ(bad_energy, 0);
  CHECK(kept_full, "%s: a full family's weights changed", what);
  free(w1), free(w2), free(ones);
}

static void block(int dim, int side, const pp_crack *crack, const char *what) {
  fixture fx;
  const pp_idx ns[3] = {side, side, side};
  const double h = 1e-3;
  if (fixture_make(&fx, dim, ns, h, 3.05 * h, PP_PARTIAL_NONE, 1, crack) == 0) {
    double lo[3], hi[3];
    for (int d = 0; d < dim; ++d) lo[d] = 1e9, hi[d] = -1e9;
    for (pp_idx i = 0; i < fx.p->n; ++i)
      for (int d = 0; d < dim; ++d) lo[d] = fmin(lo[d], fx.p->x[d][i]), hi[d] = fmax(hi[d], fx.p->x[d][i]);
    crack_now = crack;
    check_block(&fx, what, lo, hi, 1);
    crack_now = NULL;
  }
  fixture_free(&fx);
}

/* A jittered 3D cloud: each point up to 0.2 Δ off its site per axis. */
static void jittered(int side) {
  const double h = 1e-3;
  const pp_idx n = (pp_idx)side * side * side;
  double *xs = malloc((size_t)n * 3 * sizeof *xs);
  unsigned long long seed = 11;
  pp_idx k = 0;
  for (int a = 0; a < side; ++a)
    for (int b2 = 0; b2 < side; ++b2)
      for (int c = 0; c < side; ++c, ++k) {
        xs[3 * k] = (a + 0.5 + 0.2 * urand(&seed)) * h;
        xs[3 * k + 1] = (b2 + 0.5 + 0.2 * urand(&seed)) * h;
        xs[3 * k + 2] = (c + 0.5 + 0.2 * urand(&seed)) * h;
      }
  fixture fx;
  memset(&fx, 0, sizeof fx);
  CHECK(pp_points_from_array(3, n, xs, h * h * h, &fx.p) == 0, "cloud");
  free(xs);
  if (!fx.p) return;
  CHECK(pp_cells_renumber(fx.p, 3.05 * h, &fx.c) == 0, "cells");
  CHECK(pp_bonds_build(fx.p, fx.c, 3.05 * h, PP_PARTIAL_NONE, NULL, 0, &fx.b) == 0, "bonds");
  CHECK(pp_solid_create(fx.p, fx.b, 2.2e6, 1.67e6, 0, &fx.s) == 0, "solid");
  if (fx.s) {
    /* faces: within δ of the block's sides by site (a point's jitter moves it by < 0.2 Δ) */
    double lo[3] = {0.3 * h, 0.3 * h, 0.3 * h}, hi[3];
    for (int d = 0; d < 3; ++d) hi[d] = (side - 0.3) * h;
    check_block(&fx, "3D jittered cloud", lo, hi, 0);
  }
  fixture_free(&fx);
}

/* ½ Σ_j (c_ij / k̂) V ξ⊗ξ / x − I at point i (c/(k̂ x) = geo): the largest entry. */
static double flux_tensor_error(const pp_flow *f, pp_idx i) {
  const pp_points *p = f->p;
  const pp_bonds *b = f->b;
  const int dim = p->dim;
  double K[3][3] = {{0}};
  for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
    const pp_idx j = b->j[k];
    double xi[3];
    for (int e = 0; e < dim; ++e) xi[e] = p->x[e][j] - p->x[e][i];
    for (int a = 0; a < dim; ++a)
      for (int c = 0; c < dim; ++c) K[a][c] += 0.5 * f->geo[k] * pp_bond_vfrac(b, k) * p->vol[j] * xi[a] * xi[c];
  }
  double e = 0;
  for (int a = 0; a < dim; ++a)
    for (int c = 0; c < dim; ++c) e = fmax(e, fabs(K[a][c] - (a == c)));
  return e;
}

static void flow_block(int dim, int side, int floor_rows) {
  fixture fx;
  const pp_idx ns[3] = {side, side, side};
  const double h = 1e-3, delta = 3.05 * h;
  char what[64];
  snprintf(what, sizeof what, "%dD flow block", dim);
  if (fixture_make(&fx, dim, ns, h, delta, PP_PARTIAL_NONE, 1, NULL) != 0) {
    fixture_free(&fx);
    return;
  }
  pp_points *p = fx.p;
  const pp_bonds *b = fx.b;
  const int up = dim - 1; /* the floor: the lowest rows along the last axis */
  const double zfloor = floor_rows * h;
  for (pp_idx i = 0; i < p->n; ++i)
    if (p->x[up][i] < zfloor) p->flags[i] &= (uint8_t)~PP_PT_POROUS;
  double *w = malloc((size_t)b->nbonds * sizeof *w);
  pp_surface_stats st = {0, 0, -1, 1, 1};
  pp_flow_params par;
  memset(&par, 0, sizeof par);
  par.ret = (pp_retention){.n = 2, .m = 0.5, .air_entry = 1e9, .residual = 0, .maximum = 1};
  par.conductivity = 1e-7, par.water_density = 1000, par.gravity = 9.81;
  pp_flow *f0 = NULL, *f1 = NULL;
  CHECK(pp_flow_create(p, b, &par, 0, &f0) == 0 && pp_flow_create(p, b, &par, 0, &f1) == 0, "flow");
  CHECK(f0 && pp_surface_flow_weights(p, b, f0->mf, w, &st) == 0, "%s: weights", what);
  CHECK(f1 && pp_flow_set_weights(f1, w) == 0, "%s: set weights", what);
  if (!f0 || !f1) goto done;
  double mfb = 0; /* the bulk m_f: the largest */
  for (pp_idx i = 0; i < p->n; ++i) mfb = fmax(mfb, f0->mf[i]);
  double lo[3], hi[3];
  for (int d = 0; d < dim; ++d) lo[d] = 0, hi[d] = side * h;
  lo[up] = zfloor;
  int served = 0, bad_half = 0, kept = 1, floor0 = 1, sym = 1, bad_quad = 0, nquad = 0;
  double worst0 = 0, worst1 = 0;
  for (pp_idx i = 0; i < p->n; ++i) {
    if (!(p->flags[i] & PP_PT_POROUS)) continue;
    int full = fabs(f0->mf[i] - mfb) <= 1e-12 * mfb;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!(p->flags[j] & PP_PT_POROUS)) floor0 &= w[k] == 0.0;
      else if (full) kept &= w[k] == 1.0;
      sym &= f1->geo[k] == f1->geo[b->mirror[k]];
    }
    if (edge_count(p, i, lo, hi, delta) > 1) continue;
    ++served;
    double H[3][3] = {{0}};
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      const pp_idx j = b->j[k];
      if (!(p->flags[j] & PP_PT_POROUS)) continue;
      double xi[3], x2 = 0;
      for (int e = 0; e < dim; ++e) xi[e] = p->x[e][j] - p->x[e][i], x2 += xi[e] * xi[e];
      const double c = dim * w[k] / f0->mf[i] * p->vol[j] / sqrt(x2);
      for (int a = 0; a < dim; ++a)
        for (int e = 0; e < dim; ++e) H[a][e] += c * xi[a] * xi[e];
    }
    double e = 0;
    for (int a = 0; a < dim; ++a)
      for (int c = 0; c < dim; ++c) e = fmax(e, fabs(H[a][c] - (a == c)));
    bad_half += e > 1e-9;
    worst0 = fmax(worst0, flux_tensor_error(f0, i));
    worst1 = fmax(worst1, flux_tensor_error(f1, i));
  }
  printf("%s: %lld points corrected; faces and interior: %d points; the two-sided flux tensor "
         "off I by %.3f uncorrected, %.3f corrected (largest entry)\n",
         what, (long long)st.corrected, served, worst0, worst1);
  CHECK(served > 0 && st.corrected > 0, "%s: nothing served", what);
  CHECK_EQ(bad_half, 0);
  CHECK(kept, "%s: a full family's factor changed", what);
  CHECK(floor0, "%s: a bond to the floor carries flow", what);
  CHECK(sym, "%s: the conductances are not symmetric", what);
  /* conservation and the oracle, random pressures */
  const pp_idx n = p->n;
  double *pr = calloc((size_t)n, sizeof *pr), *Q = calloc((size_t)n, sizeof *Q);
  double *Qr = calloc((size_t)n, sizeof *Qr);
  unsigned long long seed = 3;
  for (pp_idx i = 0; i < n; ++i) pr[i] = 1e4 * urand(&seed);
  pp_flow_rate(f1, pr, Q);
  pp_flow_rate_ref(f1, pr, Qr);
  double tot = 0, mag = 0, err = 0, big = 0;
  for (pp_idx i = 0; i < n; ++i) {
    tot += p->vol[i] * Q[i], mag += p->vol[i] * fabs(Q[i]);
    err = fmax(err, fabs(Q[i] - Qr[i])), big = fmax(big, fabs(Qr[i]));
  }
  CHECK(fabs(tot) <= 1e-13 * mag, "%s: water not conserved: %g of %g", what, tot, mag);
  CHECK(err <= 1e-12 * big, "%s: kernel vs oracle %g of %g", what, err, big);
  /* quadratic exactness 2δ inside */
  const double Hq[3][3] = {{3e6, 1e6, -2e6}, {1e6, -1e6, 5e5}, {-2e6, 5e5, 2e6}};
  double trH = 0;
  for (int d = 0; d < dim; ++d) trH += Hq[d][d];
  for (pp_idx i = 0; i < n; ++i) {
    double v = 0;
    for (int a = 0; a < dim; ++a)
      for (int c = 0; c < dim; ++c) v += 0.5 * Hq[a][c] * p->x[a][i] * p->x[c][i];
    pr[i] = v;
  }
  pp_flow_rate(f1, pr, Q);
  const double khat = par.conductivity / (par.water_density * par.gravity);
  for (pp_idx i = 0; i < n; ++i) {
    int in = 1;
    for (int d = 0; d < dim; ++d) in &= p->x[d][i] > lo[d] + 2 * delta && p->x[d][i] < hi[d] - 2 * delta;
    if (!in) continue;
    ++nquad;
    bad_quad += fabs(Q[i] - khat * trH) > 1e-9 * fabs(khat * trH);
  }
  CHECK(nquad > 0, "%s: no point 2 horizons inside", what);
  CHECK_EQ(bad_quad, 0);
  free(pr), free(Q), free(Qr);
done:
  pp_flow_destroy(&f0);
  pp_flow_destroy(&f1);
  free(w);
  fixture_free(&fx);
}

int main(void) {
  block(2, 24, NULL, "2D block");
  block(3, 12, NULL, "3D block");
  /* a pre-crack plane x = 6 mm over half the block's height */
  pp_crack c = {3, {6.0e-3, -1e-3, -1e-3}, {0, 14e-3, 0}, {0, 0, 7e-3}};
  block(3, 12, &c, "3D block with a pre-crack");
  jittered(12);
  flow_block(2, 24, 3);
  flow_block(3, 16, 3);
  return check_status("t411-surface-weights");
}
