/*
 * t302-cholesky — CHOLMOD wrapper, stale-factor PCG and the deterministic symmetric product
 * against dense LAPACK references (OpenBLAS dpotrf/dpotrs).
 *
 * Matrices: a 3D grid Laplacian (7-point pattern, off-diagonals −1) plus random symmetric
 * couplings in [−0.5, 0.5], with diagonal = Σ|off-diagonals of the row| + 1.  By Gershgorin
 * every eigenvalue lies in [1, 1 + 2 max_row Σ|off|], so the condition number is bounded by
 * that ratio (≈ 20 here; printed and asserted < 50).  That bound sets the tolerances:
 *   - two backward-stable Cholesky solves agree to ~ cond · n-ish · ε ≈ 1e-13, so 1e-10
 *     relative leaves three decades of margin without hiding a wrong answer (which would be
 *     O(1));
 *   - PCG to ‖r‖ ≤ 1e-12 ‖b‖ puts the forward error below cond · 1e-12 ≤ 5e-11 < 1e-10.
 * The symmetric product is compared entry-wise against a long-double serial sum, scaled by
 * (|A||x|)_i: ≤ 1e-13 is ~ 400 ε, far above the ~ row-length · ε rounding of a 30-term sum.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "periporo/cholesky.h"
#include "periporo/error.h"

/* LAPACK from OpenBLAS (Fortran symbols; trailing hidden string length). */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info, size_t len);
void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a, const int *lda,
             double *b, const int *ldb, int *info, size_t len);

/* ------------------------------------------------------------------ matrices */

static uint64_t rng_state = 0x2545f4914f6cdd1dULL;
static double urand(void) { /* xorshift64*, uniform in [0, 1) */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 0x2545f4914f6cdd1dULL) >> 11) * 0x1.0p-53;
}

/* Upper CSR of the grid matrix described in the file header; `extra` random couplings per
 * row on average, to partners within `reach` indices (keeps fill moderate). */
static pp_csr grid_matrix(int nx, int ny, int nz, double extra, int reach, double *gersh) {
  const int n = nx * ny * nz;
  /* candidate neighbours of row i with j > i: 3 grid ones + random ones (dedup by sort) */
  int cap = 3 + (int)(4 * extra) + 4;
  int *cols = malloc((size_t)n * (size_t)cap * sizeof *cols);
  double *vals = malloc((size_t)n * (size_t)cap * sizeof *vals);
  int *cnt = calloc((size_t)n, sizeof *cnt);
  for (int i = 0; i < n; ++i) {
    const int x = i % nx, y = i / nx % ny, zz = i / (nx * ny);
    int *c = cols + (size_t)i * cap;
    double *v = vals + (size_t)i * cap;
    int m = 0;
    if (x + 1 < nx) c[m] = i + 1, v[m++] = -1;
    if (y + 1 < ny) c[m] = i + nx, v[m++] = -1;
    if (zz + 1 < nz) c[m] = i + nx * ny, v[m++] = -1;
    const int k = (int)(2 * extra * urand() + 0.5);
    for (int e = 0; e < k && m < cap; ++e) {
      int j = i + 2 + (int)(urand() * reach);
      if (j >= n) continue;
      c[m] = j, v[m++] = urand() - 0.5;
    }
    /* sort and drop duplicates (keep the first value) */
    for (int a = 1; a < m; ++a)
      for (int b = a; b > 0 && c[b - 1] > c[b]; --b) {
        int tc = c[b]; c[b] = c[b - 1]; c[b - 1] = tc;
        double tv = v[b]; v[b] = v[b - 1]; v[b - 1] = tv;
      }
    int u = 0;
    for (int a = 0; a < m; ++a)
      if (u == 0 || c[a] != c[u - 1]) c[u] = c[a], v[u++] = v[a];
    cnt[i] = u;
  }
  pp_csr a = {.nrows = n, .ncols = n};
  a.ptr = malloc(((size_t)n + 1) * sizeof *a.ptr);
  a.ptr[0] = 0;
  for (int i = 0; i < n; ++i) a.ptr[i + 1] = a.ptr[i] + 1 + cnt[i];
  a.nnz = a.ptr[n];
  a.col = malloc((size_t)a.nnz * sizeof *a.col);
  a.val = malloc((size_t)a.nnz * sizeof *a.val);
  double *rowsum = calloc((size_t)n, sizeof *rowsum);
  for (int i = 0; i < n; ++i)
    for (int m = 0; m < cnt[i]; ++m) {
      const double v = vals[(size_t)i * cap + m];
      rowsum[i] += fabs(v);
      rowsum[cols[(size_t)i * cap + m]] += fabs(v);
    }
  double maxsum = 0;
  for (int i = 0; i < n; ++i) {
    int64_t k = a.ptr[i];
    a.col[k] = i;
    a.val[k++] = rowsum[i] + 1;
    for (int m = 0; m < cnt[i]; ++m, ++k) {
      a.col[k] = cols[(size_t)i * cap + m];
      a.val[k] = vals[(size_t)i * cap + m];
    }
    if (rowsum[i] > maxsum) maxsum = rowsum[i];
  }
  *gersh = 1 + 2 * maxsum; /* λ_max / λ_min ≤ (1 + 2 max Σ|off|) / 1 */
  free(rowsum);
  free(cnt);
  free(vals);
  free(cols);
  return a;
}

