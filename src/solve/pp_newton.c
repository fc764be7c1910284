/*
 * pp_newton.c — Newton iterations over a callback-defined point system (see newton.h).
 *
 * Phases of a solve: residual → convergence test → (assemble if the tangent changed) →
 * linear solve (direct with a current factor; CG preconditioned by a stale factor; new
 * factorisation when CG does not converge quickly) → update of the free components.
 *
 * DOF numbering is point-major over the non-prescribed components, the points taken in a
 * fill-reducing elimination order of the point pattern (`rank`, from CHOLMOD's ordering of
 * the point graph and its postorder).  So the DOF rows of point i are consecutive, the upper
 * triangle of a row (i, a) holds the columns (k, b) with rank k > rank i, or k = i and b ≥ a,
 * and CHOLMOD factorises K in its own order (pp_chol_keep_order): no permuted copy of the
 * matrix (two transposes of all its nonzeros) at any factorisation.  Each point row's upper
 * entries are listed once, sorted by rank (`uptr`, `uent`), which is the order in which DOF
 * rows are filled from the point blocks.
 */
#include "periporo/newton.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "periporo/error.h"

#define MAX_MECHANISMS 10000 /* points held as mechanisms in one factorisation at most */
#define TIE_STIFFNESS 1e4 /* a tie's largest added diagonal over the largest diagonal of its
                             rows at creation: stiff enough that the tied displacements spread
                             by ~1e-6 of the motion, soft enough that the penalty forces
                             (k u ~ 1e4 × the load) leave the residual test 1e-8 × the load
                             well above their round-off */
#define PCG_ETA 1e-2 /* CG on a stale factor cuts the Newton residual by this much: a solve to
                        1e-11 cost 1.7 times the time in the bar's first cracking step (760 CG
                        iterations against 408 at 1e-3) for the same bonds broken and the
                        displacements within 3e-9; 1e-2 against 1e-3 on seven later cracking
                        steps of the bar: 299 CG iterations against 393, 170 Newton against
                        166, the same bonds, steps and water mass, 0.80 of the wall */
#define REFRESH_CONTRACTION 0.1 /* refresh: an iteration that cuts the residual by less than
                                   this factor gets a new tangent */

struct pp_newton {
  pp_newton_problem prob;
  pp_newton_opts opts;
  int dim;
  pp_idx n;
  int64_t ndof;
  int32_t *dof;      /* n × dim: DOF index, or −1 when prescribed */
  pp_idx *rank;      /* n: position of the point in the elimination order, −1 without DOFs */
  int64_t *uptr;     /* n + 1: offsets of each pattern row's upper entries in uent */
  int32_t *uent;     /* entries e − ptr[i] of pattern row i with rank k ≥ rank i, by rank */
  int64_t *dof_pt;   /* DOF → point × dim + component */
  uint8_t *held;     /* per point */
  pp_csr K;          /* DOF-level upper triangle */
  int64_t maxrow;    /* longest point-pattern row */
  const char *order_name; /* the ordering behind rank ("amd", "metis", ...) */
  pp_chol *chol;
  int tangent_valid; /* K's values match the current tangent */
  int have_factor;   /* a factor exists (maybe of older values) */
  int factor_current;/* the factor is of K's current values */
  double dscale;     /* diagonal given to held rows */
  double pcg_extra;     /* CG cost beyond one direct solve since the last factorisation, in
                           solve-rate flops (see linear_solve) */
  double kept_extra;    /* modified-Newton iterations beyond a solve's second on a kept
                           tangent since the last factorisation, in the same flops */
  double *F, *r, *du;
  pp_newton_stats st;
  uint8_t *dirty;     /* points whose rows must be refilled (partial invalidation) */
  pp_idx *dirty_list; /* the same as a list */
  int64_t ndirty;
  int partial;        /* the pending refill covers dirty_list only */
  int debug; /* PERIPORO_DEBUG_NEWTON=1: print residual norms */
  /* per-thread assembly scratch, kept between assemblies: pos (n ints, all -1 between
   * rows: the row callback restores it) and the blocks of one pattern row */
  int nscratch;
  int32_t **pos;
  double **blocks;
  /* ties (newton.h): NULL / 0 without */
  int nties;
  int32_t *tie_of;   /* n × dim: tie of the component, or −1 */
  double *tie_k;     /* per tie: penalty stiffness per pair (N/m) */
  double *tie_diag;  /* n × dim: k × partners, the tie's addition to the diagonal */
  int64_t ntrow;     /* tied point components */
  int64_t *trow;     /* their index point × dim + component, ascending by tie then point */
  int64_t *tptr;     /* ntrow + 1 offsets into tpart */
  pp_idx *tpart;     /* partners: the tie's points in the pattern row (the point excluded) */
};

void pp_newton_destroy(pp_newton **pn) {
  if (!pn || !*pn) return;
  pp_newton *nw = *pn;
  free(nw->dof);
  free(nw->rank);
  free(nw->uptr);
  free(nw->uent);
  free(nw->dof_pt);
  free(nw->held);
  free(nw->dirty);
  free(nw->dirty_list);
  for (int t = 0; t < nw->nscratch; ++t) {
    free(nw->pos[t]);
    free(nw->blocks[t]);
  }
  free(nw->pos);
  free(nw->blocks);
  free(nw->tie_of);
  free(nw->tie_k);
  free(nw->tie_diag);
  free(nw->trow);
  free(nw->tptr);
  free(nw->tpart);
  pp_csr_free(&nw->K);
  pp_chol_destroy(&nw->chol);
  free(nw->F);
  free(nw->r);
  free(nw->du);
  free(nw);
  *pn = NULL;
}

