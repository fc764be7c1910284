/*
 * t408-broken-fluid-force — `material.fracture.broken_bond_fluid_force`: `drop` (default)
 * against `keep` (MODEL.md "Pore fluid force (effective force principle)").
 *
 * Formula under test (solid.h): with `keep` a broken bond carries t_ij = −S_r,i (d p_i / m_i) x
 * = (d w_i / m_i) x, w_i = q_i − p'_0,i (the capillary part of the bond's constant stress,
 * q_i = p'_0 − S_r,i p_i), m_i the reference weighted volume; with `drop` it carries nothing.
 * Lattices of spacing Δ = 1 mm, horizon 3.05 Δ; uniform S_r = 0.8, p = −50 kPa (w = 40 kPa),
 * p'_0 = −18 kPa (= −S_r,0 s_0 with S_r,0 = 0.9, s_0 = 20 kPa), so q = 22 kPa.  A cut: every
 * bond crossing the mid-plane x = L/2 is broken (flagged, not a pre-crack).
 *
 *  (a) drop: f equals that of the same body with the cut's bonds never formed (a pre-crack),
 *      once the pre-cracked body is given the same m_i (a pre-crack's bonds leave m_i, a
 *      broken bond's stay in it, MODEL.md; with its own m_i the two differ by design).  Same
 *      sums in the same order: asserted to 1e-14 relative (measured bitwise).  The net force
 *      across the cut, Σ_{x_i < L/2} V_i f_i, is zero to round-off (1e-12 of w × area).
 *  (b) keep: f_keep − f_drop equals the closed form Σ_broken β V_j (d w_i/m_i + d w_j/m_j) ξ_ij
 *      point by point, at u = 0 and at a random u (1e-12 relative: one subtraction of two
 *      kernel sums of the same magnitude); the net force across the cut equals the intact
 *      body's capillary part (an intact body with q = w, u = 0; it is u-independent under
 *      keep); and over a window of the cut whose families are complete (≥ 2δ from every
 *      boundary) the traction is exactly w = −S_r p (the lattice identity Σ_j V_j ξ ξ =
 *      (m/d) I), to 1e-12.
 *  (c) keep: the OpenMP kernel equals the serial `_ref` twin to 1e-12 relative (summation
 *      order) with random q, p'_0, u, broken bonds, partial volumes, 2D, 3D lattice and a 3D
 *      cloud without length classes (the generic path); 1 and 2 threads bitwise equal.
 *  (d) keep with a θ-dependent q (a quadratic hook standing for the predictor): the full
 *      tangent rows equal the central difference quotient of the residual.  F is then exactly
 *      quadratic in u, so the central quotient has no truncation error: 1e-9 relative is
 *      round-off of F(u ± v) against |F|/|ΔF|.  The exact tangent is unsymmetric (reported);
 *      the upper rows the Newton assembles (in a scrambled elimination order) equal the
 *      symmetric part (K + Kᵀ)/2 to 1e-12 and leave the lower blocks zero.
 *  (e) sign, solved by Newton: a strip with fixed ends dries uniformly (q from 0 to 22 kPa)
 *      with a broken (not pre-cracked) cut in the middle: under drop the faces separate
 *      (gap > 0), under keep they are pulled together (gap < 0; small deformation, no contact:
 *      they pass through each other), MODEL.md's "closes instead of opening".  With a
 *      θ-dependent q, Newton on the symmetric part still converges (linearly).
 */
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "solid_fixture.h"
#include "solid_problem.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/error.h"
#include "periporo/newton.h"
#include "periporo/points.h"
#include "periporo/solid.h"

static const double H = 1e-3, RATIO = 3.05;
static const double SR = 0.8, P = -50e3, P0 = -18e3; /* w = −S_r p = 40 kPa, q = 22 kPa */

static void break_pair(pp_solid *s, int64_t k) {
  s->state[k] |= PP_BOND_BROKEN;
  s->state[s->b->mirror[k]] |= PP_BOND_BROKEN;
}