/* Deep copy (same pattern, own arrays). */
static pp_csr csr_copy(const pp_csr *a) {
  pp_csr b = *a;
  b.ptr = malloc(((size_t)a->nrows + 1) * sizeof *b.ptr);
  b.col = malloc((size_t)a->nnz * sizeof *b.col);
  b.val = malloc((size_t)a->nnz * sizeof *b.val);
  memcpy(b.ptr, a->ptr, ((size_t)a->nrows + 1) * sizeof *b.ptr);
  memcpy(b.col, a->col, (size_t)a->nnz * sizeof *b.col);
  memcpy(b.val, a->val, (size_t)a->nnz * sizeof *b.val);
  return b;
}

/* Dense symmetric n × n (column-major = row-major) from the upper CSR. */
static double *dense_of(const pp_csr *a) {
  const size_t n = (size_t)a->nrows;
  double *d = calloc(n * n, sizeof *d);
  for (size_t i = 0; i < n; ++i)
    for (int64_t k = a->ptr[i]; k < a->ptr[i + 1]; ++k) {
      const size_t j = (size_t)a->col[k];
      d[i * n + j] = d[j * n + i] = a->val[k];
    }
  return d;
}

/* x = A⁻¹ b by dense LAPACK Cholesky; returns info. */
static int dense_solve(const pp_csr *a, const double *b, double *x) {
  const int n = a->nrows, one = 1;
  int info = 0;
  double *d = dense_of(a);
  memcpy(x, b, (size_t)n * sizeof *x);
  dpotrf_("L", &n, d, &n, &info, 1);
  if (info == 0) dpotrs_("L", &n, &one, d, &n, x, &n, &info, 1);
  free(d);
  return info;
}

static double max_rel_diff(int64_t n, const double *x, const double *ref) {
  double dmax = 0, rmax = 0;
  for (int64_t i = 0; i < n; ++i) {
    dmax = fmax(dmax, fabs(x[i] - ref[i]));
    rmax = fmax(rmax, fabs(ref[i]));
  }
  return dmax / rmax;
}

/* ‖b − A x‖₂ / ‖b‖₂ with a plain serial long-double product (independent of the library). */
static double relres_ref(const pp_csr *a, const double *b, const double *x) {
  const int64_t n = a->nrows;
  long double *y = calloc((size_t)n, sizeof *y);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = a->ptr[i]; k < a->ptr[i + 1]; ++k) {
      const int64_t j = a->col[k];
      y[i] += (long double)a->val[k] * x[j];
      if (j != i) y[j] += (long double)a->val[k] * x[i];
    }
  long double rr = 0, bb = 0;
  for (int64_t i = 0; i < n; ++i) {
    rr += (b[i] - y[i]) * (b[i] - y[i]);
    bb += (long double)b[i] * b[i];
  }
  free(y);
  return (double)sqrtl(rr / bb);
}

static double *random_vec(int64_t n) {
  double *v = malloc((size_t)n * sizeof *v);
  for (int64_t i = 0; i < n; ++i) v[i] = 2 * urand() - 1;
  return v;
}

static void set_threads(int t) {
#ifdef _OPENMP
  omp_set_num_threads(t);
#else
  (void)t;
#endif
}

/* y1, y2 = A x at 1 and 2 threads; they must agree to the bit. */
static void symv_both_threads(const pp_csr *a, const double *x, double *y1, double *y2,
                              const char *what) {
  set_threads(1);
  CHECK(pp_csr_symv_upper(a, x, y1) == 0, "%s 1 thread: %s", what, pp_error_message());
  set_threads(2);
  CHECK(pp_csr_symv_upper(a, x, y2) == 0, "%s 2 threads: %s", what, pp_error_message());
  CHECK(memcmp(y1, y2, (size_t)a->nrows * sizeof *y1) == 0, "%s differs between 1 and 2 threads",
        what);
}

/* The largest error of y = A x against a serial long-double product, entry by entry, in
 * units of Σ|a_ij x_j| (independent of the library). */
static double symv_ref_error(const pp_csr *a, const double *x, const double *y) {
  const int64_t n = a->nrows;
  long double *yr = calloc((size_t)n, sizeof *yr), *mag = calloc((size_t)n, sizeof *mag);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = a->ptr[i]; k < a->ptr[i + 1]; ++k) {
      const int64_t j = a->col[k];
      yr[i] += (long double)a->val[k] * x[j];
      mag[i] += fabsl((long double)a->val[k] * x[j]);
      if (j != i) {
        yr[j] += (long double)a->val[k] * x[i];
        mag[j] += fabsl((long double)a->val[k] * x[i]);
      }
    }
  double worst = 0;
  for (int64_t i = 0; i < n; ++i) worst = fmax(worst, (double)(fabsl(y[i] - yr[i]) / mag[i]));
  free(mag);
  free(yr);
  return worst;
}

/* Stale-factor PCG on a (to 1e-12 from x = 0) at 1 and 2 threads into y1, y2: the same
 * iterations, residual and iterates to the bit.  Returns the iterations; *rel the residual. */
