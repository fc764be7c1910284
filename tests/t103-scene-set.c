/*
 * t103-scene-set — `--set key.path=value` overrides.
 *
 * Covers every public-contract path (numbers with units, a list in flow form), paths through
 * named collections, replacement of one of a mutually exclusive pair, creation of sections
 * the file lacks, and the errors: unknown key (with suggestion), unknown collection entry
 * (listing the names), missing '=', a path into a value, YAML errors in the value, and values
 * found invalid later — all located at --set:N:COL.  The JSON of an overridden scene must
 * carry the new values.
 */
#include <math.h>
#include <stdlib.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/scene.h"

/* A 2D drying slab: flow and fracture on, fracture_energy given, a suction-limited top. */
static const char base[] =
    "name: slab\n"                                               /* 1 */
    "dimension: 2\n"                                             /* 2 */
    "geometry:\n"                                                /* 3 */
    "  boxes:\n"                                                 /* 4 */
    "    soil: {min: [0, 0], max: [1 m, 200 mm]}\n"              /* 5 */
    "discretization: {spacing: 5 mm}\n"                          /* 6 */
    "material:\n"                                                /* 7 */
    "  bulk_modulus: 1 GPa\n"                                    /* 8 */
    "  shear_modulus: 0.5 GPa\n"                                 /* 9 */
    "  porosity: 0.4\n"                                          /* 10 */
    "  hydraulic_conductivity: 1e-8 m/s\n"                       /* 11 */
    "  retention: {n: 1.25, air_entry: 100 kPa}\n"               /* 12 */
    "  fracture: {fracture_energy: 10 J/m^2}\n"                  /* 13 */
    "boundary:\n"                                                /* 14 */
    "  top:\n"                                                   /* 15 */
    "    of: soil\n"                                             /* 16 */
    "    face: y+\n"                                             /* 17 */
    "    evaporation: {flux: 1e-7 m/s, suction_limit: 10 MPa}\n" /* 18 */
    "  bottom: {of: soil, face: y-, displacement: [~, 0]}\n"     /* 19 */
    "time: {end: 6 hr, step: 60 s}\n";                           /* 20 */

/** Load `base` with overrides; NULL (and the message in pp_error_message) on failure. */
static pp_scene *load(const char *const *sets, int n) {
  pp_scene *s = NULL;
  pp_error_clear();
  pp_scene_load_string(base, strlen(base), "slab.yaml", sets, n, &s);
  return s;
}

/** Overrides must load; report the message if not. */
static pp_scene *load_ok(const char *const *sets, int n) {
  pp_scene *s = load(sets, n);
  CHECK(s != NULL, "overrides refused: %s", pp_error_message());
  return s;
}

/** Overrides must fail with a message starting `where` and containing `says`. */
static void load_bad(const char *const *sets, int n, const char *where, const char *says) {
  pp_scene *s = load(sets, n);
  const char *m = pp_error_message();
  CHECK(s == NULL, "accepted %s", sets[n - 1]);
  CHECK(pp_error_code() == PP_ERR_INPUT, "code %d for %s", pp_error_code(), sets[n - 1]);
  CHECK(!strncmp(m, where, strlen(where)), "'%s' does not start with '%s'", m, where);
  CHECK(strstr(m, says) != NULL, "'%s' does not contain '%s'", m, says);
  pp_scene_destroy(&s);
}

static void public_paths(void) {
  const char *sets[] = {
      "discretization.spacing=4mm",
      "discretization.horizon_ratio=4",
      "time.end=2 hr",
      "time.step=30 s",
      "material.bulk_modulus=2 GPa",
      "material.shear_modulus=1.5GPa",
      "material.porosity=35 %",
      "material.hydraulic_conductivity=5 nm/s",
      "material.retention.n=1.5",
      "material.retention.m=0.3",
      "material.retention.air_entry=50 kPa",
      "material.fracture.critical_stretch=0.002",
      "initial.suction=50 kPa",
      "output.times=[1 hr, 2 hr]",
  };
  pp_scene *s = load_ok(sets, (int)(sizeof sets / sizeof sets[0]));
  if (!s) return;
  CHECK_NEAR(s->disc.spacing, 0.004, 0);
  CHECK_NEAR(s->disc.horizon_ratio, 4, 0);
  CHECK_NEAR(s->time.end, 7200, 0);
  CHECK_NEAR(s->time.step, 30, 0);
  CHECK_NEAR(s->mat.bulk_modulus, 2e9, 0);
  CHECK_NEAR(s->mat.shear_modulus, 1.5e9, 0);
  CHECK_NEAR(s->mat.porosity, 0.35, 0);
  CHECK_NEAR(s->mat.hydraulic_conductivity, 5e-9, 0);
  CHECK_NEAR(s->mat.retention.n, 1.5, 0);
  CHECK_NEAR(s->mat.retention.m, 0.3, 0);
  CHECK(s->mat.retention.m_given, "m from --set counts as given");
  CHECK_NEAR(s->mat.retention.air_entry, 5e4, 0);
  /* critical_stretch replaced fracture_energy (a mutually exclusive pair) */
  CHECK_NEAR(s->mat.fracture.critical_stretch, 0.002, 0);
  CHECK_NEAR(s->mat.fracture.fracture_energy, 0, 0);
  /* p'_0 follows the overridden suction and curve: -S_r(50 kPa) * 50 kPa with s/s_a = 1 */
  CHECK_NEAR(s->init.suction, 5e4, 0);
  CHECK_NEAR(s->init.effective_stress, -pow(2.0, -0.3) * 5e4, 1e-6);
  CHECK_EQ(s->output.ntimes, 2);
  CHECK_NEAR(s->output.times[0], 3600, 0);
  CHECK_NEAR(s->output.times[1], 7200, 0);
  /* the JSON carries the overridden values */
  char *j = pp_scene_to_json(s);
  CHECK(j != NULL, "json");
  if (j) {
    CHECK_CONTAINS(j, "\"spacing\":0.0040000000000000001");
    CHECK_CONTAINS(j, "\"critical_stretch\":0.002");
    CHECK(strstr(j, "fracture_energy") == NULL, "fracture_energy still in %s", j);
    CHECK_CONTAINS(j, "\"times\":[3600,7200]");
    CHECK_CONTAINS(j, "\"porosity\":0.34999999999999998");
  }
  free(j);
  pp_scene_destroy(&s);
}