/* Break every bond crossing x = xc; returns the directed count. */
static int64_t break_cut(pp_solid *s, double xc) {
  const pp_points *p = s->p;
  int64_t c = 0;
  for (pp_idx i = 0; i < p->n; ++i)
    for (int64_t k = s->b->ptr[i]; k < s->b->ptr[i + 1]; ++k) {
      pp_idx j = s->b->j[k];
      if (j > i && (p->x[0][i] - xc) * (p->x[0][j] - xc) < 0) break_pair(s, k), c += 2;
    }
  return c;
}

static void break_every(pp_solid *s, int mod) {
  for (pp_idx i = 0; i < s->n; ++i)
    for (int64_t k = s->b->ptr[i]; k < s->b->ptr[i + 1]; ++k)
      if (s->b->j[k] > i && k % mod == 0) break_pair(s, k);
}

static double maxabs(const double *v, size_t n) {
  double m = 0;
  for (size_t k = 0; k < n; ++k) m = fmax(m, fabs(v[k]));
  return m;
}

static void fill(double *v, size_t n, double val) {
  for (size_t k = 0; k < n; ++k) v[k] = val;
}

/* Σ_{x_i < xc} V_i f_i,x: the force side A gets across the cut (pairs inside A cancel). */
static double net_across(const pp_points *p, const double *f, double xc) {
  double N = 0;
  for (pp_idx i = 0; i < p->n; ++i)
    if (p->x[0][i] < xc) N += p->vol[i] * f[(size_t)i * p->dim];
  return N;
}

/* ------------------------------------------------------------------ (a) drop = pre-crack */

static void drop_vs_precrack(int dim, int side, int lattice) {
  pp_idx ns[3] = {side, side, side};
  const double L = side * H, xc = L / 2;
  pp_crack cr = {dim, {xc, -H, -H}, {xc, L + H, 0}, {0, 0, 0}};
  if (dim == 3) {
    cr.b[0] = 0, cr.b[1] = L + 2 * H, cr.b[2] = 0;
    cr.c[0] = 0, cr.c[1] = 0, cr.c[2] = L + 2 * H;
  }
  fixture fb, fc;
  int bad = fixture_make(&fb, dim, ns, H, RATIO * H, PP_PARTIAL_NONE, lattice, NULL);
  bad |= fixture_make(&fc, dim, ns, H, RATIO * H, PP_PARTIAL_NONE, lattice, &cr);
  if (bad) goto done;
  const pp_points *p = fb.p;
  const pp_idx n = p->n;
  const size_t nd = (size_t)n * dim;
  int same = 1;
  for (pp_idx i = 0; i < n; ++i)
    for (int d = 0; d < dim; ++d) same &= p->x[d][i] == fc.p->x[d][i];
  CHECK(same, "the two clouds are numbered differently");
  int64_t nb = break_cut(fb.s, xc);
  CHECK(nb == fc.b->ncut && nb > 0, "broken %lld vs pre-crack cut %lld", (long long)nb,
        (long long)fc.b->ncut);
  /* the face point's m_i: kept with broken bonds, smaller with a pre-crack */
  pp_idx face = -1;
  for (pp_idx i = 0; i < n && face < 0; ++i)
    if (fabs(p->x[0][i] - (xc - H / 2)) < 1e-9 && fabs(p->x[1][i] - (xc - H / 2)) < 1e-9 &&
        (dim == 2 || fabs(p->x[2][i] - (xc - H / 2)) < 1e-9))
      face = i;
  if (face >= 0)
    printf("%dD%s: face point m_i pre-crack / broken = %.4f (pre-crack bonds leave m_i)\n", dim,
           lattice ? "" : " (generic)", fc.s->m[face] / fb.s->m[face]);
  for (pp_idx i = 0; i < n; ++i) { /* the pre-cracked body with the broken body's m_i */
    fc.s->m[i] = fb.s->m[i];
    fc.s->a[i] = fb.s->a[i];
    fc.s->bcoef[i] = fb.s->bcoef[i];
    fc.s->dsdt[i] = fb.s->dsdt[i];
  }
  double *q = malloc((size_t)n * sizeof *q), *u = calloc(nd, sizeof *u);
  double *f1 = calloc(nd, sizeof *f1), *f2 = calloc(nd, sizeof *f2);
  fill(q, (size_t)n, P0 - SR * P);
  pp_solid_set_q(fb.s, q);
  pp_solid_set_q(fc.s, q);
  const double area = dim == 2 ? L : L * L, wt = -SR * P;
  pp_solid_force(fb.s, u, f1);
  double N0 = net_across(p, f1, xc);
  CHECK(fabs(N0) <= 1e-12 * wt * area, "drop: net force across the cut %g (w A = %g)", N0, wt * area);
  unsigned long long seed = 11;
  for (size_t k = 0; k < nd; ++k) u[k] = 1e-6 * urand(&seed);
  pp_solid_force(fb.s, u, f1);
  pp_solid_force(fc.s, u, f2);
  double err = 0, big = maxabs(f1, nd);
  for (size_t k = 0; k < nd; ++k) err = fmax(err, fabs(f1[k] - f2[k]));
  printf("%dD%s drop: broken vs pre-crack (same m_i) max |df| = %.3g of %.3g (%s); net across "
         "cut at u = 0: %.3g N\n",
         dim, lattice ? "" : " (generic)", err, big,
         memcmp(f1, f2, nd * sizeof *f1) == 0 ? "bitwise" : "not bitwise", N0);
  CHECK(err <= 1e-14 * big, "drop vs pre-crack: %g of %g", err, big);
  free(q), free(u), free(f1), free(f2);
done:
  fixture_free(&fb);
  fixture_free(&fc);
}

