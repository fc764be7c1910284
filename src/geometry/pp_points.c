/*
 * pp_points.c — point-cloud storage, lattice generation from a scene, region selection.
 *
 * Generation walks the lattice sites of the bounding box of all scene boxes in x-fastest
 * order and keeps a site when its centre lies in a box (the first box that contains it owns
 * it).  Counting is done once per z-plane in parallel, then an exclusive scan gives each
 * plane its output offset, so the cloud is the same at any thread count.
 *
 * Region selection (boundary regions of the scene): a region's base set is its box (closed,
 * tolerance 1e-9 Δ) or the points of a named geometry box; a `face` keeps the outer `layers`
 * lattice layers of that set on that side.  A region that selects nothing is an input error
 * located at the region in the scene.
 */
#include "periporo/points.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"

#define GEOM_TOL 1e-9 /* relative to Δ: containment tolerance of lattice centres */

int pp_points_alloc(int dim, pp_idx n, pp_points **out) {
  int rc = 0;
  *out = NULL;
  PP_CHECK(dim == 2 || dim == 3, PP_ERR_INTERNAL, "dimension %d is not 2 or 3", dim);
  PP_CHECK(n >= 0 && n <= INT32_MAX - PP_BLOCK, PP_ERR_OVERFLOW,
           "%d points exceed the 32-bit point index", (int)n);
  pp_points *p = calloc(1, sizeof *p);
  PP_CHECK(p != NULL, PP_ERR_NOMEM, "out of memory for the point cloud");
  p->dim = dim;
  p->n = n;
  p->cap = (pp_idx)(((int64_t)n + PP_BLOCK - 1) / PP_BLOCK * PP_BLOCK);
  size_t cap = (size_t)(p->cap > 0 ? p->cap : PP_BLOCK);
  for (int d = 0; d < dim; ++d) PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&p->x[d], "positions"));
  PP_TRY(rc, pp_alloc(cap, sizeof(double), (void **)&p->vol, "volumes"));
  PP_TRY(rc, pp_alloc(cap, sizeof(uint8_t), (void **)&p->box, "box indices"));
  PP_TRY(rc, pp_alloc(cap, sizeof(uint8_t), (void **)&p->flags, "point flags"));
  PP_TRY(rc, pp_alloc(cap, sizeof(uint32_t), (void **)&p->regions, "region masks"));
  *out = p;
  return 0;
fail:
  pp_points_destroy(&p);
  return rc;
}

void pp_points_destroy(pp_points **pp) {
  if (!pp || !*pp) return;
  pp_points *p = *pp;
  for (int d = 0; d < 3; ++d) free(p->x[d]);
  free(p->vol);
  free(p->box);
  free(p->flags);
  free(p->regions);
  free(p);
  *pp = NULL;
}

size_t pp_points_bytes(const pp_points *p) {
  size_t per = (size_t)p->dim * sizeof(double) + sizeof(double) + 2 + sizeof(uint32_t);
  return (size_t)p->cap * per + sizeof *p;
}

/* Bounding box of the lattice sites' cells: after generation, lo/hi enclose every point ± Δ/2. */
static void set_bounds(pp_points *p) {
  for (int d = 0; d < 3; ++d) {
    p->lo[d] = 0.0;
    p->hi[d] = 0.0;
  }
  if (p->n == 0) return;
  for (int d = 0; d < p->dim; ++d) {
    double lo = p->x[d][0], hi = p->x[d][0];
    for (pp_idx i = 1; i < p->n; ++i) {
      lo = fmin(lo, p->x[d][i]);
      hi = fmax(hi, p->x[d][i]);
    }
    p->lo[d] = lo - 0.5 * p->spacing;
    p->hi[d] = hi + 0.5 * p->spacing;
  }
}

/* A well-mixed 64-bit hash (splitmix64's finaliser). */
static uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* Site index of coordinate x along axis d (exact for a point at most Δ/4 from its site). */
static int64_t site_index(const pp_points *p, int d, double x) {
  return (int64_t)floor((x - p->lo[d]) / p->spacing);
}

