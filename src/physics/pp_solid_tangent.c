/*
 * pp_solid_tangent.c — the solid's tangent: the point pattern (two bond steps) and the rows of
 * K = −∂F/∂u as dense point blocks (see pp_solid.c's header for the terms and solid.h).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/solid.h"
#include "pp_solid_inline.h"

#define MAXD 3

int pp_solid_pattern(const pp_solid *s, pp_csr *pat) {
  const pp_bonds *b = s->b;
  const pp_idx n = s->n;
  int rc = 0;
  memset(pat, 0, sizeof *pat);
  pat->nrows = pat->ncols = n;
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof(int64_t), (void **)&pat->ptr, "tangent pattern"));
  /* count (parallel, per-thread stamps), scan, fill + sort */
  int err = 0;
  for (int pass = 0; pass < 2; ++pass) {
#pragma omp parallel default(none) shared(b, pat, n, pass, err)
    {
      int32_t *stamp = malloc(((size_t)n + 1) * sizeof *stamp);
      if (!stamp) {
#pragma omp atomic write
        err = 1;
      } else {
        for (pp_idx i = 0; i <= n; ++i) stamp[i] = -1;
      }
#pragma omp for schedule(dynamic, 128)
      for (pp_idx i = 0; i < n; ++i) {
        if (!stamp) continue;
        int64_t cnt = 0, at = pass ? pat->ptr[i] : 0;
        stamp[i] = i;
        if (pass) pat->col[at + cnt] = i;
        ++cnt;
        for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
          pp_idx j = b->j[k];
          if (stamp[j] != i) {
            stamp[j] = i;
            if (pass) pat->col[at + cnt] = j;
            ++cnt;
          }
          for (int64_t l = b->ptr[j]; l < b->ptr[j + 1]; ++l) {
            pp_idx m = b->j[l];
            if (stamp[m] == i) continue;
            stamp[m] = i;
            if (pass) pat->col[at + cnt] = m;
            ++cnt;
          }
        }
        if (!pass) {
          pat->ptr[i + 1] = cnt;
        } else { /* insertion sort is fine: rows are a few hundred, mostly ordered */
          pp_idx *c = pat->col + at;
          for (int64_t x = 1; x < cnt; ++x) {
            pp_idx v = c[x];
            int64_t y = x - 1;
            while (y >= 0 && c[y] > v) c[y + 1] = c[y], --y;
            c[y + 1] = v;
          }
        }
      }
      free(stamp);
    }
    if (err) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory building the tangent pattern");
    if (!pass) {
      for (pp_idx i = 0; i < n; ++i) pat->ptr[i + 1] += pat->ptr[i];
      pat->nnz = pat->ptr[n];
      PP_TRY(rc, pp_alloc((size_t)pat->nnz, sizeof(pp_idx), (void **)&pat->col, "tangent pattern"));
    }
  }
  return 0;
fail:
  pp_csr_free(pat);
  return rc;
}

/* G_i = Σ_j ω β V_j ξ_ij, needed by every tangent row; call before filling rows. */
void pp_solid_prepare_tangent(pp_solid *s) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const pp_idx n = s->n;
  const int dim = s->dim;
#pragma omp parallel for default(none) shared(s, b, p, n, dim) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double g[MAXD] = {0, 0, 0}, gb[MAXD] = {0, 0, 0};
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (!intact(s, k)) {
        if (s->Gb) { /* `keep`: the broken bonds' own vector, for the tangent */
          pp_idx j = b->j[k];
          double w = bw_own(s, k) * p->vol[j];
          for (int d = 0; d < dim; ++d) gb[d] += w * (p->x[d][j] - p->x[d][i]);
        }
        continue;
      }
      pp_idx j = b->j[k];
      double w = bw_own(s, k) * p->vol[j];
      for (int d = 0; d < dim; ++d) g[d] += w * (p->x[d][j] - p->x[d][i]);
    }
    for (int d = 0; d < dim; ++d) s->G[(size_t)i * dim + d] = g[d];
    if (s->Gb)
      for (int d = 0; d < dim; ++d) s->Gb[(size_t)i * dim + d] = gb[d];
  }
}

/* blocks[pos[k]] -= h ⊗ g  (dim × dim), skipping columns that are not stored. */
static inline void add_outer(double *blocks, const int32_t *pos, pp_idx k, int dim, double sc,
                             const double *h, const double *g) {
  int32_t at = pos[k];
  if (at < 0) return;
  double *B = blocks + (size_t)at * (size_t)(dim * dim);
  for (int a = 0; a < dim; ++a)
    for (int c = 0; c < dim; ++c) B[a * dim + c] += sc * h[a] * g[c];
}

