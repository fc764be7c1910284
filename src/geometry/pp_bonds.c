/*
 * pp_bonds.c — neighbour search over the cell list and the bond CSR (see bonds.h).
 *
 * Phases of pp_bonds_build:
 *   1. split the cells into one contiguous run per thread, balanced by point count;
 *   2. search: each thread walks its cells; for every cell it gathers the 3^d neighbour
 *      cells' point ranges (contiguous, because points are stored in cell order), sorts them
 *      by start so partners come out ascending, and tests every candidate with a branch-free
 *      append into a thread buffer (partner, length class or length); bonds of points near a
 *      pre-crack are then filtered by the exact cut test;
 *   3. exclusive scan of the row counts, then each thread copies its buffer to its offset;
 *   4. mirrors: thread t owns rows [s_t, e_t); for a pair i < j the reverse slot in row j
 *      is the next unassigned "lower" slot of row j, because row j lists its lower partners
 *      ascending and thread t meets them in ascending i.  Each thread starts its cursor of
 *      row j at the number of partners of j below s_t (a binary search per row), so the
 *      assignment is the serial one at any thread count.
 *
 * Tolerance: a candidate is a partner when |ξ|² ≤ R² (1 + 1e-10), so lattice ties at exactly
 * R (e.g. R = 3Δ) are included whatever the round-off of the positions.
 *
 * Cost (3D, R = 3.05Δ): about 27 × 28 = 760 candidates per point for 122 partners.
 */
#include "periporo/bonds.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "periporo/error.h"

#define R2_TOL 1e-10   /* relative tolerance on R² */
#define CUT_TOL 1e-12  /* parametric tolerance of the crack tests */

double pp_bonds_radius(double horizon, double spacing, pp_partial_volume partial) {
  return partial == PP_PARTIAL_LINEAR ? horizon + 0.5 * spacing : horizon;
}

/* Partial-volume factor β of a bond of length x. */
static double vfrac_of(double x, double horizon, double spacing, pp_partial_volume partial) {
  if (partial != PP_PARTIAL_LINEAR) return 1.0;
  if (x <= horizon - 0.5 * spacing) return 1.0;
  double f = (horizon + 0.5 * spacing - x) / spacing;
  return f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
}

/* ------------------------------------------------------------------ pre-crack geometry */