/* ------------------------------------------------------------------ (b) keep: closed forms */

static void keep_closed_form(int dim, int side, int lattice) {
  pp_idx ns[3] = {side, side, side};
  const double L = side * H, xc = L / 2, delta = RATIO * H, wt = -SR * P;
  fixture fx;
  pp_solid *sd = NULL, *si = NULL; /* the same body: drop, and intact */
  if (fixture_make(&fx, dim, ns, H, RATIO * H, PP_PARTIAL_NONE, lattice, NULL)) goto done;
  CHECK(pp_solid_create(fx.p, fx.b, 2.2e6, 1.67e6, 1, &sd) == 0, "solid");
  CHECK(pp_solid_create(fx.p, fx.b, 2.2e6, 1.67e6, 1, &si) == 0, "solid");
  if (!sd || !si) goto done;
  const pp_points *p = fx.p;
  const pp_bonds *b = fx.b;
  const pp_idx n = p->n;
  const size_t nd = (size_t)n * dim;
  break_cut(fx.s, xc);
  break_cut(sd, xc);
  double *q = malloc((size_t)n * sizeof *q), *p0 = malloc((size_t)n * sizeof *p0);
  double *u = calloc(nd, sizeof *u), *fk = calloc(nd, sizeof *fk), *fd = calloc(nd, sizeof *fd);
  double *fi = calloc(nd, sizeof *fi), *cf = calloc(nd, sizeof *cf);
  fill(q, (size_t)n, P0 - SR * P);
  fill(p0, (size_t)n, P0);
  CHECK(pp_solid_keep_fluid_force(fx.s, p0) == 0, "keep");
  pp_solid_set_q(fx.s, q);
  pp_solid_set_q(sd, q);
  /* the closed form of the broken bonds' force, straight from t_ij = −S_r (d p / m_i) x */
  for (pp_idx i = 0; i < n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (!(fx.s->state[k] & PP_BOND_BROKEN)) continue;
      pp_idx j = b->j[k];
      double xi[3], x2 = 0;
      for (int d = 0; d < dim; ++d) xi[d] = p->x[d][j] - p->x[d][i], x2 += xi[d] * xi[d];
      const double x = sqrt(x2);
      const double tij = -SR * dim * P / fx.s->m[i] * x, tji = -SR * dim * P / fx.s->m[j] * x;
      for (int d = 0; d < dim; ++d) cf[(size_t)i * dim + d] += (tij + tji) * xi[d] / x * p->vol[j];
    }
  const double cbig = maxabs(cf, nd);
  double Nk[2];
  unsigned long long seed = 5;
  for (int pass = 0; pass < 2; ++pass) { /* u = 0, then a random u */
    if (pass)
      for (size_t k = 0; k < nd; ++k) u[k] = 1e-6 * urand(&seed);
    pp_solid_force(fx.s, u, fk);
    pp_solid_force(sd, u, fd);
    double err = 0, big = fmax(maxabs(fk, nd), cbig);
    for (size_t k = 0; k < nd; ++k) err = fmax(err, fabs(fk[k] - fd[k] - cf[k]));
    CHECK(err <= 1e-12 * big, "keep - drop vs closed form (u %s): %g of %g", pass ? "random" : "0",
          err, big);
    Nk[pass] = net_across(p, fk, xc);
    if (!pass) { /* window of complete families on the cut: traction = w exactly */
      double T[3] = {0, 0, 0};
      int64_t cnt = 0;
      for (pp_idx i = 0; i < n; ++i) {
        if (p->x[0][i] > xc) continue;
        int in = 1;
        for (int d = 1; d < dim; ++d) in &= p->x[d][i] > 2 * delta && p->x[d][i] < L - 2 * delta;
        if (!in) continue;
        cnt += fabs(p->x[0][i] - (xc - H / 2)) < 1e-9; /* points of the window per row */
        for (int d = 0; d < dim; ++d) T[d] += p->vol[i] * (fk[(size_t)i * dim + d] - fd[(size_t)i * dim + d]);
      }
      const double A = (double)cnt * pow(H, dim - 1);
      printf("%dD%s keep: window of %lld face points: traction %.15g Pa (w = −S_r p = %.15g), "
             "transverse %.3g\n",
             dim, lattice ? "" : " (generic)", (long long)cnt, T[0] / A, wt, T[1] / A);
      /* a cloud without length classes stores |ξ| as float, so its m_i (from |ξ|²) misses
       * Σ V ξ·ξ by ~2^-23: 1e-6 there, round-off on lattices */
      const double tol = lattice ? 1e-12 : 1e-6;
      CHECK(cnt > 0, "empty window");
      CHECK(fabs(T[0] / A - wt) <= tol * wt, "window traction %.17g vs %.17g", T[0] / A, wt);
      CHECK(fabs(T[1] / A) <= tol * wt && (dim == 2 || fabs(T[2] / A) <= tol * wt),
            "transverse traction %g %g", T[1] / A, T[2] / A);
    }
  }
  /* the intact body's capillary part: q = w, u = 0 */
  double *qw = malloc((size_t)n * sizeof *qw);
  fill(qw, (size_t)n, wt);
  pp_solid_set_q(si, qw);
  memset(u, 0, nd * sizeof *u);
  pp_solid_force(si, u, fi);
  const double Ni = net_across(p, fi, xc), area = dim == 2 ? L : L * L;
  printf("%dD%s keep: net across the cut %.12g N (u = 0), %.12g N (random u); intact body's "
         "capillary part %.12g N; w x area %.6g N (edges: ratio %.4f)\n",
         dim, lattice ? "" : " (generic)", Nk[0], Nk[1], Ni, wt * area, Nk[0] / (wt * area));
  CHECK(fabs(Nk[0] - Ni) <= 1e-12 * fabs(Ni), "keep net %g vs intact capillary %g", Nk[0], Ni);
  CHECK(fabs(Nk[1] - Nk[0]) <= 1e-12 * fabs(Ni), "keep net depends on u: %g vs %g", Nk[1], Nk[0]);
  free(q), free(p0), free(u), free(fk), free(fd), free(fi), free(cf), free(qw);
done:
  pp_solid_destroy(&sd);
  pp_solid_destroy(&si);
  fixture_free(&fx);
}