static int pcg_both_threads(pp_chol *c, const pp_csr *a, const double *b, double *y1,
                            double *y2, double *rel, const char *what) {
  const size_t n = (size_t)a->nrows;
  int it1 = 0, it2 = 0;
  double r2 = 0;
  memset(y1, 0, n * sizeof *y1);
  memset(y2, 0, n * sizeof *y2);
  set_threads(1);
  CHECK(pp_chol_pcg(c, a, b, y1, 1e-12, 100, &it1, rel) == 0, "%s 1: %s", what,
        pp_error_message());
  set_threads(2);
  CHECK(pp_chol_pcg(c, a, b, y2, 1e-12, 100, &it2, &r2) == 0, "%s 2: %s", what,
        pp_error_message());
  CHECK_EQ(it1, it2);
  CHECK(*rel == r2 && memcmp(y1, y2, n * sizeof *y1) == 0, "%s differs between 1 and 2 threads",
        what);
  return it1;
}

/* "Break" a few couplings (value → 0, diagonals lose |v|: dominance margin stays 1) and
 * stiffen a few diagonals by 5 %: a small change of the same pattern. */
static void perturb(pp_csr *a, int nbreak, int nstiff) {
  for (int e = 0; e < nbreak; ++e) {
    const int i = (int)(urand() * (a->nrows - 1));
    if (a->ptr[i + 1] - a->ptr[i] < 2) continue;
    const int64_t k = a->ptr[i] + 1;
    const int j = a->col[k];
    const double v = fabs(a->val[k]);
    a->val[k] = 0;
    a->val[a->ptr[i]] -= v;
    a->val[a->ptr[j]] -= v;
  }
  for (int e = 0; e < nstiff; ++e) {
    const int i = (int)(urand() * a->nrows);
    a->val[a->ptr[i]] *= 1.05;
  }
}

/* ------------------------------------------------------------------ cases */

/* (a) solve vs dense, (f) statistics, (b) stale factor in PCG, PCG failure modes. */
static void case_solve_and_reuse(void) {
  double gersh = 0;
  pp_csr a = grid_matrix(13, 13, 13, 1.0, 60, &gersh);
  const int64_t n = a.nrows;
  printf("grid 13^3: n %lld, nnz %lld, condition bound %.1f\n", (long long)n,
         (long long)a.nnz, gersh);
  CHECK(gersh < 50, "condition bound %g too large for the stated tolerances", gersh);
  pp_chol *c = NULL;
  CHECK(pp_chol_create(&c) == 0, "create");
  CHECK(pp_chol_analyse(c, &a) == 0, "analyse: %s", pp_error_message());
  CHECK(pp_chol_factorise(c, &a) == 0, "factorise: %s", pp_error_message());
  CHECK_EQ(pp_chol_minor(c), -1);

  /* (a) one solve against dense LAPACK */
  double *b = random_vec(n), *x = calloc((size_t)n, sizeof *x), *xd = malloc((size_t)n * 8);
  CHECK(pp_chol_solve(c, b, x) == 0, "solve: %s", pp_error_message());
  CHECK_EQ(dense_solve(&a, b, xd), 0);
  double e = max_rel_diff(n, x, xd);
  printf("  solve vs dpotrs: %.3g\n", e);
  CHECK(e <= 1e-10, "solve vs dense: %g", e);
  CHECK(relres_ref(&a, b, x) <= 1e-14, "solve residual %g", relres_ref(&a, b, x));

  /* (f) statistics */
  pp_chol_stats st = pp_chol_get_stats(c);
  printf("  ordering %s, supernodal %d, nnz(L) %lld, flops %.3g\n", st.ordering, st.supernodal,
         (long long)st.nnz_factor, st.flops_factor);
  CHECK_EQ(st.n, n);
  CHECK_EQ(st.nnz_matrix, a.nnz);
  CHECK(st.nnz_factor >= st.nnz_matrix, "nnz(L) %lld < nnz(A) %lld", (long long)st.nnz_factor,
        (long long)st.nnz_matrix);
  CHECK(st.nnz_factor <= n * (n + 1) / 2, "nnz(L) %lld beyond dense", (long long)st.nnz_factor);
  CHECK(st.flops_factor > 0, "flops %g", st.flops_factor);
  CHECK(st.ordering && strcmp(st.ordering, "none") && strcmp(st.ordering, "unknown"),
        "ordering %s", st.ordering ? st.ordering : "(null)");
  CHECK(st.supernodal == 1, "a 3D grid should be supernodal");
  CHECK_EQ(st.analyses, 1);
  CHECK_EQ(st.factorisations, 1);
  CHECK_EQ(st.solves, 1);
  CHECK(st.t_analyse > 0 && st.t_factorise > 0 && st.t_solve > 0, "times");

  /* PCG with the fresh factor: converges at once */
  int it = -1;
  double rel = -1;
  memset(x, 0, (size_t)n * sizeof *x);
  CHECK(pp_chol_pcg(c, &a, b, x, 1e-12, 50, &it, &rel) == 0, "pcg fresh: %s",
        pp_error_message());
  CHECK(it >= 1 && it <= 2, "fresh-factor PCG took %d iterations", it);

  /* (b) perturbed matrix, stale factor */
  pp_csr a2 = csr_copy(&a);
  perturb(&a2, 20, 20);
  double *xd2 = malloc((size_t)n * sizeof *xd2);
  CHECK_EQ(dense_solve(&a2, b, xd2), 0);
  memset(x, 0, (size_t)n * sizeof *x);
  int rc = pp_chol_pcg(c, &a2, b, x, 1e-12, 100, &it, &rel);
  CHECK(rc == 0, "pcg stale: %s", pp_error_message());
  printf("  stale-factor PCG: %d iterations, relres %.3g, vs dpotrs %.3g\n", it, rel,
         max_rel_diff(n, x, xd2));
  CHECK(it > 1 && it < 30, "stale-factor PCG took %d iterations", it);
  CHECK(rel <= 1e-12, "relres %g", rel);
  CHECK(relres_ref(&a2, b, x) <= 1.01e-12, "independent residual %g", relres_ref(&a2, b, x));
  e = max_rel_diff(n, x, xd2);
  CHECK(e <= 1e-10, "stale PCG vs dense: %g", e);
  st = pp_chol_get_stats(c);
  CHECK_EQ(st.pcg_calls, 2);
  CHECK(st.pcg_iterations >= it + 1, "pcg iterations %d", st.pcg_iterations);
  CHECK(st.solves > 1 + it, "solves %d count the preconditioner", st.solves);

  /* PCG not converging within maxit → PP_ERR_NUMERIC, x keeps the last iterate */
  memset(x, 0, (size_t)n * sizeof *x);
  rc = pp_chol_pcg(c, &a2, b, x, 1e-15, 1, &it, &rel);
  CHECK_EQ(rc, PP_ERR_NUMERIC);
  CHECK_CONTAINS(pp_error_message(), "did not converge");
  CHECK_EQ(it, 1);
  CHECK(rel > 1e-15 && rel < 1, "relres %g after one iteration", rel);

  /* PCG breakdown: −A2 is negative definite, p·Ap < 0 at once */
  pp_csr a3 = csr_copy(&a2);
  for (int64_t k = 0; k < a3.nnz; ++k) a3.val[k] = -a3.val[k];
  memset(x, 0, (size_t)n * sizeof *x);
  rc = pp_chol_pcg(c, &a3, b, x, 1e-12, 50, &it, &rel);
  CHECK_EQ(rc, PP_ERR_NUMERIC);
  CHECK_CONTAINS(pp_error_message(), "breakdown");

  /* b = 0 → x = 0 without iterating */
  double *zero = calloc((size_t)n, sizeof *zero);
  CHECK(pp_chol_pcg(c, &a2, zero, x, 1e-12, 50, &it, &rel) == 0 && it == 0 && rel == 0,
        "b = 0");

  free(zero);
  pp_csr_free(&a3);
  free(xd2);
  pp_csr_free(&a2);
  free(xd);
  free(x);
  free(b);
  pp_chol_destroy(&c);
  CHECK(c == NULL, "destroy nulls");
  pp_chol_destroy(&c); /* accepts NULL */
  pp_csr_free(&a);
}