static double orient2(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

int pp_crack_cuts(const pp_crack *c, const double *p, const double *q) {
  if (c->dim == 2) {
    double o1 = orient2(c->a, c->b, p), o2 = orient2(c->a, c->b, q);
    double o3 = orient2(p, q, c->a), o4 = orient2(p, q, c->b);
    if (o1 == 0.0 && o2 == 0.0) return 0; /* bond along the crack line: it crosses nothing */
    return o1 * o2 <= 0.0 && o3 * o4 <= 0.0;
  }
  const double *o = c->a, *e1 = c->b, *e2 = c->c;
  double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
  double sp = 0, sq = 0;
  for (int d = 0; d < 3; ++d) {
    sp += nrm[d] * (p[d] - o[d]);
    sq += nrm[d] * (q[d] - o[d]);
  }
  if ((sp > 0 && sq > 0) || (sp < 0 && sq < 0)) return 0;
  if (sp == 0 && sq == 0) return 0; /* bond in the crack plane */
  double t = sp / (sp - sq);
  double w[3], g11 = 0, g12 = 0, g22 = 0, r1 = 0, r2 = 0;
  for (int d = 0; d < 3; ++d) {
    w[d] = p[d] + t * (q[d] - p[d]) - o[d];
    g11 += e1[d] * e1[d];
    g12 += e1[d] * e2[d];
    g22 += e2[d] * e2[d];
    r1 += w[d] * e1[d];
    r2 += w[d] * e2[d];
  }
  double det = g11 * g22 - g12 * g12;
  if (det <= 0) return 0;
  double al = (r1 * g22 - r2 * g12) / det, be = (r2 * g11 - r1 * g12) / det;
  return al >= -CUT_TOL && al <= 1 + CUT_TOL && be >= -CUT_TOL && be <= 1 + CUT_TOL;
}

double pp_crack_distance(const pp_crack *c, const double *x) {
  if (c->dim == 2) { /* segment a→b */
    double d[2] = {c->b[0] - c->a[0], c->b[1] - c->a[1]}, w[2] = {x[0] - c->a[0], x[1] - c->a[1]};
    double l2 = d[0] * d[0] + d[1] * d[1], t = l2 > 0 ? (w[0] * d[0] + w[1] * d[1]) / l2 : 0.0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double ex = w[0] - t * d[0], ey = w[1] - t * d[1];
    return sqrt(ex * ex + ey * ey);
  }
  /* rectangle (parallelogram) o + α e1 + β e2, α, β ∈ [0, 1]: project, clamp */
  const double *o = c->a, *e1 = c->b, *e2 = c->c;
  double w[3], g11 = 0, g12 = 0, g22 = 0, r1 = 0, r2 = 0;
  for (int d = 0; d < 3; ++d) {
    w[d] = x[d] - o[d];
    g11 += e1[d] * e1[d], g12 += e1[d] * e2[d], g22 += e2[d] * e2[d];
    r1 += w[d] * e1[d], r2 += w[d] * e2[d];
  }
  double det = g11 * g22 - g12 * g12;
  double al = det > 0 ? (r1 * g22 - r2 * g12) / det : 0, be = det > 0 ? (r2 * g11 - r1 * g12) / det : 0;
  al = al < 0 ? 0 : (al > 1 ? 1 : al);
  be = be < 0 ? 0 : (be > 1 ? 1 : be);
  double e = 0;
  for (int d = 0; d < 3; ++d) {
    double v = w[d] - al * e1[d] - be * e2[d];
    e += v * v;
  }
  return sqrt(e);
}

/* Is point x within distance r of the crack's bounding box (a cheap, conservative filter)? */
static int near_crack(const pp_crack *c, const double *x, double r) {
  for (int d = 0; d < c->dim; ++d) {
    double lo, hi;
    if (c->dim == 2) {
      lo = fmin(c->a[d], c->b[d]);
      hi = fmax(c->a[d], c->b[d]);
    } else {
      double v[4] = {c->a[d], c->a[d] + c->b[d], c->a[d] + c->c[d], c->a[d] + c->b[d] + c->c[d]};
      lo = fmin(fmin(v[0], v[1]), fmin(v[2], v[3]));
      hi = fmax(fmax(v[0], v[1]), fmax(v[2], v[3]));
    }
    if (x[d] < lo - r || x[d] > hi + r) return 0;
  }
  return 1;
}

static int cut_by_any(const pp_crack *cracks, int ncracks, const pp_points *p, pp_idx i, pp_idx j) {
  pp_idx a = i < j ? i : j, b = i < j ? j : i; /* ordered, so the test is symmetric */
  double pa[3] = {p->x[0][a], p->x[1][a], p->dim == 3 ? p->x[2][a] : 0};
  double pb[3] = {p->x[0][b], p->x[1][b], p->dim == 3 ? p->x[2][b] : 0};
  for (int c = 0; c < ncracks; ++c)
    if (pp_crack_cuts(&cracks[c], pa, pb)) return 1;
  return 0;
}

/* ------------------------------------------------------------------ allocation */

void pp_bonds_destroy(pp_bonds **pb) {
  if (!pb || !*pb) return;
  pp_bonds *b = *pb;
  free(b->ptr);
  free(b->j);
  free(b->mirror);
  free(b->cls);
  free(b->len);
  free(b->vfrac);
  free(b->vol_all);
  free(b);
  *pb = NULL;
}

static int bonds_new(const pp_points *p, double horizon, pp_partial_volume partial, pp_bonds **out) {
  pp_bonds *b = calloc(1, sizeof *b);
  PP_CHECK(b != NULL, PP_ERR_NOMEM, "out of memory for the bonds");
  b->dim = p->dim;
  b->n = p->n;
  b->horizon = horizon;
  b->spacing = p->spacing;
  b->partial = partial;
  b->radius = pp_bonds_radius(horizon, p->spacing, partial);
  int rc = pp_alloc((size_t)p->n + 1, sizeof(int64_t), (void **)&b->ptr, "bond offsets");
  if (rc == 0) rc = pp_alloc((size_t)p->cap + 1, sizeof(double), (void **)&b->vol_all, "family volumes");
  if (rc < 0) {
    pp_bonds_destroy(&b);
    return pp_error_trace(rc, __FILE__, __LINE__, __func__);
  }
  /* lattice length classes: k = |ξ|²/Δ² */
  for (int k = 0; k < PP_MAX_CLASS; ++k) {
    b->cls_len[k] = p->spacing * sqrt((double)k);
    b->cls_vfrac[k] = vfrac_of(b->cls_len[k], horizon, p->spacing, partial);
  }
  *out = b;
  return 0;
}

/* ------------------------------------------------------------------ search */

/* A thread's output: its own growable buffers (non-lattice clouds), or a fixed window of
 * the final arrays (lattice clouds: `fixed`, sized by the exact per-row bound). */
typedef struct {
  pp_idx *j;
  uint8_t *c;
  float *l;
  size_t n, cap;
  size_t row_bound; /* fixed windows: most partners a row can have */
  int fixed;
  int64_t ncut;
  int err;
} tbuf;

static int tbuf_reserve(tbuf *t, size_t need, int lattice) {
  if (t->fixed) return t->n + t->row_bound + 1 <= t->cap ? 0 : -1;
  if (need <= t->cap) return 0;
  size_t cap = t->cap ? t->cap : 1024;
  while (cap < need) cap *= 2;
  pp_idx *j = realloc(t->j, cap * sizeof *j);
  if (!j) return -1;
  t->j = j;
  if (lattice) {
    uint8_t *c = realloc(t->c, cap);
    if (!c) return -1;
    t->c = c;
  } else {
    float *l = realloc(t->l, cap * sizeof *l);
    if (!l) return -1;
    t->l = l;
  }
  t->cap = cap;
  return 0;
}

typedef struct {
  int64_t s, e;
} range;

static int cmp_range(const void *a, const void *b) {
  const range *x = a, *y = b;
  return (x->s > y->s) - (x->s < y->s);
}

/* Search the partners of every point of cells [r0, r1) (by rank) into t; counts into cnt. */
static void search_cells(const pp_points *p, const pp_cells *cl, int64_t r0, int64_t r1,
                         double horizon, double radius, pp_partial_volume partial, double inv_h2,
                         int lattice, const pp_crack *cracks, int ncracks, int64_t *cnt,
                         double *cutvol, tbuf *t) {
  const int dim = p->dim;
  const double R2 = radius * radius * (1.0 + R2_TOL);
  const double *X = p->x[0], *Y = p->x[1], *Z = dim == 3 ? p->x[2] : NULL;
  const int64_t nc0 = cl->nc[0], nc1 = cl->nc[1], nc2 = cl->nc[2];
  range rg[27];
  for (int64_t r = r0; r < r1 && !t->err; ++r) {
    int64_t cs = cl->start[r], ce = cl->start[r + 1];
    if (cs == ce) continue;
    int64_t id = cl->cell_of_rank[r];
    int64_t ix = id % nc0, iy = (id / nc0) % nc1, iz = id / (nc0 * nc1);
    int nr = 0;
    size_t span = 0;
    for (int64_t dz = (dim == 3 ? -1 : 0); dz <= (dim == 3 ? 1 : 0); ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          int64_t jx = ix + dx, jy = iy + dy, jz = iz + dz;
          if (jx < 0 || jy < 0 || jz < 0 || jx >= nc0 || jy >= nc1 || jz >= nc2) continue;
          int32_t rr = cl->rank[jx + nc0 * (jy + nc1 * jz)];
          if (cl->start[rr] == cl->start[rr + 1]) continue;
          rg[nr].s = cl->start[rr];
          rg[nr].e = cl->start[rr + 1];
          span += (size_t)(rg[nr].e - rg[nr].s);
          ++nr;
        }
    qsort(rg, (size_t)nr, sizeof(range), cmp_range);
    for (int64_t i = cs; i < ce; ++i) {
      if (tbuf_reserve(t, t->n + span, lattice)) {
        t->err = t->fixed ? PP_ERR_INTERNAL : PP_ERR_NOMEM;
        return;
      }
      const double xi = X[i], yi = Y[i], zi = Z ? Z[i] : 0.0;
      size_t k = t->n;
      pp_idx *jb = t->j;
      for (int q = 0; q < nr; ++q) {
        const int64_t s = rg[q].s, e = rg[q].e;
        if (Z) {
          for (int64_t j = s; j < e; ++j) {
            double ax = X[j] - xi, ay = Y[j] - yi, az = Z[j] - zi;
            double r2 = ax * ax + ay * ay + az * az;
            jb[k] = (pp_idx)j;
            k += (size_t)((r2 <= R2) & (j != i));
          }
        } else {
          for (int64_t j = s; j < e; ++j) {
            double ax = X[j] - xi, ay = Y[j] - yi;
            double r2 = ax * ax + ay * ay;
            jb[k] = (pp_idx)j;
            k += (size_t)((r2 <= R2) & (j != i));
          }
        }
      }
      /* lengths of the accepted partners, pre-crack filter (rare: near cracks only) */
      int near = 0;
      if (ncracks) {
        double pos[3] = {xi, yi, zi};
        for (int c = 0; c < ncracks && !near; ++c) near = near_crack(&cracks[c], pos, radius);
      }
      size_t w = t->n;
      for (size_t a = t->n; a < k; ++a) {
        pp_idx j = jb[a];
        double ax = X[j] - xi, ay = Y[j] - yi, az = Z ? Z[j] - zi : 0.0;
        double r2 = ax * ax + ay * ay + az * az;
        if (near && cut_by_any(cracks, ncracks, p, (pp_idx)i, j)) {
          t->ncut++;
          cutvol[i] += vfrac_of(sqrt(r2), horizon, p->spacing, partial) * p->vol[j];
          continue;
        }
        jb[w] = j;
        if (lattice) t->c[w] = (uint8_t)(int)(r2 * inv_h2 + 0.5);
        else t->l[w] = (float)sqrt(r2);
        ++w;
      }
      cnt[i] = (int64_t)(w - t->n);
      t->n = w;
    }
  }
}

/* Per point: β V_j over the formed bonds, added to the cut volume already in vol_all. */
static void family_volumes(pp_bonds *b, const pp_points *p) {
  const pp_idx n = p->n;
#pragma omp parallel for default(none) shared(b, p, n) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double v = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) v += pp_bond_vfrac(b, k) * p->vol[b->j[k]];
    b->vol_all[i] += v;
  }
}

