/*
 * t102-scene-errors — every class of scene error is reported once, at the right place, with a
 * remedy; good 2D and 3D scenes load with the right SI values and defaults.
 *
 * The bad scenes are a table: YAML text (loaded as "bad.yaml"), the expected location prefix
 * "bad.yaml:LINE:COL:" and a piece of the message.  Most rows are built from the same small
 * pieces so that line numbers are easy to check by eye:
 *   HEAD (lines 1-6): name, dimension 2, physics without flow and fracture, one 1 m box
 *   DISC (line 7), MECH (lines 8-10), TIME (line 11)
 *   FHEAD (lines 1-5) + DISC (6) + FMAT (7-13, with flow and fracture) + TIME (14)
 * The file also checks: the JSON of a loaded scene parses, the Markdown reference lists every
 * key, pp_scene_error_at formats its location, files load from disk, and random mutations
 * of a good scene never crash (run under ASan/UBSan in CI for leaks and overruns).
 */
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/scene.h"

#define HEAD                                  \
  "name: t\n"                                 \
  "dimension: 2\n"                            \
  "physics: {flow: false, fracture: false}\n" \
  "geometry:\n"                               \
  "  boxes:\n"                                \
  "    soil: {min: [0, 0], max: [1, 1]}\n"
#define DISC "discretization: {spacing: 0.1}\n"
#define MECH "material:\n  bulk_modulus: 1 GPa\n  shear_modulus: 1 GPa\n"
#define TIME "time: {end: 1, step: 0.1}\n"
#define GOOD2 HEAD DISC MECH TIME /* 11 lines */
#define FHEAD "name: t\ndimension: 2\ngeometry:\n  boxes:\n    soil: {min: [0, 0], max: [1, 1]}\n"
#define FMAT                         \
  "material:\n"                      \
  "  bulk_modulus: 1 GPa\n"          \
  "  shear_modulus: 1 GPa\n"         \
  "  porosity: 0.4\n"                \
  "  hydraulic_conductivity: 1e-8\n" \
  "  retention: {n: 1.25, air_entry: 100 kPa}\n"
#define FRAC "  fracture: {critical_stretch: 0.01}\n"
#define FGOOD FHEAD DISC FMAT FRAC TIME /* 14 lines */

typedef struct {
  const char *what; /* the error category, for the log */
  const char *text;
  const char *where; /* "bad.yaml:L:C:" */
  const char *says;  /* a piece of the message */
} bad_row;

