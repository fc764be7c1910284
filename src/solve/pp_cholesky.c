/*
 * pp_cholesky.c — sparse SPD solves on SuiteSparse CHOLMOD 3.0 (int flavour), the
 * deterministic symmetric product and preconditioned CG (see cholesky.h).
 *
 * Layout.  A pp_chol owns one cholmod_common, the factor L of the analysed pattern, the
 * CHOLMOD solve workspace (X, Y, E of cholmod_solve2, allocated by the first solve and reused
 * afterwards), an int32 copy of the row offsets (CHOLMOD's int flavour cannot read the int64
 * offsets of pp_csr) and the CG work vectors.  The caller's upper CSR is handed to CHOLMOD as
 * the CSC of the lower triangle (stype = -1, sorted, packed) by wrapping its column-index and
 * value arrays: nothing of size nnz is copied.
 *
 * Pattern identity.  cholmod_factorize trusts that the matrix has the analysed pattern.  We
 * check it for O(n + nnz/threads): the offsets are compared with the int32 copy exactly, the
 * column indices through a 64-bit hash (a sum of mixed (position, column) words, so an
 * integer OpenMP reduction gives the same value at any thread count).  A mismatch is
 * PP_ERR_INTERNAL: the caller must analyse again.
 *
 * Failure modes.  CHOLMOD_NOT_POSDEF → PP_ERR_NOT_SPD, with pp_chol_minor() the row of the
 * *caller's* numbering (L->Perm[L->minor]) at which the pivot was not positive; simplicial
 * factors are computed as LL' (Common->final_ll) so that negative pivots are caught there
 * too, not only zeros as LDL' would.  Fatal CHOLMOD statuses → PP_ERR_NOMEM (out of memory),
 * PP_ERR_OVERFLOW (too large), PP_ERR_INTERNAL (anything else), with CHOLMOD's own message
 * (captured by Common->error_handler into a thread-local buffer) in the pp error text.
 *
 * Determinism.  pp_csr_symv_upper cuts the rows into PP_SYMV_BLOCKS fixed blocks of about
 * equal nonzeros; each block writes its own rows of y and accumulates the transposed
 * (below-diagonal) products in a private scratch range, and the scratch is added to y in
 * block order.  CG dot products are fixed-block partial sums added in block order.  Neither
 * depends on the OpenMP thread count; the CHOLMOD solve depends only on OpenBLAS, the
 * single-precision one (pp_cholesky_single.c) on nothing but the factor.
 *
 * Single precision (pp_chol_set_single).  A supernodal factor is rounded to float in place
 * after each factorisation and solved by pp_cholesky_single.c instead of cholmod_solve2.
 *
 * Allocation.  analyse allocates everything the solve / pcg path needs (CG vectors, symv
 * scratch); the first cholmod_solve2 allocates X, Y, E, which later solves reuse.
 */
#define _POSIX_C_SOURCE 200809L
#include "periporo/cholesky.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <suitesparse/cholmod.h>

#include "periporo/error.h"
#include "pp_cholesky_internal.h"

/* OpenBLAS's extension (cblas.h declares it, but where cblas.h lives differs between its
 * pthread and OpenMP builds) */
void openblas_set_num_threads(int num_threads);

/* The int flavour of CHOLMOD reads pp_idx arrays in place only if they are the same type. */
_Static_assert(sizeof(int) == sizeof(pp_idx), "pp_idx must be CHOLMOD's int");

/* Below these sizes OpenMP costs more than it saves (cf. cholmod_nthreads' chunk).  They only
 * switch threads on or off: the block structure, hence the result, is the same either way. */
#define VEC_OMP_MIN 32768  /* vector length */
#define DOT_BLOCKS 8       /* fixed partial sums of the CG dot products */