/* ------------------------------------------------------------------ (c) _ref, threads */

static void oracle_keep(int dim, int side, pp_partial_volume pv, int lattice) {
  pp_idx ns[3] = {side, side, side};
  fixture fx;
  pp_solid *sd = NULL; /* the same body under drop */
  if (fixture_make(&fx, dim, ns, H, RATIO * H, pv, lattice, NULL)) goto done;
  CHECK(pp_solid_create(fx.p, fx.b, 2.2e6, 1.67e6, 1, &sd) == 0, "solid");
  if (!sd) goto done;
  const pp_points *p = fx.p;
  const pp_idx n = p->n;
  const size_t nd = (size_t)n * dim;
  unsigned long long seed = 99;
  double *u = calloc(nd, sizeof *u), *f1 = calloc(nd, sizeof *f1), *f2 = calloc(nd, sizeof *f2);
  double *fr = calloc(nd, sizeof *fr), *th = calloc((size_t)n, sizeof *th);
  double *q = calloc((size_t)n, sizeof *q), *p0 = calloc((size_t)n, sizeof *p0);
  for (size_t k = 0; k < nd; ++k) u[k] = 1e-6 * urand(&seed);
  for (pp_idx i = 0; i < n; ++i) q[i] = 1e4 * urand(&seed), p0[i] = 1e4 * urand(&seed);
  break_every(fx.s, 7);
  break_cut(fx.s, side * H / 2);
  CHECK(pp_solid_keep_fluid_force(fx.s, p0) == 0, "keep");
  pp_solid_set_q(fx.s, q);
  memcpy(sd->state, fx.s->state, (size_t)fx.b->nbonds);
  pp_solid_set_q(sd, q);
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  pp_solid_force(fx.s, u, f1);
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  pp_solid_force(fx.s, u, f2);
  pp_solid_force_ref(fx.s, u, fr, th);
  CHECK(memcmp(f1, f2, nd * sizeof *f1) == 0, "keep: 1 vs 2 threads differ");
  double err = 0, terr = 0, fbig = maxabs(fr, nd);
  for (size_t k = 0; k < nd; ++k) err = fmax(err, fabs(f1[k] - fr[k]));
  for (pp_idx i = 0; i < n; ++i) terr = fmax(terr, fabs(th[i] - fx.s->theta[i]));
  printf("%dD%s%s keep: kernel vs _ref %.3g of %.3g; 1 vs 2 threads %s\n", dim,
         lattice ? "" : " (generic)", pv == PP_PARTIAL_LINEAR ? " partial" : "", err, fbig,
         memcmp(f1, f2, nd * sizeof *f1) == 0 ? "bitwise" : "DIFFER");
  /* the keep part alone, kernel (keep − drop) against _ref (keep − drop) */
  double *fd = calloc(nd, sizeof *fd), *frd = calloc(nd, sizeof *frd);
  pp_solid_force(sd, u, fd);
  pp_solid_force_ref(sd, u, frd, th);
  double kerr = 0, kbig = 0;
  for (size_t k = 0; k < nd; ++k) {
    kerr = fmax(kerr, fabs((f1[k] - fd[k]) - (fr[k] - frd[k])));
    kbig = fmax(kbig, fabs(fr[k] - frd[k]));
  }
  printf("    keep part alone: kernel vs _ref %.3g of %.3g\n", kerr, kbig);
  /* A cloud without length classes stores |ξ| as float for the elastic bond term, the
   * oracle takes it from the coordinates: ~2^-24 of that term (the drop kernel alike). */
  const double tol = lattice ? 1e-12 : 1e-6;
  CHECK(fbig > 0 && kbig > 0, "zero reference force");
  CHECK(err <= tol * fbig, "keep kernel vs _ref: %g of %g", err, fbig);
  CHECK(kerr <= 1e-12 * fbig, "keep part, kernel vs _ref: %g of %g", kerr, fbig);
  CHECK(terr <= 1e-12 * 1e-3, "dilatation vs _ref: %g", terr);
  free(u), free(f1), free(f2), free(fr), free(th), free(q), free(p0), free(fd), free(frd);
done:
  pp_solid_destroy(&sd);
  fixture_free(&fx);
}

