/*
 * t303-newton-reuse — the Newton solver's two ways of keeping an old factorisation: CG on a
 * stale factor, solved inexactly, and the kept tangent of modified Newton, renewed when its
 * extra iterations have cost a factorisation.
 *
 * The problem: one unknown per point of an n × n × n grid (3D, so that a factorisation costs
 * as many solves as CG may take: the rent-or-buy rule lets CG run),
 *   F_i(u) = b_i − Σ_j k_ij (u_i − u_j) − (a + λ) u_i − c u_i³,
 * over the grid's 6 neighbours j, so K = −∂F/∂u = L + diag(a + λ + 3 c u_i²) with L the
 * weighted graph Laplacian.  L ⪰ 0, so every eigenvalue of K is at least a: F is strongly
 * monotone with constant a, and two states whose residuals are below ε in the 2-norm differ
 * by at most 2ε / a.  That bound is the tolerance of every comparison below.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "periporo/csr.h"
#include "periporo/error.h"
#include "periporo/newton.h"

enum { NX = 20, NY = 20, NZ = 20, NXY = NX * NY, N = NXY * NZ };

typedef struct {
  pp_csr pat;
  double kx[N], ky[N], kz[N]; /* bond to the +x, +y and +z neighbour (0 at the edge) */
  double b[N], a, lambda, c;
} prob;

static double kij(const prob *q, pp_idx i, pp_idx j) {
  if (j == i + 1) return q->kx[i];
  if (j == i - 1) return q->kx[j];
  if (j == i + NX) return q->ky[i];
  if (j == i - NX) return q->ky[j];
  if (j == i + NXY) return q->kz[i];
  return q->kz[j];
}

static void residual(void *ctx, const double *u, double *F) {
  const prob *q = ctx;
  for (pp_idx i = 0; i < N; ++i) {
    double f = q->b[i] - (q->a + q->lambda) * u[i] - q->c * u[i] * u[i] * u[i];
    for (int64_t e = q->pat.ptr[i]; e < q->pat.ptr[i + 1]; ++e) {
      const pp_idx j = q->pat.col[e];
      if (j != i) f -= kij(q, i, j) * (u[i] - u[j]);
    }
    F[i] = f;
  }
}

static const double *g_u; /* the state the tangent is taken at */

static void tangent_row(void *ctx, pp_idx i, const pp_idx *rank, int32_t *pos, double *blocks) {
  (void)rank, (void)pos;
  const prob *q = ctx;
  double diag = q->a + q->lambda + 3.0 * q->c * g_u[i] * g_u[i];
  for (int64_t e = q->pat.ptr[i]; e < q->pat.ptr[i + 1]; ++e) {
    const pp_idx j = q->pat.col[e];
    if (j != i) diag += kij(q, i, j), blocks[e - q->pat.ptr[i]] = -kij(q, i, j);
  }
  for (int64_t e = q->pat.ptr[i]; e < q->pat.ptr[i + 1]; ++e)
    if (q->pat.col[e] == i) blocks[e - q->pat.ptr[i]] = diag;
}

static void make(prob *q, double a, double c) {
  memset(q, 0, sizeof *q);
  q->pat.nrows = q->pat.ncols = N;
  q->pat.ptr = calloc(N + 1, sizeof *q->pat.ptr);
  q->pat.col = calloc(7 * N, sizeof *q->pat.col);
  int64_t nnz = 0;
  for (pp_idx i = 0; i < N; ++i) {
    const int x = i % NX, y = i / NX % NY, z = i / NXY;
    if (z > 0) q->pat.col[nnz++] = i - NXY;
    if (y > 0) q->pat.col[nnz++] = i - NX;
    if (x > 0) q->pat.col[nnz++] = i - 1;
    q->pat.col[nnz++] = i;
    if (x < NX - 1) q->pat.col[nnz++] = i + 1;
    if (y < NY - 1) q->pat.col[nnz++] = i + NX;
    if (z < NZ - 1) q->pat.col[nnz++] = i + NXY;
    q->pat.ptr[i + 1] = nnz;
    q->kx[i] = x < NX - 1 ? 1.0 + 0.5 * sin(0.37 * i) : 0.0;
    q->ky[i] = y < NY - 1 ? 1.0 + 0.5 * cos(0.23 * i) : 0.0;
    q->kz[i] = z < NZ - 1 ? 1.0 + 0.5 * sin(0.19 * i + 1.0) : 0.0;
    q->b[i] = 1.0 + 0.5 * sin(0.11 * i) * cos(0.07 * i);
  }
  q->pat.nnz = nnz;
  q->a = a;
  q->c = c;
}

static pp_newton *solver(prob *q, const double *u, int reuse, int refresh) {
  static const uint8_t free_[N];
  g_u = u;
  pp_newton_problem pr = {q, 1, N, &q->pat, residual, NULL, tangent_row};
  pp_newton_opts o = {1e-10, 0, 60, reuse, 40, refresh, 0, 0};
  pp_newton *nw = NULL;
  CHECK(pp_newton_create(&pr, free_, &o, &nw) == 0, "create: %s", pp_error_message());
  return nw;
}

static double dist(const double *x, const double *y) {
  double s = 0;
  for (int i = 0; i < N; ++i) s += (x[i] - y[i]) * (x[i] - y[i]);
  return sqrt(s);
}

static double rnorm(prob *q, const double *u) {
  static double F[N];
  residual(q, u, F);
  double s = 0;
  for (int i = 0; i < N; ++i) s += F[i] * F[i];
  return sqrt(s);
}