struct pp_chol {
  cholmod_common cm;   /* CHOLMOD parameters, statistics and workspace */
  int started;         /* cholmod_start succeeded (cholmod_finish due) */
  const char *kept;    /* pp_chol_keep_order: the caller's ordering, else NULL */
  cholmod_factor *L;   /* symbolic + numeric factor of the analysed pattern, or NULL */
  cholmod_dense *X, *Y, *E; /* cholmod_solve2 solution and workspace, reused */
  int single;          /* pp_chol_set_single: round supernodal factors to float */
  double *swork;       /* its solve's scratch, allocated when the analysed factor is
                          supernodal and single: then a valid factor is a rounded one */
  double *pwork;       /* n: the permuted vector for it, when L->Perm is not the identity */
  int factored;        /* 1 when L holds a valid numeric factor */
  int64_t minor;       /* row (caller's order) of the last non-positive pivot, or -1 */
  int64_t n, nnz;      /* analysed order and upper nonzeros */
  int *p32;            /* n + 1 int32 offsets of the analysed pattern */
  uint64_t col_hash;   /* hash of the analysed column indices */
  double *r, *z, *p, *q; /* CG vectors, n each */
  int32_t *gs;         /* symv row groups of the analysed pattern (see pp_symv_groups) */
  int64_t ng;          /* their number */
  const pp_idx *gs_col; /* the column array last found to have the analysed pattern */
  double *scratch;     /* symv transposed-part scratch */
  size_t scratch_cap;  /* its capacity in doubles */
  pp_chol_stats st;
};

/* ------------------------------------------------------------------ small helpers */

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CHOLMOD's last message on this thread.  CHOLMOD calls the handler without a user pointer,
 * so the text cannot go into the pp_chol; thread-local keeps concurrent solvers apart. */
static _Thread_local char cholmod_msg[256];

static void error_handler(int status, const char *file, int line, const char *message) {
  snprintf(cholmod_msg, sizeof cholmod_msg, "status %d: %s (%s:%d)", status,
           message ? message : "?", file ? file : "?", line);
}

static const char *ordering_name(int ordering) {
  switch (ordering) {
    case CHOLMOD_NATURAL: return "natural";
    case CHOLMOD_GIVEN: return "given";
    case CHOLMOD_AMD: return "amd";
    case CHOLMOD_METIS: return "metis";
    case CHOLMOD_NESDIS: return "nesdis";
    case CHOLMOD_COLAMD: return "colamd";
    case CHOLMOD_POSTORDERED: return "postordered";
    default: return "unknown";
  }
}

/* Reset the status before a CHOLMOD call so that a stale warning is not read afterwards. */
static void cholmod_begin(pp_chol *c) {
  c->cm.status = CHOLMOD_OK;
  cholmod_msg[0] = '\0';
}

/* After a CHOLMOD call: a fatal status becomes a recorded pp error (warnings pass). */
static int cholmod_result(const pp_chol *c, const char *call) {
  const int s = c->cm.status;
  if (s >= CHOLMOD_OK) return 0;
  const int code = s == CHOLMOD_OUT_OF_MEMORY ? PP_ERR_NOMEM
                   : s == CHOLMOD_TOO_LARGE   ? PP_ERR_OVERFLOW
                                              : PP_ERR_INTERNAL;
  return pp_error_set(code, __FILE__, __LINE__, __func__, "CHOLMOD %s failed: %s", call,
                      cholmod_msg[0] ? cholmod_msg : "no message");
}

/* splitmix64 finaliser: a good 64-bit mix for the pattern hash. */
static uint64_t mix64(uint64_t v) {
  v += 0x9e3779b97f4a7c15ULL;
  v = (v ^ (v >> 30)) * 0xbf58476d1ce4e5b9ULL;
  v = (v ^ (v >> 27)) * 0x94d049bb133111ebULL;
  return v ^ (v >> 31);
}

/* Order-free hash of the column indices: Σ_k mix(k, col[k]) mod 2⁶⁴ (exact integer sum). */
static uint64_t pattern_hash(const pp_csr *a) {
  const int64_t nnz = a->nnz;
  const pp_idx *col = a->col;
  uint64_t h = 0;
#pragma omp parallel for default(none) shared(nnz, col) reduction(+ : h) schedule(static) \
    if (nnz > SYMV_OMP_MIN)
  for (int64_t k = 0; k < nnz; ++k) h += mix64(((uint64_t)k << 32) ^ (uint32_t)col[k]);
  return h;
}

