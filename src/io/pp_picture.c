/*
 * pp_picture.c — PNG pictures through cairo: colour maps of point fields and x–y curves
 * (see picture.h for what they show).
 *
 * Pipeline of a map: validate the style → lay out the frame (pp_picture_map_frame: extent of
 * the shown points, one isotropic scale s px/m, margins for axes, colour bar and title) →
 * list the shown points with a painter's key → sort → paint the points without
 * antialiasing (adjacent squares then meet without seams and a pixel inside a point has
 * exactly the point's colour) → axes or orientation key, colour bar, title → PNG through
 * the atomic outfile of output.h (cairo_surface_write_to_png_stream into its FILE*).
 *
 * Projections (screen y up; the pixel y axis points down):
 *   plan: (u, v) = (x, y); 3D key = z (largest z painted last, so it wins its column).
 *   iso:  (u, v) = (cos30° (x − y), (x + y)/2 + z), the isometric view from (−1, −1, +1);
 *         key = z − x − y (depth towards the viewer), painted ascending = back to front.
 *         Each model axis projects to the same length s per metre, so one scale bar serves
 *         all three.  For equal cubes on a lattice, sorting by centre depth is exact.
 *
 * Colour map: viridis (van der Walt & Smith, matplotlib 1.5, 2015), sampled at 9 equally
 * spaced points as R viridisLite::viridis(9) gives them, interpolated linearly in sRGB.
 * Series colours: matplotlib's "tab10" cycle (Tableau 10).
 *
 * Failure modes: bad style → PP_ERR_INPUT; allocation, cairo out of memory → PP_ERR_NOMEM;
 * write error → PP_ERR_IO naming the file (the temporary is removed).  NaN values are grey,
 * non-finite positions are skipped, empty clouds give an empty frame: none of them fails.
 */
#define _POSIX_C_SOURCE 200809L
#include "periporo/picture.h"

#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/output.h"

/* ------------------------------------------------------------------ colours */

/* viridis at t = 0, 1/8, ..., 1 (viridisLite::viridis(9): #440154 ... #FDE725), 0..255 */
static const unsigned char viridis9[9][3] = {
    {0x44, 0x01, 0x54}, {0x47, 0x2D, 0x7B}, {0x3B, 0x52, 0x8B},  /* t = 0 .. 1/4: purple, blue */
    {0x2C, 0x72, 0x8E}, {0x21, 0x90, 0x8C}, {0x27, 0xAD, 0x81},  /* 3/8 .. 5/8: teal, green */
    {0x5D, 0xC8, 0x63}, {0xAA, 0xDC, 0x32}, {0xFD, 0xE7, 0x25}}; /* 3/4 .. 1: lime, yellow */

/* matplotlib tab10: blue, orange, green, red, purple, brown, pink, grey, olive, cyan */
static const unsigned char tab10[10][3] = {
    {0x1f, 0x77, 0xb4}, {0xff, 0x7f, 0x0e}, {0x2c, 0xa0, 0x2c}, {0xd6, 0x27, 0x28},
    {0x94, 0x67, 0xbd}, {0x8c, 0x56, 0x4b}, {0xe3, 0x77, 0xc2}, {0x7f, 0x7f, 0x7f},
    {0xbc, 0xbd, 0x22}, {0x17, 0xbe, 0xcf}};

void pp_picture_cmap(double t, double rgb[3]) {
  if (isnan(t)) {
    rgb[0] = rgb[1] = rgb[2] = PP_PICTURE_NAN_GREY;
    return;
  }
  /* segment k of 8 between control points k and k+1, weight w of the upper one */
  t = fmin(fmax(t, 0.0), 1.0) * 8.0;
  int k = (int)t;
  if (k > 7) k = 7;
  double w = t - k;
  for (int c = 0; c < 3; ++c) rgb[c] = ((1 - w) * viridis9[k][c] + w * viridis9[k + 1][c]) / 255.0;
}

void pp_picture_series_colour(int k, double rgb[3]) {
  k = k < 0 ? 0 : k % 10;
  for (int c = 0; c < 3; ++c) rgb[c] = tab10[k][c] / 255.0;
}

/* ------------------------------------------------------------------ drawing helpers */

/* Text of `size` px at (x, y); (ax, ay) = which point of the ink box sits there, as fractions
 * (0, 0) = left top ... (1, 1) = right bottom; `angle` in radians (−π/2: reads upwards). */
static void text_at(cairo_t *cr, double x, double y, const char *s, double ax, double ay,
                    double size, double angle) {
  if (!s || !s[0]) return;
  cairo_text_extents_t e;
  cairo_save(cr);
  cairo_set_font_size(cr, size);
  cairo_text_extents(cr, s, &e);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -e.x_bearing - ax * e.width, -e.y_bearing - ay * e.height);
  cairo_show_text(cr, s);
  cairo_restore(cr);
}