/* Mirrors by per-thread cursors (see the file header). */
static int build_mirrors(pp_bonds *b, int nthreads) {
  const pp_idx n = b->n;
  int32_t **cur = calloc((size_t)nthreads, sizeof *cur);
  PP_CHECK(cur != NULL, PP_ERR_NOMEM, "out of memory for mirror cursors");
  int err = 0;
#pragma omp parallel num_threads(nthreads) default(none) shared(b, cur, n, nthreads, err)
  {
#ifdef _OPENMP
    int t = omp_get_thread_num();
#else
    int t = 0;
#endif
    pp_idx s = (pp_idx)((int64_t)n * t / nthreads), e = (pp_idx)((int64_t)n * (t + 1) / nthreads);
    int32_t *c = malloc(((size_t)n + 1) * sizeof *c);
    cur[t] = c;
    if (!c) {
#pragma omp atomic write
      err = 1;
    } else {
      /* cursor of row j: number of partners of j below s */
      for (pp_idx j = s; j < n; ++j) {
        int64_t lo = b->ptr[j], hi = b->ptr[j + 1];
        while (lo < hi) {
          int64_t mid = lo + (hi - lo) / 2;
          if (b->j[mid] < s) lo = mid + 1;
          else hi = mid;
        }
        c[j] = (int32_t)(lo - b->ptr[j]);
      }
      for (pp_idx i = s; i < e; ++i)
        for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
          pp_idx j = b->j[k];
          if (j <= i) continue;
          int64_t slot = b->ptr[j] + c[j]++;
          b->mirror[k] = (int32_t)slot;
          b->mirror[slot] = (int32_t)k;
        }
    }
  }
  for (int t = 0; t < nthreads; ++t) free(cur[t]);
  free(cur);
  PP_CHECK(!err, PP_ERR_NOMEM, "out of memory for mirror cursors");
  return 0;
}

