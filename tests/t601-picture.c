/*
 * t601-picture — PNG pictures through cairo (picture.h).
 *
 * Every picture is read back with cairo_image_surface_create_from_png and checked pixel by
 * pixel at known model positions (pp_picture_map_frame gives the model → pixel mapping):
 *   2D map (40 × 20 lattice, value = x): size, every point's centre pixel has the colour of
 *     its value (left = low end of the map, right = high end), NaN points grey, masked points
 *     and the margins white, the colour bar runs monotonically from the high end (top) to
 *     the low end; a deformed configuration lands where the frame says;
 *   141 × 141 mm body: fills most of the frame;
 *   3D block: plan view shows the top layer (largest z wins); iso view shows the top faces
 *     in their own colour and the −x side faces as a darker shade of theirs;
 *   curves: a line of each series' colour spans the plot, rising / falling as the data;
 *   errors: ISO view of a 2D cloud, vmin > vmax, unwritable folder (message names the file);
 *   pictures still work after pp_picture_cleanup(); no temporary file is left behind.
 */
#define _POSIX_C_SOURCE 200809L
#include <cairo.h>
#include <dirent.h>
#include <stdint.h>
#include <stdlib.h>
#include <unistd.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/picture.h"
#include "periporo/points.h"

#define TOL (3.0 / 255.0) /* 8-bit quantisation of the drawn colours */

static char dir[64];

/* Read a PNG back; NULL (and a failed check) if it is not a valid PNG. */
static cairo_surface_t *load(const char *name) {
  char path[256];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  cairo_surface_t *sf = cairo_image_surface_create_from_png(path);
  cairo_status_t cs = cairo_surface_status(sf);
  CHECK(cs == CAIRO_STATUS_SUCCESS, "%s: %s", path, cairo_status_to_string(cs));
  if (cs != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(sf);
    return NULL;
  }
  return sf;
}

/* Colour of pixel (x, y), 0..1. */
static void pixel(cairo_surface_t *sf, double x, double y, double rgb[3]) {
  int i = (int)floor(x), j = (int)floor(y);
  const unsigned char *d = cairo_image_surface_get_data(sf);
  uint32_t v = *(const uint32_t *)(d + (size_t)j * (size_t)cairo_image_surface_get_stride(sf) +
                                   (size_t)i * 4);
  rgb[0] = ((v >> 16) & 255) / 255.0, rgb[1] = ((v >> 8) & 255) / 255.0, rgb[2] = (v & 255) / 255.0;
}

static double dist(const double a[3], const double b[3]) {
  return fmax(fabs(a[0] - b[0]), fmax(fabs(a[1] - b[1]), fabs(a[2] - b[2])));
}

/* Pixel of model point q under frame fr. */
static void to_px(const pp_map_frame *fr, const double q[3], double *x, double *y) {
  *x = fr->origin[0], *y = fr->origin[1];
  for (int d = 0; d < 3; ++d) *x += fr->axis[d][0] * q[d], *y += fr->axis[d][1] * q[d];
}

/* Position of the colour c on the map: the t in [0, 1] of the nearest map colour. */
static double cmap_inverse(const double c[3], double *err) {
  double best = -1, be = 1e9, rgb[3];
  for (int k = 0; k <= 2000; ++k) {
    pp_picture_cmap(k / 2000.0, rgb);
    double e = dist(rgb, c);
    if (e < be) be = e, best = k / 2000.0;
  }
  *err = be;
  return best;
}

static void path_of(char *buf, size_t n, const char *name) { snprintf(buf, n, "%s/%s", dir, name); }