/* Does DOF (k, b) of an upper entry of point row i belong to the upper part of row (i, a)? */
static inline int upper_of(pp_idx i, int a, pp_idx k, int b) { return k != i || b >= a; }

static int cmp_u64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

/* The elimination order: CHOLMOD's fill-reducing order of the point pattern restricted to the
 * points with a free component (a block matrix orders like its point graph); the DOFs
 * numbered point by point in it; then each row's upper entries sorted by rank. */
static int point_order(pp_newton *nw, const uint8_t *prescribed) {
  const pp_csr *P = nw->prob.pattern;
  const int dim = nw->dim;
  const pp_idx n = nw->n;
  int rc = 0;
  pp_idx *cid = NULL, *pt = NULL, *perm = NULL;
  pp_csr A = {0};
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof *cid, (void **)&cid, "elimination order"));
  PP_TRY(rc, pp_alloc((size_t)n + 1, sizeof *pt, (void **)&pt, "elimination order"));
  pp_idx m = 0;
  for (pp_idx i = 0; i < n; ++i) {
    int any = 0;
    for (int a = 0; a < dim; ++a) any |= !(prescribed && prescribed[(size_t)i * dim + a]);
    cid[i] = any ? m : -1;
    if (any) pt[m++] = i;
  }
  /* upper point pattern of the free points (rows and columns ascending) */
  A.nrows = A.ncols = m;
  PP_TRY(rc, pp_alloc((size_t)m + 1, sizeof *A.ptr, (void **)&A.ptr, "elimination order"));
  for (pp_idx q = 0; q < m; ++q) {
    const pp_idx i = pt[q];
    int64_t c = 0;
    for (int64_t e = P->ptr[i]; e < P->ptr[i + 1]; ++e) c += cid[P->col[e]] >= q;
    A.ptr[q + 1] = A.ptr[q] + c;
  }
  A.nnz = A.ptr[m];
  PP_TRY(rc, pp_alloc((size_t)A.nnz + 1, sizeof *A.col, (void **)&A.col, "elimination order"));
  for (pp_idx q = 0; q < m; ++q) {
    int64_t at = A.ptr[q];
    for (int64_t e = P->ptr[pt[q]]; e < P->ptr[pt[q] + 1]; ++e)
      if (cid[P->col[e]] >= q) A.col[at++] = cid[P->col[e]];
  }
  PP_TRY(rc, pp_alloc((size_t)m + 1, sizeof *perm, (void **)&perm, "elimination order"));
  const char *name = "natural";
  if (m > 0) PP_TRY(rc, pp_chol_fill_order(&A, perm, &name));
  nw->order_name = name;
  for (pp_idx i = 0; i < n; ++i) nw->rank[i] = -1;
  for (size_t k = 0; k < (size_t)n * (size_t)dim; ++k) nw->dof[k] = -1;
  int64_t ndof = 0;
  for (pp_idx k = 0; k < m; ++k) {
    const pp_idx i = pt[perm[k]];
    nw->rank[i] = k;
    for (int a = 0; a < dim; ++a) {
      const size_t d = (size_t)i * (size_t)dim + (size_t)a;
      if (!(prescribed && prescribed[d])) nw->dof[d] = (int32_t)ndof++;
    }
  }
  nw->ndof = ndof;

  /* each row's upper entries, by rank (rank < 2^31 and offsets < 2^32 pack in 64 bits) */
  const pp_idx *rk = nw->rank;
  nw->uptr[0] = 0;
  for (pp_idx i = 0; i < n; ++i) {
    int64_t c = 0;
    if (rk[i] >= 0)
      for (int64_t e = P->ptr[i]; e < P->ptr[i + 1]; ++e) c += rk[P->col[e]] >= rk[i];
    nw->uptr[i + 1] = nw->uptr[i] + c;
  }
  PP_TRY(rc, pp_alloc((size_t)nw->uptr[n] + 1, sizeof *nw->uent, (void **)&nw->uent,
                      "upper pattern entries"));
  int err = 0;
#pragma omp parallel default(none) shared(P, rk, nw, n, err)
  {
    uint64_t *key = malloc(((size_t)nw->maxrow + 1) * sizeof *key);
    if (!key) {
#pragma omp atomic write
      err = 1;
    }
#pragma omp for schedule(dynamic, 64)
    for (pp_idx i = 0; i < n; ++i) {
      if (!key || rk[i] < 0) continue;
      int64_t c = 0;
      for (int64_t e = P->ptr[i]; e < P->ptr[i + 1]; ++e)
        if (rk[P->col[e]] >= rk[i])
          key[c++] = (uint64_t)(uint32_t)rk[P->col[e]] << 32 | (uint32_t)(e - P->ptr[i]);
      qsort(key, (size_t)c, sizeof *key, cmp_u64);
      for (int64_t q = 0; q < c; ++q) nw->uent[nw->uptr[i] + q] = (int32_t)(key[q] & 0xffffffffu);
    }
    free(key);
  }
  if (err) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory sorting the upper pattern");