static const bad_row rows[] = {
    /* --- YAML itself */
    {"syntax: unclosed list", "name: t\ndimension: [2\n",
     "bad.yaml:3:1:", "YAML syntax error: did not find expected ',' or ']'"},
    {"syntax: bad indentation", "name: t\n  dimension: 2\n",
     "bad.yaml:2:12:", "YAML syntax error: mapping values are not allowed"},
    {"syntax: unclosed quote", "name: \"t\n", "bad.yaml:2:1:", "found unexpected end of stream"},
    {"syntax: invalid UTF-8", "name: t\xff\n", "bad.yaml:1:8:", "save the file as UTF-8"},
    {"anchor", HEAD "a: &x 1\n", "bad.yaml:7:4:", "YAML anchors ('&x') are not supported"},
    {"alias", HEAD "a: *x\n", "bad.yaml:7:4:", "aliases ('*name') are not supported"},
    {"tag", HEAD "a: !!str 1\n", "bad.yaml:7:4:", "YAML tags"},
    {"NUL escape", "name: \"a\\0b\"\n", "bad.yaml:1:7:", "NUL character"},
    {"two documents", "name: t\n---\nname: u\n", "bad.yaml:2:1:", "a second YAML document"},
    {"root not a map", "- a\n- b\n", "bad.yaml:1:1:", "must be a map of keys"},
    {"complex key", "? [a]\n: 1\n", "bad.yaml:1:3:", "a list cannot be a key"},
    {"deep nesting",
     "a: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]\n",
     "bad.yaml:1:35:", "nesting deeper than 32 levels"},
    {"duplicate key", HEAD "discretization: {spacing: 0.1, spacing: 0.2}\n" MECH TIME,
     "bad.yaml:7:32:", "duplicate key 'spacing' (first at line 7, column 18)"},
    {"duplicate section", HEAD DISC MECH "material: {}\n" TIME,
     "bad.yaml:11:1:", "duplicate key 'material' (first at line 8, column 1)"},
    /* --- unknown keys, with the nearest sibling */
    {"unknown key", HEAD "discretization:\n  spaceing: 0.1\n" MECH TIME,
     "bad.yaml:8:3:", "unknown key 'spaceing' in 'discretization'; did you mean 'spacing'?"},
    {"unknown key elsewhere", HEAD "spacing: 1\n" DISC MECH TIME,
     "bad.yaml:7:1:", "did you mean 'discretization.spacing'?"},
    {"unknown key, no near one", HEAD DISC MECH TIME "output: {colour: red}\n",
     "bad.yaml:12:10:", "known keys here: times, directory, pictures"},
    {"unknown key in an entry", HEAD DISC MECH TIME "boundary:\n  b: {of: soil, presure: 0}\n",
     "bad.yaml:13:17:", "did you mean 'pressure'?"},
    {"bad entry name", HEAD DISC MECH TIME "probes:\n  \"a b\": {point: [0, 0]}\n",
     "bad.yaml:13:3:", "bad name 'a b' in 'probes'"},
    /* --- wrong types: kind of node (map / list / value), then the value's own syntax */
    {"string for a number", HEAD "discretization: {spacing: abc}\n" MECH TIME,
     "bad.yaml:7:27:", "'abc' is not a number; write a length such as '2 mm'"},
    {"list for a map", HEAD "discretization: [1, 2]\n" MECH TIME,
     "bad.yaml:7:17:", "'discretization' must be a map of keys, not a list"},
    {"map for a list",
     "name: t\ndimension: 2\ngeometry:\n  boxes:\n    soil: {min: {x: 0}, max: [1, 1]}\n",
     "bad.yaml:5:17:", "'geometry.boxes.soil.min' must be a list, not a map"},
    {"list for a value", HEAD DISC MECH "time: {end: [1], step: 0.1}\n",
     "bad.yaml:11:13:", "'time.end' must be a single value, not a list"},
    {"not a boolean", "name: t\ndimension: 2\nphysics: {flow: yes}\n",
     "bad.yaml:3:17:", "physics.flow = 'yes' is not a boolean; write true or false"},
    {"not an integer", "name: t\ndimension: 2.5\n", "bad.yaml:2:12:", "is not a whole number"},
    {"vector length",
     "name: t\ndimension: 2\ngeometry:\n  boxes:\n    soil: {min: [0, 0, 0], max: [1, 1]}\n",
     "bad.yaml:5:17:", "has 3 components but the scene is 2D; write 2 components"},
    /* --- missing keys: cited at the parent's key, 1:1 at the top level */
    {"missing top key", "dimension: 2\n", "bad.yaml:1:1:", "missing key 'name' at the top level"},
    {"missing key", HEAD "discretization: {horizon_ratio: 3}\n" MECH TIME,
     "bad.yaml:7:1:", "missing key 'spacing' in 'discretization'; add e.g. 'spacing: 2 mm'"},
    {"missing section", HEAD DISC MECH,
     "bad.yaml:1:1:", "missing key 'time.end' (there is no 'time' section)"},
    {"key without value", HEAD "discretization:\n  spacing:\n" MECH TIME,
     "bad.yaml:8:3:", "'discretization.spacing' has no value"},
    {"missing if mechanics", HEAD DISC "material: {bulk_modulus: 1 GPa}\n" TIME,
     "bad.yaml:8:1:", "missing key 'shear_modulus' in 'material'"},
    {"missing if flow", FHEAD DISC "material: {bulk_modulus: 1 GPa, shear_modulus: 1 GPa}\n" TIME,
     "bad.yaml:7:1:", "missing key 'porosity' in 'material'"},
    {"missing fracture", FHEAD DISC FMAT TIME,
     "bad.yaml:7:1:", "missing key 'fracture' in 'material'"},
    {"missing both of a pair", FHEAD DISC FMAT "  fracture: {damage_threshold: 0.4}\n" TIME,
     "bad.yaml:13:3:", "missing key 'critical_stretch' or 'fracture_energy'"},
    {"no box", "name: t\ndimension: 2\ngeometry:\n  boxes: {}\n",
     "bad.yaml:4:3:", "geometry.boxes has no box"},
    /* --- units: the unit is checked against the key's dimension (pp_units_parse) */
    {"unknown unit", HEAD "discretization: {spacing: 2 mmm}\n" MECH TIME,
     "bad.yaml:7:27:", "unknown unit 'mmm' in '2 mmm'; known units: m, km"},
    {"wrong dimension", HEAD "discretization: {spacing: 2 kPa}\n" MECH TIME,
     "bad.yaml:7:27:", "'2 kPa' is a pressure but this key needs a length; write e.g. '2 mm'"},
    /* --- impossible values: ranges from the key table, and geometric sanity */
    {"spacing <= 0", HEAD "discretization: {spacing: -2 mm}\n" MECH TIME,
     "bad.yaml:7:27:", "discretization.spacing = '-2 mm' is out of range; use a value > 0"},
    {"horizon_ratio < 1", HEAD "discretization: {spacing: 1 mm, horizon_ratio: 0.5}\n" MECH TIME,
     "bad.yaml:7:48:", "use a value >= 1"},
    {"jitter > spacing/4", HEAD "discretization: {spacing: 1 mm, jitter: 0.3 mm}\n" MECH TIME,
     "bad.yaml:7:41:",
     "more than a quarter of the spacing (0.001 m); lower it to at most 0.00025 m"},
    {"porosity outside (0,1)", HEAD DISC MECH "  porosity: 1.5\n" TIME,
     "bad.yaml:11:13:", "material.porosity = '1.5' is out of range; use a value in (0, 1)"},
    {"dimension 4", "name: t\ndimension: 4\n", "bad.yaml:2:12:", "use a value in [2, 3]"},
    {"min >= max",
     "name: t\ndimension: 2\ngeometry:\n  boxes:\n    soil: {min: [0, 1], max: [1, 1]}\n",
     "bad.yaml:5:17:", "min y = 1 m is not below max y = 1 m; make min < max"},
    {"saturation order",
     FHEAD DISC
     "material:\n  bulk_modulus: 1 GPa\n  shear_modulus: 1 GPa\n  porosity: 0.4\n"
     "  hydraulic_conductivity: 1e-8\n"
     "  retention: {n: 1.5, air_entry: 1 kPa, residual_saturation: 0.5, max_saturation: 0.4}\n" FRAC
         TIME,
     "bad.yaml:12:83:", "must exceed residual_saturation"},
    {"step > end", HEAD DISC MECH "time: {end: 1 hr, step: 2 hr}\n",
     "bad.yaml:11:25:", "time.step = '2 hr' is longer than time.end = '1 hr'"},
    {"output times order", GOOD2 "output: {times: [0.5, 0.2]}\n",
     "bad.yaml:12:23:", "list the times in strictly increasing order"},
    {"output time beyond end", GOOD2 "output: {times: [0.5, 2]}\n",
     "bad.yaml:12:23:", "is not in (0, time.end]"},
    {"region outside the body",
     GOOD2 "boundary:\n  far: {box: {min: [2, 2], max: [3, 3]}, "
           "displacement: [0, 0]}\n",
     "bad.yaml:13:14:", "region 'far' lies outside the body; the body spans [0, 1] x [0, 1] m"},
    {"pre-crack outside the body",
     "name: t\ndimension: 2\nphysics: {flow: false}\ngeometry:\n"
     "  boxes:\n    soil: {min: [0, 0], max: [1, 1]}\n  precracks:\n"
     "    c: {from: [0.5, 0.5], to: [1.5, 0.5]}\n",
     "bad.yaml:8:31:", "pre-crack 'c' lies outside the body"},
    {"3D pre-crack corner outside",
     "name: t\ndimension: 3\nphysics: {flow: false}\ngeometry:\n"
     "  boxes:\n    soil: {min: [0, 0, 0], max: [1, 1, 1]}\n  precracks:\n"
     "    c: {origin: [0.5, 0, 0], edge1: [0, 1, 0], edge2: [0, 0, 2]}\n",
     "bad.yaml:8:55:", "pre-crack 'c' lies outside the body: its corner (0.5, 0, 2) m"},
    {"parallel crack edges",
     "name: t\ndimension: 3\nphysics: {flow: false}\ngeometry:\n"
     "  boxes:\n    soil: {min: [0, 0, 0], max: [1, 1, 1]}\n  precracks:\n"
     "    c: {origin: [0.5, 0, 0], edge1: [0, 1, 0], edge2: [0, 0.5, 0]}\n",
     "bad.yaml:8:55:", "are parallel"},
    {"2D keys in a 3D crack",
     "name: t\ndimension: 3\ngeometry:\n  boxes:\n"
     "    soil: {min: [0, 0, 0], max: [1, 1, 1]}\n  precracks:\n    c: {from: [0, 0, 0]}\n",
     "bad.yaml:7:9:", "'from' is for 2D pre-cracks"},
    {"zero-length crack",
     "name: t\ndimension: 2\ngeometry:\n  boxes:\n"
     "    soil: {min: [0, 0], max: [1, 1]}\n  precracks:\n    c: {from: [0, 0], to: [0, 0]}\n",
     "bad.yaml:7:5:", "has zero length"},
    {"probe outside", GOOD2 "probes:\n  p: {point: [2, 0]}\n",
     "bad.yaml:13:14:", "probe 'p' lies outside the body"},
    {"probe points", GOOD2 "probes:\n  p: {line: {from: [0, 0], to: [1, 1], points: 1}}\n",
     "bad.yaml:13:48:", "probes.p.line.points = '1' is out of range; use a value in [2, 100000]"},
    /* --- regions: selection and conditions */
    {"unknown box in of", GOOD2 "boundary:\n  b: {of: mud, pressure: 0}\n",
     "bad.yaml:13:11:", "names no geometry box; the boxes are: soil"},
    {"no condition", GOOD2 "boundary:\n  b: {of: soil}\n",
     "bad.yaml:13:3:", "region 'b' has no condition"},
    {"no selection", GOOD2 "boundary:\n  b: {pressure: 0}\n",
     "bad.yaml:13:3:", "region 'b' has no selection"},
    {"z face in 2D", GOOD2 "boundary:\n  b: {of: soil, face: z+, displacement: [0, 0]}\n",
     "bad.yaml:13:23:", "needs a 3D scene; in 2D use x-, x+, y- or y+"},
    /* --- enum values */
    {"enum", HEAD "discretization: {spacing: 1 mm, partial_volume: cubic}\n" MECH TIME,
     "bad.yaml:7:49:", "'cubic' is not allowed; use one of: none, linear"},
    {"enum: coupling", GOOD2 "solver: {coupling: loose}\n",
     "bad.yaml:12:20:", "use one of: fixed_stress, paper, iterated"},
    {"enum: cascade", GOOD2 "solver: {cascade: fast}\n",
     "bad.yaml:12:19:", "'fast' is not allowed; use one of: strict, inside"},
    /* --- contradictions: reported at the later key, citing the earlier one */
    {"critical_stretch and fracture_energy",
     FHEAD DISC FMAT "  fracture: {critical_stretch: 0.01, fracture_energy: 10 J/m^2}\n" TIME,
     "bad.yaml:13:38:",
     "material.fracture.fracture_energy contradicts material.fracture.critical_stretch (at "
     "bad.yaml:13:14)"},
    {"displacement and velocity",
     GOOD2 "boundary:\n  b: {of: soil, displacement: [0, ~], "
           "velocity: [1 mm/s, 0]}\n",
     "bad.yaml:13:39:", "boundary.b.velocity contradicts boundary.b.displacement"},
    {"box and of",
     GOOD2 "boundary:\n  b: {box: {min: [0, 0], max: [1, 1]}, of: soil, pressure: 0}\n",
     "bad.yaml:13:40:", "boundary.b.of contradicts boundary.b.box"},
    {"pressure and evaporation",
     FGOOD "boundary:\n  top: {of: soil, pressure: 0, "
           "evaporation: {flux: 1e-7, suction_limit: 1 MPa}}\n",
     "bad.yaml:16:32:",
     "boundary.top.evaporation contradicts boundary.top.pressure (at bad.yaml:16:19)"},
    {"pressure and flux", FGOOD "boundary:\n  top: {of: soil, pressure: 0, flux: 1 mm/s}\n",
     "bad.yaml:16:32:", "boundary.top.flux contradicts boundary.top.pressure"},
    {"suction_limit and humidity",
     FGOOD "boundary:\n  top: {of: soil, evaporation: {flux: 1e-7, "
           "relative_humidity: 50 %, suction_limit: 1 MPa}}\n",
     "bad.yaml:16:70:", "give only one of suction_limit and relative_humidity"},
    {"neither suction_limit nor humidity",
     FGOOD "boundary:\n  top: {of: soil, evaporation: "
           "{flux: 1e-7}}\n",
     "bad.yaml:16:19:", "missing key 'suction_limit' or 'relative_humidity'"},
    {"flow condition without flow", GOOD2 "boundary:\n  b: {of: soil, pressure: 0}\n",
     "bad.yaml:13:17:", "boundary.b.pressure needs physics.flow"},
    {"mechanical condition without mechanics",
     "name: t\ndimension: 2\nphysics: {mechanics: false, fracture: false}\ngeometry:\n  boxes:\n"
     "    soil: {min: [0, 0], max: [1, 1]}\n" DISC FMAT TIME "boundary:\n  b: {of: soil, "
     "traction: [0, 1 kPa]}\n",
     "bad.yaml:16:17:", "boundary.b.traction needs physics.mechanics"},
    {"total stretch without flow",
     HEAD DISC MECH "  fracture: {critical_stretch: 0.01, stretch: "
                    "total}\n" TIME,
     "bad.yaml:11:47:", "stretch = total needs physics.flow"},
    {"keep with evaporation",
     FHEAD DISC FMAT "  fracture: {critical_stretch: 0.01, "
                     "broken_bond_fluid_force: keep}\n" TIME
                     "boundary:\n  top: {of: soil, face: y+, evaporation: "
                     "{flux: 1e-7, relative_humidity: 50 %}}\n",
     "bad.yaml:13:63:", "the literal 'keep' closes drying cracks (MODEL.md); use 'drop'"},
    {"fracture_flow without fracture",
     "name: t\ndimension: 2\nphysics: {fracture: false, "
     "fracture_flow: true}\n",
     "bad.yaml:3:43:", "fracture_flow needs physics.flow and physics.fracture"},
};
#define NROWS ((int)(sizeof rows / sizeof rows[0]))

