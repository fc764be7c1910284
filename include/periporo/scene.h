/*
 * periporo/scene.h — the input layer: YAML scene files (with units and --set overrides)
 * turned into a validated, fully resolved `pp_scene` in SI units.
 *
 * Owns: reading YAML (libyaml), the key schema (every key, its dimension, default and
 * allowed range), unit conversion, `--set key.path=value` overrides, and the first class of
 * input errors.  Every error is one line `FILE:LINE:COL: problem; remedy` (for overrides the
 * "file" is `--set` and the column points into the override text).
 *
 * Units: everything in the struct is SI (m, s, Pa, kg, K).  Scene files may write a unit
 * after any dimensional number ("2 mm", "70e4 kPa", "10 nm/s", "6 hr"); a bare number is
 * SI.  Named collections (geometry.boxes, geometry.precracks, boundary, probes) are YAML
 * maps keyed by name, so every value has a dotted key path (`boundary.top.evaporation.flux`).
 *
 * Geometry checks that need the point cloud (a region selecting no point, a pre-crack
 * cutting no bond) happen in later layers; they report through `pp_scene_error_at()` with
 * the `pp_src` recorded here, so they too cite the scene file.
 *
 * Thread-safety: a loaded scene is immutable and may be read from any thread.
 */
#ifndef PERIPORO_SCENE_H
#define PERIPORO_SCENE_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PP_NAME_MAX 64  /**< longest name of a box, region, probe (incl. NUL) */
#define PP_MAX_ITEMS 32 /**< most boxes / pre-cracks / regions / probes per scene */
#define PP_MAX_TIMES 256 /**< most output times */

/** Where a value came from: scene file or `--set` override (line and column are 1-based). */
typedef struct {
  const char *file; /**< scene path, or "--set" (points into the scene's string pool) */
  int line, col;
} pp_src;

/** A box of the body: lattice points whose centres lie inside (closed) belong to it. */
typedef struct {
  char name[PP_NAME_MAX];
  double min[3], max[3]; /**< m; unused components of 2D scenes are 0 */
  bool porous;           /**< false: mechanical only (no pressure DOF, no flow), e.g. a mould */
  double stiffness_factor; /**< multiplies the material's moduli in this box (default 1) */
  pp_src src;
} pp_box_def;

/** A pre-crack: a segment (2D, `from`→`to`) or a rectangle (3D, `origin` + `edge1`, `edge2`). */
typedef struct {
  char name[PP_NAME_MAX];
  double a[3]; /**< 2D: from; 3D: origin (m) */
  double b[3]; /**< 2D: to;   3D: edge1 vector (m) */
  double c[3]; /**< 3D: edge2 vector (m); 0 in 2D */
  pp_src src;
} pp_crack_def;

/** Faces of a box, for region selection. */
typedef enum { PP_FACE_NONE = -1, PP_FACE_XMIN, PP_FACE_XMAX, PP_FACE_YMIN, PP_FACE_YMAX,
               PP_FACE_ZMIN, PP_FACE_ZMAX } pp_face;

/** Bits of pp_region_def.has: which conditions a region carries. */
enum {
  PP_BC_DISPLACEMENT = 1u << 0, /**< prescribed displacement (per component) */
  PP_BC_VELOCITY = 1u << 1,     /**< prescribed velocity (per component), from 0 at t = 0 */
  PP_BC_TRACTION = 1u << 2,     /**< applied traction, Pa, on the region's face area */
  PP_BC_PRESSURE = 1u << 3,     /**< prescribed pore-water pressure, Pa */
  PP_BC_EVAPORATION = 1u << 4,  /**< evaporation flux switching to a held suction limit */
  PP_BC_FLUX = 1u << 5,         /**< prescribed inflow flux, m/s (negative = outflow) */
  PP_BC_RIGID = 1u << 6         /**< the points move as one in some components (rigid plate) */
};

/**
 * A boundary region: a selection of points plus the conditions on them.
 * Selection is either an explicit box (`box: {min, max}`) or a geometry box by name
 * (`of: soil`), optionally narrowed to the outer `layers` of one `face`.
 */