/* (c) indefinite and singular matrices, then recovery; (d) pattern mismatches. */
static void case_not_spd_and_mismatch(void) {
  double gersh = 0;
  pp_csr a = grid_matrix(12, 12, 12, 1.0, 40, &gersh);
  const int n = a.nrows;
  pp_chol *c = NULL;
  CHECK(pp_chol_create(&c) == 0, "create");
  CHECK(pp_chol_factorise(c, &a) == PP_ERR_INTERNAL, "factorise before analyse");
  CHECK(pp_chol_analyse(c, &a) == 0, "analyse: %s", pp_error_message());

  /* (c1) a block of negative diagonals: leading minors without them stay dominant, so the
   * first non-positive pivot is one of them (in whatever elimination order) */
  const int k0 = 700, k1 = 710;
  pp_csr bad = csr_copy(&a);
  for (int i = k0; i < k1; ++i) bad.val[bad.ptr[i]] = -10;
  CHECK_EQ(pp_chol_factorise(c, &bad), PP_ERR_NOT_SPD);
  CHECK_CONTAINS(pp_error_message(), "not positive definite");
  CHECK(pp_chol_minor(c) >= k0 && pp_chol_minor(c) < k1, "minor %lld not in [%d, %d)",
        (long long)pp_chol_minor(c), k0, k1);
  double *b = random_vec(n), *x = calloc((size_t)n, sizeof *x);
  CHECK_EQ(pp_chol_solve(c, b, x), PP_ERR_INTERNAL); /* no valid factor after a failure */
  CHECK(pp_chol_pcg(c, &a, b, x, 1e-10, 10, NULL, NULL) == PP_ERR_INTERNAL, "pcg w/o factor");

  /* (c2) a zero row and column (explicit zeros: same pattern) → zero pivot exactly there */
  const int kz = 1234;
  pp_csr sing = csr_copy(&a);
  for (int i = 0; i < n; ++i)
    for (int64_t k = sing.ptr[i]; k < sing.ptr[i + 1]; ++k)
      if (i == kz || sing.col[k] == kz) sing.val[k] = 0;
  CHECK_EQ(pp_chol_factorise(c, &sing), PP_ERR_NOT_SPD);
  CHECK_EQ(pp_chol_minor(c), kz);

  /* recovery with the good matrix */
  CHECK(pp_chol_factorise(c, &a) == 0, "refactorise: %s", pp_error_message());
  CHECK_EQ(pp_chol_minor(c), -1);
  CHECK(pp_chol_solve(c, b, x) == 0 && relres_ref(&a, b, x) < 1e-14, "solve after recovery");

  /* (d1) one entry fewer */
  pp_csr fewer = csr_copy(&a);
  {
    const int r = 100; /* drop the last entry of row r */
    const int64_t k = fewer.ptr[r + 1] - 1;
    memmove(fewer.col + k, fewer.col + k + 1, (size_t)(fewer.nnz - k - 1) * sizeof *fewer.col);
    memmove(fewer.val + k, fewer.val + k + 1, (size_t)(fewer.nnz - k - 1) * sizeof *fewer.val);
    for (int i = r + 1; i <= n; ++i) fewer.ptr[i]--;
    fewer.nnz--;
  }
  CHECK_EQ(pp_chol_factorise(c, &fewer), PP_ERR_INTERNAL);
  CHECK_CONTAINS(pp_error_message(), "analyse again");

  /* (d2) same offsets, one column moved (still sorted, still in range) */
  pp_csr moved = csr_copy(&a);
  {
    int r = 200;
    while (moved.ptr[r + 1] - moved.ptr[r] < 2) ++r;
    const int64_t k = moved.ptr[r + 1] - 1;
    moved.col[k] = moved.col[k] + 1 < n ? moved.col[k] + 1 : moved.col[k] - 1;
  }
  CHECK_EQ(pp_chol_factorise(c, &moved), PP_ERR_INTERNAL);
  CHECK_CONTAINS(pp_error_message(), "column indices differ");

  /* (d3) same nnz, an entry moved to the next row (offsets differ) */
  pp_csr shifted = csr_copy(&a);
  {
    int r = 300;
    while (shifted.ptr[r + 1] - shifted.ptr[r] < 2) ++r;
    /* the last entry of row r moves to the head of row r + 1 (offsets differ; the rows
     * are not valid any more, so factorise must refuse on the offsets before reading them) */
    shifted.ptr[r + 1]--;
    shifted.col[shifted.ptr[r + 1]] = r + 1;
  }
  CHECK_EQ(pp_chol_factorise(c, &shifted), PP_ERR_INTERNAL);

  /* the good matrix still factorises after the refusals */
  CHECK(pp_chol_factorise(c, &a) == 0, "factorise after mismatch: %s", pp_error_message());

  /* analyse refuses a lower-triangle entry */
  pp_csr lower = csr_copy(&a);
  {
    const int r = 50; /* diagonal of row r becomes column r − 1 */
    lower.col[lower.ptr[r]] = r - 1;
  }
  CHECK_EQ(pp_chol_analyse(c, &lower), PP_ERR_INTERNAL);

  pp_csr_free(&lower);
  pp_csr_free(&shifted);
  pp_csr_free(&moved);
  pp_csr_free(&fewer);
  pp_csr_free(&sing);
  pp_csr_free(&bad);
  free(x);
  free(b);
  pp_chol_destroy(&c);
  pp_csr_free(&a);
}