/* ------------------------------------------------------------------ (d) tangent */

/* q_i(θ) = q0_i + g_i θ + h_i θ²: a stand-in for the predictor's p'_0 − S_r(p*) p*. */
typedef struct {
  double *q0, *g, *h;
} qquad;

static void qhook(void *c, pp_idx i, double theta, double *q, double *dq) {
  const qquad *z = c;
  *q = z->q0[i] + z->g[i] * theta + z->h[i] * theta * theta;
  *dq = z->g[i] + 2 * z->h[i] * theta;
}

static void dense_rows(pp_solid *s, const pp_csr *pat, const pp_idx *rank, double *K) {
  const int dim = s->dim;
  const pp_idx n = s->n;
  const size_t nd = (size_t)n * dim;
  int32_t *pos = malloc((size_t)n * sizeof *pos);
  for (pp_idx i = 0; i < n; ++i) pos[i] = -1;
  int64_t maxrow = 0;
  for (pp_idx i = 0; i < n; ++i) maxrow = fmax(maxrow, pat->ptr[i + 1] - pat->ptr[i]);
  double *blocks = malloc((size_t)maxrow * dim * dim * sizeof *blocks);
  memset(K, 0, nd * nd * sizeof *K);
  for (pp_idx i = 0; i < n; ++i) {
    pp_solid_tangent_row(s, pat, i, rank, pos, blocks);
    for (int64_t e = pat->ptr[i]; e < pat->ptr[i + 1]; ++e)
      for (int a = 0; a < dim; ++a)
        for (int c = 0; c < dim; ++c)
          K[((size_t)i * dim + a) * nd + (size_t)pat->col[e] * dim + c] =
              blocks[(e - pat->ptr[i]) * dim * dim + a * dim + c];
  }
  int ok = 1;
  for (pp_idx i = 0; i < n; ++i) ok &= pos[i] == -1;
  CHECK(ok, "pos scratch not restored");
  free(pos), free(blocks);
}