/* ------------------------------------------------------------ 2D map, value = x */
static void test_map_2d(void) {
  const pp_idx ns[3] = {40, 20, 1};
  const double h = 0.002;
  pp_points *p = NULL;
  CHECK(pp_points_block(2, ns, h, &p) == 0, "block: %s", pp_error_message());
  if (!p) return;
  double *f = malloc(sizeof(double) * (size_t)p->n);
  uint8_t *mask = malloc((size_t)p->n);
  for (pp_idx i = 0; i < p->n; ++i) {
    int ix = (int)(p->x[0][i] / h), iy = (int)(p->x[1][i] / h);
    f[i] = p->x[0][i];
    if (ix >= 20 && ix <= 21 && iy >= 10 && iy <= 11) f[i] = NAN;
    mask[i] = !(ix == 5 && iy == 15);
  }
  pp_map_style st = {.title = "x coordinate", .unit = "mm", .scale = 1e3, .mask = mask};
  pp_map_frame fr;
  CHECK(pp_picture_map_frame(p, f, &st, &fr) == 0, "frame: %s", pp_error_message());
  CHECK_EQ(fr.width, 1000);
  CHECK(fr.height > 300 && fr.height < 700, "height %d for a 2:1 body", fr.height);
  CHECK_NEAR(fr.vmin, 1.0, 1e-9); /* x centres 1 .. 79 mm */
  CHECK_NEAR(fr.vmax, 79.0, 1e-9);
  char path[256];
  path_of(path, sizeof path, "map2d.png");
  CHECK(pp_picture_map(path, p, f, &st) == 0, "map: %s", pp_error_message());
  cairo_surface_t *sf = load("map2d.png");
  if (sf) {
    CHECK_EQ(cairo_image_surface_get_width(sf), fr.width);
    CHECK_EQ(cairo_image_surface_get_height(sf), fr.height);
    /* every point's centre pixel: its value's colour, grey for NaN, white when masked */
    int bad = 0, nan_bad = 0, mask_bad = 0;
    double rgb[3], want[3];
    const double white[3] = {1, 1, 1}, grey[3] = {0.6, 0.6, 0.6};
    for (pp_idx i = 0; i < p->n; ++i) {
      double q[3] = {p->x[0][i], p->x[1][i], 0}, x, y;
      to_px(&fr, q, &x, &y);
      pixel(sf, x, y, rgb);
      if (!mask[i]) {
        mask_bad += dist(rgb, white) > TOL;
      } else if (isnan(f[i])) {
        nan_bad += dist(rgb, grey) > TOL;
      } else {
        pp_picture_cmap((f[i] * 1e3 - fr.vmin) / (fr.vmax - fr.vmin), want);
        if (dist(rgb, want) > TOL && bad++ < 5)
          fprintf(stderr, "point %d (%g, %g) px (%.1f, %.1f): %.3f %.3f %.3f vs %.3f %.3f %.3f\n",
                  (int)i, q[0], q[1], x, y, rgb[0], rgb[1], rgb[2], want[0], want[1], want[2]);
      }
    }
    CHECK_EQ(bad, 0);
    CHECK_EQ(nan_bad, 0);
    CHECK_EQ(mask_bad, 0);
    /* left edge of the body = low end of the map, right edge = high end */
    double lo[3], hi[3], ymid = 0.5 * (fr.plot[1] + fr.plot[3]);
    pp_picture_cmap(0, lo);
    pp_picture_cmap(1, hi);
    double q0[3] = {0.5 * h, 0.01, 0}, q1[3] = {39.5 * h, 0.01, 0}, x, y;
    to_px(&fr, q0, &x, &y);
    pixel(sf, x, y, rgb);
    CHECK(dist(rgb, lo) <= TOL, "left %.3f %.3f %.3f", rgb[0], rgb[1], rgb[2]);
    to_px(&fr, q1, &x, &y);
    pixel(sf, x, y, rgb);
    CHECK(dist(rgb, hi) <= TOL, "right %.3f %.3f %.3f", rgb[0], rgb[1], rgb[2]);
    /* white background: corner, gap between body and colour bar */
    pixel(sf, 3, 3, rgb);
    CHECK(dist(rgb, white) <= TOL, "corner not white");
    pixel(sf, fr.plot[2] + 0.5 * (fr.bar[0] - fr.plot[2]), ymid, rgb);
    CHECK(dist(rgb, white) <= TOL, "gap not white");
    /* colour bar: map colours, t falling monotonically from ~1 (top) to ~0 (bottom) */
    double prev = 2, err, first = -1, last = -1;
    int off_map = 0, rising = 0;
    const double bx = 0.5 * (fr.bar[0] + fr.bar[2]);
    for (double by = fr.bar[1] + 1; by < fr.bar[3] - 1; by += 1) {
      pixel(sf, bx, by, rgb);
      double t = cmap_inverse(rgb, &err);
      off_map += err > TOL;
      rising += t > prev + 0.002;
      if (first < 0) first = t;
      last = prev = t;
    }
    CHECK_EQ(off_map, 0);
    CHECK_EQ(rising, 0);
    CHECK(first > 0.98 && last < 0.02, "bar runs %g .. %g", first, last);
    cairo_surface_destroy(sf);
  }

  /* deformed configuration (shear u_x = 0.5 y): points land where the frame says */
  double *u = calloc((size_t)p->n * 2, sizeof(double));
  for (pp_idx i = 0; i < p->n; ++i) u[2 * (size_t)i] = 0.5 * p->x[1][i];
  pp_map_style sd = {.scale = 1e3, .disp = u, .disp_scale = 2.0, .vmin = 0, .vmax = 80};
  CHECK(pp_picture_map_frame(p, f, &sd, &fr) == 0, "frame deformed");
  path_of(path, sizeof path, "map2d-deformed.png");
  CHECK(pp_picture_map(path, p, f, &sd) == 0, "map deformed: %s", pp_error_message());
  sf = load("map2d-deformed.png");
  if (sf) {
    int bad = 0;
    double rgb[3], want[3];
    for (pp_idx i = 0; i < p->n; ++i) {
      if (isnan(f[i])) continue;
      double q[3] = {p->x[0][i] + 2.0 * u[2 * (size_t)i], p->x[1][i], 0}, x, y;
      to_px(&fr, q, &x, &y);
      pixel(sf, x, y, rgb);
      pp_picture_cmap(f[i] * 1e3 / 80.0, want);
      bad += dist(rgb, want) > TOL;
    }
    CHECK_EQ(bad, 0);
    cairo_surface_destroy(sf);
  }

  /* errors: ISO of a 2D cloud, reversed range, unwritable folder; each names the file */
  pp_map_style se = {.view = PP_VIEW_ISO};
  path_of(path, sizeof path, "bad.png");
  CHECK_EQ(pp_picture_map(path, p, f, &se), PP_ERR_INPUT);
  CHECK_CONTAINS(pp_error_message(), "bad.png");
  se.view = PP_VIEW_PLAN, se.vmin = 2, se.vmax = 1;
  CHECK_EQ(pp_picture_map(path, p, f, &se), PP_ERR_INPUT);
  CHECK_CONTAINS(pp_error_message(), "vmin");
  CHECK(access(path, F_OK) != 0, "bad.png written");
  snprintf(path, sizeof path, "%s/no-such-folder/x.png", dir);
  CHECK_EQ(pp_picture_map(path, p, f, NULL), PP_ERR_IO);
  CHECK_CONTAINS(pp_error_message(), "no-such-folder/x.png");
  free(u);
  free(mask);
  free(f);
  pp_points_destroy(&p);
}