/* (c3) a tridiagonal matrix goes the simplicial way: LL', so a negative pivot fails too. */
static void case_simplicial(void) {
  const int n = 40;
  pp_csr a = {.nrows = n, .ncols = n};
  a.ptr = malloc((n + 1) * sizeof *a.ptr);
  a.col = malloc(2 * n * sizeof *a.col);
  a.val = malloc(2 * n * sizeof *a.val);
  int64_t k = 0;
  for (int i = 0; i < n; ++i) {
    a.ptr[i] = k;
    a.col[k] = i, a.val[k++] = 2.5;
    if (i + 1 < n) a.col[k] = i + 1, a.val[k++] = -1;
  }
  a.ptr[n] = a.nnz = k;
  pp_chol *c = NULL;
  CHECK(pp_chol_create(&c) == 0, "create");
  CHECK(pp_chol_analyse(c, &a) == 0 && pp_chol_factorise(c, &a) == 0, "tridiagonal: %s",
        pp_error_message());
  pp_chol_stats st = pp_chol_get_stats(c);
  CHECK_EQ(st.supernodal, 0);
  CHECK_EQ(st.nnz_factor, 2 * n - 1);
  double *b = random_vec(n), *x = malloc(n * sizeof *x), *xd = malloc(n * sizeof *xd);
  CHECK(pp_chol_solve(c, b, x) == 0, "solve");
  CHECK_EQ(dense_solve(&a, b, xd), 0);
  CHECK(max_rel_diff(n, x, xd) <= 1e-13, "simplicial solve vs dense %g",
        max_rel_diff(n, x, xd));
  /* D(17,17) < 0 would pass an LDL' factorisation; LL' must refuse it */
  a.val[a.ptr[17]] = -3;
  CHECK_EQ(pp_chol_factorise(c, &a), PP_ERR_NOT_SPD);
  CHECK_EQ(pp_chol_minor(c), 17);
  free(xd);
  free(x);
  free(b);
  pp_chol_destroy(&c);
  pp_csr_free(&a);
}

/* (e) the symmetric product: dense reference, serial reference, bitwise 1 vs 2 threads; and
 * PCG (which uses it and the blocked dots) bitwise across thread counts. */