/* Wrap an upper CSR as CHOLMOD's lower CSC (no copy; offsets from the int32 copy). */
static cholmod_sparse wrap_sparse(const pp_chol *c, const pp_csr *a) {
  cholmod_sparse s;
  memset(&s, 0, sizeof s); /* the unused fields, dtype included, are 0 = CHOLMOD_DOUBLE */
  s.nrow = (size_t)a->nrows;
  s.ncol = (size_t)a->ncols;
  s.nzmax = (size_t)a->nnz;
  s.p = c->p32;
  s.i = a->col;
  s.x = a->val;
  s.stype = -1; /* only the lower triangle (our upper CSR) is stored */
  s.itype = CHOLMOD_INT;
  s.xtype = a->val ? CHOLMOD_REAL : CHOLMOD_PATTERN;
  s.sorted = 1;
  s.packed = 1;
  return s;
}

/* Wrap a vector of length n as a CHOLMOD dense column (CHOLMOD only reads it). */
static cholmod_dense wrap_dense(const double *v, int64_t n) {
  cholmod_dense d;
  memset(&d, 0, sizeof d);
  d.nrow = (size_t)n;
  d.ncol = 1;
  d.nzmax = (size_t)n;
  d.d = (size_t)n;
  d.x = (void *)(uintptr_t)v; /* cholmod_dense has no const variant */
  d.xtype = CHOLMOD_REAL;
  return d;
}

static void free_factor(pp_chol *c) {
  if (!c->started) return;
  cholmod_free_factor(&c->L, &c->cm);
  cholmod_free_dense(&c->X, &c->cm);
  cholmod_free_dense(&c->Y, &c->cm);
  cholmod_free_dense(&c->E, &c->cm);
  free(c->swork);
  free(c->pwork);
  c->swork = c->pwork = NULL;
  c->factored = 0;
}

static void free_work(pp_chol *c) {
  free(c->p32);
  free(c->r);
  free(c->z);
  free(c->p);
  free(c->q);
  free(c->scratch);
  free(c->gs);
  c->p32 = NULL;
  c->gs = NULL;
  c->gs_col = NULL;
  c->ng = 0;
  c->r = c->z = c->p = c->q = c->scratch = NULL;
  c->scratch_cap = 0;
}

/* ------------------------------------------------------------------ life cycle */

void pp_chol_serial_blas(void) {
  if (!getenv("OPENBLAS_NUM_THREADS")) openblas_set_num_threads(1);
}

int pp_chol_create(pp_chol **out) {
  *out = NULL;
  pp_chol *c = calloc(1, sizeof *c);
  PP_CHECK(c, PP_ERR_NOMEM, "out of memory for the Cholesky solver");
  if (!cholmod_start(&c->cm)) {
    free(c);
    PP_CHECK(0, PP_ERR_INTERNAL, "cholmod_start failed");
  }
  c->started = 1;
  c->cm.error_handler = error_handler;
  c->cm.print = 0;       /* quiet: errors reach the caller through the pp error record */
  c->cm.final_ll = 1;    /* simplicial factors as LL', so negative pivots fail as well */
  c->cm.supernodal = CHOLMOD_AUTO;
  c->minor = -1;
  c->st.ordering = "none";
  *out = c;
  return 0;
}

void pp_chol_set_single(pp_chol *c, int on) { c->single = on ? 1 : 0; }

void pp_chol_keep_order(pp_chol *c, const char *name) {
  c->cm.nmethods = 1;
  c->cm.method[0].ordering = CHOLMOD_NATURAL;
  c->cm.postorder = 0; /* a postorder would make CHOLMOD permute (and copy) the matrix */
  c->kept = name ? name : "natural";
}

/* The symbolic analysis of a pattern alone: its order (perm, name) and the factor it leads
 * to (nonzeros, flops); any output may be NULL. */