/* ------------------------------------------------------------ 141 × 141 mm damage-like map */
static void test_map_square(void) {
  const pp_idx ns[3] = {141, 141, 1};
  pp_points *p = NULL;
  CHECK(pp_points_block(2, ns, 0.001, &p) == 0, "block");
  if (!p) return;
  double *f = malloc(sizeof(double) * (size_t)p->n);
  for (pp_idx i = 0; i < p->n; ++i) {
    double dx = p->x[0][i] - 0.0705, dy = p->x[1][i] - 0.0705, r = sqrt(dx * dx + dy * dy);
    f[i] = fabs(dy - 0.3 * dx) < 0.002 && fabs(dx) < 0.05 ? 1.0 : fmax(0.0, 0.6 - 10 * r);
  }
  pp_map_style st = {.title = "damage at t = 2100 s", .unit = "-", .vmin = 0, .vmax = 1};
  pp_map_frame fr;
  CHECK(pp_picture_map_frame(p, f, &st, &fr) == 0, "frame");
  double bw = fr.axis[0][0] * 0.141; /* body width, px */
  CHECK(bw >= 0.7 * fr.width, "body %g px of %d", bw, fr.width);
  CHECK(bw * bw >= 0.5 * fr.width * fr.height, "body area %g of %d x %d", bw * bw, fr.width,
        fr.height);
  char path[256];
  path_of(path, sizeof path, "damage141.png");
  CHECK(pp_picture_map(path, p, f, &st) == 0, "map: %s", pp_error_message());
  cairo_surface_t *sf = load("damage141.png");
  if (sf) cairo_surface_destroy(sf);
  free(f);
  pp_points_destroy(&p);
}

