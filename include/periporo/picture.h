/*
 * periporo/picture.h — PNG pictures of a run, rendered in C through cairo: colour maps of a
 * point field (damage, pressure, ...) and x–y curves (reaction vs load displacement, water
 * mass vs time).  A run needs no Python to show its results (DESIGN.md, "Output directory").
 *
 * Maps.  Each shown point is a filled square of side Δ (the cloud's spacing) on a white
 * background, coloured by a perceptually uniform map (viridis, piecewise linear through 9
 * control points, see pp_picture_cmap); NaN values are grey.  Beside the body: a vertical
 * colour bar with 5 ticks and the unit, a title on top and, in plan views, x / y axes with
 * tick labels in mm.  The image is about 1000 px wide, its height follows the body's aspect
 * (the body fills the frame; very thin or very tall bodies get a minimum plot size).
 *   PP_VIEW_PLAN: 2D clouds: the x–y plane.  3D clouds: the top view; points are painted in
 *                 order of increasing z, so in every column the point with the largest z wins.
 *   PP_VIEW_ISO:  3D only: isometric projection seen from (−1, −1, +1); each point is a cube
 *                 of side Δ whose three visible faces (+z, −x, −y; the sides shaded darker)
 *                 are painted back to front, so the top and outer surfaces show.
 *
 * Curves.  1000 × 650 px: axes with "nice" ticks (1, 2, 5 × 10^k) covering all finite data,
 * a light grid, one line per series in distinct colours (pp_picture_series_colour), a legend
 * when there is more than one series, placed in the plot corner with the fewest data points.
 *
 * Units.  Positions and displacements in m (axis labels in mm); field values in the caller's
 * unit, multiplied by `scale` for display; colour ranges in display units.
 *
 * Files.  Every picture is written atomically through output.h (`<path>.tmp-<pid>`, then
 * rename); on any error the temporary is removed and the error names the file.  Text uses
 * cairo's toy font API ("sans-serif"): without fonts cairo draws boxes or nothing, which is
 * not an error.
 *
 * Thread-safety: reentrant (no shared state; cairo is thread-safe for separate surfaces);
 * calls from different threads may run concurrently, never inside an OpenMP parallel region
 * (errors are recorded in the per-thread error record).  No OpenMP is used inside.
 */
#ifndef PERIPORO_PICTURE_H
#define PERIPORO_PICTURE_H

#include <stdint.h>

#include "periporo/points.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Views of a map (pp_map_style.view). */
enum { PP_VIEW_PLAN = 0, PP_VIEW_ISO = 1 };

/** Grey level of NaN values (0..1, all three channels). */
#define PP_PICTURE_NAN_GREY 0.6

/**
 * A colour map picture of a point field.  A zero-initialised style is valid: no title, no
 * unit, scale 1, colour range from the data, all points, plan view, reference configuration.
 */
typedef struct {
  const char *title;   /**< e.g. "damage at t = 2100 s"; NULL: none */
  const char *unit;    /**< colour-bar label, e.g. "-" or "kPa"; NULL: none */
  double scale;        /**< values are multiplied by this for display (1e-3: Pa -> kPa); 0: 1 */
  double vmin, vmax;   /**< colour range after scaling; vmin == vmax: min / max of the finite
                            values of the shown points.  Values outside are clamped. */
  const uint8_t *mask; /**< non-zero: draw point i (NULL: all) */
  int view;            /**< PP_VIEW_PLAN or PP_VIEW_ISO (3D only) */
  const double *disp;  /**< displacements, m, n × dim point-major (disp[i*dim + d]) to draw
                            the deformed configuration; NULL: reference.  Points whose
                            deformed position is not finite are not drawn. */
  double disp_scale;   /**< magnification of disp; 0: 1 */
} pp_map_style;

/**
 * Where a map puts things (computed by pp_picture_map_frame, used by pp_picture_map): the model
 * point q (m) lands on pixel (origin[0] + Σ_d axis[d][0] q[d], origin[1] + Σ_d axis[d][1] q[d]),
 * pixel (i, j) covering [i, i+1) × [j, j+1), y growing downwards.
 */
typedef struct {
  int width, height;  /**< image size, px */
  double plot[4];     /**< plot area x0, y0, x1, y1, px (the body is centred in it) */
  double bar[4];      /**< colour-bar rectangle x0, y0, x1, y1, px (vmax at the top) */
  double origin[2];   /**< pixel of the model origin */
  double axis[3][2];  /**< pixel offset per metre along model x, y, z */
  double spacing;     /**< side of a point's square or cube, m */
  double vmin, vmax;  /**< colour range used, display units */
} pp_map_frame;

/**
 * Lay out a map without drawing it (the same computation pp_picture_map does): for callers
 * that annotate a picture, and for tests that sample pixels at known model positions.
 * @param[in]  p      point cloud (dim 2 or 3)
 * @param[in]  field  n values, caller's unit (NULL allowed only when n == 0)
 * @param[in]  st     style (NULL: defaults)
 * @param[out] fr     the layout
 * @return 0, PP_ERR_INPUT (bad style: ISO view of a 2D cloud, vmin > vmax, non-finite scale)
 */
int pp_picture_map_frame(const pp_points *p, const double *field, const pp_map_style *st,
                         pp_map_frame *fr);

/**
 * Write a colour map picture of `field` on the cloud as a PNG file.
 * @param[in] path   PNG file (written atomically)
 * @param[in] p      point cloud (dim 2 or 3)
 * @param[in] field  n values, caller's unit; NaN is drawn grey
 * @param[in] st     style (NULL: defaults)
 * @return 0, PP_ERR_INPUT (bad style), PP_ERR_NOMEM, PP_ERR_IO (naming the file)
 */
int pp_picture_map(const char *path, const pp_points *p, const double *field,
                   const pp_map_style *st);

/** One series of a curve picture: n points (x[k], y[k]); non-finite points break the line. */
typedef struct {
  const double *x, *y;
  int n;
  const char *label; /**< legend text (NULL: "series k") */
} pp_series;

/**
 * Write an x–y curve picture (one or more series) as a PNG file: axes, ticks, labels, title,
 * and a legend when nseries > 1.  Series with n <= 50 points also get point markers.
 * @param[in] path     PNG file (written atomically)
 * @param[in] s        nseries series (>= 1)
 * @param[in] title, xlabel, ylabel  texts (NULL: none); put the unit in the label: "time (s)"
 * @return 0, PP_ERR_INPUT (no series, n < 0, NULL arrays), PP_ERR_NOMEM, PP_ERR_IO
 */
int pp_picture_curves(const char *path, const pp_series *s, int nseries, const char *title,
                      const char *xlabel, const char *ylabel);

/**
 * The map colour of t in [0, 1] (clamped; NaN: PP_PICTURE_NAN_GREY): viridis, piecewise
 * linear in sRGB between 9 control points.
 * @param[out] rgb  red, green, blue in 0..1
 */
void pp_picture_cmap(double t, double rgb[3]);

/** The line colour of series k (k >= 0, cycling through 10 colours), rgb in 0..1. */
void pp_picture_series_colour(int k, double rgb[3]);

/**
 * Release the process-wide font caches of cairo and fontconfig (cairo_debug_reset_static_data,
 * FcFini).  Optional: call once before exit so leak checkers (ASan) report nothing; later
 * pictures re-initialise the caches.  Not thread-safe: no picture may be in progress.
 */
void pp_picture_cleanup(void);

#ifdef __cplusplus
}
#endif
#endif