/* Bonds break across part of a plane: CG on the stale factor, to 1e-2 per Newton iteration, reaches
 * the answer of a fresh factorisation. */
static void case_stale_cg(void) {
  static prob q;
  make(&q, 1.0, 0.1);
  static double u[N], v[N];
  pp_newton *nw = solver(&q, u, 1, 0);
  CHECK(pp_newton_solve(nw, u, 1.0) == 0, "first solve: %s", pp_error_message());
  memcpy(v, u, sizeof u);
  for (int z = NZ / 4; z < NZ / 2; ++z) /* a crack: bonds across x = NX/2 break */
    for (int y = 0; y < NY / 2; ++y) q.kx[z * NXY + y * NX + NX / 2] = 0.0;
  const double ref = rnorm(&q, u);
  pp_newton_invalidate(nw);
  CHECK(pp_newton_solve(nw, u, 1.0) == 0, "stale-factor solve: %s", pp_error_message());
  pp_newton_stats st = pp_newton_get_stats(nw);
  /* CG did the work (no refactorisation), over a few Newton iterations */
  CHECK_EQ(st.factorisations, 1);
  CHECK(st.pcg_solves >= 1 && st.pcg_solves == st.iterations, "%lld CG solves, %d iterations",
        (long long)st.pcg_solves, st.iterations);
  printf("stale CG: %d Newton iterations, %lld CG iterations\n", st.iterations,
         (long long)st.pcg_iterations);

  pp_newton *fresh = solver(&q, v, 0, 0);
  CHECK(pp_newton_solve(fresh, v, 1.0) == 0, "fresh solve: %s", pp_error_message());
  const double r1 = rnorm(&q, u), r2 = rnorm(&q, v);
  /* the solver's test: 1e-10 of the larger of the first residual and the force scale, 1 */
  const double goal = 1e-10 * fmax(ref, 1.0);
  CHECK(r1 <= goal && r2 <= goal, "residuals %g %g against %g", r1, r2, goal);
  CHECK(dist(u, v) <= 2.0 * fmax(r1, r2) / q.a + 1e-14, "states differ by %g", dist(u, v));
  pp_newton_destroy(&nw);
  pp_newton_destroy(&fresh);
  free(q.pat.ptr), free(q.pat.col);
}

/* A linear problem whose tangent changes by 5 % after the first solve without the solver
 * being told: the kept factor still contracts (by ~0.05 per iteration, inside the 10x
 * rule), so without the cost rule (refresh off) every later solve pays ~8 iterations; with
 * it the tangent is renewed once its iterations beyond each solve's second have cost a
 * factorisation, and every solve after that takes one. */
static void case_refresh(void) {
  enum { SOLVES = 30 };
  static prob q;
  static double u[2][N];
  int its[2][SOLVES], first_after = -1;
  pp_newton_stats st[2];
  double rmax = 0;
  for (int run = 0; run < 2; ++run) {
    make(&q, 1e-2, 0.0);
    q.lambda = 0.2;
    pp_newton *nw = solver(&q, u[run], 1, run);
    for (int k = 0; k < SOLVES; ++k) {
      if (k == 1) q.lambda *= 1.05;
      for (int i = 0; i < N; ++i) q.b[i] *= 1.02;
      CHECK(pp_newton_solve(nw, u[run], 1.0) == 0, "run %d solve %d: %s", run, k,
            pp_error_message());
      its[run][k] = pp_newton_get_stats(nw).iterations;
      if (run == 1 && first_after < 0 && pp_newton_get_stats(nw).refreshes > 0)
        first_after = k + 1;
    }
    st[run] = pp_newton_get_stats(nw);
    rmax = fmax(rmax, rnorm(&q, u[run]));
    pp_newton_destroy(&nw);
    if (run == 0) free(q.pat.ptr), free(q.pat.col);
  }
  /* without the rule: one factorisation, and every solve after the change pays */
  CHECK_EQ(st[0].refreshes, 0);
  CHECK_EQ(st[0].factorisations, 1);
  for (int k = 1; k < SOLVES; ++k) CHECK(its[0][k] >= 4, "solve %d: %d iterations", k, its[0][k]);
  /* with it: renewed once (the renewed tangent is exact), after a few solves */
  CHECK_EQ(st[1].refreshes, 1);
  CHECK_EQ(st[1].factorisations, 2);
  CHECK(first_after > 1 && first_after < SOLVES / 2, "renewed before solve %d", first_after);
  for (int k = first_after; k < SOLVES; ++k)
    CHECK(its[1][k] == 1, "solve %d after the renewal: %d iterations", k, its[1][k]);
  CHECK(st[1].total_iterations < st[0].total_iterations / 2, "%lld against %lld iterations",
        (long long)st[1].total_iterations, (long long)st[0].total_iterations);
  printf("kept tangent: %lld iterations without the cost rule, %lld with it (renewed before "
         "solve %d)\n", (long long)st[0].total_iterations, (long long)st[1].total_iterations,
         first_after);
  /* the same answer, to what the residual test allows */
  CHECK(dist(u[0], u[1]) <= 2.0 * rmax / q.a + 1e-14, "states differ by %g", dist(u[0], u[1]));
  free(q.pat.ptr), free(q.pat.col);
}

int main(void) {
  case_stale_cg();
  case_refresh();
  return check_status("t303-newton-reuse");
}