/* A "nice" tick step (1, 2 or 5 × 10^k) giving about `nticks` intervals over `range` > 0. */
static double nice_step(double range, int nticks) {
  double raw = range / nticks, mag = pow(10.0, floor(log10(raw))), f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

/* Tick label of v on a grid of `step`: fixed decimals enough for the step, %g for extremes. */
static void tick_label(char *buf, size_t len, double v, double step) {
  if (fabs(v) < 1e-9 * step) v = 0.0; /* no "-0" or "1e-17" at zero */
  double big = fmax(fabs(v), step);
  if (big >= 1e6 || step < 1e-4) {
    snprintf(buf, len, "%.3g", v);
    return;
  }
  int dec = (int)ceil(-log10(step) - 1e-9);
  snprintf(buf, len, "%.*f", dec < 0 ? 0 : dec, v);
}

/* A range [lo, hi] with lo < hi from data extremes (padded when degenerate or empty). */
static void finite_range(double *lo, double *hi) {
  if (!(*lo <= *hi)) *lo = 0.0, *hi = 1.0; /* no finite data */
  if (*lo == *hi) {
    double d = *lo != 0.0 ? 0.05 * fabs(*lo) : 0.5;
    *lo -= d, *hi += d;
  }
}

/* cairo's PNG writer hands us the bytes; they go to the outfile's FILE*. */
static cairo_status_t png_sink(void *closure, const unsigned char *data, unsigned int len) {
  return fwrite(data, 1, len, (FILE *)closure) == len ? CAIRO_STATUS_SUCCESS
                                                       : CAIRO_STATUS_WRITE_ERROR;
}

/* Check the drawing, then write the surface as PNG `path` atomically. */
static int png_commit(cairo_t *cr, cairo_surface_t *sf, const char *path) {
  cairo_status_t cs = cairo_status(cr);
  /* cairo errors are sticky: one check of the context covers every drawing call before */
  PP_CHECK(cs == CAIRO_STATUS_SUCCESS,
           cs == CAIRO_STATUS_NO_MEMORY ? PP_ERR_NOMEM : PP_ERR_INTERNAL,
           "cannot draw picture %s: cairo: %s", path, cairo_status_to_string(cs));
  cairo_surface_flush(sf); /* finish pending drawing before the PNG encoder reads pixels */
  /* through `<path>.tmp-<pid>`: a failed write removes the temporary, never `path` */
  pp_outfile of;
  PP_CALL(pp_out_open(path, &of));
  cs = cairo_surface_write_to_png_stream(sf, png_sink, of.f);
  if (cs != CAIRO_STATUS_SUCCESS) {
    pp_out_abort(&of);
    return pp_error_set(PP_ERR_IO, __FILE__, __LINE__, __func__,
                        "cannot write picture %s: cairo: %s; free disk space or choose another "
                        "output folder (-o)", path, cairo_status_to_string(cs));
  }
  PP_CALL(pp_out_commit(&of));
  return 0;
}

/* A white RGB24 canvas with a font selected; NULL context status on failure (checked later). */
static cairo_t *canvas(int w, int h, cairo_surface_t **sf) {
  *sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_t *cr = cairo_create(*sf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  return cr;
}

/* ------------------------------------------------------------------ map layout */

/* Layout constants, px.  Plan views need room for tick labels left and below; the right
 * margin holds the colour bar (BAR_W wide, BAR_GAP from the plot) and its labels. */
enum { MAP_W = 1000, MAP_PH_MAX = 1000, MAP_MIN_W = 250, MAP_MIN_H = 300, MAP_TOP = 60,
       MAP_RIGHT = 160, BAR_GAP = 30, BAR_W = 24, BAR_H_MAX = 600 };
static const int map_left[2] = {90, 40}, map_bottom[2] = {75, 60}; /* by view */

#define COS30 0.86602540378443864676 /* cos 30° = √3/2 */
#define PI 3.14159265358979323846

/* Style with defaults filled in; checks what the caller could get wrong. */
static int map_style(const char *path, const pp_points *p, const double *field,
                     const pp_map_style *st, pp_map_style *s) {
  static const pp_map_style none = {0};
  *s = st ? *st : none;
  /* zero means "not set", so that `(pp_map_style){.title = ...}` is a complete style */
  if (s->scale == 0.0) s->scale = 1.0;
  if (s->disp_scale == 0.0) s->disp_scale = 1.0;
  PP_CHECK(p && (p->dim == 2 || p->dim == 3) && p->n >= 0, PP_ERR_INPUT,
           "picture %s: the point cloud must be 2D or 3D", path);
  PP_CHECK(field || p->n == 0, PP_ERR_INPUT, "picture %s: no field values", path);
  PP_CHECK(s->view == PP_VIEW_PLAN || (s->view == PP_VIEW_ISO && p->dim == 3), PP_ERR_INPUT,
           "picture %s: view %d is not available for a %dD cloud (use PP_VIEW_PLAN)", path, s->view,
           p->dim);
  PP_CHECK(isfinite(s->scale) && isfinite(s->disp_scale), PP_ERR_INPUT,
           "picture %s: scale %g and disp_scale %g must be finite", path, s->scale, s->disp_scale);
  PP_CHECK(isfinite(s->vmin) && isfinite(s->vmax) && s->vmin <= s->vmax, PP_ERR_INPUT,
           "picture %s: colour range [%g, %g] must be finite with vmin <= vmax", path, s->vmin,
           s->vmax);
  return 0;
}

/* Drawn position of point i (reference or deformed), 3 components (2D: z = 0). */
static void point_pos(const pp_points *p, const pp_map_style *s, pp_idx i, double q[3]) {
  pp_points_site(p, i, q); /* a jittered point is drawn in its lattice cell */
  for (int d = 0; d < 3; ++d) {
    if (s->disp && d < p->dim) /* point-major: disp[i*dim + d] */
      q[d] += s->disp_scale * s->disp[(size_t)i * (size_t)p->dim + (size_t)d];
  }
}

/* Side of a point's square: the lattice spacing, else the volume's edge, else 1 mm. */
static double cell_side(const pp_points *p) {
  if (p->spacing > 0 && isfinite(p->spacing)) return p->spacing;
  if (p->n > 0 && p->vol && p->vol[0] > 0) return pow(p->vol[0], 1.0 / p->dim);
  return 1e-3;
}

/* Screen coordinates (u, v) of model point q, m (v up): the identity on x, y in plan views
 * (z is dropped: it only orders the painting), the isometric projection otherwise. */
static void project(int iso, const double q[3], double *u, double *v) {
  *u = iso ? COS30 * (q[0] - q[1]) : q[0];
  *v = iso ? 0.5 * (q[0] + q[1]) + q[2] : q[1];
}

/* Lay out a map (see pp_map_frame): extent of the shown points in screen coordinates, padded
 * by the size of one point, one scale, margins; colour range from the style or the data. */
static int map_frame(const char *path, const pp_points *p, const double *field,
                     const pp_map_style *s, pp_map_frame *fr) {
  const int iso = s->view == PP_VIEW_ISO;
  const double h = cell_side(p);
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  double vlo = INFINITY, vhi = -INFINITY;
  memset(fr, 0, sizeof *fr);

  /* extent of the shown points (screen coordinates, m) and range of their values */
  for (pp_idx i = 0; i < p->n; ++i) {
    if (s->mask && !s->mask[i]) continue;
    double q[3], uv[2];
    point_pos(p, s, i, q);
    if (!isfinite(q[0] + q[1] + q[2])) continue;
    project(iso, q, &uv[0], &uv[1]);
    for (int k = 0; k < 2; ++k) lo[k] = fmin(lo[k], uv[k]), hi[k] = fmax(hi[k], uv[k]);
    double v = field[i] * s->scale;
    if (isfinite(v)) vlo = fmin(vlo, v), vhi = fmax(vhi, v);
  }
  if (!(lo[0] <= hi[0])) lo[0] = lo[1] = hi[0] = hi[1] = 0.0; /* nothing shown */
  /* pad by the point's own extent: a square ±Δ/2; a cube's hexagon ±cos30 Δ, ±Δ */
  const double pu = iso ? COS30 * h : 0.5 * h, pv = iso ? h : 0.5 * h;
  lo[0] -= pu, hi[0] += pu, lo[1] -= pv, hi[1] += pv;
  const double ex = hi[0] - lo[0], ey = hi[1] - lo[1];

  /* one isotropic scale s (px/m): the body fills MAP_W across, or MAP_PH_MAX high when it is
   * taller than wide; thin or narrow bodies get a plot area of at least MAP_MIN_W × MAP_MIN_H
   * (room for the colour bar and the axes) with the body centred in it */
  const int left = map_left[iso], bottom = map_bottom[iso];
  const double sc = fmin((MAP_W - left - MAP_RIGHT) / ex, MAP_PH_MAX / ey);
  const double pw = fmax(sc * ex, MAP_MIN_W), ph = fmax(sc * ey, MAP_MIN_H);
  fr->width = (int)ceil(left + pw + MAP_RIGHT);
  fr->height = (int)ceil(MAP_TOP + ph + bottom);
  fr->plot[0] = left, fr->plot[1] = MAP_TOP, fr->plot[2] = left + pw, fr->plot[3] = MAP_TOP + ph;
  fr->bar[0] = fr->plot[2] + BAR_GAP, fr->bar[1] = MAP_TOP;
  fr->bar[2] = fr->bar[0] + BAR_W, fr->bar[3] = MAP_TOP + fmin(ph, BAR_H_MAX);

  /* body centred in the plot area: pixel = X0 + s (u − lo_u), Y1 − s (v − lo_v) */
  const double x0 = fr->plot[0] + 0.5 * (pw - sc * ex), y1 = fr->plot[3] - 0.5 * (ph - sc * ey);
  fr->origin[0] = x0 - sc * lo[0];
  fr->origin[1] = y1 + sc * lo[1];
  /* pixel offsets per metre: plan x right, y up; iso x right-up, y left-up, z up, each of
   * length s (|(cos30, 1/2)| = 1) */
  if (iso) {
    const double a[3][2] = {{sc * COS30, -0.5 * sc}, {-sc * COS30, -0.5 * sc}, {0.0, -sc}};
    memcpy(fr->axis, a, sizeof a);
  } else {
    const double a[3][2] = {{sc, 0.0}, {0.0, -sc}, {0.0, 0.0}};
    memcpy(fr->axis, a, sizeof a);
  }
  fr->spacing = h;

  /* colour range: the style's, else the data's (padded if constant, [0, 1] if none finite) */
  if (s->vmin < s->vmax) {
    fr->vmin = s->vmin, fr->vmax = s->vmax;
  } else {
    finite_range(&vlo, &vhi);
    fr->vmin = vlo, fr->vmax = vhi;
  }
  PP_CHECK(fr->width <= 32767 && fr->height <= 32767, PP_ERR_INTERNAL,
           "picture %s: %d x %d px is too large", path, fr->width, fr->height);
  return 0;
}

/* Public layout: the same checks and computation pp_picture_map does, without a file. */
int pp_picture_map_frame(const pp_points *p, const double *field, const pp_map_style *st,
                         pp_map_frame *fr) {
  pp_map_style s;
  PP_CALL(map_style("(layout)", p, field, st, &s));
  PP_CALL(map_frame("(layout)", p, field, &s, fr));
  return 0;
}

/* ------------------------------------------------------------------ map drawing */

typedef struct {
  double key;
  pp_idx i;
} paint_item;

/* Ascending key, ties by index: a total order, so pictures do not depend on qsort. */
static int paint_cmp(const void *a, const void *b) {
  const paint_item *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return (x->i > y->i) - (x->i < y->i);
}

/* Pixel of model point q. */
static void to_px(const pp_map_frame *fr, const double q[3], double *px, double *py) {
  *px = fr->origin[0], *py = fr->origin[1];
  for (int d = 0; d < 3; ++d) *px += fr->axis[d][0] * q[d], *py += fr->axis[d][1] * q[d];
}

/* One parallelogram c + (±a ± b), filled with rgb × shade. */
static void quad(cairo_t *cr, const double c[2], const double a[2], const double b[2],
                 const double rgb[3], double shade) {
  cairo_move_to(cr, c[0] + a[0] + b[0], c[1] + a[1] + b[1]);
  cairo_line_to(cr, c[0] + a[0] - b[0], c[1] + a[1] - b[1]);
  cairo_line_to(cr, c[0] - a[0] - b[0], c[1] - a[1] - b[1]);
  cairo_line_to(cr, c[0] - a[0] + b[0], c[1] - a[1] + b[1]);
  cairo_close_path(cr);
  cairo_set_source_rgb(cr, rgb[0] * shade, rgb[1] * shade, rgb[2] * shade);
  cairo_fill(cr);
}

/* Paint the listed points in order: squares (plan) or three cube faces (iso).  Returns
 * whether a NaN value was painted (the colour bar then gets a grey "NaN" box). */
static int paint_points(cairo_t *cr, const pp_points *p, const double *field,
                        const pp_map_style *s, const pp_map_frame *fr, const paint_item *it,
                        pp_idx m) {
  const double span = fr->vmax - fr->vmin; /* > 0 (finite_range or a checked style) */
  /* half side, model units, grown by 0.3 px so neighbours overlap instead of leaving seams */
  const double sc = hypot(fr->axis[0][0], fr->axis[0][1]);
  const double hh = 0.5 * fr->spacing + 0.3 / sc;
  int any_nan = 0;
  cairo_save(cr);
  /* clipped to the plot area; no antialiasing: a pixel whose centre is inside a square gets
   * exactly its colour (no blending with the background or a neighbour, no seams) */
  const double *pl = fr->plot;
  cairo_rectangle(cr, pl[0], pl[1], pl[2] - pl[0], pl[3] - pl[1]);
  cairo_clip(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (pp_idx k = 0; k < m; ++k) {
    const pp_idx i = it[k].i;
    double q[3], c[2], rgb[3];
    point_pos(p, s, i, q);
    to_px(fr, q, &c[0], &c[1]);
    const double v = field[i] * s->scale;
    if (!isfinite(v)) any_nan = 1;
    pp_picture_cmap(isfinite(v) ? (v - fr->vmin) / span : NAN, rgb);
    if (s->view == PP_VIEW_PLAN) {
      const double a[2] = {hh * sc, 0.0}, b[2] = {0.0, hh * sc};
      quad(cr, c, a, b, rgb, 1.0);
      continue;
    }
    /* iso cube: half-edge vectors along x, y, z in pixels; faces +z, −x, −y */
    double a[2], b[2], z[2], f[2];
    for (int r = 0; r < 2; ++r)
      a[r] = hh * fr->axis[0][r], b[r] = hh * fr->axis[1][r], z[r] = hh * fr->axis[2][r];
    /* a face is a parallelogram around its centre: +z at c + z spanned by a, b; −x at c − a
     * spanned by b, z; −y at c − b spanned by a, z.  Later (nearer) cubes cover earlier ones. */
    f[0] = c[0] + z[0], f[1] = c[1] + z[1];
    quad(cr, f, a, b, rgb, 1.0);  /* top, unshaded: shows the value's own colour */
    f[0] = c[0] - a[0], f[1] = c[1] - a[1];
    quad(cr, f, b, z, rgb, 0.80); /* −x face */
    f[0] = c[0] - b[0], f[1] = c[1] - b[1];
    quad(cr, f, a, z, rgb, 0.62); /* −y face, the darkest */
  }
  cairo_restore(cr);
  return any_nan;
}

/* Plan-view frame with outward ticks and labels in mm on the bottom and left edges. */
static void plan_axes(cairo_t *cr, const pp_map_frame *fr) {
  const double sc = fr->axis[0][0];
  const double *pl = fr->plot;
  /* model range covered by the plot area, m: x from left to right, y from bottom to top */
  const double rng[2][2] = {{(pl[0] - fr->origin[0]) / sc, (pl[2] - fr->origin[0]) / sc},
                            {(fr->origin[1] - pl[3]) / sc, (fr->origin[1] - pl[1]) / sc}};
  char buf[64];
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, pl[0] + 0.5, pl[1] + 0.5, pl[2] - pl[0] - 1, pl[3] - pl[1] - 1);
  cairo_stroke(cr);
  for (int d = 0; d < 2; ++d) {
    const double a = rng[d][0] * 1e3, b = rng[d][1] * 1e3, step = nice_step(b - a, 6); /* mm */
    for (double t = ceil(a / step - 1e-9) * step; t <= b + 1e-9 * step; t += step) {
      tick_label(buf, sizeof buf, t, step);
      if (d == 0) {
        const double x = floor(fr->origin[0] + sc * t * 1e-3) + 0.5;
        cairo_move_to(cr, x, pl[3]);
        cairo_line_to(cr, x, pl[3] + 6);
        text_at(cr, x, pl[3] + 10, buf, 0.5, 0.0, 13, 0.0);
      } else {
        const double y = floor(fr->origin[1] - sc * t * 1e-3) + 0.5;
        cairo_move_to(cr, pl[0], y);
        cairo_line_to(cr, pl[0] - 6, y);
        text_at(cr, pl[0] - 10, y, buf, 1.0, 0.5, 13, 0.0);
      }
    }
    cairo_stroke(cr);
  }
  text_at(cr, 0.5 * (pl[0] + pl[2]), pl[3] + 32, "x (mm)", 0.5, 0.0, 15, 0.0);
  text_at(cr, 12, 0.5 * (pl[1] + pl[3]), "y (mm)", 0.5, 0.0, 15, -PI / 2);
}

/* Iso view: axis triad (x, y, z arrows) and a scale bar, valid along every axis. */
static void iso_key(cairo_t *cr, const pp_map_frame *fr) {
  static const char *names[3] = {"x", "y", "z"};
  const double sc = hypot(fr->axis[0][0], fr->axis[0][1]); /* px per m along any axis */
  const double ox = fr->plot[0] + 40, oy = fr->height - 14.0;
  char buf[80];
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.5);
  for (int d = 0; d < 3; ++d) {
    const double ux = fr->axis[d][0] / sc, uy = fr->axis[d][1] / sc;
    cairo_move_to(cr, ox, oy);
    cairo_line_to(cr, ox + 28 * ux, oy + 28 * uy);
    cairo_stroke(cr);
    text_at(cr, ox + 36 * ux, oy + 36 * uy, names[d], 0.5, 0.5, 12, 0.0);
  }
  /* scale bar of a nice length near 120 px */
  const double len = nice_step(120.0 / sc * 1e3, 1) * 1e-3, x0 = ox + 90, y = oy - 8;
  cairo_move_to(cr, x0, y);
  cairo_line_to(cr, x0 + len * sc, y);
  cairo_move_to(cr, x0, y - 4), cairo_line_to(cr, x0, y + 4);
  cairo_move_to(cr, x0 + len * sc, y - 4), cairo_line_to(cr, x0 + len * sc, y + 4);
  cairo_stroke(cr);
  snprintf(buf, sizeof buf, "%g mm along x, y, z", len * 1e3);
  text_at(cr, x0 + len * sc + 10, y, buf, 0.0, 0.5, 13, 0.0);
}

/* Vertical colour bar, one row of pixels per colour, 5 ticks, the unit on top; a grey box
 * "NaN" below it when NaN values were drawn. */
static void colour_bar(cairo_t *cr, const pp_map_frame *fr, const char *unit, int any_nan) {
  const double *b = fr->bar;
  const int rows = (int)(b[3] - b[1]);
  double rgb[3];
  char buf[64];
  cairo_save(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  /* one 1 px row per colour (exactly the map's colours, no gradient resampling) */
  for (int r = 0; r < rows; ++r) {
    pp_picture_cmap(1.0 - (r + 0.5) / rows, rgb); /* top row: vmax */
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, b[0], b[1] + r, b[2] - b[0], 1);
    cairo_fill(cr);
  }
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, b[0] - 0.5, b[1] - 0.5, b[2] - b[0] + 1, rows + 1);
  /* 5 ticks: vmin, the quarters, vmax (not "nice" values: the ends are what the data spans) */
  const double step = (fr->vmax - fr->vmin) / 4;
  for (int k = 0; k <= 4; ++k) {
    const double y = floor(b[1] + rows * (1.0 - k / 4.0)) + 0.5;
    /* labels to 1/1000 of a tick interval: no "-8.7e-05" for a middle tick near zero */
    const double res = 1e-3 * step;
    double v = res * round((fr->vmin + k * step) / res);
    if (fabs(v) < 0.5 * res) v = 0.0;
    cairo_move_to(cr, b[2], y);
    cairo_line_to(cr, b[2] + 5, y);
    /* enough significant digits that neighbouring ticks read differently (a pressure map
     * spanning a few Pa around −50 kPa needs 7, not "-50.01" five times) */
    const double mag = fmax(fabs(fr->vmin), fabs(fr->vmax));
    int sig = step > 0 && mag > 0 ? (int)ceil(log10(mag / step)) + 2 : 4;
    sig = sig < 4 ? 4 : sig > 12 ? 12 : sig;
    snprintf(buf, sizeof buf, "%.*g", sig, v);
    text_at(cr, b[2] + 9, y, buf, 0.0, 0.5, 13, 0.0);
  }
  cairo_stroke(cr);
  if (unit) text_at(cr, 0.5 * (b[0] + b[2]), b[1] - 10, unit, 0.5, 1.0, 14, 0.0);
  if (any_nan) {
    cairo_set_source_rgb(cr, PP_PICTURE_NAN_GREY, PP_PICTURE_NAN_GREY, PP_PICTURE_NAN_GREY);
    cairo_rectangle(cr, b[0], b[3] + 14, b[2] - b[0], 16);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, b[2] + 9, b[3] + 22, "NaN", 0.0, 0.5, 13, 0.0);
  }
}