static void case_symv(void) {
  /* small: against the dense product */
  double gersh = 0;
  pp_csr s = grid_matrix(10, 11, 12, 1.5, 80, &gersh);
  const int64_t ns = s.nrows;
  double *xs = random_vec(ns), *ys = malloc((size_t)ns * sizeof *ys);
  CHECK(pp_csr_symv_upper(&s, xs, ys) == 0, "symv small: %s", pp_error_message());
  double *d = dense_of(&s), worst = 0;
  for (int64_t i = 0; i < ns; ++i) {
    double yd = 0, mag = 0;
    for (int64_t j = 0; j < ns; ++j) {
      yd += d[i * ns + j] * xs[j];
      mag += fabs(d[i * ns + j] * xs[j]);
    }
    worst = fmax(worst, fabs(ys[i] - yd) / mag);
  }
  printf("symv vs dense: %.3g (scaled by |A||x|)\n", worst);
  CHECK(worst <= 1e-13, "symv vs dense %g", worst);
  free(d);
  free(ys);
  free(xs);
  pp_csr_free(&s);

  /* large enough for the threaded paths (nnz > 20,000, n > 32,768) */
  pp_csr a = grid_matrix(210, 210, 1, 1.0, 300, &gersh); /* 2D: cheap to factorise */
  const int64_t n = a.nrows;
  double *x = random_vec(n), *y1 = malloc((size_t)n * 8), *y2 = malloc((size_t)n * 8);
  symv_both_threads(&a, x, y1, y2, "symv");
  worst = symv_ref_error(&a, x, y1);
  CHECK(worst <= 1e-13, "symv vs serial reference %g", worst);
  CHECK(pp_csr_symv_upper(&a, x, x) == PP_ERR_INTERNAL, "aliasing refused");

  /* PCG with a stale factor at 1 and 2 threads: same iterates bit for bit */
  pp_chol *c = NULL;
  CHECK(pp_chol_create(&c) == 0 && pp_chol_analyse(c, &a) == 0 && pp_chol_factorise(c, &a) == 0,
        "large factor: %s", pp_error_message());
  pp_csr a2 = csr_copy(&a);
  perturb(&a2, 200, 200);
  double r1 = 0;
  const int it1 = pcg_both_threads(c, &a2, x, y1, y2, &r1, "PCG");
  printf("large: n %lld, nnz %lld; stale PCG %d iterations, relres %.3g\n", (long long)n,
         (long long)a.nnz, it1, r1);
  CHECK(it1 < 30, "large stale PCG %d iterations", it1);
  pp_chol_destroy(&c);
  pp_csr_free(&a2);
  free(y2);
  free(y1);
  free(x);
  pp_csr_free(&a);
}

/* (e2) a point matrix's unknowns, numbered point by point as the mechanics tangent numbers
 * them: P ⊗ B (P a grid matrix over points, B an SPD 3 × 3 coupling), with one component of
 * every 7th point and two of every 11th prescribed (their rows and columns gone).  Its
 * full points' rows go through the product three at a time.  Checked: the product against a
 * serial long-double one to 1e-13 of |A||x| (rounding of sums of a few hundred terms);
 * bitwise the same at 1 and 2 threads; PCG on a stale factor reaches its 1e-12 by the same
 * independent residual (1e-11 allows the true residual's own rounding); the grouped rows
 * counted are at least the full points' (the others' rows are taken one by one). */
static pp_csr point_matrix(const pp_csr *P, int **ncomp_out) {
  static const double B[3][3] = {{2.0, 0.5, 0.3}, {0.5, 2.0, 0.4}, {0.3, 0.4, 2.0}};
  const int n = P->nrows;
  int *nc = malloc((size_t)n * sizeof *nc), *first = malloc(((size_t)n + 1) * sizeof *first);
  int comp[3][3] = {{0, 1, 2}, {0, 2, -1}, {1, -1, -1}}; /* kept components by kind */
  first[0] = 0;
  for (int i = 0; i < n; ++i) {
    nc[i] = i % 11 == 5 ? 1 : i % 7 == 3 ? 2 : 3;
    first[i + 1] = first[i] + nc[i];
  }
  const int nd = first[n];
  pp_csr a = {.nrows = nd, .ncols = nd};
  a.ptr = calloc((size_t)nd + 1, sizeof *a.ptr);
  int64_t cap = 0;
  for (int i = 0; i < n; ++i) cap += (P->ptr[i + 1] - P->ptr[i]) * 9;
  a.col = malloc((size_t)cap * sizeof *a.col);
  a.val = malloc((size_t)cap * sizeof *a.val);
  int64_t k = 0;
  for (int i = 0; i < n; ++i) {
    const int *ci = comp[3 - nc[i]];
    for (int p = 0; p < nc[i]; ++p) {
      const int r = first[i] + p;
      a.ptr[r] = k;
      for (int64_t q = P->ptr[i]; q < P->ptr[i + 1]; ++q) { /* diagonal first, then j > i */
        const int j = P->col[q];
        const int *cj = comp[3 - nc[j]];
        for (int b = j == i ? p : 0; b < nc[j]; ++b) {
          a.col[k] = first[j] + b;
          a.val[k++] = P->val[q] * B[ci[p]][cj[b]];
        }
      }
    }
  }
  a.ptr[nd] = a.nnz = k;
  free(first);
  *ncomp_out = nc;
  return a;
}