/* Thread t searches cells cut_at[t] .. cut_at[t + 1]: the first cell whose start is at least
 * t n / T, so the runs hold about equal numbers of points. */
static void thread_runs(const pp_cells *cl, pp_idx n, int nthreads, int64_t *cut_at) {
  for (int t = 0; t <= nthreads; ++t) {
    int64_t target = (int64_t)n * t / nthreads, lo = 0, hi = cl->ncells;
    while (lo < hi) {
      int64_t mid = lo + (hi - lo) / 2;
      if (cl->start[mid] < target) lo = mid + 1;
      else hi = mid;
    }
    cut_at[t] = t == nthreads ? cl->ncells : lo;
  }
}

/* A lattice cloud's final arrays, and each thread's window in them: thread t's window starts
 * at (its first point) × bound + t, bound being the number of lattice offsets within the
 * radius. */
static int lattice_windows(const pp_points *p, const pp_cells *cl, const int64_t *cut_at,
                           int nthreads, double radius, pp_bonds *b, tbuf *tb) {
  const double h = p->spacing;
  size_t bound = 0;
  const int m = (int)(radius / h) + 1;
  const double lim = (radius / h) * (radius / h) * (1.0 + R2_TOL);
  for (int a = -m; a <= m; ++a)
    for (int c = -m; c <= m; ++c)
      for (int e = (p->dim == 3 ? -m : 0); e <= (p->dim == 3 ? m : 0); ++e) {
        int k = a * a + c * c + e * e;
        bound += k > 0 && k <= lim;
      }
  size_t total;
  PP_CALL(pp_mul_size((size_t)p->n, bound, &total, "bond bound"));
  total += (size_t)nthreads + 1;
  PP_CALL(pp_alloc_raw(total, sizeof(pp_idx), (void **)&b->j, "bond partners"));
  PP_CALL(pp_alloc_raw(total, 1, (void **)&b->cls, "bond length classes"));
  for (int t = 0; t < nthreads; ++t) {
    size_t first = (size_t)cl->start[cut_at[t]], last = (size_t)cl->start[cut_at[t + 1]];
    size_t off = first * bound + (size_t)t;
    tb[t].j = b->j + off;
    tb[t].c = b->cls + off;
    tb[t].cap = (last - first) * bound + 1;
    tb[t].row_bound = bound;
    tb[t].fixed = 1;
  }
  return 0;
}