/* Shift every point by a uniform amount in [−a, a] per axis, a function of (seed, the
 * point's site, axis) only.  The bounds stay the lattice's (points move at most Δ/4). */
static void jitter_points(pp_points *p, double a, uint64_t seed, const int64_t ns[3]) {
  const int dim = p->dim;
#pragma omp parallel for default(none) shared(p, a, seed, ns, dim) schedule(static)
  for (pp_idx i = 0; i < p->n; ++i) {
    int64_t site = 0;
    for (int d = dim - 1; d >= 0; --d) site = site * ns[d] + site_index(p, d, p->x[d][i]);
    for (int d = 0; d < dim; ++d) {
      const uint64_t z = mix64(mix64(seed * 0x9E3779B97F4A7C15ull + (uint64_t)site) + (uint64_t)d);
      const double r = (double)(z >> 11) * 0x1p-53; /* [0, 1) */
      p->x[d][i] += a * (2.0 * r - 1.0);
    }
  }
  p->jitter = a;
  p->lattice = false;
}

void pp_points_site(const pp_points *p, pp_idx i, double q[3]) {
  for (int d = 0; d < 3; ++d) q[d] = d < p->dim ? p->x[d][i] : 0.0;
  if (!(p->jitter > 0)) return;
  for (int d = 0; d < p->dim; ++d)
    q[d] = p->lo[d] + ((double)site_index(p, d, q[d]) + 0.5) * p->spacing;
}

int pp_points_from_array(int dim, pp_idx n, const double *xs, double vol, pp_points **out) {
  PP_CALL(pp_points_alloc(dim, n, out));
  pp_points *p = *out;
  for (pp_idx i = 0; i < n; ++i) {
    for (int d = 0; d < dim; ++d) p->x[d][i] = xs[(size_t)i * (size_t)dim + (size_t)d];
    p->vol[i] = vol;
    p->flags[i] = PP_PT_POROUS;
  }
  p->lattice = false;
  p->spacing = pow(vol, 1.0 / dim);
  set_bounds(p);
  return 0;
}

int pp_points_block(int dim, const pp_idx nside[3], double h, pp_points **out) {
  int64_t n = (int64_t)nside[0] * nside[1] * (dim == 3 ? nside[2] : 1);
  PP_CHECK(n <= INT32_MAX - PP_BLOCK, PP_ERR_OVERFLOW, "%lld points exceed the 32-bit point index",
           (long long)n);
  PP_CALL(pp_points_alloc(dim, (pp_idx)n, out));
  pp_points *p = *out;
  int64_t nx = nside[0], ny = nside[1];
#pragma omp parallel for default(none) shared(p, nx, ny, n, h, dim) schedule(static)
  for (int64_t k = 0; k < n; ++k) {
    int64_t ix = k % nx, iy = (k / nx) % ny, iz = k / (nx * ny);
    p->x[0][k] = (ix + 0.5) * h;
    p->x[1][k] = (iy + 0.5) * h;
    if (dim == 3) p->x[2][k] = (iz + 0.5) * h;
    p->vol[k] = pow(h, dim);
    p->flags[k] = PP_PT_POROUS;
  }
  p->lattice = true;
  p->spacing = h;
  set_bounds(p);
  return 0;
}

/* Does the closed box [mn, mx] (tolerance tol) contain point c? */
static int box_contains(const double *mn, const double *mx, const double *c, int dim, double tol) {
  for (int d = 0; d < dim; ++d)
    if (c[d] < mn[d] - tol || c[d] > mx[d] + tol) return 0;
  return 1;
}

/* First scene box containing c, or -1. */
static int owner_box(const pp_scene *s, const double *c, double tol) {
  for (int b = 0; b < s->nboxes; ++b)
    if (box_contains(s->boxes[b].min, s->boxes[b].max, c, s->dim, tol)) return b;
  return -1;
}

