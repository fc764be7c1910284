/*
 * pp_cholesky_single.c — a supernodal Cholesky factor held in single precision, and its
 * solves (see pp_cholesky_internal.h).
 *
 * Why.  A stale factor preconditions most of the mechanics' linear solves, and a solve
 * streams L twice: on the 3D bar 78 M entries, 1.25 GB a solve pair in double, about 40 % of
 * a cracking step.  As a preconditioner L needs no more than single precision (its error,
 * ~6e-8 relative, is far below what a few broken bonds change), and a direct solve with it is
 * an inexact Newton step whose next residual, computed in double, corrects it.  Half the
 * bytes, so about half the time of a bandwidth-bound solve.
 *
 * Storage.  After each numeric factorisation the values are rounded to float in place, in
 * the first half of CHOLMOD's own L->x (entry k's float overwrites bytes that entries
 * ≤ k/2 held, which have been read by then): no memory is added.  The next
 * cholmod_factorize writes every value afresh, so nothing reads the rounded array as
 * doubles; the owning pp_chol never hands this L to cholmod_solve.
 *
 * Layout of CHOLMOD's supernodal L (int flavour): supernode s holds the columns
 * k1 = super[s] .. super[s+1]−1; its row indices are s[pi[s] .. pi[s+1]) (its own nscol
 * columns first, then the m rows below), its values the column-major nsrow × nscol block at
 * x[px[s]]: the diagonal triangle on top of an m × nscol rectangle.
 *
 * The solve runs on one thread, supernode after supernode, like CHOLMOD's, with every sum
 * in double: the same bits at any thread count.  The diagonal triangles are taken in panels
 * of four columns and the rectangles eight columns at a time (eight streams of L in flight;
 * with four the bar's solve took 45.5 ms, with eight 42.8 ms, CHOLMOD's double 63–68 ms).
 */
#include "pp_cholesky_internal.h"

#include <stdint.h>
#include <string.h>

void pp_chol_single_round(cholmod_factor *L) {
  /* through small buffers and memcpy, so that no double is read through a float pointer or
   * after a float store that could reach it: chunk [a, a + B) goes to bytes [4a, 4a + 4B),
   * which hold doubles below a (already rounded) or, in the first chunk, the chunk itself
   * (already copied out) */
  enum { B = 512 };
  char *base = L->x;
  const size_t n = L->xsize;
  double d[B];
  float f[B];
  for (size_t a = 0; a < n; a += B) {
    const size_t len = n - a < B ? n - a : B;
    memcpy(d, base + a * sizeof(double), len * sizeof(double));
    for (size_t k = 0; k < len; ++k) f[k] = (float)d[k];
    memcpy(base + a * sizeof(float), f, len * sizeof(float));
  }
}

/* The kernels in two builds, AVX2 and baseline x86-64, chosen once per machine when the
 * program loads.  The arithmetic is the same, lane for lane, in both, except the order in which a
 * dot product's partial sums are added (fixed per build, so per machine). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__)
/* (not under the sanitizers: an ifunc resolver runs before their runtime is up) */
#define PP_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PP_CLONES
#endif

typedef struct { /* one supernode */
  const float *Lx; /* its nsrow × nscol block */
  const int *rows; /* its m rectangle rows */
  int nsrow, nscol, m, k1;
} snode;

static snode snode_at(const cholmod_factor *L, int s) {
  const int *super = L->super, *pi = L->pi, *px = L->px, *si = L->s;
  snode z;
  z.k1 = super[s];
  z.nscol = super[s + 1] - z.k1;
  z.nsrow = pi[s + 1] - pi[s];
  z.m = z.nsrow - z.nscol;
  z.Lx = (const float *)L->x + px[s];
  z.rows = si + pi[s] + z.nscol;
  return z;
}

/* y[i] −= Σ_q c_q[i] a_q, four columns ld apart, i < len */
static inline void axpy4(const float *c, int64_t ld, const double *a, int len, double *y) {
  const float *c0 = c, *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld;
  const double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3];
#pragma omp simd
  for (int i = 0; i < len; ++i)
    y[i] -= (double)c0[i] * a0 + (double)c1[i] * a1 + (double)c2[i] * a2 + (double)c3[i] * a3;
}

/* out[q] = c_q · g over n entries for four columns ld apart */
static inline void dots4(const float *c, int64_t ld, const double *g, int n, double out[4]) {
  const float *c0 = c, *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld;
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
#pragma omp simd reduction(+ : s0, s1, s2, s3)
  for (int i = 0; i < n; ++i) {
    s0 += (double)c0[i] * g[i];
    s1 += (double)c1[i] * g[i];
    s2 += (double)c2[i] * g[i];
    s3 += (double)c3[i] * g[i];
  }
  out[0] = s0, out[1] = s1, out[2] = s2, out[3] = s3;
}

/* the same with eight columns (eight streams) */
static inline void axpy8(const float *c, int64_t ld, const double *a, int len, double *y) {
  const float *c0 = c, *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld, *c4 = c3 + ld, *c5 = c4 + ld,
              *c6 = c5 + ld, *c7 = c6 + ld;
  const double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6],
               a7 = a[7];
#pragma omp simd
  for (int i = 0; i < len; ++i)
    y[i] -= ((double)c0[i] * a0 + (double)c1[i] * a1 + (double)c2[i] * a2 + (double)c3[i] * a3) +
            ((double)c4[i] * a4 + (double)c5[i] * a5 + (double)c6[i] * a6 + (double)c7[i] * a7);
}