/* ---------------------------------------------------------------- a tiny JSON validator */

static const char *json_value(const char *p, int depth);

static const char *json_ws(const char *p) {
  while (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r') ++p;
  return p;
}

static const char *json_string(const char *p) {
  if (*p++ != '"') return NULL;
  for (; *p != '"'; ++p) {
    if ((unsigned char)*p < 0x20) return NULL;
    if (*p == '\\') {
      ++p;
      if (*p == 'u') {
        for (int i = 1; i <= 4; ++i)
          if (!strchr("0123456789abcdefABCDEF", p[i]) || !p[i]) return NULL;
        p += 4;
      } else if (!*p || !strchr("\"\\/bfnrt", *p)) {
        return NULL;
      }
    }
  }
  return p + 1;
}

static const char *json_number(const char *p) {
  const char *s = p;
  if (*p == '-') ++p;
  if (*p < '0' || *p > '9') return NULL;
  if (*p == '0')
    ++p;
  else
    while (*p >= '0' && *p <= '9') ++p;
  if (*p == '.') {
    ++p;
    if (*p < '0' || *p > '9') return NULL;
    while (*p >= '0' && *p <= '9') ++p;
  }
  if (*p == 'e' || *p == 'E') {
    ++p;
    if (*p == '+' || *p == '-') ++p;
    if (*p < '0' || *p > '9') return NULL;
    while (*p >= '0' && *p <= '9') ++p;
  }
  return p > s ? p : NULL;
}

static const char *json_value(const char *p, int depth) {
  if (depth > 64) return NULL;
  p = json_ws(p);
  if (*p == '{' || *p == '[') {
    char close = *p == '{' ? '}' : ']';
    bool obj = *p == '{';
    p = json_ws(p + 1);
    if (*p == close) return p + 1;
    for (;;) {
      if (obj) {
        p = json_string(json_ws(p));
        if (!p) return NULL;
        p = json_ws(p);
        if (*p++ != ':') return NULL;
      }
      p = json_value(p, depth + 1);
      if (!p) return NULL;
      p = json_ws(p);
      if (*p == close) return p + 1;
      if (*p++ != ',') return NULL;
    }
  }
  if (*p == '"') return json_string(p);
  if (!strncmp(p, "true", 4)) return p + 4;
  if (!strncmp(p, "false", 5)) return p + 5;
  if (!strncmp(p, "null", 4)) return p + 4;
  return json_number(p);
}

static bool json_valid(const char *s) {
  const char *end = s ? json_value(s, 0) : NULL;
  return end && *json_ws(end) == '\0';
}

/* ---------------------------------------------------------------- helpers */

static pp_scene *load(const char *text, const char *const *sets, int nsets) {
  pp_scene *s = NULL;
  pp_error_clear();
  int rc = pp_scene_load_string(text, strlen(text), "bad.yaml", sets, nsets, &s);
  CHECK(rc == 0 && s, "load failed: %s", pp_error_message());
  return s;
}

/* A good 3D scene: the paper's bar, one evaporating face, a pre-crack, probes. */
static const char bar3d[] =
    "name: bar\n"
    "dimension: 3\n"
    "geometry:\n"
    "  boxes:\n"
    "    soil: {min: [0, 0, 0], max: [300 mm, 30 mm, 12 mm]}\n"
    "    mould: {min: [-2 mm, 0, 0], max: [0, 30 mm, 12 mm], porous: false}\n"
    "  precracks:\n"
    "    notch: {origin: [150 mm, 0, 0], edge1: [0, 0, 12 mm], edge2: [0, 5 mm, 0]}\n"
    "discretization: {spacing: 2 mm, horizon_ratio: 3.015, partial_volume: linear}\n"
    "material:\n"
    "  density: 2.65 g/cm^3\n"
    "  bulk_modulus: 70e4 kPa\n"
    "  shear_modulus: 300 MPa\n"
    "  porosity: 40 %\n"
    "  hydraulic_conductivity: 10 nm/s\n"
    "  retention: {n: 1.25, m: 0.45403, air_entry: 100 kPa}\n"
    "  fracture: {fracture_energy: 10 J/m^2, damage_threshold: 0.4}\n"
    "initial: {suction: 100 kPa}\n"
    "boundary:\n"
    "  top:\n"
    "    of: soil\n"
    "    face: z+\n"
    "    evaporation: {flux: 1e-7 m/s, relative_humidity: 50 %}\n"
    "  ends:\n"
    "    box: {min: [0, 0, 0], max: [0, 30 mm, 12 mm]}\n"
    "    displacement: [0, ~, null]\n"
    "    velocity: [null, 1 mm/s, null]\n"
    "    unbreakable: 4 mm\n"
    "time: {end: 6 hr, step: 1 s}\n"
    "solver: {coupling: iterated, cascade: inside}\n"
    "output: {times: [1 hr, 6 hr], pictures: false}\n"
    "probes:\n"
    "  mid: {point: [150 mm, 15 mm, 6 mm]}\n"
    "  axis: {line: {from: [0, 15 mm, 6 mm], to: [300 mm, 15 mm, 6 mm], points: 31}}\n";

/* The minimal 2D scene: every default the brief names, and locations of what later layers
 * cite (box and spacing sources). */
static void check_good_2d(void) {
  pp_scene *s = load(GOOD2, NULL, 0);
  if (!s) return;
  CHECK(!strcmp(s->name, "t"), "name %s", s->name);
  CHECK(!strcmp(s->path, "bad.yaml"), "path %s", s->path);
  CHECK_EQ(s->dim, 2);
  CHECK(s->physics.mechanics && !s->physics.flow && !s->physics.fracture, "physics switches");
  CHECK(!s->physics.fracture_flow && !s->physics.gravity && !s->physics.dynamics, "defaults");
  CHECK_EQ(s->nboxes, 1);
  CHECK(s->boxes[0].porous, "porous default");
  CHECK_NEAR(s->boxes[0].max[1], 1.0, 0);
  CHECK_EQ(s->boxes[0].src.line, 6);
  CHECK_EQ(s->boxes[0].src.col, 5);
  CHECK_NEAR(s->disc.spacing, 0.1, 0);
  CHECK_NEAR(s->disc.horizon_ratio, 3.05, 0);
  CHECK(s->disc.partial_volume == PP_PARTIAL_NONE, "partial volume default");
  CHECK_EQ(s->disc.src.line, 7);
  CHECK_NEAR(s->mat.density, 2000, 0);
  CHECK_NEAR(s->mat.bulk_modulus, 1e9, 0);
  CHECK_NEAR(s->mat.porosity, 0.3, 0); /* default without flow */
  CHECK_NEAR(s->mat.water_density, 1000, 0);
  CHECK_NEAR(s->mat.water_bulk_modulus, 2.2e9, 0);
  CHECK_NEAR(s->mat.water_viscosity, 1e-3, 0);
  CHECK(s->mat.fracture.stretch == PP_STRETCH_KINEMATIC, "kinematic without flow");
  CHECK_NEAR(s->mat.fracture.damage_threshold, 0.5, 0);
  CHECK(!s->mat.fracture.keep_broken_fluid_force, "drop by default");
  CHECK_NEAR(s->init.suction, 0, 0);
  CHECK_NEAR(s->init.effective_stress, 0, 0);
  CHECK(!s->init.effective_stress_given, "p'_0 not given");
  CHECK_EQ(s->nregions, 0);
  CHECK_EQ(s->ncracks, 0);
  CHECK_EQ(s->nprobes, 0);
  CHECK_NEAR(s->time.end, 1, 0);
  CHECK_NEAR(s->time.step, 0.1, 0);
  CHECK(s->solver.coupling == PP_COUPLING_FIXED_STRESS, "coupling default");
  CHECK(s->solver.cascade == PP_CASCADE_STRICT, "cascade default");
  CHECK_EQ(s->output.ntimes, 1);
  CHECK_NEAR(s->output.times[0], 1, 0);
  CHECK(!strcmp(s->output.directory, "results/t"), "directory %s", s->output.directory);
  CHECK(s->output.pictures, "pictures default");
  char *j = pp_scene_to_json(s);
  CHECK(json_valid(j), "2D JSON invalid: %s", j ? j : "(null)");
  free(j);
  pp_scene_destroy(&s);
  CHECK(s == NULL, "destroy nulls the pointer");
  pp_scene_destroy(&s); /* accepts NULL */
  pp_scene_destroy(NULL);
}

/* The 3D bar: unit conversions, the computed p'_0 and Kelvin suction, regions with free
 * components, and the JSON text.  Called for the string and for the same scene on disk. */
static void check_good_3d(pp_scene *s) {
  CHECK_EQ(s->dim, 3);
  CHECK(s->physics.flow && s->physics.fracture && s->physics.fracture_flow, "flow && fracture");
  CHECK_EQ(s->nboxes, 2);
  CHECK_NEAR(s->boxes[0].max[0], 0.3, 0);
  CHECK_NEAR(s->boxes[0].max[2], 0.012, 0);
  CHECK(!s->boxes[1].porous, "mould not porous");
  CHECK_EQ(s->ncracks, 1);
  CHECK_NEAR(s->cracks[0].a[0], 0.15, 0);
  CHECK_NEAR(s->cracks[0].b[2], 0.012, 0);
  CHECK_NEAR(s->cracks[0].c[1], 0.005, 0);
  CHECK_NEAR(s->disc.spacing, 0.002, 0);
  CHECK_NEAR(s->disc.horizon_ratio, 3.015, 0);
  CHECK(s->disc.partial_volume == PP_PARTIAL_LINEAR, "linear");
  CHECK_NEAR(s->mat.density, 2650, 1e-9);
  CHECK_NEAR(s->mat.bulk_modulus, 7e8, 0);
  CHECK_NEAR(s->mat.shear_modulus, 3e8, 0);
  CHECK_NEAR(s->mat.porosity, 0.4, 0);
  CHECK_NEAR(s->mat.hydraulic_conductivity, 1e-8, 0);
  CHECK_NEAR(s->mat.retention.n, 1.25, 0);
  CHECK_NEAR(s->mat.retention.m, 0.45403, 0);
  CHECK(s->mat.retention.m_given, "m given");
  CHECK_NEAR(s->mat.retention.air_entry, 1e5, 0);
  CHECK_NEAR(s->mat.retention.residual, 0, 0);
  CHECK_NEAR(s->mat.retention.maximum, 1, 0);
  CHECK_NEAR(s->mat.fracture.fracture_energy, 10, 0);
  CHECK_NEAR(s->mat.fracture.critical_stretch, 0, 0);
  CHECK(s->mat.fracture.stretch == PP_STRETCH_TOTAL, "total with flow");
  CHECK_NEAR(s->mat.fracture.damage_threshold, 0.4, 0);
  /* p'_0 = -S_r(s0) s0, S_r = [1 + (s0/s_a)^n]^-m = 2^-0.45403 = 0.7300 (MODEL.md) */
  CHECK_NEAR(s->init.suction, 1e5, 0);
  CHECK_NEAR(s->init.effective_stress, -pow(2.0, -0.45403) * 1e5, 1e-6);
  CHECK_NEAR(s->init.effective_stress, -73.0e3, 1.0);
  CHECK(!s->init.effective_stress_given, "computed p'_0");
  CHECK_EQ(s->nregions, 2);
  const pp_region_def *top = &s->regions[0], *ends = &s->regions[1];
  CHECK(!strcmp(top->name, "top") && !top->sel_box && top->of_box == 0, "top selection");
  CHECK(top->face == PP_FACE_ZMAX && top->layers == 1, "top face");
  CHECK(top->has == PP_BC_EVAPORATION, "top has %u", top->has);
  CHECK_NEAR(top->evap_flux, 1e-7, 0);
  CHECK_NEAR(top->evap_relative_humidity, 0.5, 0);
  CHECK_NEAR(top->evap_temperature, 293.15, 0);
  /* Kelvin: s = -(1000 * 8.314462618 * 293.15 / 0.018015) ln 0.5 = 93.78 MPa */
  CHECK_NEAR(top->evap_suction_limit, -(1000 * 8.314462618 * 293.15 / 0.018015) * log(0.5), 1e-3);
  CHECK_NEAR(top->evap_suction_limit, 93.78e6, 0.01e6);
  CHECK(ends->sel_box && ends->face == PP_FACE_NONE, "ends selection");
  CHECK(ends->has == (PP_BC_DISPLACEMENT | PP_BC_VELOCITY), "ends has %u", ends->has);
  CHECK(ends->comp[0] && ends->comp[1] && !ends->comp[2], "comp");
  CHECK(ends->disp_comp[0] && !ends->disp_comp[1] && !ends->disp_comp[2], "disp_comp");
  CHECK(!ends->vel_comp[0] && ends->vel_comp[1] && !ends->vel_comp[2], "vel_comp");
  CHECK_NEAR(ends->vel[1], 1e-3, 0);
  CHECK_NEAR(ends->unbreakable, 4e-3, 0);
  CHECK_NEAR(s->time.end, 21600, 0);
  CHECK_NEAR(s->time.step, 1, 0);
  CHECK(s->solver.coupling == PP_COUPLING_ITERATED, "iterated");
  CHECK(s->solver.cascade == PP_CASCADE_INSIDE, "cascade inside");
  CHECK_EQ(s->output.ntimes, 2);
  CHECK_NEAR(s->output.times[0], 3600, 0);
  CHECK(!s->output.pictures, "pictures off");
  CHECK(!strcmp(s->output.directory, "results/bar"), "directory %s", s->output.directory);
  CHECK_EQ(s->nprobes, 2);
  CHECK_EQ(s->probes[0].points, 1);
  CHECK_NEAR(s->probes[0].b[1], 0.015, 0);
  CHECK_EQ(s->probes[1].points, 31);
  CHECK_NEAR(s->probes[1].b[0], 0.3, 0);
  char *j = pp_scene_to_json(s);
  CHECK(json_valid(j), "3D JSON invalid: %s", j ? j : "(null)");
  if (j) {
    CHECK_CONTAINS(j, "\"boxes\":{\"soil\":{\"min\":[0,0,0],\"max\":[0.29999999999999999,");
    CHECK_CONTAINS(j, "\"displacement\":[0,null,null]");
    CHECK_CONTAINS(j, "\"velocity\":[null,0.001,null]");
    CHECK_CONTAINS(j, "\"fracture_energy\":10");
    CHECK_CONTAINS(j, "\"coupling\":\"iterated\"");
    CHECK_CONTAINS(j, "\"cascade\":\"inside\"");
    CHECK_CONTAINS(j, "\"times\":[3600,21600]");
  }
  free(j);
}

/** Random damage to a good scene: must return 0 or PP_ERR_INPUT, never crash. */
static void fuzz(void) {
  size_t n = strlen(bar3d);
  char *buf = malloc(n + 64);
  uint64_t x = 88172645463325252ull;
  int crashes = 0, loaded = 0;
  for (int it = 0; it < 3000 && buf; ++it) {
    memcpy(buf, bar3d, n + 1);
    int edits = 1 + it % 4;
    for (int e = 0; e < edits; ++e) {
      x ^= x << 13, x ^= x >> 7, x ^= x << 17; /* xorshift64 */
      size_t at = (size_t)(x % n);
      static const char pool[] = "[]{}:,-&*!'\"#\n \t0.e9%|>?~\\\xc2\xb5\xff";
      buf[at] = pool[(x >> 32) % (sizeof pool - 1)];
    }
    pp_scene *s = NULL;
    int rc = pp_scene_load_string(buf, n, "fuzz.yaml", NULL, 0, &s);
    if (rc == 0) {
      ++loaded;
      char *j = pp_scene_to_json(s);
      if (!json_valid(j)) ++crashes;
      free(j);
      pp_scene_destroy(&s);
    } else if (rc != PP_ERR_INPUT || s != NULL || strncmp(pp_error_message(), "fuzz.yaml:", 10)) {
      ++crashes;
      fprintf(stderr, "fuzz: rc %d, message '%s'\n", rc, pp_error_message());
    }
  }
  CHECK_EQ(crashes, 0);
  CHECK(loaded > 0, "no mutation loaded");
  free(buf);
}

int main(void) {
  /* --- the table of bad scenes: return code, NULL out, location prefix, words, one line, a
   * remedy after "; " */
  for (int i = 0; i < NROWS; ++i) {
    pp_scene *s = (pp_scene *)&s; /* must be set to NULL on failure */
    pp_error_clear();
    int rc = pp_scene_load_string(rows[i].text, strlen(rows[i].text), "bad.yaml", NULL, 0, &s);
    const char *m = pp_error_message();
    CHECK(rc == PP_ERR_INPUT, "[%s] rc %d", rows[i].what, rc);
    CHECK(s == NULL, "[%s] out not NULL", rows[i].what);
    CHECK(!strncmp(m, rows[i].where, strlen(rows[i].where)), "[%s] '%s' does not start with '%s'",
          rows[i].what, m, rows[i].where);
    CHECK(strstr(m, rows[i].says) != NULL, "[%s] '%s' does not contain '%s'", rows[i].what, m,
          rows[i].says);
    CHECK(strchr(m, '\n') == NULL, "[%s] message is not one line", rows[i].what);
    CHECK(strstr(m, "; ") != NULL, "[%s] message has no remedy: %s", rows[i].what, m);
    if (getenv("T102_VERBOSE")) printf("%-40s %s\n", rows[i].what, m);
  }

  /* --- the right SI values and defaults */
  check_good_2d();
  pp_scene *s = load(bar3d, NULL, 0);
  if (s) check_good_3d(s);
  pp_scene_destroy(&s);

  /* --- from a file (workdir = tests/), and a file that is not there */
  s = NULL;
  int rc = pp_scene_load("scenes/bar-3d.yaml", NULL, 0, &s);
  CHECK(rc == 0, "scenes/bar-3d.yaml: %s", pp_error_message());
  if (s) {
    check_good_3d(s);
    CHECK(!strcmp(s->path, "scenes/bar-3d.yaml"), "path %s", s->path);
    CHECK(!strcmp(s->regions[0].src.file, "scenes/bar-3d.yaml"), "src.file");
    CHECK_EQ(s->regions[0].src.line, 20);
  }
  pp_scene_destroy(&s);
  rc = pp_scene_load("scenes/no-such-file.yaml", NULL, 0, &s);
  CHECK(rc == PP_ERR_INPUT && !s, "missing file rc %d", rc);
  CHECK_CONTAINS(pp_error_message(), "scenes/no-such-file.yaml:1:1: cannot open");

  /* --- size limit */
  size_t big = (4u << 20) + 1;
  char *huge = malloc(big);
  if (huge) {
    memset(huge, ' ', big);
    rc = pp_scene_load_string(huge, big, "big.yaml", NULL, 0, &s);
    CHECK(rc == PP_ERR_INPUT, "huge rc %d", rc);
    CHECK_CONTAINS(pp_error_message(), "big.yaml:1:1: the scene is larger than 4 MiB");
    free(huge);
  }
  /* --- an empty scene, and text that is not NUL-terminated */
  rc = pp_scene_load_string("", 0, "empty.yaml", NULL, 0, &s);
  CHECK_CONTAINS(pp_error_message(), "empty.yaml:1:1: missing key 'name'");
  rc = pp_scene_load_string(GOOD2 "junk", strlen(GOOD2), "cut.yaml", NULL, 0, &s);
  CHECK(rc == 0, "length-limited text: %s", pp_error_message());
  pp_scene_destroy(&s);

  /* --- pp_scene_error_at for later layers */
  pp_src at = {"scene.yaml", 12, 5};
  rc = pp_scene_error_at(at, "region '%s' selects no point; %s", "top", "enlarge its box");
  CHECK(rc == PP_ERR_INPUT && pp_error_code() == PP_ERR_INPUT, "error_at rc");
  CHECK(!strcmp(pp_error_message(),
                "scene.yaml:12:5: region 'top' selects no point; enlarge its box"),
        "error_at message '%s'", pp_error_message());

  /* --- the reference table has a row per key and well-formed rows */
  const char *md = pp_scene_reference_markdown();
  CHECK(md == pp_scene_reference_markdown(), "reference is static");
  CHECK_CONTAINS(md, "| key | type / unit | default | allowed | meaning |");
  CHECK_CONTAINS(md, "| `discretization.spacing` | length (m) | required | > 0 |");
  CHECK_CONTAINS(md, "| `material.porosity` | dimensionless |");
  CHECK_CONTAINS(md, "`boundary.<name>.evaporation.relative_humidity`");
  CHECK_CONTAINS(md, "`probes.<name>.line.points`");
  int lines = 0, bad_lines = 0;
  for (const char *p = md; *p; ++lines) {
    const char *nl = strchr(p, '\n');
    if (p[0] != '|' || !nl || nl[-1] != '|') ++bad_lines;
    p = nl ? nl + 1 : p + strlen(p);
  }
  CHECK(lines > 80, "only %d reference lines", lines);
  CHECK_EQ(bad_lines, 0);

  fuzz();
  return check_status("t102-scene-errors");
}