int pp_bonds_build(const pp_points *p, const pp_cells *cl, double horizon,
                   pp_partial_volume partial, const pp_crack *cracks, int ncracks,
                   pp_bonds **out) {
  int rc = 0;
  pp_bonds *b = NULL;
  tbuf *tb = NULL;
  int64_t *cut_at = NULL;
  int nthreads = 1;
  *out = NULL;
  PP_TRY(rc, bonds_new(p, horizon, partial, &b));
  const double radius = b->radius;
  for (int d = 0; d < p->dim; ++d)
    if (!(cl->edge[d] >= radius * (1 - 1e-12)))
      PP_FAIL(rc, PP_ERR_INTERNAL, "cell edge %g is below the search radius %g", cl->edge[d],
              radius);
  for (pp_idx k = 0; k < p->n; ++k)
    if (cl->order[k] != k)
      PP_FAIL(rc, PP_ERR_INTERNAL, "the cloud is not in cell order: call pp_cells_renumber first");
  const double h = p->spacing;
  const int lattice = p->lattice && (radius / h) * (radius / h) < PP_MAX_CLASS - 1;
  const double inv_h2 = 1.0 / (h * h);

  /* ---- 1. one run of cells per thread, balanced by points */
#ifdef _OPENMP
  nthreads = omp_get_max_threads();
#endif
  if (p->n < 4096) nthreads = 1;
  tb = calloc((size_t)nthreads, sizeof *tb);
  if (!tb) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory for search buffers");
  PP_TRY(rc, pp_alloc((size_t)nthreads + 1, sizeof(int64_t), (void **)&cut_at, "thread runs"));
  thread_runs(cl, p->n, nthreads, cut_at);

  /* ---- 2. search; row counts into ptr[i + 1].  Lattice clouds write straight into the
   * final arrays: thread t's window starts at (its first point) × bound + t, where bound is
   * the number of lattice offsets within R (no row can exceed it; the +t leaves the one slot
   * that the branch-free append may scribble past a row).  Other clouds use buffers. */
  if (lattice) PP_TRY(rc, lattice_windows(p, cl, cut_at, nthreads, radius, b, tb));
  int64_t *cnt = b->ptr + 1;
#pragma omp parallel num_threads(nthreads) default(none) \
    shared(p, cl, b, tb, cut_at, cnt, horizon, radius, partial, inv_h2, lattice, cracks, ncracks, \
           nthreads)
  {
#ifdef _OPENMP
    int t = omp_get_thread_num();
#else
    int t = 0;
#endif
    search_cells(p, cl, cut_at[t], cut_at[t + 1], horizon, radius, partial, inv_h2, lattice,
                 cracks, ncracks, cnt, b->vol_all, &tb[t]);
  }
  for (int t = 0; t < nthreads; ++t) {
    if (tb[t].err == PP_ERR_INTERNAL) PP_FAIL(rc, PP_ERR_INTERNAL, "a bond row exceeded its lattice bound");
    if (tb[t].err) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory for the neighbour search buffers");
    b->ncut += tb[t].ncut;
  }

  /* ---- 3. offsets, then each thread's rows to their place */
  b->ptr[0] = 0;
  for (pp_idx i = 0; i < p->n; ++i) b->ptr[i + 1] += b->ptr[i];
  b->nbonds = b->ptr[p->n];
  if (b->nbonds > INT32_MAX)
    PP_FAIL(rc, PP_ERR_OVERFLOW,
            "%lld directed bonds exceed the 32-bit bond index; increase discretization.spacing "
            "or reduce discretization.horizon_ratio",
            (long long)b->nbonds);
  size_t nb = (size_t)b->nbonds;
  if (lattice) {
    /* windows move left, in thread order: a window's destination never reaches the source
     * of the next one, but may overlap the tail of its own (memmove) */
    for (int t = 1; t < nthreads; ++t) {
      int64_t at = b->ptr[cl->start[cut_at[t]]];
      memmove(b->j + at, tb[t].j, tb[t].n * sizeof(pp_idx));
      memmove(b->cls + at, tb[t].c, tb[t].n);
    }
  } else {
    PP_TRY(rc, pp_alloc_raw(nb ? nb : 1, sizeof(pp_idx), (void **)&b->j, "bond partners"));
    PP_TRY(rc, pp_alloc_raw(nb ? nb : 1, sizeof(float), (void **)&b->len, "bond lengths"));
#pragma omp parallel num_threads(nthreads) default(none) shared(b, cl, tb, cut_at)
    {
#ifdef _OPENMP
      int t = omp_get_thread_num();
#else
      int t = 0;
#endif
      int64_t at = b->ptr[cl->start[cut_at[t]]];
      memcpy(b->j + at, tb[t].j, tb[t].n * sizeof(pp_idx));
      memcpy(b->len + at, tb[t].l, tb[t].n * sizeof(float));
      free(tb[t].j);
      free(tb[t].l);
      tb[t].j = NULL;
      tb[t].l = NULL;
    }
  }
  PP_TRY(rc, pp_alloc_raw(nb ? nb : 1, sizeof(int32_t), (void **)&b->mirror, "bond mirrors"));
  if (!lattice && partial != PP_PARTIAL_NONE) {
    PP_TRY(rc, pp_alloc(nb ? nb : 1, sizeof(float), (void **)&b->vfrac, "bond partial volumes"));
    for (size_t k = 0; k < nb; ++k) b->vfrac[k] = (float)vfrac_of(b->len[k], horizon, h, partial);
  }

  /* ---- 4. mirrors, family volumes */
  PP_TRY(rc, build_mirrors(b, nthreads));
  family_volumes(b, p);

  free(tb);
  free(cut_at);
  *out = b;
  return 0;
fail:
  if (tb)
    for (int t = 0; t < nthreads; ++t)
      if (!tb[t].fixed) {
        free(tb[t].j);
        free(tb[t].c);
        free(tb[t].l);
      }
  free(tb);
  free(cut_at);
  pp_bonds_destroy(&b);
  return rc;
}