/* A map: check → layout → painter's list → points → axes or key → colour bar → title → PNG. */
int pp_picture_map(const char *path, const pp_points *p, const double *field,
                   const pp_map_style *st) {
  pp_map_style s;
  pp_map_frame fr;
  paint_item *it = NULL;
  cairo_surface_t *sf = NULL;
  cairo_t *cr = NULL;
  int rc = 0;
  PP_CHECK(path != NULL, PP_ERR_INPUT, "picture: no file name");
  PP_CALL(map_style(path, p, field, st, &s));
  PP_CALL(map_frame(path, p, field, &s, &fr));

  /* ---- painter's list: shown points with a finite position, sorted by key */
  pp_idx m = 0;
  if (p->n > 0)
    PP_TRY(rc, pp_alloc_raw((size_t)p->n, sizeof *it, (void **)&it, "picture paint order"));
  for (pp_idx i = 0; i < p->n; ++i) {
    double q[3];
    if (s.mask && !s.mask[i]) continue;
    point_pos(p, &s, i, q);
    if (!isfinite(q[0] + q[1] + q[2])) continue;
    it[m].key = s.view == PP_VIEW_ISO ? q[2] - q[0] - q[1] : q[2]; /* 2D: q[2] = 0 */
    it[m++].i = i;
  }
  /* 2D: every point is in its own place, the order does not matter; 3D: back to front */
  if (p->dim == 3) qsort(it, (size_t)m, sizeof *it, paint_cmp);

  /* ---- draw */
  cr = canvas(fr.width, fr.height, &sf);
  const int any_nan = paint_points(cr, p, field, &s, &fr, it, m);
  if (s.view == PP_VIEW_PLAN)
    plan_axes(cr, &fr);
  else
    iso_key(cr, &fr);
  colour_bar(cr, &fr, s.unit, any_nan);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text_at(cr, 0.5 * fr.width, 0.5 * MAP_TOP, s.title, 0.5, 0.5, 20, 0.0);

  /* ---- write */
  PP_TRY(rc, png_commit(cr, sf, path));
fail:
  if (cr) cairo_destroy(cr);
  if (sf) cairo_surface_destroy(sf);
  free(it);
  return rc;
}