static void collections_and_sections(void) {
  /* through named collections; a whole new entry; a section the file lacks */
  const char *sets[] = {
      "boundary.top.evaporation.flux=2e-7 m/s",
      "geometry.boxes.soil.max=[2 m, 300 mm]",
      "boundary.top.evaporation.relative_humidity=50 %", /* replaces suction_limit */
      "boundary.left={of: soil, face: x-, displacement: [0, ~]}",
      "solver.coupling=paper",
      "output.pictures=false",
      "physics.gravity=true",
      "probes.mid={point: [1 m, 100 mm]}",
  };
  pp_scene *s = load_ok(sets, (int)(sizeof sets / sizeof sets[0]));
  if (!s) return;
  CHECK_EQ(s->nregions, 3);
  const pp_region_def *top = &s->regions[0];
  CHECK_NEAR(top->evap_flux, 2e-7, 0);
  CHECK_NEAR(top->evap_relative_humidity, 0.5, 0);
  CHECK(fabs(top->evap_suction_limit - 93.78e6) < 0.01e6, "Kelvin suction %g",
        top->evap_suction_limit);
  CHECK_NEAR(s->boxes[0].max[0], 2, 0);
  CHECK_NEAR(s->boxes[0].max[1], 0.3, 0);
  CHECK(!strcmp(s->regions[2].name, "left") && s->regions[2].face == PP_FACE_XMIN, "new region");
  CHECK(s->regions[2].disp_comp[0] && !s->regions[2].disp_comp[1], "new region components");
  /* locations of override values point into the override */
  CHECK(!strcmp(s->regions[2].src.file, "--set"), "src.file %s", s->regions[2].src.file);
  CHECK_EQ(s->regions[2].src.line, 4);
  CHECK_EQ(s->regions[2].src.col, 10);
  CHECK(s->solver.coupling == PP_COUPLING_PAPER, "coupling");
  CHECK(!s->output.pictures && s->physics.gravity, "bools");
  CHECK_EQ(s->nprobes, 1);
  CHECK_NEAR(s->probes[0].a[0], 1, 0);
  char *j = pp_scene_to_json(s);
  if (j) {
    CHECK_CONTAINS(j, "\"relative_humidity\":0.5");
    CHECK_CONTAINS(j, "\"left\":{\"of\":\"soil\",\"face\":\"x-\"");
    CHECK_CONTAINS(j, "\"coupling\":\"paper\"");
  }
  free(j);
  pp_scene_destroy(&s);

  /* the later of two overrides wins; a null value removes a key (default comes back) */
  const char *twice[] = {"time.step=10 s", "time.step=20 s", "discretization.horizon_ratio=~"};
  s = load_ok(twice, 3);
  if (s) {
    CHECK_NEAR(s->time.step, 20, 0);
    CHECK_NEAR(s->disc.horizon_ratio, 3.05, 0);
  }
  pp_scene_destroy(&s);
  /* setting the other of a pair back: fracture_energy replaces critical_stretch */
  const char *back[] = {"material.fracture.critical_stretch=0.002",
                        "material.fracture.fracture_energy=20 J/m^2"};
  s = load_ok(back, 2);
  if (s) {
    CHECK_NEAR(s->mat.fracture.fracture_energy, 20, 0);
    CHECK_NEAR(s->mat.fracture.critical_stretch, 0, 0);
  }
  pp_scene_destroy(&s);
}