static void tangent_keep(int dim, int side, pp_partial_volume pv) {
  pp_idx ns[3] = {side, side, side};
  fixture fx;
  if (fixture_make(&fx, dim, ns, H, RATIO * H, pv, 1, NULL)) goto done;
  const pp_points *p = fx.p;
  const pp_idx n = p->n;
  const size_t nd = (size_t)n * dim;
  unsigned long long seed = 7;
  qquad z = {calloc((size_t)n, sizeof(double)), calloc((size_t)n, sizeof(double)),
             calloc((size_t)n, sizeof(double))};
  double *p0 = calloc((size_t)n, sizeof *p0);
  for (pp_idx i = 0; i < n; ++i) {
    z.q0[i] = 2.2e4 + 5e3 * urand(&seed);
    z.g[i] = 1e6 * (1 + 0.5 * urand(&seed)); /* the undrained stiffening, ~κ */
    z.h[i] = 1e8 * urand(&seed);
    p0[i] = P0 + 2e3 * urand(&seed);
  }
  break_every(fx.s, 5);
  break_cut(fx.s, side * H / 2);
  CHECK(pp_solid_keep_fluid_force(fx.s, p0) == 0, "keep");
  fx.s->qhook = qhook;
  fx.s->qctx = &z;
  pp_csr pat;
  CHECK(pp_solid_pattern(fx.s, &pat) == 0, "pattern");
  double *u = calloc(nd, sizeof *u), *v = calloc(nd, sizeof *v), *w = calloc(nd, sizeof *w);
  double *fp = calloc(nd, sizeof *fp), *fm = calloc(nd, sizeof *fm);
  double *K = malloc(nd * nd * sizeof *K), *Ku = malloc(nd * nd * sizeof *Ku);
  for (size_t k = 0; k < nd; ++k) u[k] = 1e-6 * urand(&seed), v[k] = 1e-7 * urand(&seed);
  pp_solid_force(fx.s, u, fp); /* θ, dsdt, dcw at u */
  pp_solid_prepare_tangent(fx.s);
  /* upper rows in a scrambled elimination order (as the Newton solver's is) */
  pp_idx *rank = malloc((size_t)n * sizeof *rank);
  for (pp_idx i = 0; i < n; ++i) rank[i] = i;
  for (pp_idx i = n - 1; i > 0; --i) {
    pp_idx j = (pp_idx)(0.5 * (urand(&seed) + 1.0) * (double)(i + 1)) % (i + 1), t = rank[i];
    rank[i] = rank[j], rank[j] = t;
  }
  dense_rows(fx.s, &pat, NULL, K);
  dense_rows(fx.s, &pat, rank, Ku);
  double kmax = 0, asym = 0;
  for (size_t r = 0; r < nd; ++r)
    for (size_t c = 0; c < nd; ++c) {
      kmax = fmax(kmax, fabs(K[r * nd + c]));
      asym = fmax(asym, fabs(K[r * nd + c] - K[c * nd + r]));
    }
  /* central difference: exact for F quadratic in u */
  for (size_t k = 0; k < nd; ++k) w[k] = u[k] + v[k];
  pp_solid_force(fx.s, w, fp);
  for (size_t k = 0; k < nd; ++k) w[k] = u[k] - v[k];
  pp_solid_force(fx.s, w, fm);
  double err = 0, ref = 0;
  for (size_t r = 0; r < nd; ++r) {
    double kv = 0;
    for (size_t c = 0; c < nd; ++c) kv += K[r * nd + c] * v[c];
    double dF = -0.5 * (fp[r] - fm[r]) * p->vol[r / (size_t)dim];
    err = fmax(err, fabs(kv - dF));
    ref = fmax(ref, fabs(dF));
  }
  /* upper rows = the upper blocks (rank k ≥ rank i) of (K + Kᵀ)/2, the others left zero */
  double uerr = 0;
  for (size_t r = 0; r < nd; ++r)
    for (size_t c = 0; c < nd; ++c) {
      const double want = rank[c / (size_t)dim] < rank[r / (size_t)dim]
                              ? 0.0 : 0.5 * (K[r * nd + c] + K[c * nd + r]);
      uerr = fmax(uerr, fabs(Ku[r * nd + c] - want));
    }
  printf("%dD%s keep tangent: K v vs central quotient %.3g of %.3g; asymmetry %.3g of %.3g; "
         "upper rows vs (K + K^T)/2 %.3g\n",
         dim, pv == PP_PARTIAL_LINEAR ? " partial" : "", err, ref, asym, kmax, uerr);
  CHECK(ref > 0, "zero force difference");
  CHECK(err <= 1e-9 * ref, "K v vs central quotient: %g of %g", err, ref);
  CHECK(asym > 1e-6 * kmax, "the keep term should make K unsymmetric (%g of %g)", asym, kmax);
  CHECK(uerr <= 1e-12 * kmax, "upper rows vs symmetric part: %g of %g", uerr, kmax);
  free(u), free(v), free(w), free(fp), free(fm), free(K), free(Ku), free(p0), free(rank);
  free(z.q0), free(z.g), free(z.h);
  pp_csr_free(&pat);
done:
  fixture_free(&fx);
}