/* ------------------------------------------------------------------ curves */

enum { CRV_W = 1000, CRV_H = 650, CRV_LEFT = 95, CRV_RIGHT = 30, CRV_TOP = 60, CRV_BOTTOM = 75,
       CRV_MARKERS_MAX = 50 };

/* Nice axis: [lo, hi] widened to whole steps of about 5 intervals; the 1e-9 keeps data that
 * sits on a tick (0, 100, ...) from gaining a whole empty interval through rounding. */
static void nice_axis(double *lo, double *hi, double *step) {
  finite_range(lo, hi);
  *step = nice_step(*hi - *lo, 5);
  *lo = floor(*lo / *step + 1e-9) * *step;
  *hi = ceil(*hi / *step - 1e-9) * *step;
}

/* The plot area pl (left, top, right, bottom pixels) and the data ranges it shows. */
typedef struct {
  double pl[4], xr[2], yr[2], sx, sy;
} crv_frame;

/* The legend of a curves picture: a box of one row per series, in the plot corner that covers
 * the fewest data points. */
static void draw_legend(cairo_t *cr, const crv_frame *f, const pp_series *s, int nseries) {
  const double *pl = f->pl, *xr = f->xr, *yr = f->yr, sx = f->sx, sy = f->sy;
  char buf[64];
  double rgb[3];
#define PX(x) (pl[0] + sx * ((x) - xr[0]))
#define PY(y) (pl[3] - sy * ((y) - yr[0]))
  /* box lw × bh, one row of height lh per series; the corner with the fewest points
   * inside wins (ties: the first, top right) */
  const double lh = 20, lw = 220, bh = 10 + lh * nseries;
  double best_x = pl[2] - lw - 10, best_y = pl[1] + 10;
  long best = -1;
  for (int corner = 0; corner < 4; ++corner) {
    const double cx = corner & 1 ? pl[0] + 10 : pl[2] - lw - 10;
    const double cy = corner & 2 ? pl[3] - bh - 10 : pl[1] + 10;
    long cnt = 0;
    for (int k = 0; k < nseries; ++k)
      for (int j = 0; j < s[k].n; ++j) {
        const double x = PX(s[k].x[j]), y = PY(s[k].y[j]);
        cnt += x >= cx && x <= cx + lw && y >= cy && y <= cy + bh;
      }
    if (best < 0 || cnt < best) best = cnt, best_x = cx, best_y = cy;
  }
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, best_x, best_y, lw, bh);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  cairo_set_line_width(cr, 2.5);
  for (int k = 0; k < nseries; ++k) {
    const double y = best_y + 5 + lh * (k + 0.5);
    pp_picture_series_colour(k, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_move_to(cr, best_x + 10, y);
    cairo_line_to(cr, best_x + 40, y);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    if (s[k].label) snprintf(buf, sizeof buf, "%s", s[k].label);
    else snprintf(buf, sizeof buf, "series %d", k + 1);
    text_at(cr, best_x + 48, y, buf, 0.0, 0.5, 13, 0.0);
  }
#undef PX
#undef PY
}