fail:
  free(cid);
  free(pt);
  free(perm);
  pp_csr_free(&A);
  return rc;
}

/* DOF-level pattern: count per point, scan, fill (columns ascending by construction). */
static int build_pattern(pp_newton *nw) {
  const pp_csr *P = nw->prob.pattern;
  const int dim = nw->dim;
  const pp_idx n = nw->n;
  int rc = 0;
  pp_csr *K = &nw->K;
  PP_CHECK(nw->ndof <= INT32_MAX, PP_ERR_OVERFLOW, "%lld unknowns exceed the 32-bit DOF index",
           (long long)nw->ndof);
  K->nrows = K->ncols = (pp_idx)nw->ndof;
  PP_TRY(rc, pp_alloc((size_t)nw->ndof + 1, sizeof(int64_t), (void **)&K->ptr, "matrix offsets"));
#pragma omp parallel for default(none) shared(nw, P, K, n, dim) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    for (int a = 0; a < dim; ++a) {
      int32_t r = nw->dof[(size_t)i * dim + a];
      if (r < 0) continue;
      int64_t c = 0;
      for (int64_t q = nw->uptr[i]; q < nw->uptr[i + 1]; ++q) {
        pp_idx k = P->col[P->ptr[i] + nw->uent[q]];
        for (int b = 0; b < dim; ++b) c += nw->dof[(size_t)k * dim + b] >= 0 && upper_of(i, a, k, b);
      }
      K->ptr[r + 1] = c;
    }
  }
  for (int64_t r = 0; r < nw->ndof; ++r) K->ptr[r + 1] += K->ptr[r];
  K->nnz = K->ptr[nw->ndof];
  PP_CHECK(K->nnz <= INT32_MAX, PP_ERR_OVERFLOW,
           "the tangent has %lld nonzeros, more than the 32-bit solver takes; increase the spacing",
           (long long)K->nnz);
  PP_TRY(rc, pp_alloc((size_t)K->nnz, sizeof(pp_idx), (void **)&K->col, "matrix columns"));
  PP_TRY(rc, pp_alloc((size_t)K->nnz, sizeof(double), (void **)&K->val, "matrix values"));
#pragma omp parallel for default(none) shared(nw, P, K, n, dim) schedule(static)
  for (pp_idx i = 0; i < n; ++i)
    for (int a = 0; a < dim; ++a) {
      int32_t r = nw->dof[(size_t)i * dim + a];
      if (r < 0) continue;
      int64_t at = K->ptr[r];
      for (int64_t q = nw->uptr[i]; q < nw->uptr[i + 1]; ++q) {
        pp_idx k = P->col[P->ptr[i] + nw->uent[q]];
        for (int b = 0; b < dim; ++b) {
          int32_t c = nw->dof[(size_t)k * dim + b];
          if (c >= 0 && upper_of(i, a, k, b)) K->col[at++] = c;
        }
      }
    }
  return 0;
fail:
  return rc;
}

static int scratch(pp_newton *nw, int threads);

/* Ties: which tie each point component belongs to, the partners of every tied component
 * (the tie's points in its pattern row), and the penalty from the tangent's diagonal now. */