static void errors(void) {
  /* unknown keys in the path, with the nearest known key */
  load_bad((const char *[]){"discretization.spaceing=4mm"}, 1,
           "--set:1:16:", "unknown key 'spaceing' in 'discretization'; did you mean 'spacing'?");
  load_bad((const char *[]){"time.end=1 hr", "spacing=4mm"}, 2,
           "--set:2:1:", "did you mean 'discretization.spacing'?");
  load_bad((const char *[]){"materail.porosity=0.3"}, 1,
           "--set:1:1:", "unknown key 'materail' at the top level; did you mean 'material'?");
  load_bad((const char *[]){"boundary.top.evaporation.flx=1"}, 1,
           "--set:1:26:", "did you mean 'flux'?");
  /* a collection entry the file does not have: list the names */
  load_bad((const char *[]){"boundary.nosuch.pressure=0"}, 1,
           "--set:1:10:", "'boundary' has no entry named 'nosuch'; existing names: top, bottom");
  load_bad((const char *[]){"probes.p.point=[0, 0]"}, 1,
           "--set:1:8:", "'probes' has no entry named 'p'; the scene has none");
  /* malformed overrides */
  load_bad((const char *[]){"discretization.spacing"}, 1,
           "--set:1:1:", "missing '=' in 'discretization.spacing'; write key.path=value");
  load_bad((const char *[]){"=4mm"}, 1, "--set:1:1:", "no key path before '='");
  load_bad((const char *[]){"discretization..spacing=4mm"}, 1, "--set:1:16:", "empty key in path");
  load_bad((const char *[]){"time.end.unit=s"}, 1,
           "--set:1:6:", "'time.end' takes a value and has no keys");
  load_bad((const char *[]){"output.times=[1 hr, 2 hr"}, 1,
           "--set:1:25:", "YAML syntax error: did not find expected ',' or ']'");
  load_bad((const char *[]){"time.end=*a"}, 1, "--set:1:10:", "aliases");
  /* values from an override found invalid later: located in the override text */
  load_bad((const char *[]){"time.end=1 hr", "time.step=abc"}, 2,
           "--set:2:11:", "time.step: 'abc' is not a number; write a time such as '6 hr'");
  load_bad((const char *[]){"discretization.spacing=-1 mm"}, 1,
           "--set:1:24:", "discretization.spacing = '-1 mm' is out of range; use a value > 0");
  load_bad((const char *[]){"material.porosity=2 kPa"}, 1,
           "--set:1:19:", "'2 kPa' is a pressure but this key needs a plain number");
  load_bad((const char *[]){"output.times=[1 hr, 30 min]"}, 1,
           "--set:1:21:", "strictly increasing");
  load_bad((const char *[]){"geometry.boxes.soil.max=[1 m]"}, 1,
           "--set:1:25:", "has 1 component but the scene is 2D");
  load_bad((const char *[]){"boundary.left={of: soil, colour: red}"}, 1,
           "--set:1:26:", "unknown key 'colour' in 'boundary.left'");
  load_bad((const char *[]){"material.retention={n: 1.5}"}, 1,
           "--set:1:10:", "missing key 'air_entry' in 'material.retention'");
  /* a contradiction created by an override cites the override and the file */
  load_bad((const char *[]){"boundary.top.pressure=0"}, 1, "--set:1:14:",
           "boundary.top.pressure contradicts boundary.top.evaporation (at slab.yaml:18:5)");
  load_bad((const char *[]){"physics.flow=false"}, 1,
           "slab.yaml:18:5:", "boundary.top.evaporation needs physics.flow");
  load_bad((const char *[]){"material.fracture.broken_bond_fluid_force=keep"}, 1,
           "--set:1:43:", "the literal 'keep' closes drying cracks (MODEL.md); use 'drop'");
  /* a section that is a value in the file cannot be descended into */
  const char flat[] = "name: x\ntime: 5\n";
  pp_scene *s = NULL;
  const char *into[] = {"time.end=1"};
  int rc = pp_scene_load_string(flat, strlen(flat), "flat.yaml", into, 1, &s);
  CHECK(rc == PP_ERR_INPUT && !s, "rc %d", rc);
  CHECK_CONTAINS(pp_error_message(),
                 "--set:1:1: cannot set 'time.end': 'time' at flat.yaml:2:7 "
                 "is not a map");
}

int main(void) {
  public_paths();
  collections_and_sections();
  errors();
  /* overrides through pp_scene_load as well (workdir = tests/) */
  pp_scene *s = NULL;
  const char *sets[] = {"discretization.spacing=3 mm", "initial.suction=0"};
  int rc = pp_scene_load("scenes/bar-3d.yaml", sets, 2, &s);
  CHECK(rc == 0, "%s", pp_error_message());
  if (s) {
    CHECK_NEAR(s->disc.spacing, 0.003, 0);
    CHECK_NEAR(s->init.effective_stress, 0, 0);
    CHECK(!strcmp(s->disc.src.file, "--set") && s->disc.src.line == 1 && s->disc.src.col == 24,
          "disc.src %s:%d:%d", s->disc.src.file, s->disc.src.line, s->disc.src.col);
  }
  pp_scene_destroy(&s);
  return check_status("t103-scene-set");
}