/* ------------------------------------------------------------------ (e) sign by Newton */

enum { INTACT, DROP, KEEP };

/* Gap of the cut (mean u_x of the first column right of it − of the last column left). */
static double strip(int dim, int mode, int hook, int *iters) {
  const int nx = 40, nw = dim == 2 ? 8 : 6;
  pp_idx ns[3] = {nx, nw, nw};
  const double L = nx * H, xc = L / 2, delta = RATIO * H;
  fixture fx;
  double gap = NAN;
  ctx c;
  memset(&c, 0, sizeof c);
  pp_newton *nwt = NULL;
  qquad z = {0};
  if (fixture_make(&fx, dim, ns, H, RATIO * H, PP_PARTIAL_NONE, 1, NULL)) goto done;
  const pp_points *p = fx.p;
  const pp_idx n = p->n;
  const size_t nd = (size_t)n * dim;
  c.s = fx.s;
  c.p = p;
  if (mode != INTACT) break_cut(fx.s, xc);
  double *q = malloc((size_t)n * sizeof *q), *p0 = malloc((size_t)n * sizeof *p0);
  fill(q, (size_t)n, P0 - SR * P);
  fill(p0, (size_t)n, P0);
  if (mode == KEEP) CHECK(pp_solid_keep_fluid_force(fx.s, p0) == 0, "keep");
  pp_solid_set_q(fx.s, q);
  if (hook) { /* q(θ) = q + g θ: an undrained stiffening g = 1 MPa */
    z.q0 = q, z.g = malloc((size_t)n * sizeof(double)), z.h = calloc((size_t)n, sizeof(double));
    fill(z.g, (size_t)n, 1e6);
    fx.s->qhook = qhook;
    fx.s->qctx = &z;
  }
  CHECK(pp_solid_pattern(fx.s, &c.pat) == 0, "pattern");
  uint8_t *presc = calloc(nd, 1);
  double *u = calloc(nd, sizeof *u);
  for (pp_idx i = 0; i < n; ++i)
    if (p->x[0][i] < delta || p->x[0][i] > L - delta) /* the restraint: fixed end layers */
      for (int a = 0; a < dim; ++a) presc[(size_t)i * dim + a] = 1;
  pp_newton_problem prob = {.ctx = &c, .dim = dim, .n = n, .pattern = &c.pat,
                            .residual = residual, .prepare = prepare, .tangent_row = trow};
  pp_newton_opts o = {.rtol = 1e-10, .atol = 0, .maxit = 60, .reuse = 0, .pcg_maxit = 40};
  CHECK(pp_newton_create(&prob, presc, &o, &nwt) == 0, "newton");
  if (nwt) {
    int rc = pp_newton_solve(nwt, u, (P0 - SR * P) * (dim == 2 ? nw * H : nw * nw * H * H));
    CHECK(rc == 0, "newton failed: %s", pp_error_message());
    *iters = pp_newton_get_stats(nwt).iterations;
    double sl = 0, sr = 0;
    int cl = 0, cr = 0;
    for (pp_idx i = 0; i < n; ++i) {
      if (fabs(p->x[0][i] - (xc - H / 2)) < 1e-9) sl += u[(size_t)i * dim], ++cl;
      if (fabs(p->x[0][i] - (xc + H / 2)) < 1e-9) sr += u[(size_t)i * dim], ++cr;
    }
    gap = sr / cr - sl / cl;
  }
  pp_newton_destroy(&nwt);
  free(presc), free(u), free(q), free(p0), free(z.g), free(z.h);
  pp_csr_free(&c.pat);
done:
  fixture_free(&fx);
  return gap;
}