static int analyse_pattern(const pp_csr *a, pp_idx *perm, const char **name, int64_t *lnz,
                           double *flops) {
  pp_chol *c = NULL;
  int rc = 0;
  PP_CALL(pp_chol_create(&c));
  c->cm.supernodal = CHOLMOD_SIMPLICIAL; /* the order and the counts are all we need */
  PP_TRY(rc, pp_chol_analyse(c, a));
  const int *lp = c->L->Perm;
  for (pp_idx k = 0; perm && k < a->nrows; ++k) perm[k] = lp ? lp[k] : k;
  if (name) *name = c->st.ordering;
  if (lnz) *lnz = c->st.nnz_factor;
  if (flops) *flops = c->st.flops_factor;
fail:
  pp_chol_destroy(&c);
  return rc;
}

int pp_chol_fill_order(const pp_csr *a, pp_idx *perm, const char **name) {
  return analyse_pattern(a, perm, name, NULL, NULL);
}

int pp_chol_predict(const pp_csr *a, int64_t *nnz_factor, double *flops) {
  return analyse_pattern(a, NULL, NULL, nnz_factor, flops);
}

void pp_chol_destroy(pp_chol **pc) {
  if (!pc || !*pc) return;
  pp_chol *c = *pc;
  free_factor(c);
  free_work(c);
  if (c->started) cholmod_finish(&c->cm);
  free(c);
  *pc = NULL;
}

int64_t pp_chol_minor(const pp_chol *c) { return c ? c->minor : -1; }

pp_chol_stats pp_chol_get_stats(const pp_chol *c) { return c->st; }

/* ------------------------------------------------------------------ analyse */

/*
 * The analysis is CHOLMOD's default strategy (Common->nmethods = 0): AMD, and METIS as well
 * when AMD's fill is poor (fl/lnz ≥ 500 and lnz/nnz(A) ≥ 5), keeping the better; then the
 * supernodal/simplicial choice by flops per nonzero of L (supernodal_switch = 40).
 */
int pp_chol_analyse(pp_chol *c, const pp_csr *a) {
  const double t0 = now();
  int rc = 0;
  /* check inputs: square, valid CSR, upper triangle, sizes fit CHOLMOD's int flavour */
  PP_CHECK(a->nrows == a->ncols, PP_ERR_INTERNAL, "Cholesky of a %d x %d matrix", a->nrows,
           a->ncols);
  PP_CHECK(a->nnz <= INT32_MAX, PP_ERR_OVERFLOW,
           "matrix has %lld nonzeros, more than the int CHOLMOD flavour holds (%d)",
           (long long)a->nnz, INT32_MAX);
  PP_CALL(pp_csr_check(a, true));
  for (pp_idx r = 0; r < a->nrows; ++r)
    PP_CHECK(a->col[a->ptr[r]] == r, PP_ERR_INTERNAL,
             "row %d has an entry below the diagonal: not an upper triangle", r);

  /* forget the previous pattern, then size everything the solve path needs */
  free_factor(c);
  free_work(c);
  c->n = a->nrows;
  c->nnz = a->nnz;
  c->minor = -1;
  const size_t n = (size_t)a->nrows, n1 = n ? n : 1;
  PP_TRY(rc, pp_alloc_raw(n + 1, sizeof *c->p32, (void **)&c->p32, "CHOLMOD offsets"));
  for (size_t r = 0; r <= n; ++r) c->p32[r] = (int)a->ptr[r];
  c->col_hash = pattern_hash(a);
  PP_TRY(rc, pp_alloc(n1, sizeof *c->r, (void **)&c->r, "CG residual"));
  PP_TRY(rc, pp_alloc(n1, sizeof *c->z, (void **)&c->z, "CG preconditioned residual"));
  PP_TRY(rc, pp_alloc(n1, sizeof *c->p, (void **)&c->p, "CG direction"));
  PP_TRY(rc, pp_alloc(n1, sizeof *c->q, (void **)&c->q, "CG product"));
  PP_TRY(rc, pp_symv_groups(a, &c->gs, &c->ng));
  c->st.grouped_rows = a->nrows - c->ng + pp_symv_grouped_count(c->gs, c->ng);
  if (a->val) {
    pp_symv_plan pl;
    PP_TRY(rc, pp_symv_plan_make(a, c->gs, c->ng, &pl));
    c->scratch_cap = pl.off[PP_SYMV_BLOCKS] ? pl.off[PP_SYMV_BLOCKS] : 1;
    PP_TRY(rc, pp_alloc_raw(c->scratch_cap, sizeof *c->scratch, (void **)&c->scratch,
                            "symmetric product scratch"));
  }

  /* symbolic analysis: ordering, elimination tree, supernodes */
  cholmod_sparse s = wrap_sparse(c, a);
  s.xtype = CHOLMOD_PATTERN; /* the values play no part in the analysis */
  cholmod_begin(c);
  c->L = cholmod_analyze(&s, &c->cm);
  PP_TRY(rc, cholmod_result(c, "analyze"));
  if (!c->L) PP_FAIL(rc, PP_ERR_INTERNAL, "cholmod_analyze returned no factor");
  if (c->single && c->L->is_super) {
    PP_TRY(rc, pp_alloc_raw(pp_chol_single_work(c->L), sizeof *c->swork, (void **)&c->swork,
                            "single-precision solve scratch"));
    const int *perm = c->L->Perm;
    int ident = 1;
    for (int64_t k = 0; perm && k < c->n && ident; ++k) ident = perm[k] == k;
    if (!ident)
      PP_TRY(rc, pp_alloc_raw(n1, sizeof *c->pwork, (void **)&c->pwork, "permuted vector"));
  }

  /* statistics of the chosen ordering */
  const int sel = c->cm.selected;
  const int ord = sel >= 0 && sel < CHOLMOD_MAXMETHODS + 1 ? c->cm.method[sel].ordering
                                                          : c->L->ordering;
  c->st.n = a->nrows;
  c->st.nnz_matrix = a->nnz;
  c->st.nnz_factor = (int64_t)c->cm.lnz;
  c->st.flops_factor = c->cm.fl;
  c->st.supernodal = c->L->is_super ? 1 : 0;
  c->st.single = c->swork != NULL;
  c->st.ordering = c->kept ? c->kept : ordering_name(ord);
  c->st.analyses++;
  c->st.t_analyse += now() - t0;
  return 0;
fail:
  free_factor(c);
  free_work(c);
  c->n = c->nnz = 0;
  c->st.t_analyse += now() - t0;
  return rc;
}