/* ------------------------------------------------------------------ oracle */

int pp_bonds_build_ref(const pp_points *p, double horizon, pp_partial_volume partial,
                       const pp_crack *cracks, int ncracks, pp_bonds **out) {
  int rc = 0;
  pp_bonds *b = NULL;
  *out = NULL;
  PP_TRY(rc, bonds_new(p, horizon, partial, &b));
  const double R2 = b->radius * b->radius * (1.0 + R2_TOL);
  const int dim = p->dim;
  /* count, then fill: O(n²), serial */
  for (int pass = 0; pass < 2; ++pass) {
    int64_t at = 0;
    for (pp_idx i = 0; i < p->n; ++i) {
      if (pass == 1) b->ptr[i] = at;
      for (pp_idx j = 0; j < p->n; ++j) {
        if (j == i) continue;
        double r2 = 0;
        for (int d = 0; d < dim; ++d) r2 += (p->x[d][j] - p->x[d][i]) * (p->x[d][j] - p->x[d][i]);
        if (r2 > R2) continue;
        if (ncracks && cut_by_any(cracks, ncracks, p, i, j)) {
          if (pass == 0) {
            b->ncut++;
            b->vol_all[i] += vfrac_of(sqrt(r2), horizon, p->spacing, partial) * p->vol[j];
          }
          continue;
        }
        if (pass == 1) {
          b->j[at] = j;
          b->len[at] = (float)sqrt(r2);
        }
        ++at;
      }
    }
    if (pass == 0) {
      b->nbonds = at;
      size_t nb = at ? (size_t)at : 1;
      PP_TRY(rc, pp_alloc(nb, sizeof(pp_idx), (void **)&b->j, "bond partners"));
      PP_TRY(rc, pp_alloc(nb, sizeof(int32_t), (void **)&b->mirror, "bond mirrors"));
      PP_TRY(rc, pp_alloc(nb, sizeof(float), (void **)&b->len, "bond lengths"));
      if (partial != PP_PARTIAL_NONE)
        PP_TRY(rc, pp_alloc(nb, sizeof(float), (void **)&b->vfrac, "bond partial volumes"));
    } else {
      b->ptr[p->n] = at;
    }
  }
  for (int64_t k = 0; k < b->nbonds; ++k)
    if (b->vfrac) b->vfrac[k] = (float)vfrac_of(b->len[k], horizon, p->spacing, partial);
  /* mirrors by binary search in the partner's row */
  for (pp_idx i = 0; i < p->n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      pp_idx j = b->j[k];
      int64_t lo = b->ptr[j], hi = b->ptr[j + 1] - 1;
      b->mirror[k] = -1;
      while (lo <= hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (b->j[mid] == i) {
          b->mirror[k] = (int32_t)mid;
          break;
        }
        if (b->j[mid] < i) lo = mid + 1;
        else hi = mid - 1;
      }
    }
  family_volumes(b, p);
  *out = b;
  return 0;
fail:
  pp_bonds_destroy(&b);
  return rc;
}

