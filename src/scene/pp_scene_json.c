/*
 * pp_scene_json.c — the resolved scene as one JSON object (pp_scene_to_json).
 *
 * Keys mirror the YAML paths, every default is filled in, values are SI, doubles are printed
 * with %.17g (round-trip exact), strings are JSON-escaped.  Vectors have `dimension`
 * components; a free displacement / velocity component is null.  Only the conditions a
 * region has are written.  The text is built in a growing buffer; NULL if out of memory.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/scene.h"

/* ---------------------------------------------------------------- the output buffer */

/** A growing output buffer; `bad` latches the first allocation failure, after which every
 * put() is a no-op and pp_scene_to_json returns NULL (one check at the end, not per call). */
typedef struct {
  char *p;
  size_t n, cap;
  bool bad;
} sbuf;

static void put(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(sbuf *b, const char *fmt, ...) {
  if (b->bad) return;
  /* Try to format into the free space; if it did not fit, grow to at least the needed size
   * and format again (vsnprintf reports the full length even when it truncates). */
  for (;;) {
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(b->p + b->n, b->cap - b->n, fmt, ap);
    va_end(ap);
    if (w < 0) {
      b->bad = true;
      return;
    }
    if ((size_t)w < b->cap - b->n) {
      b->n += (size_t)w;
      return;
    }
    size_t cap = 2 * b->cap + (size_t)w;
    char *np = realloc(b->p, cap);
    if (!np) {
      b->bad = true;
      return;
    }
    b->p = np;
    b->cap = cap;
  }
}

/** A JSON string literal.  Quotes, backslashes and control bytes are escaped; other bytes
 * pass through (the tree holds UTF-8 only: libyaml validates its input). */
static void put_str(sbuf *b, const char *s) {
  put(b, "\"");
  for (const unsigned char *c = (const unsigned char *)s; *c; ++c) {
    if (*c == '"' || *c == '\\')
      put(b, "\\%c", *c);
    else if (*c < 0x20)
      put(b, "\\u%04x", *c);
    else
      put(b, "%c", *c);
  }
  put(b, "\"");
}

/** `"k":` for a key that may need escaping (entry names are restricted, but cheaply safe). */
static void put_key(sbuf *b, const char *k) {
  put_str(b, k);
  put(b, ":");
}

/** `"k":v` with v round-trip exact (%.17g); the validators guarantee v is finite. */
static void put_num(sbuf *b, const char *k, double v) { put(b, "\"%s\":%.17g", k, v); }

/** A vector of `dim` components; comp (may be NULL) marks which are set (others null). */
static void put_vec(sbuf *b, const char *k, const double *v, int dim, const bool *comp) {
  put(b, "\"%s\":[", k);
  for (int d = 0; d < dim; ++d) {
    if (d) put(b, ",");
    if (comp && !comp[d])
      put(b, "null");
    else
      put(b, "%.17g", v[d]);
  }
  put(b, "]");
}

static const char *tf(bool v) { return v ? "true" : "false"; }

/* ---------------------------------------------------------------- sections */

/** geometry: {boxes: {name: {min, max, porous}}, precracks: {name: {from, to} | {origin,
 * edge1, edge2}}} — the crack keys follow the scene's dimension as in the YAML. */
static void put_geometry(sbuf *b, const pp_scene *s) {
  put(b, ",\"geometry\":{\"boxes\":{");
  for (int i = 0; i < s->nboxes; ++i) {
    const pp_box_def *x = &s->boxes[i];
    put(b, "%s", i ? "," : "");
    put_key(b, x->name);
    put(b, "{");
    put_vec(b, "min", x->min, s->dim, NULL);
    put(b, ",");
    put_vec(b, "max", x->max, s->dim, NULL);
    put(b, ",\"porous\":%s,\"stiffness_factor\":%.17g}", tf(x->porous), x->stiffness_factor);
  }
  /* pre-cracks: the YAML keys of the scene's dimension */
  put(b, "},\"precracks\":{");
  for (int i = 0; i < s->ncracks; ++i) {
    const pp_crack_def *k = &s->cracks[i];
    put(b, "%s", i ? "," : "");
    put_key(b, k->name);
    put(b, "{");
    if (s->dim == 2) {
      put_vec(b, "from", k->a, 2, NULL);
      put(b, ",");
      put_vec(b, "to", k->b, 2, NULL);
    } else {
      put_vec(b, "origin", k->a, 3, NULL);
      put(b, ",");
      put_vec(b, "edge1", k->b, 3, NULL);
      put(b, ",");
      put_vec(b, "edge2", k->c, 3, NULL);
    }
    put(b, "}");
  }
  put(b, "}}");
}

/** material: scalars, retention (null when the scene gives none), fracture (only the one of
 * critical_stretch / fracture_energy the scene chose). */
static void put_material(sbuf *b, const pp_scene *s) {
  static const char *const stretch[] = {"kinematic", "total"};
  put(b, ",\"material\":{");
  /* solid and water scalars: all of them, defaults included */
  put_num(b, "density", s->mat.density);
  put(b, ",");
  put_num(b, "bulk_modulus", s->mat.bulk_modulus);
  put(b, ",");
  put_num(b, "shear_modulus", s->mat.shear_modulus);
  put(b, ",");
  put_num(b, "porosity", s->mat.porosity);
  put(b, ",");
  put_num(b, "water_density", s->mat.water_density);
  put(b, ",");
  put_num(b, "water_bulk_modulus", s->mat.water_bulk_modulus);
  put(b, ",");
  put_num(b, "water_viscosity", s->mat.water_viscosity);
  put(b, ",");
  put_num(b, "hydraulic_conductivity", s->mat.hydraulic_conductivity);
  if (s->mat.retention.n > 0) {
    put(b, ",\"retention\":{");
    put_num(b, "n", s->mat.retention.n);
    put(b, ",");
    put_num(b, "m", s->mat.retention.m);
    put(b, ",\"m_given\":%s,", tf(s->mat.retention.m_given));
    put_num(b, "air_entry", s->mat.retention.air_entry);
    put(b, ",");
    put_num(b, "residual_saturation", s->mat.retention.residual);
    put(b, ",");
    put_num(b, "max_saturation", s->mat.retention.maximum);
    put(b, "}");
  } else {
    put(b, ",\"retention\":null");
  }
  /* fracture: omit the one of the pair the scene did not give (it is 0 in the struct) */
  put(b, ",\"fracture\":{");
  if (s->mat.fracture.critical_stretch > 0) {
    put_num(b, "critical_stretch", s->mat.fracture.critical_stretch);
    put(b, ",");
  }
  if (s->mat.fracture.fracture_energy > 0) {
    put_num(b, "fracture_energy", s->mat.fracture.fracture_energy);
    put(b, ",");
  }
  /* resolved defaults: stretch kind follows physics.flow unless given */
  put(b, "\"stretch\":\"%s\",", stretch[s->mat.fracture.stretch == PP_STRETCH_TOTAL]);
  put_num(b, "damage_threshold", s->mat.fracture.damage_threshold);
  put(b, ",\"broken_bond_fluid_force\":\"%s\"",
      s->mat.fracture.keep_broken_fluid_force ? "keep" : "drop");
  if (s->mat.fracture.heterogeneity.spread > 0) { /* only when given: older fingerprints hold */
    put(b, ",\"heterogeneity\":{");
    put_num(b, "spread", s->mat.fracture.heterogeneity.spread);
    put(b, ",");
    put_num(b, "correlation_length", s->mat.fracture.heterogeneity.correlation);
    put(b, ",\"seed\":%d}", s->mat.fracture.heterogeneity.seed);
  }
  put(b, "}}");
}

/** One boundary region: its selection as written (box or of), face (null = whole selection),
 * layers, then only the conditions it carries, and unbreakable (0 = off) always. */
static void put_region(sbuf *b, const pp_scene *s, const pp_region_def *r) {
  static const char *const faces[] = {"x-", "x+", "y-", "y+", "z-", "z+"};
  put_key(b, r->name);
  put(b, "{");
  /* the selection as written: an explicit box or the name of a geometry box */
  if (r->sel_box) {
    put(b, "\"box\":{");
    put_vec(b, "min", r->min, s->dim, NULL);
    put(b, ",");
    put_vec(b, "max", r->max, s->dim, NULL);
    put(b, "}");
  } else {
    put(b, "\"of\":");
    put_str(b, s->boxes[r->of_box].name);
  }
  if (r->face >= PP_FACE_XMIN && r->face <= PP_FACE_ZMAX)
    put(b, ",\"face\":\"%s\"", faces[r->face]);
  else
    put(b, ",\"face\":null");
  put(b, ",\"layers\":%d", r->layers);
  /* a free component (null in the scene) is null here too */
  if (r->has & PP_BC_DISPLACEMENT) {
    put(b, ",");
    put_vec(b, "displacement", r->disp, s->dim, r->disp_comp);
  }
  if (r->has & PP_BC_VELOCITY) {
    put(b, ",");
    put_vec(b, "velocity", r->vel, s->dim, r->vel_comp);
  }
  if (r->has & PP_BC_RIGID) {
    put(b, ",\"rigid\":[");
    for (int d = 0; d < s->dim; ++d) put(b, "%s%s", d ? "," : "", tf(r->rigid_comp[d]));
    put(b, "]");
  }
  /* the remaining conditions, each only when the region has it */
  if (r->has & PP_BC_TRACTION) {
    put(b, ",");
    put_vec(b, "traction", r->traction, s->dim, NULL);
  }
  if (r->has & PP_BC_PRESSURE) {
    put(b, ",");
    put_num(b, "pressure", r->pressure);
  }
  if (r->has & PP_BC_EVAPORATION) {
    put(b, ",\"evaporation\":{");
    put_num(b, "flux", r->evap_flux);
    put(b, ",");
    put_num(b, "suction_limit", r->evap_suction_limit); /* resolved by Kelvin's law if need be */
    if (r->evap_relative_humidity > 0) {
      put(b, ",");
      put_num(b, "relative_humidity", r->evap_relative_humidity);
    }
    put(b, ",");
    put_num(b, "temperature", r->evap_temperature);
    put(b, "}");
  }
  if (r->has & PP_BC_FLUX) {
    put(b, ",");
    put_num(b, "flux", r->flux);
  }
  put(b, ",");
  put_num(b, "unbreakable", r->unbreakable);
  put(b, "}");
}

/* ---------------------------------------------------------------- the whole scene */

char *pp_scene_to_json(const pp_scene *s) {
  if (!s) return NULL;
  /* enum values by index, spelled as in the YAML */
  static const char *const partial[] = {"none", "linear"};
  static const char *const coupling[] = {"fixed_stress", "paper", "iterated"};
  sbuf b = {malloc(4096), 0, 4096, false};
  if (!b.p) return NULL;
  b.p[0] = '\0';
  /* top level, physics, geometry, discretization (order of the YAML reference) */
  put(&b, "{\"name\":");
  put_str(&b, s->name);
  put(&b, ",\"path\":");
  put_str(&b, s->path);
  put(&b, ",\"dimension\":%d", s->dim);
  put(&b,
      ",\"physics\":{\"mechanics\":%s,\"flow\":%s,\"fracture\":%s,\"fracture_flow\":%s,"
      "\"gravity\":%s,\"dynamics\":%s}",
      tf(s->physics.mechanics), tf(s->physics.flow), tf(s->physics.fracture),
      tf(s->physics.fracture_flow), tf(s->physics.gravity), tf(s->physics.dynamics));
  put_geometry(&b, s);
  /* discretization: the enum by name */
  put(&b, ",\"discretization\":{");
  put_num(&b, "spacing", s->disc.spacing);
  put(&b, ",");
  put_num(&b, "horizon_ratio", s->disc.horizon_ratio);
  put(&b, ",\"partial_volume\":\"%s\",", partial[s->disc.partial_volume == PP_PARTIAL_LINEAR]);
  static const char *const surface[4] = {"none", "moments_solid", "moments_flow", "moments"};
  put(&b, "\"surface_correction\":\"%s\",", surface[s->disc.surface_correction & 3]);
  put_num(&b, "jitter", s->disc.jitter);
  put(&b, ",\"seed\":%d}", s->disc.seed);
  put_material(&b, s);
  /* initial state: p'_0 as resolved (computed from S_r(s_0) unless given) */
  put(&b, ",\"initial\":{");
  put_num(&b, "suction", s->init.suction);
  put(&b, ",");
  put_num(&b, "effective_stress", s->init.effective_stress);
  put(&b, ",\"effective_stress_given\":%s}", tf(s->init.effective_stress_given));
  /* boundary regions in scene order */
  put(&b, ",\"boundary\":{");
  for (int i = 0; i < s->nregions; ++i) {
    if (i) put(&b, ",");
    put_region(&b, s, &s->regions[i]);
  }
  /* time, solver, output, probes (a point probe is {"point"}, a line {"line": {...}}) */
  put(&b, "},\"time\":{");
  put_num(&b, "end", s->time.end);
  put(&b, ",");
  put_num(&b, "step", s->time.step);
  put(&b, ",");
  put_num(&b, "max_step", s->time.max_step);
  put(&b, ",");
  put_num(&b, "min_step", s->time.min_step);
  put(&b, ",");
  put_num(&b, "pressure_change", s->time.pressure_change);
  put(&b, ",\"bonds_per_step\":%d,", s->time.bonds_per_step);
  put_num(&b, "approach", s->time.approach);
  put(&b, "},\"solver\":{\"coupling\":\"%s\",\"flow_solver\":\"%s\",\"tolerance\":%.17g,"
          "\"cascade_tolerance\":%.17g,\"max_iterations\":%d,"
          "\"max_resolves\":%d,\"max_cuts\":%d,\"reuse_factor\":%s,\"pcg_max_iterations\":%d,"
          "\"factor_precision\":\"%s\",\"cascade\":\"%s\"}",
      coupling[s->solver.coupling], s->solver.flow_newton ? "newton" : "picard", s->solver.tolerance,
      s->solver.cascade_tolerance, s->solver.max_iterations,
      s->solver.max_resolves, s->solver.max_cuts, s->solver.reuse_factor ? "true" : "false",
      s->solver.pcg_max_iterations, s->solver.factor_single ? "single" : "double",
      s->solver.cascade == PP_CASCADE_INSIDE ? "inside" : "strict");
  /* output: times resolved (default [time.end]), directory resolved (default results/<name>) */
  put(&b, ",\"output\":{\"times\":[");
  for (int i = 0; i < s->output.ntimes; ++i) put(&b, "%s%.17g", i ? "," : "", s->output.times[i]);
  put(&b, "],\"directory\":");
  put_str(&b, s->output.directory);
  put(&b, ",\"pictures\":%s,\"checkpoint_every\":%d,", tf(s->output.pictures),
      s->output.checkpoint_every);
  put_num(&b, "checkpoint_interval", s->output.checkpoint_interval);
  put(&b, "}");
  put(&b, ",\"probes\":{");
  for (int i = 0; i < s->nprobes; ++i) {
    const pp_probe_def *p = &s->probes[i];
    put(&b, "%s", i ? "," : "");
    put_key(&b, p->name);
    put(&b, "{");
    if (p->points == 1) {
      put_vec(&b, "point", p->a, s->dim, NULL);
    } else {
      put(&b, "\"line\":{");
      put_vec(&b, "from", p->a, s->dim, NULL);
      put(&b, ",");
      put_vec(&b, "to", p->b, s->dim, NULL);
      put(&b, ",\"points\":%d}", p->points);
    }
    put(&b, "}");
  }
  put(&b, "}}");
  /* one allocation check for the whole text */
  if (b.bad) {
    free(b.p);
    return NULL;
  }
  return b.p;
}