int pp_newton_set_ties(pp_newton *nw, const pp_newton_tie *ties, int nties) {
  const pp_newton_problem *pr = &nw->prob;
  const pp_csr *P = pr->pattern;
  const int dim = nw->dim, d2 = dim * dim;
  const size_t nd = (size_t)nw->n * (size_t)dim;
  int rc = 0;
  PP_CHECK(nw->tie_of == NULL, PP_ERR_INTERNAL, "ties are set once");
  if (nties <= 0) return 0;
  nw->nties = nties;
  PP_TRY(rc, pp_alloc(nd + 1, sizeof(int32_t), (void **)&nw->tie_of, "ties"));
  PP_TRY(rc, pp_alloc(nd + 1, sizeof(double), (void **)&nw->tie_diag, "ties"));
  PP_TRY(rc, pp_alloc((size_t)nties + 1, sizeof(double), (void **)&nw->tie_k, "ties"));
  for (size_t k = 0; k < nd; ++k) nw->tie_of[k] = -1;
  int64_t nrow = 0;
  for (int t = 0; t < nties; ++t) {
    const pp_newton_tie *T = &ties[t];
    if (T->comp < 0 || T->comp >= dim) PP_FAIL(rc, PP_ERR_INTERNAL, "tie %d: component %d", t, T->comp);
    for (int64_t q = 0; q < T->npts; ++q) {
      if (T->pts[q] < 0 || T->pts[q] >= nw->n)
        PP_FAIL(rc, PP_ERR_INTERNAL, "tie %d: point %lld", t, (long long)T->pts[q]);
      const size_t k = (size_t)T->pts[q] * (size_t)dim + (size_t)T->comp;
      if (nw->tie_of[k] >= 0 && nw->tie_of[k] != t)
        PP_FAIL(rc, PP_ERR_INPUT, "point %lld is in two ties in component %c; merge them",
                (long long)T->pts[q], "xyz"[T->comp]);
      if (nw->tie_of[k] < 0) ++nrow;
      nw->tie_of[k] = t;
    }
  }
  nw->ntrow = nrow;
  PP_TRY(rc, pp_alloc((size_t)nrow + 1, sizeof(int64_t), (void **)&nw->trow, "ties"));
  PP_TRY(rc, pp_alloc((size_t)nrow + 1, sizeof(int64_t), (void **)&nw->tptr, "ties"));
  /* the tied components in index order (deterministic), then their partners */
  int64_t r = 0, np = 0;
  for (size_t k = 0; k < nd; ++k)
    if (nw->tie_of[k] >= 0) nw->trow[r++] = (int64_t)k;
  nw->tptr[0] = 0;
  for (int64_t q = 0; q < nrow; ++q) {
    const pp_idx i = (pp_idx)(nw->trow[q] / dim);
    const int c = (int)(nw->trow[q] % dim), t = nw->tie_of[nw->trow[q]];
    for (int64_t e = P->ptr[i]; e < P->ptr[i + 1]; ++e)
      np += P->col[e] != i && nw->tie_of[(size_t)P->col[e] * dim + c] == t;
    nw->tptr[q + 1] = np;
  }
  PP_TRY(rc, pp_alloc((size_t)np + 1, sizeof(pp_idx), (void **)&nw->tpart, "ties"));
  for (int64_t q = 0; q < nrow; ++q) {
    const pp_idx i = (pp_idx)(nw->trow[q] / dim);
    const int c = (int)(nw->trow[q] % dim), t = nw->tie_of[nw->trow[q]];
    int64_t at = nw->tptr[q];
    for (int64_t e = P->ptr[i]; e < P->ptr[i + 1]; ++e)
      if (P->col[e] != i && nw->tie_of[(size_t)P->col[e] * dim + c] == t) nw->tpart[at++] = P->col[e];
  }
  /* the penalty: TIE_STIFFNESS × the largest diagonal of the tie's rows, over the most
   * partners any of its points has (so no diagonal grows by more than that factor) */
  double *dmax = NULL;
  int64_t *degmax = NULL;
  PP_TRY(rc, pp_alloc((size_t)nties + 1, sizeof(double), (void **)&dmax, "ties"));
  rc = pp_alloc((size_t)nties + 1, sizeof(int64_t), (void **)&degmax, "ties");
  if (rc) {
    free(dmax);
    goto fail;
  }
  for (int t = 0; t < nties; ++t) dmax[t] = 0, degmax[t] = 0;
  if (nw->ndof > 0 && nrow > 0) {
    rc = scratch(nw, 1);
    if (!rc && pr->prepare) pr->prepare(pr->ctx);
    for (int64_t q = 0; q < nrow && !rc; ++q) {
      const pp_idx i = (pp_idx)(nw->trow[q] / dim);
      const int c = (int)(nw->trow[q] % dim), t = nw->tie_of[nw->trow[q]];
      const int64_t deg = nw->tptr[q + 1] - nw->tptr[q];
      degmax[t] = deg > degmax[t] ? deg : degmax[t];
      pr->tangent_row(pr->ctx, i, nw->rank, nw->pos[0], nw->blocks[0]);
      for (int64_t e = P->ptr[i]; e < P->ptr[i + 1]; ++e)
        if (P->col[e] == i)
          dmax[t] = fmax(dmax[t], fabs(nw->blocks[0][(size_t)(e - P->ptr[i]) * d2 + c * dim + c]));
    }
  }
  for (int t = 0; t < nties; ++t)
    nw->tie_k[t] = degmax[t] > 0 ? TIE_STIFFNESS * dmax[t] / (double)degmax[t] : 0.0;
  free(dmax);
  free(degmax);
  PP_TRY(rc, rc);
  memset(nw->tie_diag, 0, (nd + 1) * sizeof(double));
  for (int64_t q = 0; q < nrow; ++q)
    nw->tie_diag[nw->trow[q]] =
        nw->tie_k[nw->tie_of[nw->trow[q]]] * (double)(nw->tptr[q + 1] - nw->tptr[q]);
  pp_newton_invalidate(nw);
  return 0;
fail:
  /* leave the solver without ties (the caller reports the error and destroys it) */
  free(nw->tie_of), nw->tie_of = NULL;
  free(nw->tie_k), nw->tie_k = NULL;
  free(nw->tie_diag), nw->tie_diag = NULL;
  free(nw->trow), nw->trow = NULL;
  free(nw->tptr), nw->tptr = NULL;
  free(nw->tpart), nw->tpart = NULL;
  nw->nties = 0;
  nw->ntrow = 0;
  return rc;
}

/* F += the tie forces −k Σ_partners (u_i − u_j) (serial: a few dozen rows, fixed order). */
static void tie_forces(const pp_newton *nw, const double *u, double *F) {
  const int dim = nw->dim;
  for (int64_t q = 0; q < nw->ntrow; ++q) {
    const int64_t k = nw->trow[q];
    const int c = (int)(k % dim);
    double s = 0;
    for (int64_t e = nw->tptr[q]; e < nw->tptr[q + 1]; ++e)
      s += u[k] - u[(size_t)nw->tpart[e] * dim + c];
    F[k] -= nw->tie_k[nw->tie_of[k]] * s;
  }
}

double pp_newton_tie_stiffness(const pp_newton *nw, int t) {
  return t >= 0 && t < nw->nties ? nw->tie_k[t] : 0.0;
}

static pp_idx uf_find(pp_idx *par, pp_idx x) {
  while (par[x] != x) {
    par[x] = par[par[x]];
    x = par[x];
  }
  return x;
}

