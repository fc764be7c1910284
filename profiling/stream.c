/*
 * profiling/stream.c — the machine's memory bandwidth, measured the way STREAM does (McCalpin's
 * copy, scale, add and triad over arrays far larger than the caches), so that the kernels'
 * streamed bytes per second can be put against what the memory can deliver.
 *
 *   periporo-stream [MiB per array, default 256]      # threads: OMP_NUM_THREADS
 *
 * Prints one line per operation: best bandwidth over 10 repetitions (GB/s = 1e9 B/s, counting
 * the bytes read and written as STREAM does), and the best triad last as `triad_GBps N` for
 * scripts.  Arrays are first touched in parallel with the same static schedule as the loops,
 * so each thread streams pages near its core.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
  const long mib = argc > 1 ? atol(argv[1]) : 256;
  if (mib < 1) return fprintf(stderr, "periporo-stream: give the MiB per array (>= 1)\n"), 2;
  const long n = mib * 1024L * 1024L / (long)sizeof(double);
  double *a = malloc((size_t)n * sizeof *a), *b = malloc((size_t)n * sizeof *b),
         *c = malloc((size_t)n * sizeof *c);
  if (!a || !b || !c) return fprintf(stderr, "periporo-stream: out of memory\n"), 1;
#pragma omp parallel for schedule(static)
  for (long i = 0; i < n; ++i) a[i] = 1.0, b[i] = 2.0, c[i] = 0.0;
  const char *name[4] = {"copy", "scale", "add", "triad"};
  const double words[4] = {2, 2, 3, 3};
  double best[4] = {1e30, 1e30, 1e30, 1e30};
  const double q = 3.0;
  for (int rep = 0; rep < 10; ++rep) {
    double t;
    t = now();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) c[i] = a[i];
    t = now() - t, best[0] = t < best[0] ? t : best[0];
    t = now();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) b[i] = q * c[i];
    t = now() - t, best[1] = t < best[1] ? t : best[1];
    t = now();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) c[i] = a[i] + b[i];
    t = now() - t, best[2] = t < best[2] ? t : best[2];
    t = now();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) a[i] = b[i] + q * c[i];
    t = now() - t, best[3] = t < best[3] ? t : best[3];
  }
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  printf("arrays %ld MiB each, %d thread(s)\n", mib, threads);
  for (int k = 0; k < 4; ++k)
    printf("%-6s %8.2f GB/s\n", name[k], words[k] * (double)n * sizeof(double) / best[k] * 1e-9);
  printf("triad_GBps %.3f\n", words[3] * (double)n * sizeof(double) / best[3] * 1e-9);
  /* keep the results live */
  double s = 0;
  for (long i = 0; i < n; i += 4096) s += a[i] + b[i] + c[i];
  if (s < 0) printf("%g\n", s);
  free(a);
  free(b);
  free(c);
  return 0;
}