/* ------------------------------------------------------------ 3D block: plan and iso */
static void test_map_3d(void) {
  const pp_idx ns[3] = {20, 10, 6};
  const double h = 0.005;
  pp_points *p = NULL;
  CHECK(pp_points_block(3, ns, h, &p) == 0, "block");
  if (!p) return;
  double *fz = malloc(sizeof(double) * (size_t)p->n), *fx = malloc(sizeof(double) * (size_t)p->n);
  for (pp_idx i = 0; i < p->n; ++i) fz[i] = p->x[2][i], fx[i] = p->x[0][i];
  char path[256];
  double rgb[3], want[3];

  /* plan: value = z, so the top layer (largest z) must win every column: all high end */
  pp_map_style st = {.title = "z (top view)", .unit = "m"};
  pp_map_frame fr;
  CHECK(pp_picture_map_frame(p, fz, &st, &fr) == 0, "frame");
  path_of(path, sizeof path, "block-plan.png");
  CHECK(pp_picture_map(path, p, fz, &st) == 0, "plan: %s", pp_error_message());
  cairo_surface_t *sf = load("block-plan.png");
  if (sf) {
    int bad = 0;
    pp_picture_cmap(1, want);
    for (int ix = 0; ix < 20; ++ix)
      for (int iy = 0; iy < 10; ++iy) {
        double q[3] = {(ix + 0.5) * h, (iy + 0.5) * h, 0}, x, y;
        to_px(&fr, q, &x, &y);
        pixel(sf, x, y, rgb);
        bad += dist(rgb, want) > TOL;
      }
    CHECK_EQ(bad, 0);
    cairo_surface_destroy(sf);
  }

  /* iso: value = x; top faces of the top layer show their own colour, −x faces a shade */
  st.view = PP_VIEW_ISO, st.title = "x (isometric)";
  CHECK(pp_picture_map_frame(p, fx, &st, &fr) == 0, "frame iso");
  CHECK_EQ(fr.width, 1000);
  path_of(path, sizeof path, "block-iso.png");
  CHECK(pp_picture_map(path, p, fx, &st) == 0, "iso: %s", pp_error_message());
  sf = load("block-iso.png");
  if (sf) {
    CHECK_EQ(cairo_image_surface_get_height(sf), fr.height);
    int bad = 0;
    for (int ix = 0; ix < 20; ++ix)
      for (int iy = 0; iy < 10; ++iy) {
        double q[3] = {(ix + 0.5) * h, (iy + 0.5) * h, 6 * h}, x, y; /* top face centre */
        to_px(&fr, q, &x, &y);
        pixel(sf, x, y, rgb);
        pp_picture_cmap((q[0] - fr.vmin) / (fr.vmax - fr.vmin), want);
        bad += dist(rgb, want) > TOL;
      }
    CHECK_EQ(bad, 0);
    /* −x face of the point at ix = 0: a uniform darker shade of the low end */
    for (int iz = 0; iz < 6; ++iz) {
      double q[3] = {0.0, 4.5 * h, (iz + 0.5) * h}, x, y, k[3];
      to_px(&fr, q, &x, &y);
      pixel(sf, x, y, rgb);
      pp_picture_cmap(0.0, want);
      for (int c = 0; c < 3; ++c) k[c] = rgb[c] / want[c]; /* green of the low end ~ 0 */
      CHECK(k[0] > 0.4 && k[0] < 0.95 && fabs(k[2] - k[0]) < 0.05 && rgb[1] < 0.02,
            "side face iz %d: shade %.3f %.3f %.3f", iz, k[0], k[1], k[2]);
    }
    /* white outside the body: a corner of the plot area beside the block's hexagon */
    pixel(sf, fr.plot[0] + 2, fr.plot[1] + 2, rgb);
    const double white[3] = {1, 1, 1};
    CHECK(dist(rgb, white) <= TOL, "iso corner not white");
    cairo_surface_destroy(sf);
  }
  free(fx);
  free(fz);
  pp_points_destroy(&p);
}