/* Select region r's points into p->regions (bit r); report an empty selection. */
static int select_region(const pp_scene *s, int r, pp_points *p) {
  const pp_region_def *reg = &s->regions[r];
  const double tol = GEOM_TOL * p->spacing;
  const uint32_t bit = 1u << r;
  int64_t count = 0;
  /* base set */
  for (pp_idx i = 0; i < p->n; ++i) {
    double c[3] = {p->x[0][i], p->x[1][i], p->dim == 3 ? p->x[2][i] : 0.0};
    int in = reg->sel_box ? box_contains(reg->min, reg->max, c, s->dim, tol)
                          : (p->box[i] == (uint8_t)reg->of_box);
    if (in) {
      p->regions[i] |= bit;
      ++count;
    }
  }
  if (count > 0 && reg->face != PP_FACE_NONE) {
    /* keep the outer `layers` lattice layers on that side of the selected set */
    int axis = (int)reg->face / 2;
    int upper = (int)reg->face % 2;
    double ext = upper ? -INFINITY : INFINITY;
    for (pp_idx i = 0; i < p->n; ++i)
      if (p->regions[i] & bit) ext = upper ? fmax(ext, p->x[axis][i]) : fmin(ext, p->x[axis][i]);
    double depth = (reg->layers - 0.5) * p->spacing;
    count = 0;
    for (pp_idx i = 0; i < p->n; ++i) {
      if (!(p->regions[i] & bit)) continue;
      double dist = upper ? ext - p->x[axis][i] : p->x[axis][i] - ext;
      if (dist > depth) p->regions[i] &= ~bit;
      else ++count;
    }
  }
  if (count == 0)
    return pp_scene_error_at(reg->src,
                             "boundary region '%s' selects no points; enlarge its box or check "
                             "its coordinates against the geometry boxes (lattice centres at "
                             "(k + 1/2) x spacing from the body's lower corner)",
                             reg->name);
  return 0;
}

int pp_points_from_scene(const pp_scene *s, pp_points **out) {
  int rc = 0;
  pp_points *p = NULL;
  int64_t *plane_count = NULL;
  *out = NULL;
  const int dim = s->dim;
  const double h = s->disc.spacing;
  const double tol = GEOM_TOL * h;

  /* ---- lattice over the bounding box of all boxes */
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int d = 0; d < dim; ++d) {
    lo[d] = s->boxes[0].min[d];
    hi[d] = s->boxes[0].max[d];
    for (int b = 1; b < s->nboxes; ++b) {
      lo[d] = fmin(lo[d], s->boxes[b].min[d]);
      hi[d] = fmax(hi[d], s->boxes[b].max[d]);
    }
  }
  int64_t ns[3] = {1, 1, 1};
  for (int d = 0; d < dim; ++d) {
    double sites = (hi[d] - lo[d]) / h;
    PP_CHECK(sites < 4.0e6, PP_ERR_INPUT,
             "%s: the body spans %.3g lattice spacings along axis %d; increase "
             "discretization.spacing",
             s->path, sites, d);
    ns[d] = (int64_t)ceil(sites - 1e-9);
    if (ns[d] < 1) ns[d] = 1;
  }
  int64_t total_sites = ns[0] * ns[1] * ns[2];
  PP_CHECK(total_sites <= (int64_t)INT32_MAX / 2, PP_ERR_INPUT,
           "%s: %lld lattice sites exceed what a 32-bit point index can hold; increase "
           "discretization.spacing",
           s->path, (long long)total_sites);

  /* ---- count kept sites per z-plane (y-plane in 2D), in parallel */
  const int64_t nplanes = dim == 3 ? ns[2] : ns[1];
  const int64_t per_plane = dim == 3 ? ns[0] * ns[1] : ns[0];
  PP_TRY(rc, pp_alloc((size_t)nplanes + 1, sizeof(int64_t), (void **)&plane_count, "plane counts"));