static int cmp_idx(const void *a, const void *b) {
  pp_idx x = *(const pp_idx *)a, y = *(const pp_idx *)b;
  return (x > y) - (x < y);
}

int64_t pp_newton_tie_pieces(const pp_csr *P, const pp_idx *pts, int64_t npts) {
  if (npts <= 0) return 0;
  pp_idx *srt = malloc((size_t)npts * sizeof *srt), *par = malloc((size_t)npts * sizeof *par);
  if (!srt || !par) {
    free(srt);
    free(par);
    return -1;
  }
  memcpy(srt, pts, (size_t)npts * sizeof *srt);
  qsort(srt, (size_t)npts, sizeof *srt, cmp_idx);
  for (int64_t a = 0; a < npts; ++a) par[a] = (pp_idx)a;
  for (int64_t a = 0; a < npts; ++a)
    for (int64_t e = P->ptr[srt[a]]; e < P->ptr[srt[a] + 1]; ++e) {
      const pp_idx *hit = bsearch(&P->col[e], srt, (size_t)npts, sizeof *srt, cmp_idx);
      if (!hit) continue;
      pp_idx x = uf_find(par, (pp_idx)a), y = uf_find(par, (pp_idx)(hit - srt));
      if (x != y) par[x > y ? x : y] = x < y ? x : y;
    }
  int64_t pieces = 0;
  for (int64_t a = 0; a < npts; ++a) pieces += uf_find(par, (pp_idx)a) == (pp_idx)a;
  free(srt);
  free(par);
  return pieces;
}

int pp_newton_create(const pp_newton_problem *prob, const uint8_t *prescribed,
                     const pp_newton_opts *opts, pp_newton **out) {
  int rc = 0;
  *out = NULL;
  pp_newton *nw = calloc(1, sizeof *nw);
  PP_CHECK(nw != NULL, PP_ERR_NOMEM, "out of memory for the Newton solver");
  nw->prob = *prob;
  nw->opts = (pp_newton_opts){1e-8, 0.0, 20, 1, 40, 0, 0, 0};
  if (opts) nw->opts = *opts;
  nw->dim = prob->dim;
  nw->n = prob->n;
  nw->dscale = 1.0;
  nw->debug = getenv("PERIPORO_DEBUG_NEWTON") != NULL;
  const size_t nd = (size_t)prob->n * (size_t)prob->dim;
  PP_TRY(rc, pp_alloc(nd + 1, sizeof(int32_t), (void **)&nw->dof, "DOF map"));
  PP_TRY(rc, pp_alloc((size_t)prob->n + 1, 1, (void **)&nw->held, "held points"));
  PP_TRY(rc, pp_alloc((size_t)prob->n + 1, 1, (void **)&nw->dirty, "changed rows"));
  PP_TRY(rc, pp_alloc((size_t)prob->n + 1, sizeof(pp_idx), (void **)&nw->dirty_list, "changed rows"));
  PP_TRY(rc, pp_alloc((size_t)prob->n + 1, sizeof(pp_idx), (void **)&nw->rank, "elimination order"));
  PP_TRY(rc, pp_alloc((size_t)prob->n + 1, sizeof(int64_t), (void **)&nw->uptr, "upper pattern entries"));
  for (pp_idx i = 0; i < prob->n; ++i) {
    const int64_t len = prob->pattern->ptr[i + 1] - prob->pattern->ptr[i];
    nw->maxrow = len > nw->maxrow ? len : nw->maxrow;
  }
  PP_TRY(rc, point_order(nw, prescribed)); /* rank, dof, ndof, uptr, uent */
  const int64_t c = nw->ndof;
  PP_TRY(rc, pp_alloc((size_t)c + 1, sizeof(int64_t), (void **)&nw->dof_pt, "DOF map"));
  for (size_t k = 0; k < nd; ++k)
    if (nw->dof[k] >= 0) nw->dof_pt[nw->dof[k]] = (int64_t)k;
  PP_TRY(rc, pp_alloc(nd + 1, sizeof(double), (void **)&nw->F, "residual"));
  PP_TRY(rc, pp_alloc((size_t)c + 1, sizeof(double), (void **)&nw->r, "residual"));
  PP_TRY(rc, pp_alloc((size_t)c + 1, sizeof(double), (void **)&nw->du, "update"));
  if (c > 0) {
    PP_TRY(rc, build_pattern(nw));
    PP_TRY(rc, pp_chol_create(&nw->chol));
    pp_chol_keep_order(nw->chol, nw->order_name);
    pp_chol_set_single(nw->chol, nw->opts.single_factor);
    PP_TRY(rc, pp_chol_analyse(nw->chol, &nw->K));
  }
  *out = nw;
  return 0;
fail:
  pp_newton_destroy(&nw);
  return rc;
}

void pp_newton_invalidate(pp_newton *nw) {
  nw->tangent_valid = 0;
  nw->factor_current = 0;
  nw->partial = 0;
  for (int64_t k = 0; k < nw->ndirty; ++k) nw->dirty[nw->dirty_list[k]] = 0;
  nw->ndirty = 0;
}

void pp_newton_reset(pp_newton *nw) {
  pp_newton_invalidate(nw);
  nw->have_factor = 0;
  nw->pcg_extra = 0;
  nw->kept_extra = 0;
}