/* Curves: check and range → nice axes → grid, ticks, labels → series → legend → PNG. */
int pp_picture_curves(const char *path, const pp_series *s, int nseries, const char *title,
                      const char *xlabel, const char *ylabel) {
  cairo_surface_t *sf = NULL;
  cairo_t *cr = NULL;
  int rc = 0;
  char buf[64];
  double rgb[3];

  /* ---- check inputs, data ranges */
  PP_CHECK(path != NULL, PP_ERR_INPUT, "picture: no file name");
  PP_CHECK(s && nseries >= 1, PP_ERR_INPUT, "picture %s: no series to draw", path);
  double xr[2] = {INFINITY, -INFINITY}, yr[2] = {INFINITY, -INFINITY};
  for (int k = 0; k < nseries; ++k) {
    PP_CHECK(s[k].n >= 0 && (s[k].n == 0 || (s[k].x && s[k].y)), PP_ERR_INPUT,
             "picture %s: series %d has n = %d or no data arrays", path, k, s[k].n);
    for (int j = 0; j < s[k].n; ++j) {
      if (!isfinite(s[k].x[j]) || !isfinite(s[k].y[j])) continue;
      xr[0] = fmin(xr[0], s[k].x[j]), xr[1] = fmax(xr[1], s[k].x[j]);
      yr[0] = fmin(yr[0], s[k].y[j]), yr[1] = fmax(yr[1], s[k].y[j]);
    }
  }
  double xs, ys;
  nice_axis(&xr[0], &xr[1], &xs);
  nice_axis(&yr[0], &yr[1], &ys);
  const double pl[4] = {CRV_LEFT, CRV_TOP, CRV_W - CRV_RIGHT, CRV_H - CRV_BOTTOM};
  /* data → pixel: x to the right, y upwards (pixel y grows downwards) */
  const double sx = (pl[2] - pl[0]) / (xr[1] - xr[0]), sy = (pl[3] - pl[1]) / (yr[1] - yr[0]);
#define PX(x) (pl[0] + sx * ((x) - xr[0]))
#define PY(y) (pl[3] - sy * ((y) - yr[0]))

  cr = canvas(CRV_W, CRV_H, &sf);

  /* ---- grid, frame, ticks and labels */
  cairo_set_line_width(cr, 1.0);
  for (int a = 0; a < 2; ++a) { /* a = 0: x axis (bottom), 1: y axis (left) */
    const double lo = a ? yr[0] : xr[0], hi = a ? yr[1] : xr[1], st = a ? ys : xs;
    const int nt = (int)floor((hi - lo) / st + 0.5);
    for (int k = 0; k <= nt; ++k) {
      const double v = lo + k * st;
      const double c = floor(a ? PY(v) : PX(v)) + 0.5; /* pixel centre: crisp 1 px lines */
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      if (a) cairo_move_to(cr, pl[0], c), cairo_line_to(cr, pl[2], c);
      else cairo_move_to(cr, c, pl[1]), cairo_line_to(cr, c, pl[3]);
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      if (a) cairo_move_to(cr, pl[0] - 6, c), cairo_line_to(cr, pl[0], c);
      else cairo_move_to(cr, c, pl[3]), cairo_line_to(cr, c, pl[3] + 6);
      cairo_stroke(cr);
      tick_label(buf, sizeof buf, v, st);
      if (a) text_at(cr, pl[0] - 10, c, buf, 1.0, 0.5, 13, 0.0);
      else text_at(cr, c, pl[3] + 10, buf, 0.5, 0.0, 13, 0.0);
    }
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, pl[0] + 0.5, pl[1] + 0.5, pl[2] - pl[0] - 1, pl[3] - pl[1] - 1);
  cairo_stroke(cr);
  text_at(cr, 0.5 * (pl[0] + pl[2]), pl[3] + 34, xlabel, 0.5, 0.0, 15, 0.0);
  text_at(cr, 14, 0.5 * (pl[1] + pl[3]), ylabel, 0.5, 0.0, 15, -PI / 2);
  text_at(cr, 0.5 * CRV_W, 0.5 * CRV_TOP, title, 0.5, 0.5, 20, 0.0);

  /* ---- series: polylines broken at non-finite points, markers for short series */
  cairo_save(cr);
  cairo_rectangle(cr, pl[0], pl[1], pl[2] - pl[0], pl[3] - pl[1]);
  cairo_clip(cr);
  cairo_set_line_width(cr, 2.5);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (int k = 0; k < nseries; ++k) {
    pp_picture_series_colour(k, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    int pen = 0; /* 0: the next finite point starts a new sub-path */
    for (int j = 0; j < s[k].n; ++j) {
      if (!isfinite(s[k].x[j]) || !isfinite(s[k].y[j])) {
        pen = 0;
        continue;
      }
      if (pen) cairo_line_to(cr, PX(s[k].x[j]), PY(s[k].y[j]));
      else cairo_move_to(cr, PX(s[k].x[j]), PY(s[k].y[j]));
      pen = 1;
    }
    cairo_stroke(cr);
    for (int j = 0; s[k].n <= CRV_MARKERS_MAX && j < s[k].n; ++j) {
      if (!isfinite(s[k].x[j]) || !isfinite(s[k].y[j])) continue;
      cairo_new_sub_path(cr);
      cairo_arc(cr, PX(s[k].x[j]), PY(s[k].y[j]), 3.5, 0, 2 * PI);
    }
    cairo_fill(cr);
  }
  cairo_restore(cr);

  /* ---- legend: in the plot corner covering the fewest data points */
  if (nseries > 1) {
    const crv_frame fr = {{pl[0], pl[1], pl[2], pl[3]}, {xr[0], xr[1]}, {yr[0], yr[1]}, sx, sy};
    draw_legend(cr, &fr, s, nseries);
  }
#undef PX
#undef PY

  /* ---- write */
  PP_TRY(rc, png_commit(cr, sf, path));
fail:
  if (cr) cairo_destroy(cr);
  if (sf) cairo_surface_destroy(sf);
  return rc;
}

/* ------------------------------------------------------------------ process-wide caches */

void pp_picture_cleanup(void) {
  /* cairo first: its font map holds fontconfig patterns that FcFini would otherwise orphan */
  cairo_debug_reset_static_data();
  FcFini();
}