static inline void dots8(const float *c, int64_t ld, const double *g, int n, double out[8]) {
  const float *c0 = c, *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld, *c4 = c3 + ld, *c5 = c4 + ld,
              *c6 = c5 + ld, *c7 = c6 + ld;
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0, s6 = 0, s7 = 0;
#pragma omp simd reduction(+ : s0, s1, s2, s3, s4, s5, s6, s7)
  for (int i = 0; i < n; ++i) {
    const double gi = g[i];
    s0 += (double)c0[i] * gi;
    s1 += (double)c1[i] * gi;
    s2 += (double)c2[i] * gi;
    s3 += (double)c3[i] * gi;
    s4 += (double)c4[i] * gi;
    s5 += (double)c5[i] * gi;
    s6 += (double)c6[i] * gi;
    s7 += (double)c7[i] * gi;
  }
  out[0] = s0, out[1] = s1, out[2] = s2, out[3] = s3;
  out[4] = s4, out[5] = s5, out[6] = s6, out[7] = s7;
}

static inline double dot1(const float *c, const double *g, int n) {
  double s = 0;
#pragma omp simd reduction(+ : s)
  for (int i = 0; i < n; ++i) s += (double)c[i] * g[i];
  return s;
}

/* x ← L⁻¹ x over one supernode: its triangle, then x at the rectangle's rows (y scratch) */
PP_CLONES static void forward(const snode *z, double *x, double *y) {
  const int64_t ld = z->nsrow;
  double *xs = x + z->k1;
  for (int jb = 0; jb < z->nscol; jb += 4) {
    const int below = jb + 4 < z->nscol ? jb + 4 : z->nscol;
    for (int j = jb; j < below; ++j) {
      const float *cj = z->Lx + j * ld;
      const double xj = xs[j] / cj[j];
      xs[j] = xj;
      for (int i = j + 1; i < below; ++i) xs[i] -= cj[i] * xj;
    }
    if (below < z->nscol) axpy4(z->Lx + jb * ld + below, ld, xs + jb, z->nscol - below, xs + below);
  }
  if (z->m <= 0) return;
  memset(y, 0, (size_t)z->m * sizeof *y);
  const float *R = z->Lx + z->nscol;
  int j = 0;
  for (; j + 8 <= z->nscol; j += 8) axpy8(R + j * ld, ld, xs + j, z->m, y);
  for (; j + 4 <= z->nscol; j += 4) axpy4(R + j * ld, ld, xs + j, z->m, y);
  for (; j < z->nscol; ++j) {
    const float *c = R + j * ld;
    const double a = xs[j];
#pragma omp simd
    for (int i = 0; i < z->m; ++i) y[i] -= (double)c[i] * a;
  }
  for (int i = 0; i < z->m; ++i) x[z->rows[i]] += y[i]; /* y holds −L_rs x_s */
}

/* x ← L⁻ᵀ x over one supernode: the rectangle's rows gathered into g, then the triangle */
PP_CLONES static void backward(const snode *z, double *x, double *g) {
  const int64_t ld = z->nsrow;
  double *xs = x + z->k1;
  if (z->m > 0) {
    for (int i = 0; i < z->m; ++i) g[i] = x[z->rows[i]];
    const float *R = z->Lx + z->nscol;
    int j = 0;
    for (; j + 8 <= z->nscol; j += 8) {
      double d[8];
      dots8(R + j * ld, ld, g, z->m, d);
      for (int q = 0; q < 8; ++q) xs[j + q] -= d[q];
    }
    for (; j + 4 <= z->nscol; j += 4) {
      double d[4];
      dots4(R + j * ld, ld, g, z->m, d);
      for (int q = 0; q < 4; ++q) xs[j + q] -= d[q];
    }
    for (; j < z->nscol; ++j) xs[j] -= dot1(R + j * ld, g, z->m);
  }
  for (int jb = (z->nscol - 1) / 4 * 4; jb >= 0; jb -= 4) {
    const int below = jb + 4 < z->nscol ? jb + 4 : z->nscol;
    if (below < z->nscol) { /* then the panel is four wide: only the last can be narrower */
      double d[4];
      dots4(z->Lx + jb * ld + below, ld, xs + below, z->nscol - below, d);
      for (int q = 0; q < 4; ++q) xs[jb + q] -= d[q];
    }
    for (int j = below - 1; j >= jb; --j) {
      const float *cj = z->Lx + j * ld;
      double t = xs[j];
      for (int i = j + 1; i < below; ++i) t -= cj[i] * xs[i];
      xs[j] = t / cj[j];
    }
  }
}

void pp_chol_single_solve(const cholmod_factor *L, double *x, double *work) {
  const int ns = (int)L->nsuper;
  for (int s = 0; s < ns; ++s) {
    const snode z = snode_at(L, s);
    forward(&z, x, work);
  }
  for (int s = ns - 1; s >= 0; --s) {
    const snode z = snode_at(L, s);
    backward(&z, x, work);
  }
}

size_t pp_chol_single_work(const cholmod_factor *L) {
  const int *pi = L->pi, *super = L->super;
  size_t m = 1;
  for (size_t s = 0; s < L->nsuper; ++s) {
    const size_t r = (size_t)(pi[s + 1] - pi[s]) - (size_t)(super[s + 1] - super[s]);
    if (r > m) m = r;
  }
  return m;
}
