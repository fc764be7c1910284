/*
 * blas_threads.c — two properties of the machine's OpenBLAS that decide how periporo uses it.
 *
 *   1. Concurrency: the bandwidth of dgemv (N and T) on BLOCKS independent m × n blocks
 *      when one thread makes all the calls and when two OpenMP threads make them at once
 *      (each call on one OpenBLAS thread): whether level-2 work can be shared among
 *      threads by giving each its own calls.
 *   2. Reproducibility: dgemm (m × n × k) and dpotrf (m × m) on one and on two OpenBLAS
 *      threads, entry by entry.  If they differ, a factorisation on two threads rounds
 *      differently from one on one thread, and a cracking run's bonds (decided at a
 *      threshold) would then depend on the thread count: periporo keeps OpenBLAS on one.
 *
 * Usage: periporo-blas-threads [m n k]   (default 2000 200 700)
 * Prints one line per measurement; the numbers are this machine's, today.
 */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void openblas_set_num_threads(int num_threads);
void dgemv_(const char *trans, const int *m, const int *n, const double *alpha, const double *a,
            const int *lda, const double *x, const int *incx, const double *beta, double *y,
            const int *incy);
void dgemm_(const char *ta, const char *tb, const int *m, const int *n, const int *k,
            const double *alpha, const double *a, const int *lda, const double *b,
            const int *ldb, const double *beta, double *c, const int *ldc);
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);

#define BLOCKS 16 /* independent blocks: 51 MB at the default size, beyond the caches */
#define REPS 10

static double fill(size_t i) { return (double)((i * 7919u) % 1000u) / 1000.0 - 0.5; }

/* dgemv over all blocks by `callers` threads at once; GB/s of matrix read */
static double gemv_rate(char trans, int m, int n, double *const *a, double *x, double *y,
                        int callers) {
  const int one = 1, len = m > n ? m : n;
  const double p1 = 1.0, z0 = 0.0;
  const double t0 = omp_get_wtime();
  for (int r = 0; r < REPS; ++r) {
#pragma omp parallel for num_threads(callers) schedule(static)
    for (int b = 0; b < BLOCKS; ++b)
      dgemv_(&trans, &m, &n, &p1, a[b], &m, x + (size_t)b * len, &one, &z0,
             y + (size_t)b * len, &one);
  }
  const double t = omp_get_wtime() - t0;
  return REPS * BLOCKS * (double)m * n * sizeof(double) / t / 1e9;
}

static void compare(const char *what, const double *u, const double *v, size_t n, double t1,
                    double t2) {
  size_t diff = 0;
  double dmax = 0;
  for (size_t i = 0; i < n; ++i)
    if (u[i] != v[i]) {
      ++diff;
      const double d = u[i] > v[i] ? u[i] - v[i] : v[i] - u[i];
      if (d > dmax) dmax = d;
    }
  printf("%-6s 1 thread %.3f s, 2 threads %.3f s: %zu of %zu entries differ (largest %.3g)\n",
         what, t1, t2, diff, n, dmax);
}

int main(int argc, char **argv) {
  int m = 2000, n = 200, k = 700;
  if (argc == 4) m = atoi(argv[1]), n = atoi(argv[2]), k = atoi(argv[3]);
  if (m < 1 || n < 1 || k < 1) {
    fprintf(stderr, "usage: %s [m n k] (positive sizes)\n", argv[0]);
    return 2;
  }
  openblas_set_num_threads(1);

  /* 1. concurrency */
  const int len = m > n ? m : n;
  double *a[BLOCKS], *x = malloc(sizeof *x * BLOCKS * len), *y = malloc(sizeof *y * BLOCKS * len);
  if (!x || !y) return 1;
  for (int b = 0; b < BLOCKS; ++b) {
    a[b] = malloc(sizeof *a[b] * (size_t)m * n);
    if (!a[b]) return 1;
    for (size_t i = 0; i < (size_t)m * n; ++i) a[b][i] = fill(i + (size_t)b);
  }
  for (size_t i = 0; i < (size_t)BLOCKS * len; ++i) x[i] = fill(3 * i), y[i] = 0;
  for (int t = 0; t < 2; ++t) {
    const char tr = t ? 'T' : 'N';
    const double one = gemv_rate(tr, m, n, a, x, y, 1), two = gemv_rate(tr, m, n, a, x, y, 2);
    printf("dgemv %c %d x %d, %d blocks: one caller %.1f GB/s, two callers at once %.1f GB/s "
           "(%.2f)\n", tr, m, n, BLOCKS, one, two, two / one);
  }
  for (int b = 0; b < BLOCKS; ++b) free(a[b]);

  /* 2. reproducibility: the same calls on one and on two OpenBLAS threads */
  double *A = malloc(sizeof *A * (size_t)m * k), *B = malloc(sizeof *B * (size_t)n * k);
  double *C[2], *S[2], tc[2], ts[2];
  if (!A || !B) return 1;
  for (size_t i = 0; i < (size_t)m * k; ++i) A[i] = fill(i);
  for (size_t i = 0; i < (size_t)n * k; ++i) B[i] = fill(5 * i + 1);
  for (int t = 0; t < 2; ++t) {
    const double p1 = 1.0, m1 = -1.0;
    int info = 0;
    openblas_set_num_threads(t + 1);
    C[t] = calloc((size_t)m * n, sizeof *C[t]);
    S[t] = calloc((size_t)m * m, sizeof *S[t]);
    if (!C[t] || !S[t]) return 1;
    double t0 = omp_get_wtime();
    dgemm_("N", "T", &m, &n, &k, &m1, A, &m, B, &n, &p1, C[t], &m);
    tc[t] = omp_get_wtime() - t0;
    /* S = A Aᵀ + m I (positive definite), then its Cholesky factor */
    for (int i = 0; i < m; ++i) S[t][(size_t)i * m + i] = m;
    dgemm_("N", "T", &m, &m, &k, &p1, A, &m, A, &m, &p1, S[t], &m);
    t0 = omp_get_wtime();
    dpotrf_("L", &m, S[t], &m, &info);
    ts[t] = omp_get_wtime() - t0;
    if (info) fprintf(stderr, "dpotrf: info %d\n", info);
  }
  openblas_set_num_threads(1);
  compare("dgemm", C[0], C[1], (size_t)m * n, tc[0], tc[1]);
  compare("dpotrf", S[0], S[1], (size_t)m * m, ts[0], ts[1]);
  return 0;
}