static void case_symv_groups(void) {
  double gersh = 0;
  pp_csr P = grid_matrix(110, 110, 1, 1.0, 300, &gersh);
  int *nc = NULL;
  pp_csr a = point_matrix(&P, &nc);
  const int64_t n = a.nrows;
  int64_t expect = 0;
  for (int i = 0; i < P.nrows; ++i) expect += nc[i] == 3 ? 3 : 0;
  double *x = random_vec(n), *y1 = malloc((size_t)n * 8), *y2 = malloc((size_t)n * 8);
  symv_both_threads(&a, x, y1, y2, "grouped symv");
  const double worst = symv_ref_error(&a, x, y1);
  printf("grouped symv: %lld unknowns of %d points, %lld nonzeros; vs serial reference %.3g\n",
         (long long)n, P.nrows, (long long)a.nnz, worst);
  CHECK(worst <= 1e-13, "grouped symv vs serial reference %g", worst);

  pp_chol *c = NULL;
  CHECK(pp_chol_create(&c) == 0 && pp_chol_analyse(c, &a) == 0 && pp_chol_factorise(c, &a) == 0,
        "grouped factor: %s", pp_error_message());
  const pp_chol_stats st = pp_chol_get_stats(c);
  printf("grouped rows: %lld (full points' rows: %lld)\n",
         (long long)st.grouped_rows, (long long)expect);
  CHECK(st.grouped_rows >= expect, "grouped rows %lld < %lld", (long long)st.grouped_rows,
        (long long)expect);
  pp_csr a2 = csr_copy(&a);
  perturb(&a2, 200, 200);
  double r1 = 0;
  const int it1 = pcg_both_threads(c, &a2, x, y1, y2, &r1, "grouped PCG");
  const double rr = relres_ref(&a2, x, y1);
  printf("grouped stale PCG: %d iterations, relres %.3g (independent %.3g)\n", it1, r1, rr);
  CHECK(rr <= 1e-11, "grouped PCG residual by the serial product %g", rr);
  pp_chol_destroy(&c);
  pp_csr_free(&a2);
  free(y2);
  free(y1);
  free(x);
  free(nc);
  pp_csr_free(&a);
  pp_csr_free(&P);
}

/* (g) a matrix numbered in pp_chol_fill_order's order and analysed with pp_chol_keep_order
 * (the Newton solver's way of avoiding CHOLMOD's permuted copies): same fill as CHOLMOD's own
 * ordering of the original, to the entry, since that order is the one CHOLMOD would use;
 * the solution is the original's, permuted, to the dense solve's tolerance. */
static void case_kept_order(void) {
  double gersh = 0;
  pp_csr a = grid_matrix(11, 9, 7, 1.0, 40, &gersh);
  const pp_idx n = a.nrows;
  pp_idx *perm = malloc((size_t)n * sizeof *perm), *inv = malloc((size_t)n * sizeof *inv);
  const char *name = NULL;
  CHECK(pp_chol_fill_order(&a, perm, &name) == 0, "fill order: %s", pp_error_message());
  CHECK(name && strcmp(name, "none") && strcmp(name, "unknown"), "ordering name %s",
        name ? name : "(null)");
  int ok = 1;
  for (pp_idx k = 0; k < n; ++k) inv[k] = -1;
  for (pp_idx k = 0; k < n; ++k) {
    ok &= perm[k] >= 0 && perm[k] < n && inv[perm[k]] < 0;
    if (ok) inv[perm[k]] = k;
  }
  CHECK(ok, "not a permutation");
  /* B = A(perm, perm), upper CSR: entry (i, j) of A goes to (min, max) of (inv i, inv j) */
  double *d = dense_of(&a); /* full symmetric, n × n */
  pp_csr bm = {.nrows = n, .ncols = n};
  bm.ptr = calloc((size_t)n + 1, sizeof *bm.ptr);
  bm.col = malloc((size_t)a.nnz * sizeof *bm.col);
  bm.val = malloc((size_t)a.nnz * sizeof *bm.val);
  for (pp_idx r = 0; r < n; ++r) {
    bm.ptr[r + 1] = bm.ptr[r];
    for (pp_idx c = r; c < n; ++c) {
      const double v = d[(size_t)perm[r] * n + perm[c]];
      if (v == 0 && c != r) continue;
      bm.col[bm.ptr[r + 1]] = c;
      bm.val[bm.ptr[r + 1]++] = v;
    }
  }
  bm.nnz = bm.ptr[n];
  CHECK_EQ(bm.nnz, a.nnz);
  pp_chol *ca = NULL, *cb = NULL;
  CHECK(pp_chol_create(&ca) == 0 && pp_chol_create(&cb) == 0, "create");
  pp_chol_keep_order(cb, name);
  CHECK(pp_chol_analyse(ca, &a) == 0 && pp_chol_factorise(ca, &a) == 0, "own order: %s",
        pp_error_message());
  CHECK(pp_chol_analyse(cb, &bm) == 0 && pp_chol_factorise(cb, &bm) == 0, "kept order: %s",
        pp_error_message());
  const pp_chol_stats sa = pp_chol_get_stats(ca), sb = pp_chol_get_stats(cb);
  printf("kept order (%s): nnz(L) %lld vs %lld with CHOLMOD's own ordering\n", sb.ordering,
         (long long)sb.nnz_factor, (long long)sa.nnz_factor);
  CHECK_EQ(sb.nnz_factor, sa.nnz_factor);
  CHECK(strcmp(sb.ordering, name) == 0, "reported ordering %s", sb.ordering);
  double *b = random_vec(n), *bp = malloc((size_t)n * 8), *x = calloc((size_t)n, 8),
         *xp = calloc((size_t)n, 8), *xd = malloc((size_t)n * 8);
  for (pp_idx k = 0; k < n; ++k) bp[k] = b[perm[k]];
  CHECK(pp_chol_solve(ca, b, x) == 0 && pp_chol_solve(cb, bp, xp) == 0, "solves");
  CHECK_EQ(dense_solve(&a, b, xd), 0);
  double e = 0, xmax = 0;
  for (pp_idx k = 0; k < n; ++k) {
    e = fmax(e, fabs(xp[k] - xd[perm[k]]));
    xmax = fmax(xmax, fabs(xd[k]));
  }
  printf("  kept-order solve vs dense: %.3g\n", e / xmax);
  CHECK(e <= 1e-10 * xmax, "kept-order solve vs dense: %g of %g", e, xmax);
  pp_chol_destroy(&ca);
  pp_chol_destroy(&cb);
  free(b), free(bp), free(x), free(xp), free(xd), free(d), free(perm), free(inv);
  pp_csr_free(&bm);
  pp_csr_free(&a);
}