/* ------------------------------------------------------------------ checks, reports */

int pp_bonds_check(const pp_bonds *b) {
  PP_CHECK(b->ptr[0] == 0 && b->ptr[b->n] == b->nbonds, PP_ERR_INTERNAL,
           "bond offsets do not span the bonds");
  for (pp_idx i = 0; i < b->n; ++i) {
    PP_CHECK(b->ptr[i + 1] >= b->ptr[i], PP_ERR_INTERNAL, "bond offsets decrease at point %d", i);
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      pp_idx j = b->j[k];
      PP_CHECK(j >= 0 && j < b->n, PP_ERR_INTERNAL, "bond %lld of point %d: partner %d out of range",
               (long long)k, i, j);
      PP_CHECK(j != i, PP_ERR_INTERNAL, "point %d is bonded to itself", i);
      PP_CHECK(k == b->ptr[i] || b->j[k - 1] < j, PP_ERR_INTERNAL,
               "row %d is not strictly ascending at bond %lld", i, (long long)k);
      int64_t m = b->mirror[k];
      PP_CHECK(m >= b->ptr[j] && m < b->ptr[j + 1] && b->j[m] == i && b->mirror[m] == k,
               PP_ERR_INTERNAL, "bond %lld (%d -> %d) has a wrong mirror %lld", (long long)k, i, j,
               (long long)m);
      PP_CHECK(pp_bond_len(b, k) == pp_bond_len(b, m), PP_ERR_INTERNAL,
               "bond %lld and its mirror differ in length", (long long)k);
    }
  }
  return 0;
}

void pp_bonds_precrack_damage(const pp_bonds *b, const pp_points *p, double *zeta) {
  const pp_idx n = b->n;
#pragma omp parallel for default(none) shared(b, p, zeta, n) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    double v = 0;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) v += pp_bond_vfrac(b, k) * p->vol[b->j[k]];
    zeta[i] = b->vol_all[i] > 0 ? 1.0 - v / b->vol_all[i] : 0.0;
  }
}

double pp_bonds_bytes_per_bond(const pp_bonds *b) {
  double per = sizeof(pp_idx) + sizeof(int32_t);
  per += b->cls ? 1.0 : sizeof(float);
  if (b->vfrac) per += sizeof(float);
  return per;
}

size_t pp_bonds_bytes(const pp_bonds *b) {
  return (size_t)(pp_bonds_bytes_per_bond(b) * (double)b->nbonds) +
         ((size_t)b->n + 1) * (sizeof(int64_t) + sizeof(double)) + sizeof *b;
}