int pp_newton_state(pp_newton *nw, pp_state_part *parts) {
  parts[0] = (pp_state_part){"newton.held", nw->held, (size_t)nw->n};
  parts[1] = (pp_state_part){"newton.stats", &nw->st, sizeof nw->st};
  return 2;
}

void pp_newton_invalidate_points(pp_newton *nw, const pp_idx *pts, int64_t npts) {
  if (!nw->tangent_valid && !nw->partial) return; /* a full refill is pending anyway */
  nw->tangent_valid = 0;
  nw->factor_current = 0;
  nw->partial = 1;
  for (int64_t k = 0; k < npts; ++k)
    if (!nw->dirty[pts[k]]) {
      nw->dirty[pts[k]] = 1;
      nw->dirty_list[nw->ndirty++] = pts[k];
    }
}

/* held[i]: bit 0 held by the caller (no support), bit 1 held as a mechanism (sticky). */
void pp_newton_hold(pp_newton *nw, pp_idx i, int hold) {
  uint8_t h = (uint8_t)((nw->held[i] & ~1u) | (hold ? 1u : 0u));
  if (h == nw->held[i]) return;
  nw->held[i] = h;
  pp_newton_invalidate(nw);
}

int pp_newton_is_held(const pp_newton *nw, pp_idx i) { return nw->held[i] & 1u; }
int64_t pp_newton_ndof(const pp_newton *nw) { return nw->ndof; }
const double *pp_newton_last_residual(const pp_newton *nw) { return nw->F; }
pp_newton_stats pp_newton_get_stats(const pp_newton *nw) { return nw->st; }

void pp_newton_set_tolerance(pp_newton *nw, double rtol) { nw->opts.rtol = rtol; }

pp_chol_stats pp_newton_chol_stats(const pp_newton *nw) {
  pp_chol_stats z;
  memset(&z, 0, sizeof z);
  return nw->chol ? pp_chol_get_stats(nw->chol) : z;
}

/* Per-thread scratch for `threads` threads, allocated once (grown if the count grows). */
static int scratch(pp_newton *nw, int threads) {
  if (threads <= nw->nscratch) return 0;
  const int d2 = nw->dim * nw->dim;
  int32_t **pos = realloc(nw->pos, (size_t)threads * sizeof *pos);
  PP_CHECK(pos != NULL, PP_ERR_NOMEM, "out of memory for assembly scratch");
  nw->pos = pos;
  double **blocks = realloc(nw->blocks, (size_t)threads * sizeof *blocks);
  PP_CHECK(blocks != NULL, PP_ERR_NOMEM, "out of memory for assembly scratch");
  nw->blocks = blocks;
  for (int t = nw->nscratch; t < threads; ++t) {
    nw->pos[t] = NULL;
    nw->blocks[t] = NULL;
  }
  for (int t = nw->nscratch; t < threads; ++t) {
    PP_CALL(pp_alloc((size_t)nw->n + 1, sizeof(int32_t), (void **)&nw->pos[t], "assembly scratch"));
    PP_CALL(pp_alloc(((size_t)nw->maxrow + 1) * (size_t)d2, sizeof(double), (void **)&nw->blocks[t],
                     "assembly scratch"));
    for (pp_idx i = 0; i <= nw->n; ++i) nw->pos[t][i] = -1;
    nw->nscratch = t + 1;
  }
  return 0;
}

/* Values of K from the callback's point blocks; held rows/columns become identity. */
static int assemble(pp_newton *nw) {
  double t0 = pp_wtime();
  const pp_csr *P = nw->prob.pattern;
  const int dim = nw->dim, d2 = dim * dim;
  const pp_idx n = nw->n;
  pp_csr *K = &nw->K;
  if (nw->prob.prepare) nw->prob.prepare(nw->prob.ctx);
#ifdef _OPENMP
  PP_CALL(scratch(nw, omp_get_max_threads()));
#else
  PP_CALL(scratch(nw, 1));
#endif
  double dsum = 0;
  int64_t dcnt = 0;
  const double dscale = nw->dscale;
  /* rows to fill: all, or only those of points a partial invalidation named */
  const int partial = nw->partial;
  const int64_t nrows = partial ? nw->ndirty : (int64_t)n;
#pragma omp parallel default(none) shared(nw, P, K, n, dim, d2, dscale, partial, nrows) \
    reduction(+ : dsum, dcnt)
  {
#ifdef _OPENMP
    const int t = omp_get_thread_num();
#else
    const int t = 0;
#endif
    int32_t *pos = nw->pos[t];
    double *blocks = nw->blocks[t];
#pragma omp for schedule(dynamic, 64)
    for (int64_t row = 0; row < nrows; ++row) {
      const pp_idx i = partial ? nw->dirty_list[row] : (pp_idx)row;
      int any = 0;
      for (int a = 0; a < dim; ++a) any |= nw->dof[(size_t)i * dim + a] >= 0;
      if (!any) continue;
      nw->prob.tangent_row(nw->prob.ctx, i, nw->rank, pos, blocks);
      for (int a = 0; a < dim; ++a) {
        int32_t r = nw->dof[(size_t)i * dim + a];
        if (r < 0) continue;
        int64_t at = K->ptr[r];
        /* a tied component: its Laplacian over the pattern's pairs in the same tie */
        const int32_t ti = nw->tie_of ? nw->tie_of[(size_t)i * dim + a] : -1;
        const double tk = ti >= 0 ? nw->tie_k[ti] : 0.0;
        for (int64_t q = nw->uptr[i]; q < nw->uptr[i + 1]; ++q) {
          const int32_t e = nw->uent[q];
          const pp_idx k = P->col[P->ptr[i] + e];
          const double *B = blocks + (size_t)e * (size_t)d2;
          for (int b = 0; b < dim; ++b) {
            if (nw->dof[(size_t)k * dim + b] < 0 || !upper_of(i, a, k, b)) continue;
            double v = B[a * dim + b];
            if (ti >= 0 && b == a) {
              if (k == i)
                v += nw->tie_diag[(size_t)i * dim + a];
              else if (nw->tie_of[(size_t)k * dim + a] == ti)
                v -= tk;
            }
            if (k == i && b == a) {
              if (!nw->held[i] && v > 0) dsum += v, dcnt++;
              if (nw->held[i]) v = v > 0 ? v : dscale;
            } else if (nw->held[i] || nw->held[k]) {
              v = 0.0;
            }
            K->val[at++] = v;
          }
        }
      }
    }
  }
  if (dcnt > 0 && !partial) nw->dscale = dsum / (double)dcnt;
  for (int64_t k = 0; k < nw->ndirty; ++k) nw->dirty[nw->dirty_list[k]] = 0;
  nw->ndirty = 0;
  nw->partial = 0;
  nw->tangent_valid = 1;
  nw->factor_current = 0;
  nw->st.assemblies++;
  nw->st.t_assembly += pp_wtime() - t0;
  return 0;
}