static void sign(int dim) {
  static const char *name[] = {"intact", "drop", "keep"};
  double g[3];
  for (int hook = 0; hook < 2; ++hook) {
    for (int m = 0; m < 3; ++m) {
      int it = 0;
      g[m] = strip(dim, m, hook, &it);
      printf("%dD restrained strip, q 0 -> 22 kPa%s, %s: gap %+.4f um (%d Newton iterations)\n", dim,
             hook ? " with g = 1 MPa" : "", name[m], 1e6 * g[m], it);
    }
    CHECK(g[DROP] > 0, "drop: the cut should open (gap %g)", g[DROP]);
    CHECK(g[KEEP] < 0, "keep: the cut should close (gap %g)", g[KEEP]);
    CHECK(fabs(g[INTACT]) < 0.1 * g[DROP], "intact gap %g against drop %g", g[INTACT], g[DROP]);
  }
}

int main(void) {
  drop_vs_precrack(2, 24, 1);
  drop_vs_precrack(3, 16, 1);
  drop_vs_precrack(3, 14, 0);
  keep_closed_form(2, 24, 1);
  keep_closed_form(3, 16, 1);
  keep_closed_form(3, 14, 0);
  oracle_keep(2, 40, PP_PARTIAL_LINEAR, 1);
  oracle_keep(3, 14, PP_PARTIAL_LINEAR, 1);
  oracle_keep(3, 12, PP_PARTIAL_LINEAR, 0);
  oracle_keep(2, 30, PP_PARTIAL_NONE, 1);
  tangent_keep(2, 10, PP_PARTIAL_NONE);
  tangent_keep(3, 6, PP_PARTIAL_NONE);
  tangent_keep(3, 6, PP_PARTIAL_LINEAR);
  sign(2);
  sign(3);
  return check_status("t408-broken-fluid-force");
}
