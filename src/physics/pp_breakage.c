/*
 * pp_breakage.c — which bonds break, their undo and the tangent rows they touch (see
 * breakage.h).
 *
 * The record is a list of (directed bond, owner row) pairs: the breaking loop knows the owner
 * of each bond it flips (the row it walks) and of its mirror (the bond's other end), so the
 * rows around the broken bonds follow without searching the CSR offsets.
 */
#include "periporo/breakage.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"

#define FIELD_MODES 256 /* cosine modes of the random field: its variance is exact in the mean
                           over seeds, and within ~1/sqrt(modes) = 6 % for one seed */

struct pp_breakage {
  const pp_bonds *b;
  double s_cr;
  int total;
  int64_t *bond; /* the directed bonds broken since pp_breakage_begin, in breaking order */
  pp_idx *owner; /* the row of each */
  size_t n, cap;
  uint8_t *seen; /* per point: scratch of pp_breakage_rows, zero between calls */
};

double pp_breakage_critical_stretch(const pp_scene *s, int dim) {
  if (s->mat.fracture.critical_stretch > 0) return s->mat.fracture.critical_stretch;
  const double G0 = s->mat.fracture.fracture_energy, mu = s->mat.shear_modulus;
  const double K = s->mat.bulk_modulus, delta = s->disc.horizon_ratio * s->disc.spacing;
  const double pi = 3.14159265358979323846;
  if (dim == 3) return sqrt(G0 / ((3 * mu + pow(0.75, 4) * (K - 5 * mu / 3)) * delta));
  const double kap = K + mu / 3;
  return sqrt(G0 / ((6 * mu / pi + 16 / (9 * pi * pi) * (kap - 2 * mu)) * delta));
}

/* splitmix64: the field's random numbers, from its seed alone. */
static uint64_t splitmix(uint64_t *x) {
  uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static double uniform01(uint64_t *x) { return ((double)(splitmix(x) >> 11) + 0.5) / 9007199254740992.0; }

int pp_breakage_field(const pp_points *p, double spread, double corr, int seed, double *h) {
  const double pi = 3.14159265358979323846;
  const int dim = p->dim;
  double kv[FIELD_MODES][3], ph[FIELD_MODES];
  uint64_t st = 0x5eed0000ull + (uint64_t)seed;
  for (int m = 0; m < FIELD_MODES; ++m) { /* κ ~ N(0, I/ℓ²) (Box–Muller), φ ~ U(0, 2π) */
    for (int d = 0; d < 3; ++d) {
      const double r = sqrt(-2 * log(uniform01(&st))), a = 2 * pi * uniform01(&st);
      kv[m][d] = d < dim ? r * cos(a) / corr : 0.0;
    }
    ph[m] = 2 * pi * uniform01(&st);
  }
  const double sg2 = log(1 + spread * spread), sg = sqrt(sg2), amp = sqrt(2.0 / FIELD_MODES);
  const pp_idx n = p->n;
#pragma omp parallel for default(none) shared(p, n, dim, kv, ph, sg, sg2, amp, h) schedule(static)
  for (pp_idx i = 0; i < n; ++i) {
    const double x[3] = {p->x[0][i], p->x[1][i], dim == 3 ? p->x[2][i] : 0.0};
    double g = 0;
    for (int m = 0; m < FIELD_MODES; ++m) g += cos(kv[m][0] * x[0] + kv[m][1] * x[1] + kv[m][2] * x[2] + ph[m]);
    h[i] = exp(sg * amp * g - 0.5 * sg2); /* lognormal, mean 1, std `spread` */
  }
  return 0;
}

int pp_breakage_create(const pp_bonds *b, double s_cr, int total, pp_breakage **out) {
  *out = NULL;
  pp_breakage *bk = calloc(1, sizeof *bk);
  PP_CHECK(bk != NULL, PP_ERR_NOMEM, "out of memory for the breakage record");
  bk->b = b;
  bk->s_cr = s_cr;
  bk->total = total;
  bk->seen = calloc((size_t)b->n + 1, 1);
  if (!bk->seen) {
    free(bk);
    return pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__,
                        "out of memory for the breakage record");
  }
  *out = bk;
  return 0;
}

void pp_breakage_destroy(pp_breakage **bk) {
  if (!bk || !*bk) return;
  free((*bk)->bond);
  free((*bk)->owner);
  free((*bk)->seen);
  free(*bk);
  *bk = NULL;
}

void pp_breakage_begin(pp_breakage *bk) { bk->n = 0; }

/* Room for two more records. */
static int reserve(pp_breakage *bk) {
  if (bk->n + 2 <= bk->cap) return 0;
  size_t cap = bk->cap ? 2 * bk->cap : 4096;
  int64_t *nb = realloc(bk->bond, cap * sizeof *nb);
  if (!nb) return -1;
  bk->bond = nb;
  pp_idx *no = realloc(bk->owner, cap * sizeof *no);
  if (!no) return -1;
  bk->owner = no;
  bk->cap = cap;
  return 0;
}

int64_t pp_breakage_break(pp_breakage *bk, pp_solid *solid, const double *u) {
  if (!solid || !solid->state) return 0;
  const pp_bonds *b = bk->b;
  int64_t nb = 0;
  for (pp_idx i = 0; i < b->n; ++i)
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      if (b->j[k] < i || solid->state[k]) continue;
      if (pp_solid_stretch(solid, u, i, k, bk->total) < bk->s_cr * pp_solid_threshold(solid, i, k))
        continue;
      if (reserve(bk) != 0) {
        solid->nbroken += nb;
        return -1;
      }
      const int64_t m = b->mirror[k];
      solid->state[k] |= PP_BOND_BROKEN;
      solid->state[m] |= PP_BOND_BROKEN;
      bk->bond[bk->n] = k, bk->owner[bk->n++] = i;
      bk->bond[bk->n] = m, bk->owner[bk->n++] = b->j[k];
      nb += 2;
    }
  solid->nbroken += nb;
  return nb;
}

int64_t pp_breakage_undo(pp_breakage *bk, pp_solid *solid) {
  const int64_t n = (int64_t)bk->n;
  if (solid && solid->state) {
    for (size_t q = 0; q < bk->n; ++q) solid->state[bk->bond[q]] &= (uint8_t)~PP_BOND_BROKEN;
    solid->nbroken -= n;
  }
  bk->n = 0;
  return n;
}

int64_t pp_breakage_rows(pp_breakage *bk, int64_t last, pp_idx *pts) {
  const pp_bonds *b = bk->b;
  int64_t np = 0;
  for (size_t q = bk->n - (size_t)last; q < bk->n; ++q) {
    const pp_idx ends[2] = {bk->owner[q], b->j[bk->bond[q]]};
    for (int e = 0; e < 2; ++e) {
      const pp_idx a = ends[e];
      if (!bk->seen[a]) bk->seen[a] = 1, pts[np++] = a;
      for (int64_t m = b->ptr[a]; m < b->ptr[a + 1]; ++m)
        if (!bk->seen[b->j[m]]) bk->seen[b->j[m]] = 1, pts[np++] = b->j[m];
    }
  }
  for (int64_t q = 0; q < np; ++q) bk->seen[pts[q]] = 0;
  return np;
}