/* A factor held in single precision (pp_chol_set_single): its solves against dense LAPACK
 * in double, as a direct solve and as CG's preconditioner (fresh, stale, refactorised), in
 * CHOLMOD's own order (a permutation) and in a kept order (none).  Tolerances: a float
 * Cholesky factor solves to about n_eff · 6e-8 · cond; the condition bound here is below 50,
 * so 1e-4 is loose enough never to be rounding's and tight enough to catch any entry read
 * from the wrong place (an O(1) error).  That the error exceeds 1e-12 shows the rounded
 * factor was really used (a double solve is at 1e-15). */
static void case_single(void) {
  double gersh = 0;
  pp_csr a = grid_matrix(13, 13, 13, 1.0, 60, &gersh);
  const int64_t n = a.nrows;
  CHECK(gersh < 50, "condition bound %g", gersh);
  for (int kept = 0; kept < 2; ++kept) {
    pp_chol *c = NULL, *cd = NULL;
    CHECK(pp_chol_create(&c) == 0 && pp_chol_create(&cd) == 0, "create");
    if (kept) pp_chol_keep_order(c, "natural"), pp_chol_keep_order(cd, "natural");
    pp_chol_set_single(c, 1);
    CHECK(pp_chol_analyse(c, &a) == 0 && pp_chol_factorise(c, &a) == 0, "single: %s",
          pp_error_message());
    CHECK(pp_chol_analyse(cd, &a) == 0 && pp_chol_factorise(cd, &a) == 0, "double: %s",
          pp_error_message());
    CHECK(pp_chol_get_stats(c).supernodal == 1, "the grid should be supernodal");
    double *b = random_vec(n), *x = calloc((size_t)n, 8), *xd = malloc((size_t)n * 8),
           *x2 = calloc((size_t)n, 8);
    CHECK_EQ(dense_solve(&a, b, xd), 0);
    CHECK(pp_chol_solve(c, b, x) == 0, "single solve: %s", pp_error_message());
    const double e = max_rel_diff(n, x, xd);
    printf("single-precision factor (%s order): solve vs dpotrs %.3g\n",
           kept ? "kept" : "CHOLMOD's", e);
    CHECK(e <= 1e-4 && e > 1e-12, "single solve vs dense: %g", e);
    /* PCG on the matrix itself: the float factor is a near-exact preconditioner */
    int it = -1, itd = -1;
    double rel = -1;
    memset(x, 0, (size_t)n * 8);
    CHECK(pp_chol_pcg(c, &a, b, x, 1e-12, 50, &it, &rel) == 0, "pcg: %s", pp_error_message());
    printf("  PCG to 1e-12 on the fresh float factor: %d iterations\n", it);
    CHECK(it >= 1 && it <= 4, "PCG took %d iterations", it);
    CHECK(relres_ref(&a, b, x) <= 1.01e-12, "independent residual %g", relres_ref(&a, b, x));
    /* stale: a perturbed matrix, float factor against double factor */
    pp_csr a2 = csr_copy(&a);
    perturb(&a2, 20, 20);
    memset(x, 0, (size_t)n * 8);
    memset(x2, 0, (size_t)n * 8);
    CHECK(pp_chol_pcg(c, &a2, b, x, 1e-12, 100, &it, &rel) == 0, "stale: %s",
          pp_error_message());
    CHECK(pp_chol_pcg(cd, &a2, b, x2, 1e-12, 100, &itd, &rel) == 0, "stale double: %s",
          pp_error_message());
    printf("  stale PCG: %d iterations with the float factor, %d with the double\n", it, itd);
    CHECK(it <= itd + 2, "stale PCG %d iterations against %d", it, itd);
    CHECK(relres_ref(&a2, b, x) <= 1.01e-12, "stale residual %g", relres_ref(&a2, b, x));
    /* refactorised on the new values: CHOLMOD writes every value afresh over the floats */
    CHECK(pp_chol_factorise(c, &a2) == 0, "refactorise: %s", pp_error_message());
    CHECK_EQ(dense_solve(&a2, b, xd), 0);
    CHECK(pp_chol_solve(c, b, x) == 0, "solve after refactorising");
    const double e2 = max_rel_diff(n, x, xd);
    CHECK(e2 <= 1e-4 && e2 > 1e-12, "after refactorising: %g", e2);
    /* one thread or two: the solve is serial, the product blocked; bitwise the same */
    double *y1 = malloc((size_t)n * 8), *y2 = malloc((size_t)n * 8), r1 = 0;
    pcg_both_threads(c, &a, b, y1, y2, &r1, "PCG on the float factor");
    free(y1), free(y2);
    pp_csr_free(&a2);
    free(b), free(x), free(xd), free(x2);
    pp_chol_destroy(&c);
    pp_chol_destroy(&cd);
  }
  pp_csr_free(&a);
}

int main(void) {
  case_solve_and_reuse();
  case_kept_order();
  case_not_spd_and_mismatch();
  case_simplicial();
  case_symv();
  case_symv_groups();
  case_single();
  return check_status("t302-cholesky");
}