/* Name the point and component of a DOF in an error message. */
static int dof_error(const pp_newton *nw, int code, int64_t dof, const char *what) {
  int64_t k = dof >= 0 && dof < nw->ndof ? nw->dof_pt[dof] : -1;
  return pp_error_set(code, __FILE__, __LINE__, __func__, "%s at point %lld, component %c", what,
                      (long long)(k >= 0 ? k / nw->dim : -1), "xyz"[k >= 0 ? k % nw->dim : 0]);
}

/* Factorise; with hold_mechanisms, a non-positive pivot holds the point it belongs to (a point
 * whose remaining bonds cannot restrain it: a mechanism left by breakage) and tries again. */
static int factorise(pp_newton *nw) {
  double t0 = pp_wtime();
  int rc;
  for (int tries = 0;; ++tries) {
    rc = pp_chol_factorise(nw->chol, &nw->K);
    if (rc != PP_ERR_NOT_SPD || !nw->opts.hold_mechanisms || tries >= MAX_MECHANISMS) break;
    const int64_t minor = pp_chol_minor(nw->chol);
    if (minor < 0 || minor >= nw->ndof) break;
    const pp_idx i = (pp_idx)(nw->dof_pt[minor] / nw->dim);
    if (nw->held[i]) break; /* already held: something else is wrong */
    pp_error_clear();
    nw->held[i] |= 2u;
    nw->st.mechanisms_held++;
    for (int a = 0; a < nw->dim; ++a) {
      int32_t r = nw->dof[(size_t)i * nw->dim + a];
      if (r >= 0) nw->r[r] = 0.0;
    }
    pp_newton_invalidate(nw);
    PP_CALL(assemble(nw));
  }
  nw->st.t_factorise += pp_wtime() - t0;
  if (rc == PP_ERR_NOT_SPD) {
    pp_error_clear();
    return dof_error(nw, PP_ERR_NOT_SPD, pp_chol_minor(nw->chol),
                     "the stiffness matrix is not positive definite (a mechanism or an unsupported "
                     "piece?)");
  }
  PP_CALL(rc);
  nw->have_factor = 1;
  nw->factor_current = 1;
  nw->pcg_extra = 0;
  nw->kept_extra = 0;
  nw->st.factorisations++;
  return 0;
}

/* The rent-or-buy costs, in flops at the rate of a triangular solve.  Costs are counted,
 * not timed, so the choice (and with it every result) is the same in every run of a scene,
 * at any thread count, and after a restart.  A supernodal factorisation runs its flops at
 * about PP_CHOL_FACTOR_RATE times that rate (cholesky.h). */
static double cost_factorise(const pp_chol_stats *cs) { return cs->flops_factor / PP_CHOL_FACTOR_RATE; }
static double cost_direct(const pp_chol_stats *cs) {
  /* a float factor streams half the bytes: its solves took 0.63 of the double's time on the
   * 3D bar (pp_cholesky_single.c) */
  return (cs->single ? 0.63 : 1.0) * 4.0 * (double)cs->nnz_factor;
}
static double cost_pcg_iteration(const pp_chol_stats *cs) {
  /* one preconditioner solve, one product with the upper triangle (both halves), vectors */
  return cost_direct(cs) + 4.0 * (double)cs->nnz_matrix + 12.0 * (double)cs->n;
}

/* du = K⁻¹ r: direct with a current factor, else CG on a stale one (to cg_rtol of r), else
 * refactorise.
 * CG on the stale factor is kept while what it costs beyond one direct solve, summed since
 * the last factorisation, stays below what that factorisation cost (the rent-or-buy rule:
 * never more than twice the better of the two choices made in hindsight). */