typedef struct {
  char name[PP_NAME_MAX];
  bool sel_box;          /**< true: min/max below; false: `of` box index */
  double min[3], max[3]; /**< m (sel_box) */
  int of_box;            /**< index into pp_scene.boxes (!sel_box) */
  pp_face face;          /**< PP_FACE_NONE: the whole selection */
  int layers;            /**< outer layers of points of `face` (default 1) */
  unsigned has;          /**< PP_BC_* bits */
  bool comp[3];          /**< displacement/velocity: which components are prescribed */
  bool disp_comp[3];     /**< components prescribed by displacement (null = free) */
  bool vel_comp[3];      /**< components prescribed by velocity; never overlaps disp_comp */
  bool rigid_comp[3];    /**< components in which all the region's points move together (one
                              unknown displacement; with `traction`, a force-controlled rigid
                              frictionless plate); never overlaps comp */
  double disp[3];        /**< m */
  double vel[3];         /**< m/s */
  double traction[3];    /**< Pa */
  double pressure;       /**< Pa */
  double evap_flux;      /**< m/s (positive = water leaving) */
  double evap_suction_limit; /**< Pa; from Kelvin's law if the scene gives relative humidity */
  double evap_relative_humidity; /**< humidity as given, in (0, 1); 0 if suction_limit given */
  double evap_temperature;   /**< K, for Kelvin's law (default 293.15 K) */
  double flux;           /**< m/s, inflow positive */
  double unbreakable;    /**< m; bonds with an end within this distance of the region never break (0: off) */
  pp_src src;
} pp_region_def;

/** A probe: one point, or `points` equally spaced points on a line from `a` to `b`. */
typedef struct {
  char name[PP_NAME_MAX];
  double a[3], b[3]; /**< m; a point probe has a == b */
  int points;        /**< 1 for a point probe */
  pp_src src;
} pp_probe_def;

typedef enum { PP_STRETCH_KINEMATIC, PP_STRETCH_TOTAL } pp_stretch_kind;
typedef enum { PP_PARTIAL_NONE, PP_PARTIAL_LINEAR } pp_partial_volume;
enum { PP_SURFACE_SOLID = 1, PP_SURFACE_FLOW = 2 }; /**< disc.surface_correction's bits */
typedef enum { PP_COUPLING_FIXED_STRESS, PP_COUPLING_PAPER, PP_COUPLING_ITERATED } pp_coupling;
/** How a breakage cascade is re-solved (solver.cascade). */
typedef enum { PP_CASCADE_STRICT, PP_CASCADE_INSIDE } pp_cascade;

/** A validated scene, all values in SI. */
typedef struct pp_scene {
  char name[PP_NAME_MAX];
  char path[1024]; /**< the scene file as given */
  int dim;         /**< 2 (plane strain, per unit thickness) or 3 */

  struct { bool mechanics, flow, fracture, fracture_flow, gravity, dynamics; } physics;

  int nboxes;
  pp_box_def boxes[PP_MAX_ITEMS];
  int ncracks;
  pp_crack_def cracks[PP_MAX_ITEMS];

  struct {
    double spacing;       /**< Δ, m, > 0 */
    double horizon_ratio; /**< δ/Δ, ≥ 1, default 3.05 */
    pp_partial_volume partial_volume; /**< default none */
    int surface_correction; /**< bits PP_SURFACE_SOLID, PP_SURFACE_FLOW (surface.h): 0 `none`
                                 (the paper's model), both `moments`, one `moments_solid` or
                                 `moments_flow` */
    double jitter;        /**< largest shift of a point from its site per axis, m, ≤ Δ/4 */
    int seed;             /**< seed of the shifts, ≥ 0, default 1 */
    pp_src src;
  } disc;

  struct {
    double density;              /**< ρ_s, kg/m³ */
    double bulk_modulus;         /**< K, Pa */
    double shear_modulus;        /**< μ, Pa */
    double porosity;             /**< φ in (0,1) */
    double water_density;        /**< ρ_w, kg/m³, default 1000 */
    double water_bulk_modulus;   /**< K_w, Pa, default 2.2e9 */
    double water_viscosity;      /**< μ_w, Pa·s, default 1.0e-3 */
    double hydraulic_conductivity; /**< k_w, m/s */
    struct {
      double n;          /**< van Genuchten n > 1 */
      double m;          /**< van Genuchten m in (0,1); default 1 - 1/n */
      bool m_given;      /**< m was written in the scene (not Mualem's closed form) */
      double air_entry;  /**< s_a, Pa > 0 */
      double residual;   /**< S_res, default 0 */
      double maximum;    /**< S_sat, default 1 */
    } retention;
    struct {
      double critical_stretch; /**< s_cr (> 0), or 0 when fracture_energy is given */
      double fracture_energy;  /**< G0, J/m² (> 0), or 0 when critical_stretch is given */
      pp_stretch_kind stretch; /**< default: total when flow is on, else kinematic */
      double damage_threshold; /**< ζ_fr, default 0.5 */
      bool keep_broken_fluid_force; /**< the paper's literal text; refused for drying scenes */
      struct {
        double spread;       /**< standard deviation of the threshold over its mean; 0: none */
        double correlation;  /**< correlation length of the field, m (default: the horizon) */
        int seed;            /**< its seed, ≥ 0, default 1 */
      } heterogeneity;       /**< a lognormal random field of the critical stretch (breakage.h) */
    } fracture;
  } mat;

  struct {
    double suction;          /**< s_0, Pa ≥ 0 */
    double effective_stress; /**< p'_0, Pa (tension positive) */
    bool effective_stress_given; /**< false: p'_0 = -S_r(s_0) s_0, filled in by the loader */
  } init;

  int nregions;
  pp_region_def regions[PP_MAX_ITEMS];

  struct {
    double end;  /**< s, > 0 */
    double step; /**< s, > 0, ≤ end; the first step when adaptive */
    double max_step, min_step; /**< s; resolved: max_step ≥ step ≥ min_step > 0 */
    double pressure_change;    /**< adaptive target (0: off) */
    int bonds_per_step;        /**< adaptive target (0: off) */
    double approach;           /**< adaptive target (0: off) */
    bool adaptive;             /**< any target set, or max_step > step */
    pp_src src;
  } time;

  struct {
    pp_coupling coupling;   /**< default fixed_stress */
    bool flow_newton;       /**< flow stage by Newton–Krylov (default) instead of modified Picard */
    double tolerance;       /**< Newton relative residual tolerance, default 1e-8 */
    double cascade_tolerance; /**< the same for re-solves between breakages, default 1e-4 */
    int max_iterations;     /**< Newton iterations per solve, default 20 */
    int max_resolves;       /**< re-solves after breakage per step, default 50 */
    int max_cuts;           /**< step halvings, default 10 */
    bool reuse_factor;      /**< CG on the stale factor after breakage, default true */
    int pcg_max_iterations; /**< CG iterations before refactorising, default 40 */
    bool factor_single;     /**< the mechanics and flow factors in single precision, default true */
    pp_cascade cascade;     /**< default strict */
  } solver;

  struct {
    int ntimes;
    double times[PP_MAX_TIMES]; /**< s, strictly increasing, within (0, end] */
    char directory[1024];       /**< default "results/<name>" */
    bool pictures;              /**< default true */
    int checkpoint_every;       /**< steps between exact checkpoints, default 0 (none) */
    double checkpoint_interval; /**< wall seconds between checkpoints, default 1800 (0: none) */
  } output;

  int nprobes;
  pp_probe_def probes[PP_MAX_ITEMS];

  /* private: string pool for pp_src.file and the parsed tree (opaque to other modules) */
  void *priv;
} pp_scene;