/* ------------------------------------------------------------------ factorise */

/* The analysed pattern's row groups for a product with `a`, or NULL (rows one by one).
 * The offsets are compared on every call (O(n)); the columns by hash (O(nnz), a third of a
 * product) only the first time a column array is seen: it is remembered, so CG on the same
 * matrix (the mechanics tangent, whose pattern is fixed) does not pay for it again.
 * Contract (cholesky.h): a matrix's column indices are not rewritten in place between
 * calls. */
static const int32_t *groups_for(pp_chol *c, const pp_csr *a) {
  if (!c->gs || !c->p32 || a->nrows != c->n || a->ncols != c->n || a->nnz != c->nnz)
    return NULL;
  for (int64_t r = 0; r <= c->n; ++r)
    if (a->ptr[r] != c->p32[r]) return NULL;
  if (a->col != c->gs_col && pattern_hash(a) == c->col_hash) c->gs_col = a->col;
  return a->col == c->gs_col ? c->gs : NULL;
}

static int same_pattern(const pp_chol *c, const pp_csr *a) {
  PP_CHECK(c->L && c->p32, PP_ERR_INTERNAL, "Cholesky factorisation before analysis");
  PP_CHECK(a->nrows == c->n && a->ncols == c->n && a->nnz == c->nnz, PP_ERR_INTERNAL,
           "matrix %d x %d with %lld nonzeros, but the analysed pattern is %lld x %lld with "
           "%lld: analyse again",
           a->nrows, a->ncols, (long long)a->nnz, (long long)c->n, (long long)c->n,
           (long long)c->nnz);
  const int64_t n = c->n;
  const int *p32 = c->p32;
  const int64_t *ptr = a->ptr;
  int64_t bad = n;
#pragma omp parallel for default(none) shared(n, p32, ptr) reduction(min : bad) \
    schedule(static) if (n > VEC_OMP_MIN)
  for (int64_t r = 0; r <= n; ++r)
    if (ptr[r] != p32[r] && r < bad) bad = r;
  PP_CHECK(bad == n && ptr[n] == p32[n], PP_ERR_INTERNAL,
           "row %lld differs from the analysed pattern: analyse again", (long long)bad);
  PP_CHECK(pattern_hash(a) == c->col_hash, PP_ERR_INTERNAL,
           "column indices differ from the analysed pattern: analyse again");
  return 0;
}