void pp_solid_tangent_row(const pp_solid *s, const pp_csr *pat, pp_idx i, const pp_idx *rank,
                          int32_t *pos, double *blocks) {
  const pp_bonds *b = s->b;
  const pp_points *p = s->p;
  const int dim = s->dim;
  const int64_t r0 = pat->ptr[i], r1 = pat->ptr[i + 1];
  for (int64_t e = r0; e < r1; ++e)
    if (!rank || rank[pat->col[e]] >= rank[i]) pos[pat->col[e]] = (int32_t)(e - r0);
  memset(blocks, 0, (size_t)(r1 - r0) * (size_t)(dim * dim) * sizeof(double));
  const double Vi = p->vol[i];
  double xi[MAXD], h[MAXD], g[MAXD];

  /* ---- bond term: K_ij −= c ξξᵀ, K_ii += c ξξᵀ, c = V_i β V_j (b_i + b_j) / x² */
  for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
    if (!intact(s, k)) continue;
    pp_idx j = b->j[k];
    for (int d = 0; d < dim; ++d) xi[d] = p->x[d][j] - p->x[d][i];
    double c = Vi * p->vol[j] * (bw_own(s, k) * s->bcoef[i] + bw_rev(s, k) * s->bcoef[j]) * inv_x2(s, k);
    add_outer(blocks, pos, j, dim, -c, xi, xi);
    add_outer(blocks, pos, i, dim, c, xi, xi);
  }

  /* `keep` with the predictor hook: the broken bonds' capillary force F^w_i =
   * V_i Σ_broken β V_j (cw_i + cw_j) ξ_ij depends on u through cw_l(θ_l), ∂cw_l/∂θ_l = dcw_l:
   *   K^w_ik = −Σ_l dcw_l H_l[i] ⊗ ∂θ_l/∂u_k,  H_i[i] = V_i Gb_i,  H_l[i] = V_i β V_l ξ_il
   * (l a broken partner of i), while θ_l runs over intact bonds: K^w is not symmetric.  A
   * full row is exact; an upper row takes half of it here and half of its transpose below. */
  const int kw = s->dcw != NULL;
  const int upper = rank != NULL;
  const double sw = upper ? 0.5 : 1.0;

  /* ---- dilatation term: K_ik −= Σ_l h_il ⊗ ∂θ_l/∂u_k */
  for (int64_t kk = b->ptr[i] - 1; kk < b->ptr[i + 1]; ++kk) {
    pp_idx l;
    if (kk < b->ptr[i]) { /* l = i: h_ii = V_i ∂s_i/∂θ_i G_i */
      l = i;
      for (int d = 0; d < dim; ++d) h[d] = Vi * s->dsdt[i] * s->G[(size_t)i * dim + d];
      if (kw)
        for (int d = 0; d < dim; ++d) h[d] += sw * Vi * s->dcw[i] * s->Gb[(size_t)i * dim + d];
    } else {
      l = b->j[kk];
      double w;
      if (intact(s, kk)) w = Vi * bw_rev(s, kk) * p->vol[l] * s->dsdt[l];
      else if (kw && s->dcw[l] != 0) w = sw * Vi * bw_rev(s, kk) * p->vol[l] * s->dcw[l];
      else continue;
      for (int d = 0; d < dim; ++d) h[d] = w * (p->x[d][l] - p->x[d][i]);
    }
    if (s->m[l] <= 0) continue;
    const double dm = dim / s->m[l];
    /* k = l: ∂θ_l/∂u_l = −(d/m_l) G_l */
    for (int d = 0; d < dim; ++d) g[d] = -dm * s->G[(size_t)l * dim + d];
    add_outer(blocks, pos, l, dim, -1.0, h, g);
    for (int64_t q = b->ptr[l]; q < b->ptr[l + 1]; ++q) {
      if (!intact(s, q)) continue;
      pp_idx k = b->j[q];
      if (pos[k] < 0) continue;
      double w = dm * bw_own(s, q) * p->vol[k];
      for (int d = 0; d < dim; ++d) g[d] = w * (p->x[d][k] - p->x[d][l]);
      add_outer(blocks, pos, k, dim, -1.0, h, g);
    }
  }

  /* ---- `keep`, upper rows: the other half, (K^w)ᵀ_ik = −Σ_l dcw_l ∂θ_l/∂u_i ⊗ H_l[k] over
   * l ∈ {i} ∪ intact partners of i (where ∂θ_l/∂u_i ≠ 0) and k ∈ {l} ∪ broken partners of l */
  if (kw && upper)
    for (int64_t kk = b->ptr[i] - 1; kk < b->ptr[i + 1]; ++kk) {
      pp_idx l;
      double dl[MAXD], hk[MAXD];
      if (kk < b->ptr[i]) { /* ∂θ_i/∂u_i = −(d/m_i) G_i */
        l = i;
        if (s->m[i] <= 0 || s->dcw[i] == 0) continue;
        for (int d = 0; d < dim; ++d) dl[d] = -dim / s->m[i] * s->G[(size_t)i * dim + d];
      } else { /* ∂θ_l/∂u_i = (d/m_l) β V_i ξ_li */
        if (!intact(s, kk)) continue;
        l = b->j[kk];
        if (s->m[l] <= 0 || s->dcw[l] == 0) continue;
        const double w = dim / s->m[l] * bw_rev(s, kk) * Vi;
        for (int d = 0; d < dim; ++d) dl[d] = w * (p->x[d][i] - p->x[d][l]);
      }
      const double c = -0.5 * s->dcw[l], Vl = p->vol[l];
      for (int d = 0; d < dim; ++d) hk[d] = Vl * s->Gb[(size_t)l * dim + d]; /* H_l[l] */
      add_outer(blocks, pos, l, dim, c, dl, hk);
      for (int64_t q = b->ptr[l]; q < b->ptr[l + 1]; ++q) {
        if (intact(s, q)) continue;
        pp_idx k = b->j[q];
        if (pos[k] < 0) continue;
        const double w = p->vol[k] * bw_own(s, q) * Vl; /* H_l[k] = V_k W_lk V_l ξ_kl */
        for (int d = 0; d < dim; ++d) hk[d] = w * (p->x[d][l] - p->x[d][k]);
        add_outer(blocks, pos, k, dim, c, dl, hk);
      }
    }
  for (int64_t e = r0; e < r1; ++e) pos[pat->col[e]] = -1;
}