/* ------------------------------------------------------------ curves */
static void test_curves(void) {
  enum { N = 101 };
  double x[N], ya[N], yb[N];
  for (int k = 0; k < N; ++k) x[k] = k, ya[k] = 2.0 * k, yb[k] = 200.0 - 2.0 * k;
  yb[50] = NAN; /* a gap, no crash */
  pp_series s[2] = {{x, ya, N, "rising"}, {x, yb, N, "falling"}};
  char path[256];
  path_of(path, sizeof path, "curves.png");
  CHECK(pp_picture_curves(path, s, 2, "two lines", "load displacement (mm)", "reaction (kN)") == 0,
        "curves: %s", pp_error_message());
  cairo_surface_t *sf = load("curves.png");
  if (sf) {
    CHECK_EQ(cairo_image_surface_get_width(sf), 1000);
    CHECK_EQ(cairo_image_surface_get_height(sf), 650);
    /* pixels of each series' colour: many, spanning the plot, with the data's slope */
    for (int k = 0; k < 2; ++k) {
      double col[3], rgb[3], sx = 0, sy = 0, sxx = 0, sxy = 0, xmin = 1e9, xmax = -1e9;
      long cnt = 0;
      pp_picture_series_colour(k, col);
      for (int j = 0; j < 650; ++j)
        for (int i = 0; i < 1000; ++i) {
          pixel(sf, i, j, rgb);
          if (dist(rgb, col) > TOL) continue;
          cnt++, sx += i, sy += j, sxx += (double)i * i, sxy += (double)i * j;
          xmin = fmin(xmin, i), xmax = fmax(xmax, i);
        }
      CHECK(cnt > 500, "series %d: %ld pixels of its colour", k, cnt);
      if (cnt < 2) continue;
      double slope = (cnt * sxy - sx * sy) / (cnt * sxx - sx * sx); /* pixel y per pixel x */
      CHECK(xmax - xmin > 700, "series %d spans %g px", k, xmax - xmin);
      CHECK(k == 0 ? slope < -0.2 : slope > 0.2, "series %d slope %g", k, slope);
    }
    cairo_surface_destroy(sf);
  }
  /* one series, one point (after releasing the font caches: they come back), bad input */
  pp_picture_cleanup();
  pp_series one = {x, ya, 1, NULL};
  path_of(path, sizeof path, "curve1.png");
  CHECK(pp_picture_curves(path, &one, 1, NULL, NULL, NULL) == 0, "one point");
  sf = load("curve1.png");
  if (sf) cairo_surface_destroy(sf);
  CHECK_EQ(pp_picture_curves(path, s, 0, "", "", ""), PP_ERR_INPUT);
  CHECK_CONTAINS(pp_error_message(), "curve1.png");
}

/* No "<name>.tmp-<pid>" left in the folder. */
static void test_no_temporaries(void) {
  DIR *d = opendir(dir);
  CHECK(d != NULL, "opendir %s", dir);
  if (!d) return;
  int tmp = 0, png = 0;
  for (struct dirent *e; (e = readdir(d));) {
    tmp += strstr(e->d_name, ".tmp-") != NULL;
    png += strstr(e->d_name, ".png") != NULL;
  }
  closedir(d);
  CHECK_EQ(tmp, 0);
  CHECK_EQ(png, 7);
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/t601-XXXXXX");
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  test_map_2d();
  test_map_square();
  test_map_3d();
  test_curves();
  test_no_temporaries();
  printf("t601-picture: pictures in %s\n", dir);
  if (!getenv("T601_KEEP")) {
    DIR *d = opendir(dir);
    char path[512];
    for (struct dirent *e; d && (e = readdir(d));)
      if (e->d_name[0] != '.') snprintf(path, sizeof path, "%s/%s", dir, e->d_name), remove(path);
    if (d) closedir(d);
    rmdir(dir);
  }
  pp_picture_cleanup(); /* font caches: no leak report under ASan */
  return check_status("t601-picture");
}