/* Numeric factorisation into the analysed L.  After a failure L holds a partial factor, so
 * `factored` stays 0 and solve / pcg refuse until a factorisation succeeds. */
int pp_chol_factorise(pp_chol *c, const pp_csr *a) {
  const double t0 = now();
  int rc = 0;
  PP_TRY(rc, same_pattern(c, a));
  if (!a->val) PP_FAIL(rc, PP_ERR_INTERNAL, "Cholesky factorisation of a pattern without values");
  c->factored = 0;
  c->minor = -1;

  /* numeric factorisation in place of the previous one */
  cholmod_sparse s = wrap_sparse(c, a);
  cholmod_begin(c);
  cholmod_factorize(&s, c->L, &c->cm);
  if (c->cm.status == CHOLMOD_NOT_POSDEF) {
    /* L->minor is a column of the permuted matrix: name the row in the caller's order */
    const int64_t k = (int64_t)c->L->minor;
    const int *perm = c->L->Perm;
    c->minor = k < c->n ? (perm ? perm[k] : k) : -1;
    PP_FAIL(rc, PP_ERR_NOT_SPD,
            "matrix is not positive definite: non-positive pivot at row %lld (pivot %lld of "
            "%lld in elimination order)",
            (long long)c->minor, (long long)k, (long long)c->n);
  }
  PP_TRY(rc, cholmod_result(c, "factorize"));
  if (c->swork) pp_chol_single_round(c->L);
  c->factored = 1;
  c->st.factorisations++;
  c->st.t_factorise += now() - t0;
  return 0;
fail:
  c->st.t_factorise += now() - t0;
  return rc;
}

/* ------------------------------------------------------------------ solve */

/* x = P' L' \ (L \ (P b)) through cholmod_solve2, whose X, Y, E handles live in the pp_chol:
 * the first call allocates them, later calls of the same order only reuse them. */
int pp_chol_solve(pp_chol *c, const double *b, double *x) {
  const double t0 = now();
  int rc = 0;
  if (!c->factored) PP_FAIL(rc, PP_ERR_INTERNAL, "Cholesky solve without a valid factor");
  if (b == x) PP_FAIL(rc, PP_ERR_INTERNAL, "Cholesky solve: b and x alias");
  if (c->n == 0) goto done;
  if (c->swork) { /* factored, so rounded */
    const int *perm = c->L->Perm;
    if (c->pwork) {
      for (int64_t k = 0; k < c->n; ++k) c->pwork[k] = b[perm[k]];
      pp_chol_single_solve(c->L, c->pwork, c->swork);
      for (int64_t k = 0; k < c->n; ++k) x[perm[k]] = c->pwork[k];
    } else {
      memcpy(x, b, (size_t)c->n * sizeof *x);
      pp_chol_single_solve(c->L, x, c->swork);
    }
    goto done;
  }
  cholmod_dense B = wrap_dense(b, c->n);
  cholmod_begin(c);
  /* X, Y, E are allocated on the first call and reused while their sizes hold */
  if (!cholmod_solve2(CHOLMOD_A, c->L, &B, NULL, &c->X, NULL, &c->Y, &c->E, &c->cm) &&
      c->cm.status >= CHOLMOD_OK)
    PP_FAIL(rc, PP_ERR_INTERNAL, "cholmod_solve2 failed without a status");
  PP_TRY(rc, cholmod_result(c, "solve2"));
  memcpy(x, c->X->x, (size_t)c->n * sizeof *x);
done:
  c->st.solves++;
  c->st.t_solve += now() - t0;
  return 0;
fail:
  c->st.t_solve += now() - t0;
  return rc;
}

/* ------------------------------------------------------------------ CG kernels */