/**
 * Load, override and validate a scene.
 * @param[in] path   scene file
 * @param[in] sets   `key.path=value` overrides, applied in order after the file is read
 * @param[in] nsets  number of overrides
 * @param[out] out   the scene (destroy with pp_scene_destroy) — NULL on error
 * @return 0, or PP_ERR_INPUT with the message `FILE:LINE:COL: problem; remedy`
 */
int pp_scene_load(const char *path, const char *const *sets, int nsets, pp_scene **out);

/** As pp_scene_load, from text in memory; `name` stands for the file in messages. */
int pp_scene_load_string(const char *text, size_t len, const char *name, const char *const *sets,
                         int nsets, pp_scene **out);

/** Free a scene; accepts NULL and nulls *s. */
void pp_scene_destroy(pp_scene **s);

/**
 * Record an input error located at `src` and return PP_ERR_INPUT:
 * the message reads `FILE:LINE:COL: <formatted text>`.
 */
int pp_scene_error_at(pp_src src, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/**
 * The whole resolved scene as one JSON object (SI values, every default filled in), in a
 * malloc'ed NUL-terminated string the caller frees.  NULL if out of memory.
 */
char *pp_scene_to_json(const pp_scene *s);

/** Markdown table of every key: path, type/unit, default, allowed range, meaning. */
const char *pp_scene_reference_markdown(void);

/* ---------------------------------------------------------------- units */

/** Physical dimension of a quantity as exponents of (kg, m, s, K). */
typedef struct { signed char kg, m, s, K; } pp_dim;

/**
 * Parse "value [unit]" into SI.  `unit` may be a product/quotient of known units with
 * integer powers ("kg/m^3", "m/s^2", "Pa*s", "J/m^2", "nm/s", "hr").
 * @param[in]  text      the scalar text
 * @param[in]  want      the dimension the key requires
 * @param[out] si        the value in SI
 * @param[out] why       on failure, "problem; remedy" (no location)
 * @return 0, or PP_ERR_INPUT (does not touch the error record)
 */
int pp_units_parse(const char *text, pp_dim want, double *si, char *why, size_t whylen);

#ifdef __cplusplus
}
#endif
#endif