static int linear_solve(pp_newton *nw, double cg_rtol) {
  if (!nw->tangent_valid) PP_CALL(assemble(nw));
  double t0 = pp_wtime();
  const pp_chol_stats cs = pp_chol_get_stats(nw->chol);
  if (!nw->factor_current && nw->have_factor && nw->opts.reuse &&
      nw->pcg_extra < cost_factorise(&cs)) {
    int it = 0;
    double rel = 0;
    memset(nw->du, 0, (size_t)nw->ndof * sizeof(double));
    int rc = pp_chol_pcg(nw->chol, &nw->K, nw->r, nw->du, cg_rtol, nw->opts.pcg_maxit, &it, &rel);
    nw->st.pcg_iterations += it;
    nw->pcg_extra += fmax(0.0, it * cost_pcg_iteration(&cs) - cost_direct(&cs));
    if (rc == 0) {
      nw->st.pcg_solves++;
      nw->st.t_solve += pp_wtime() - t0;
      return 0;
    }
    pp_error_clear(); /* the stale factor is too far off: refactorise */
  }
  nw->st.t_solve += pp_wtime() - t0; /* CG attempts and assembly above count as solve time */
  if (!nw->factor_current) PP_CALL(factorise(nw));
  double t1 = pp_wtime();
  PP_CALL(pp_chol_solve(nw->chol, nw->r, nw->du));
  nw->st.direct_solves++;
  nw->st.t_solve += pp_wtime() - t1;
  return 0;
}

int pp_newton_solve(pp_newton *nw, double *u, double fscale) {
  return pp_newton_iterate(nw, u, fscale, 0); /* cap 0: opts.maxit only */
}

int pp_newton_iterate(pp_newton *nw, double *u, double fscale, int cap) {
  const int dim = nw->dim;
  const size_t nd = (size_t)nw->n * (size_t)dim;
  double ref = 0, prev = INFINITY;
  nw->st.iterations = 0;
  for (int it = 0;; ++it) {
    double t0 = pp_wtime();
    nw->prob.residual(nw->prob.ctx, u, nw->F);
    if (nw->ntrow) tie_forces(nw, u, nw->F);
    nw->st.t_residual += pp_wtime() - t0;
    /* gather the free residual, its norm and the worst entry */
    double nrm2 = 0, worst = -1, react2 = 0;
    int64_t wdof = -1;
    for (size_t k = 0; k < nd; ++k) {
      int32_t r = nw->dof[k];
      if (r < 0) {
        if (it == 0 && isfinite(nw->F[k])) react2 += nw->F[k] * nw->F[k];
        continue;
      }
      double v = nw->held[k / (size_t)dim] ? 0.0 : nw->F[k];
      nw->r[r] = v;
      if (!isfinite(v)) return dof_error(nw, PP_ERR_NUMERIC, r, "the residual is not finite");
      nrm2 += v * v;
      if (fabs(v) > worst) worst = fabs(v), wdof = r;
    }
    double nrm = sqrt(nrm2);
    if (it == 0) ref = fmax(fmax(nrm, fscale), sqrt(react2));
    if (nw->debug) fprintf(stderr, "newton: iteration %d residual %.6e (ref %.3e)\n", it, nrm, ref);
    nw->st.residual = nrm;
    nw->st.worst_dof = wdof;
    if (nrm <= nw->opts.rtol * ref + nw->opts.atol || nw->ndof == 0) {
      nw->st.iterations = it;
      return 0;
    }
    if (cap > 0 && it == cap) return 1;
    if (it == nw->opts.maxit)
      return dof_error(nw, PP_ERR_NUMERIC, wdof, "Newton did not converge (largest residual)");
    /* a tangent that depends on u is kept while it still converges fast (modified Newton:
     * the residual is exact, so the answer is the same), refreshed when it does not */
    if (nw->opts.refresh && nrm > REFRESH_CONTRACTION * prev) pp_newton_invalidate(nw);
    /* ... and when the kept tangent, though it contracts, has cost in iterations beyond a
     * solve's second what a factorisation costs (rent-or-buy, as for CG below: a tangent that
     * drifts slowly, as the undrained stiffening does when the step grows, would otherwise
     * be paid for in every later solve).  The new values go straight to a factorisation */
    if (nw->opts.refresh && it >= 2 && nw->factor_current) {
      const pp_chol_stats cs = pp_chol_get_stats(nw->chol);
      nw->kept_extra += cost_direct(&cs);
      if (nw->kept_extra >= cost_factorise(&cs)) {
        pp_newton_invalidate(nw);
        nw->pcg_extra = cost_factorise(&cs);
        nw->st.refreshes++;
      }
    }
    prev = nrm;
    /* inexact Newton: CG (if used) cuts the residual by PCG_ETA (only to a tenth of the
     * solve's goal when that asks less), not to round-off: the next iteration's exact
     * residual corrects the rest */
    const double goal = nw->opts.rtol * ref + nw->opts.atol;
    PP_CALL(linear_solve(nw, fmin(0.1, fmax(PCG_ETA, 0.1 * goal / nrm))));
    for (size_t k = 0; k < nd; ++k) {
      int32_t r = nw->dof[k];
      if (r >= 0 && !nw->held[k / (size_t)dim]) u[k] += nw->du[r];
    }
    nw->st.total_iterations++;
    nw->st.iterations = it + 1;
  }
}