/* Block b of DOT_BLOCKS covers [n b / B, n (b+1) / B). */
static int64_t blk(int64_t n, int b) { return n / DOT_BLOCKS * b + n % DOT_BLOCKS * b / DOT_BLOCKS; }

/* u·v as fixed-block partial sums added in block order (thread-count independent). */
static double dot(int64_t n, const double *u, const double *v) {
  double part[DOT_BLOCKS];
#pragma omp parallel for default(none) shared(n, u, v, part) schedule(static) \
    if (n > VEC_OMP_MIN)
  for (int b = 0; b < DOT_BLOCKS; ++b) {
    double s = 0;
    for (int64_t i = blk(n, b); i < blk(n, b + 1); ++i) s += u[i] * v[i];
    part[b] = s;
  }
  double s = 0;
  for (int b = 0; b < DOT_BLOCKS; ++b) s += part[b];
  return s;
}

/* x += α p, r -= α q, and return r·r (fused, same fixed blocks as dot). */
static double update_xr(int64_t n, double alpha, const double *p, const double *q, double *x,
                        double *r) {
  double part[DOT_BLOCKS];
#pragma omp parallel for default(none) shared(n, alpha, p, q, x, r, part) schedule(static) \
    if (n > VEC_OMP_MIN)
  for (int b = 0; b < DOT_BLOCKS; ++b) {
    double s = 0;
    for (int64_t i = blk(n, b); i < blk(n, b + 1); ++i) {
      x[i] += alpha * p[i];
      r[i] -= alpha * q[i];
      s += r[i] * r[i];
    }
    part[b] = s;
  }
  double s = 0;
  for (int b = 0; b < DOT_BLOCKS; ++b) s += part[b];
  return s;
}

/* p = z + β p */
static void update_p(int64_t n, double beta, const double *z, double *p) {
#pragma omp parallel for default(none) shared(n, beta, z, p) schedule(static) \
    if (n > VEC_OMP_MIN)
  for (int64_t i = 0; i < n; ++i) p[i] = z[i] + beta * p[i];
}

/* r = b − A x with the solver's scratch; returns ‖r‖₂. */
static double residual(pp_chol *c, const pp_csr *a, const pp_symv_plan *pl, const double *b,
                       const double *x, double *r) {
  const int64_t n = c->n;
  pp_symv_run(a, pl, x, r, c->scratch);
#pragma omp parallel for default(none) shared(n, b, r) schedule(static) if (n > VEC_OMP_MIN)
  for (int64_t i = 0; i < n; ++i) r[i] = b[i] - r[i];
  return sqrt(dot(n, r, r));
}

/* ------------------------------------------------------------------ PCG */

/*
 * Preconditioned conjugate gradients (Saad, Iterative Methods for Sparse Linear Systems,
 * 2nd ed., 2003, Algorithm 9.1), M = L Lᵀ of a possibly older matrix of the same order:
 *     r = b − A x,  z = M⁻¹ r,  p = z
 *     repeat:  α = (r·z) / (p·A p),  x += α p,  r −= α A p
 *              stop if ‖r‖ ≤ rtol ‖b‖
 *              z = M⁻¹ r,  β = (r·z)_new / (r·z)_old,  p = z + β p
 * Cost per iteration: one product, one CHOLMOD solve, three dots, three vector updates.
 * Breakdown (p·Ap ≤ 0, r·z ≤ 0, or NaN) means A or M is not positive definite: there is no
 * sensible continuation, so it is an error, as is reaching maxit.
 * The recursive residual r drifts from b − A x by rounding; convergence is declared on the
 * true residual, recomputed when the recursive one passes the test (and CG restarted from it
 * if it does not, which costs one extra product).
 */