#pragma omp parallel for default(none) shared(s, plane_count, lo, ns, nplanes, per_plane, h, tol, dim) \
    schedule(static)
  for (int64_t k = 0; k < nplanes; ++k) {
    int64_t c = 0;
    for (int64_t q = 0; q < per_plane; ++q) {
      int64_t ix = q % ns[0], iy = dim == 3 ? q / ns[0] : k, iz = dim == 3 ? k : 0;
      double pos[3] = {lo[0] + (ix + 0.5) * h, lo[1] + (iy + 0.5) * h, lo[2] + (iz + 0.5) * h};
      if (owner_box(s, pos, tol) >= 0) ++c;
    }
    plane_count[k + 1] = c;
  }
  for (int64_t k = 0; k < nplanes; ++k) plane_count[k + 1] += plane_count[k];
  int64_t n = plane_count[nplanes];
  PP_CHECK(n > 0, PP_ERR_INPUT,
           "%s: no lattice point lies inside the geometry boxes; make the boxes larger than "
           "discretization.spacing",
           s->path);
  PP_TRY(rc, pp_points_alloc(dim, (pp_idx)n, &p));
  p->lattice = true;
  p->spacing = h;

  /* ---- fill, each plane at its offset (same order at any thread count) */
  const double vol = pow(h, dim);
#pragma omp parallel for default(none) \
    shared(s, p, plane_count, lo, ns, nplanes, per_plane, h, tol, dim, vol) schedule(static)
  for (int64_t k = 0; k < nplanes; ++k) {
    int64_t at = plane_count[k];
    for (int64_t q = 0; q < per_plane; ++q) {
      int64_t ix = q % ns[0], iy = dim == 3 ? q / ns[0] : k, iz = dim == 3 ? k : 0;
      double pos[3] = {lo[0] + (ix + 0.5) * h, lo[1] + (iy + 0.5) * h, lo[2] + (iz + 0.5) * h};
      int b = owner_box(s, pos, tol);
      if (b < 0) continue;
      for (int d = 0; d < dim; ++d) p->x[d][at] = pos[d];
      p->vol[at] = vol;
      p->box[at] = (uint8_t)b;
      p->flags[at] = s->boxes[b].porous ? PP_PT_POROUS : 0;
      ++at;
    }
  }
  set_bounds(p);

  /* ---- boundary regions (of the sites), then the jitter */
  PP_CHECK(s->nregions <= 32, PP_ERR_INPUT, "%s: more than 32 boundary regions", s->path);
  for (int r = 0; r < s->nregions; ++r) PP_TRY(rc, select_region(s, r, p));
  if (s->disc.jitter > 0) jitter_points(p, s->disc.jitter, (uint64_t)s->disc.seed, ns);

  free(plane_count);
  *out = p;
  return 0;
fail:
  free(plane_count);
  pp_points_destroy(&p);
  return rc;
}

/* Permute one array of `size`-byte elements through scratch. */
static void permute_bytes(void *arr, void *scratch, size_t size, const pp_idx *perm, pp_idx n) {
  char *a = arr, *t = scratch;
#pragma omp parallel for default(none) shared(a, t, perm, n, size) schedule(static)
  for (pp_idx k = 0; k < n; ++k) memcpy(t + (size_t)k * size, a + (size_t)perm[k] * size, size);
  memcpy(a, t, (size_t)n * size);
}

int pp_points_permute(pp_points *p, const pp_idx *perm) {
  void *scratch = NULL;
  PP_CALL(pp_alloc((size_t)p->cap, sizeof(double), &scratch, "renumbering scratch"));
  for (int d = 0; d < p->dim; ++d) permute_bytes(p->x[d], scratch, sizeof(double), perm, p->n);
  permute_bytes(p->vol, scratch, sizeof(double), perm, p->n);
  permute_bytes(p->box, scratch, sizeof(uint8_t), perm, p->n);
  permute_bytes(p->flags, scratch, sizeof(uint8_t), perm, p->n);
  permute_bytes(p->regions, scratch, sizeof(uint32_t), perm, p->n);
  free(scratch);
  return 0;
}