int pp_chol_pcg(pp_chol *c, const pp_csr *a, const double *b, double *x, double rtol, int maxit,
                int *iters, double *relres) {
  const double t0 = now();
  int rc = 0, it = 0;
  double rel = NAN;
  const int64_t n = c->n;
  pp_symv_plan pl;

  /* check inputs; the scratch grows only if `a` needs more than the analysed pattern */
  if (!c->factored) PP_FAIL(rc, PP_ERR_INTERNAL, "PCG without a valid factor");
  if (a->nrows != n || a->ncols != n)
    PP_FAIL(rc, PP_ERR_INTERNAL, "PCG on a %d x %d matrix with a factor of order %lld",
            a->nrows, a->ncols, (long long)n);
  /* the analysed pattern's row groups, if `a` has that pattern */
  PP_TRY(rc, pp_symv_plan_make(a, groups_for(c, a), c->ng, &pl));
  if (pl.off[PP_SYMV_BLOCKS] > c->scratch_cap) {
    free(c->scratch);
    c->scratch = NULL;
    c->scratch_cap = 0;
    PP_TRY(rc, pp_alloc_raw(pl.off[PP_SYMV_BLOCKS], sizeof *c->scratch, (void **)&c->scratch,
                            "symmetric product scratch"));
    c->scratch_cap = pl.off[PP_SYMV_BLOCKS];
  }
  double *r = c->r, *z = c->z, *p = c->p, *q = c->q;

  /* r = b − A x; stop at once if x already solves the system (or b = 0 → x = 0) */
  const double bnorm = sqrt(dot(n, b, b));
  if (bnorm == 0) {
    memset(x, 0, (size_t)n * sizeof *x);
    rel = 0;
    goto done;
  }
  const double tol = rtol * bnorm;
  /* from x = 0 (how the Newton solver starts each solve) r = b, without a product */
  int64_t nz = 0;
  while (nz < n && x[nz] == 0) ++nz;
  double rnorm = bnorm;
  if (nz < n) rnorm = residual(c, a, &pl, b, x, r);
  else memcpy(r, b, (size_t)n * sizeof *r);
  if (!isfinite(rnorm)) PP_FAIL(rc, PP_ERR_NUMERIC, "PCG: initial residual is not finite");

  /* Outer loop: restart from the true residual whenever the recursively updated one says
   * converged but the true one does not (rounding drift); each pass is plain PCG. */
  while (rnorm > tol && it < maxit) {
    PP_TRY(rc, pp_chol_solve(c, r, z));
    double rz = dot(n, r, z);
    memcpy(p, z, (size_t)n * sizeof *p);
    while (it < maxit) {
      /* breakdown tests: M must be SPD (r·z > 0) and A as well (p·Ap > 0) */
      if (!(rz > 0))
        PP_FAIL(rc, PP_ERR_NUMERIC,
                "PCG breakdown at iteration %d: r·M⁻¹r = %g (preconditioner not positive "
                "definite?)", it, rz);
      pp_symv_run(a, &pl, p, q, c->scratch);
      const double pq = dot(n, p, q);
      if (!(pq > 0) || !isfinite(pq))
        PP_FAIL(rc, PP_ERR_NUMERIC,
                "PCG breakdown at iteration %d: p·Ap = %g (matrix not positive definite?)", it,
                pq);
      const double alpha = rz / pq;
      const double rr = update_xr(n, alpha, p, q, x, r);
      ++it;
      if (!isfinite(rr)) PP_FAIL(rc, PP_ERR_NUMERIC, "PCG: residual not finite at iteration %d", it);
      if (sqrt(rr) <= tol) break;
      PP_TRY(rc, pp_chol_solve(c, r, z));
      const double rz_new = dot(n, r, z);
      update_p(n, rz_new / rz, z, p);
      rz = rz_new;
    }
    rnorm = residual(c, a, &pl, b, x, r); /* the true residual decides */
  }
  rel = rnorm / bnorm;
  if (rnorm > tol)
    PP_FAIL(rc, PP_ERR_NUMERIC,
            "PCG did not converge in %d iterations: relative residual %.3g > %.3g", maxit, rel,
            rtol);
done:
  if (iters) *iters = it;
  if (relres) *relres = rel;
  c->st.pcg_calls++;
  c->st.pcg_iterations += it;
  c->st.t_pcg += now() - t0;
  return 0;
fail:
  if (iters) *iters = it;
  if (relres) *relres = rel;
  c->st.pcg_calls++;
  c->st.pcg_iterations += it;
  c->st.t_pcg += now() - t0;
  return rc;
}
