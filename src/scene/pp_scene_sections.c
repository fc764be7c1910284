/*
 * pp_scene_sections.c — the readers of the first scene sections: top level (name,
 * dimension), physics, geometry (boxes, bounding box, pre-cracks), discretization, material,
 * initial state; and the helpers every section reader shares (inside the body, its bounding
 * box in words).
 *
 * Defaults that depend on other keys are filled here: porosity 0.3 without flow,
 * fracture_flow = flow && fracture, stretch = total with flow else kinematic, retention m =
 * 1 - 1/n (MODEL.md), and p'_0 = -S_r(s_0) s_0 with van Genuchten
 * S_r = S_res + (S_sat - S_res) [1 + (s/s_a)^n]^(-m) (MODEL.md, "retention"), 0 without a
 * retention curve.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pp_scene_sections.h"

/* ---------------------------------------------------------------- shared helpers */

/* Inside tests are closed and allow 1e-9 of the body's size: "300 mm" and "0.3" may differ in
 * the last bit, and a pre-crack or probe on the surface is legitimate. */
bool pp_scene_inside(const pp_scene_ctx *c, const double p[3]) {
  for (int d = 0; d < c->s->dim; ++d)
    if (p[d] < c->lo[d] - c->tol || p[d] > c->hi[d] + c->tol) return false;
  return true;
}

void pp_scene_bbox_text(const pp_scene_ctx *c, char *buf, size_t len) {
  size_t o = 0;
  buf[0] = '\0';
  for (int d = 0; d < c->s->dim && o < len; ++d)
    o += (size_t)snprintf(buf + o, len - o, "%s[%g, %g]", d ? " x " : "", c->lo[d], c->hi[d]);
  if (o < len) snprintf(buf + o, len - o, " m");
}

static const char axis[3] = {'x', 'y', 'z'}; /* component names in messages */

/* ---------------------------------------------------------------- name, dimension, physics */

/** name (also the default output directory, so it must be a safe directory name) and
 * dimension, which every vector read afterwards depends on. */
int pp_scene_read_top(pp_scene_ctx *c, pp_sect *root) {
  pp_scene *s = c->s;
  PP_CALL(pp_scene_read_str(root, "name", true, s->name, sizeof s->name));
  const pp_node *n = pp_scene_sect_node(root, "name");
  bool ok = s->name[0] != '\0' && s->name[0] != '.';
  for (const char *p = s->name; ok && *p; ++p)
    ok = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
         *p == '_' || *p == '-' || *p == '.';
  if (!ok) {
    char e[PP_ECHO_MAX];
    return SCENE_ERR(n->src,
                     "name '%s' cannot name a directory; use letters, digits, '_', '-' "
                     "and '.' (not first)",
                     pp_scene_echo(s->name, e));
  }
  PP_CALL(pp_scene_read_int(root, "dimension", true, &s->dim));
  root->dim = s->dim; /* sub-sections inherit it: vectors must have s->dim components */
  return 0;
}

/** The physics switches; fracture_flow defaults to flow && fracture and cannot be on alone. */
int pp_scene_read_physics(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  pp_sect ph;
  pp_scene_sect_sub(root, "physics", &ph);
  PP_CALL(pp_scene_read_bool(&ph, "mechanics", false, &s->physics.mechanics));
  PP_CALL(pp_scene_read_bool(&ph, "flow", false, &s->physics.flow));
  PP_CALL(pp_scene_read_bool(&ph, "fracture", false, &s->physics.fracture));
  PP_CALL(pp_scene_read_bool(&ph, "gravity", false, &s->physics.gravity));
  PP_CALL(pp_scene_read_bool(&ph, "dynamics", false, &s->physics.dynamics));
  bool both = s->physics.flow && s->physics.fracture;
  int given;
  PP_CALL(given = pp_scene_read_bool(&ph, "fracture_flow", false, &s->physics.fracture_flow));
  if (!given) s->physics.fracture_flow = both;
  if (s->physics.fracture_flow && !both)
    return SCENE_ERR(pp_scene_sect_node(&ph, "fracture_flow")->src,
                     "physics.fracture_flow needs physics.flow and physics.fracture; turn both "
                     "on or set fracture_flow: false");
  if (!s->physics.mechanics && !s->physics.flow)
    return SCENE_ERR(ph.where, "physics has neither mechanics nor flow; turn one of them on");
  return 0;
}

/* ---------------------------------------------------------------- geometry */

/** geometry.boxes: at least one box, min < max in every component; also computes the
 * bounding box of the body that regions, pre-cracks and probes are checked against. */
static int read_boxes(pp_scene_ctx *c, const pp_sect *geo) {
  pp_scene *s = c->s;
  pp_sect bx;
  pp_scene_sect_sub(geo, "boxes", &bx);
  if (!bx.map) return pp_scene_missing(geo, "boxes");
  if (bx.map->n == 0)
    return SCENE_ERR(bx.where,
                     "geometry.boxes has no box; add one, e.g. 'soil: {min: [...], "
                     "max: [...]}'");
  for (int d = 0; d < 3; ++d) c->lo[d] = INFINITY, c->hi[d] = -INFINITY;
  for (const pp_node *e = bx.map->first; e; e = e->next) {
    pp_box_def *b = &s->boxes[s->nboxes++]; /* the structural check capped entries at 32 */
    pp_sect es;
    pp_scene_sect_entry(&bx, e, &es);
    if (!es.map)
      return SCENE_ERR(e->key_src, "%s is empty; give min: [...] and max: [...]", es.path);
    snprintf(b->name, sizeof b->name, "%s", e->key);
    b->src = e->key_src;
    PP_CALL(pp_scene_read_vec(&es, "min", true, b->min, NULL));
    PP_CALL(pp_scene_read_vec(&es, "max", true, b->max, NULL));
    PP_CALL(pp_scene_read_bool(&es, "porous", false, &b->porous));
    PP_CALL(pp_scene_read_num(&es, "stiffness_factor", false, &b->stiffness_factor));
    for (int d = 0; d < s->dim; ++d) {
      if (!(b->min[d] < b->max[d]))
        return SCENE_ERR(pp_scene_sect_node(&es, "min")->src,
                         "%s: min %c = %g m is not below max %c = %g m; make min < max in every "
                         "component",
                         es.path, axis[d], b->min[d], axis[d], b->max[d]);
      if (b->min[d] < c->lo[d]) c->lo[d] = b->min[d];
      if (b->max[d] > c->hi[d]) c->hi[d] = b->max[d];
    }
  }
  /* slack of the inside tests: relative to the largest coordinate or extent */
  double ext = 0;
  for (int d = 0; d < s->dim; ++d) {
    double a = fmax(fabs(c->lo[d]), fabs(c->hi[d]));
    ext = fmax(ext, fmax(a, c->hi[d] - c->lo[d]));
  }
  for (int d = s->dim; d < 3; ++d) c->lo[d] = c->hi[d] = 0.0;
  c->tol = 1e-9 * ext;
  return 0;
}

/** A pre-crack point outside the body: the error, cited at the key that placed it. */
static int crack_outside(const pp_scene_ctx *c, const pp_sect *es, const char *key,
                         const char *what, const double p[3]) {
  char bb[160], pt[96];
  pp_scene_bbox_text(c, bb, sizeof bb);
  if (c->s->dim == 3)
    snprintf(pt, sizeof pt, "(%g, %g, %g) m", p[0], p[1], p[2]);
  else
    snprintf(pt, sizeof pt, "(%g, %g) m", p[0], p[1]);
  return SCENE_ERR(pp_scene_sect_node(es, key)->src,
                   "pre-crack '%s' lies outside the body: its %s %s is not in the body %s; move "
                   "it inside",
                   strrchr(es->path, '.') + 1, what, pt, bb);
}

/** geometry.precracks: 2D segments (from, to) or 3D rectangles (origin, edge1, edge2), with
 * non-degenerate shape and every end / corner inside the body's bounding box.  The keys of
 * the other dimension are refused rather than ignored. */
static int read_cracks(pp_scene_ctx *c, const pp_sect *geo) {
  pp_scene *s = c->s;
  pp_sect ck;
  pp_scene_sect_sub(geo, "precracks", &ck);
  if (!ck.map) return 0;
  static const char *const k2[] = {"from", "to"}, *const k3[] = {"origin", "edge1", "edge2"};
  for (const pp_node *e = ck.map->first; e; e = e->next) {
    pp_crack_def *k = &s->cracks[s->ncracks++];
    pp_sect es;
    pp_scene_sect_entry(&ck, e, &es);
    snprintf(k->name, sizeof k->name, "%s", e->key);
    k->src = e->key_src;
    /* the other dimension's keys are a mistake, not something to ignore */
    const char *const *wrong = s->dim == 2 ? k3 : k2;
    for (int i = 0; i < (s->dim == 2 ? 3 : 2); ++i) {
      const pp_node *w = pp_scene_node_get(es.map, wrong[i]);
      if (w)
        return SCENE_ERR(w->key_src, "'%s' is for %dD pre-cracks; a %dD pre-crack is %s", wrong[i],
                         s->dim == 2 ? 3 : 2, s->dim,
                         s->dim == 2 ? "a segment 'from: [x, y]', 'to: [x, y]'"
                                     : "a rectangle 'origin', 'edge1', 'edge2' (3 lengths each)");
    }
    if (!es.map) return SCENE_ERR(e->key_src, "%s is empty; describe the crack", es.path);
    if (s->dim == 2) {
      PP_CALL(pp_scene_read_vec(&es, "from", true, k->a, NULL));
      PP_CALL(pp_scene_read_vec(&es, "to", true, k->b, NULL));
      if (k->a[0] == k->b[0] && k->a[1] == k->b[1])
        return SCENE_ERR(e->key_src, "pre-crack '%s' has zero length; make 'from' and 'to' differ",
                         k->name);
      if (!pp_scene_inside(c, k->a)) return crack_outside(c, &es, "from", "start", k->a);
      if (!pp_scene_inside(c, k->b)) return crack_outside(c, &es, "to", "end", k->b);
      continue;
    }
    /* 3D: the edges must be non-zero and span a plane (|e1 x e2| > 1e-9 |e1||e2|) */
    PP_CALL(pp_scene_read_vec(&es, "origin", true, k->a, NULL));
    PP_CALL(pp_scene_read_vec(&es, "edge1", true, k->b, NULL));
    PP_CALL(pp_scene_read_vec(&es, "edge2", true, k->c, NULL));
    double n1 = sqrt(k->b[0] * k->b[0] + k->b[1] * k->b[1] + k->b[2] * k->b[2]);
    double n2 = sqrt(k->c[0] * k->c[0] + k->c[1] * k->c[1] + k->c[2] * k->c[2]);
    if (n1 == 0 || n2 == 0)
      return SCENE_ERR(pp_scene_sect_node(&es, n1 == 0 ? "edge1" : "edge2")->src,
                       "pre-crack '%s' has a zero edge; give two non-zero edge vectors", k->name);
    double x[3] = {k->b[1] * k->c[2] - k->b[2] * k->c[1], k->b[2] * k->c[0] - k->b[0] * k->c[2],
                   k->b[0] * k->c[1] - k->b[1] * k->c[0]};
    if (sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) <= 1e-9 * n1 * n2)
      return SCENE_ERR(pp_scene_sect_node(&es, "edge2")->src,
                       "edge1 and edge2 of pre-crack '%s' are parallel; give two edges spanning "
                       "a rectangle",
                       k->name);
    /* all four corners: origin, origin + edge1, origin + edge2, origin + edge1 + edge2 */
    for (int corner = 0; corner < 4; ++corner) {
      double p[3];
      for (int d = 0; d < 3; ++d)
        p[d] = k->a[d] + ((corner & 1) ? k->b[d] : 0) + ((corner & 2) ? k->c[d] : 0);
      if (!pp_scene_inside(c, p))
        return crack_outside(c, &es,
                             corner == 0   ? "origin"
                             : corner == 1 ? "edge1"
                                           : "edge2",
                             "corner", p);
    }
  }
  return 0;
}

/* ---------------------------------------------------------------- discretization, material */

/** discretization: spacing (required), horizon ratio, partial-volume rule, jitter and seed.
 * disc.src cites the spacing, which is what later layers complain about (too coarse for the
 * body, ...). */
int pp_scene_read_disc(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  pp_sect ds;
  pp_scene_sect_sub(root, "discretization", &ds);
  PP_CALL(pp_scene_read_num(&ds, "spacing", true, &s->disc.spacing));
  s->disc.src = pp_scene_sect_node(&ds, "spacing")->src;
  PP_CALL(pp_scene_read_num(&ds, "horizon_ratio", false, &s->disc.horizon_ratio));
  int pv = 0;
  PP_CALL(pp_scene_read_enum(&ds, "partial_volume", false, &pv));
  s->disc.partial_volume = pv == 1 ? PP_PARTIAL_LINEAR : PP_PARTIAL_NONE;
  int sc = 0; /* none, moments, moments_solid, moments_flow */
  PP_CALL(pp_scene_read_enum(&ds, "surface_correction", false, &sc));
  static const int bits[4] = {0, PP_SURFACE_SOLID | PP_SURFACE_FLOW, PP_SURFACE_SOLID, PP_SURFACE_FLOW};
  s->disc.surface_correction = bits[sc];
  PP_CALL(pp_scene_read_num(&ds, "jitter", false, &s->disc.jitter));
  PP_CALL(pp_scene_read_int(&ds, "seed", false, &s->disc.seed));
  if (s->disc.jitter > 0.25 * s->disc.spacing)
    return SCENE_ERR(pp_scene_sect_node(&ds, "jitter")->src,
                     "discretization.jitter = %g m is more than a quarter of the spacing (%g m); "
                     "lower it to at most %g m",
                     s->disc.jitter, s->disc.spacing, 0.25 * s->disc.spacing);
  return 0;
}

/** material.retention (van Genuchten): required with flow; when absent without flow, n = m =
 * s_a = 0 mark "no curve" (p'_0 then defaults to 0). */
static int read_retention(pp_scene_ctx *c, const pp_sect *mat) {
  pp_scene *s = c->s;
  pp_sect rt;
  pp_scene_sect_sub(mat, "retention", &rt);
  s->mat.retention.residual = 0.0;
  s->mat.retention.maximum = 1.0;
  if (!rt.map) return s->physics.flow ? pp_scene_missing(mat, "retention") : 0;
  PP_CALL(pp_scene_read_num(&rt, "n", true, &s->mat.retention.n));
  int given;
  PP_CALL(given = pp_scene_read_num(&rt, "m", false, &s->mat.retention.m));
  s->mat.retention.m_given = given == 1;
  if (!given) s->mat.retention.m = 1.0 - 1.0 / s->mat.retention.n; /* Mualem (MODEL.md) */
  PP_CALL(pp_scene_read_num(&rt, "air_entry", true, &s->mat.retention.air_entry));
  PP_CALL(pp_scene_read_num(&rt, "residual_saturation", false, &s->mat.retention.residual));
  PP_CALL(pp_scene_read_num(&rt, "max_saturation", false, &s->mat.retention.maximum));
  if (!(s->mat.retention.maximum > s->mat.retention.residual)) {
    const pp_node *n = pp_scene_sect_node(&rt, "max_saturation");
    return SCENE_ERR(n ? n->src : rt.where,
                     "material.retention.max_saturation (%g) must exceed "
                     "residual_saturation (%g); raise max_saturation or lower the residual",
                     s->mat.retention.maximum, s->mat.retention.residual);
  }
  return 0;
}

/** material.fracture: exactly one of critical_stretch / fracture_energy when fracture is on;
 * stretch kind (total needs flow); the `keep` choice is only recorded here and judged after
 * the boundary is read (it is refused for drying scenes). */
static int read_fracture(pp_scene_ctx *c, const pp_sect *mat) {
  pp_scene *s = c->s;
  pp_sect fr;
  pp_scene_sect_sub(mat, "fracture", &fr);
  s->mat.fracture.damage_threshold = 0.5;
  s->mat.fracture.stretch = s->physics.flow ? PP_STRETCH_TOTAL : PP_STRETCH_KINEMATIC;
  if (!fr.map) return s->physics.fracture ? pp_scene_missing(mat, "fracture") : 0;
  const pp_node *cs = pp_scene_sect_node(&fr, "critical_stretch");
  const pp_node *ge = pp_scene_sect_node(&fr, "fracture_energy");
  if (cs && ge) { /* report at the one written later, citing the other */
    const pp_node *later =
        cs->key_src.line > ge->key_src.line ||
                (cs->key_src.line == ge->key_src.line && cs->key_src.col > ge->key_src.col)
            ? cs
            : ge;
    const pp_node *first = later == cs ? ge : cs;
    return SCENE_ERR(later->key_src,
                     "material.fracture.%s contradicts material.fracture.%s (at "
                     "%s:%d:%d); give only one of critical_stretch and fracture_energy",
                     later->key, first->key, first->key_src.file, first->key_src.line,
                     first->key_src.col);
  }
  if (!cs && !ge && s->physics.fracture)
    return SCENE_ERR(fr.where,
                     "missing key 'critical_stretch' or 'fracture_energy' in "
                     "'material.fracture'; add e.g. 'critical_stretch: 0.001' or "
                     "'fracture_energy: 10 J/m^2'");
  PP_CALL(pp_scene_read_num(&fr, "critical_stretch", false, &s->mat.fracture.critical_stretch));
  PP_CALL(pp_scene_read_num(&fr, "fracture_energy", false, &s->mat.fracture.fracture_energy));
  int st = 0, given;
  PP_CALL(given = pp_scene_read_enum(&fr, "stretch", false, &st));
  if (given) {
    s->mat.fracture.stretch = st == 1 ? PP_STRETCH_TOTAL : PP_STRETCH_KINEMATIC;
    if (st == 1 && !s->physics.flow)
      return SCENE_ERR(pp_scene_sect_node(&fr, "stretch")->src,
                       "material.fracture.stretch = total needs physics.flow (the total stretch "
                       "includes the pore-water part); use 'kinematic' or turn flow on");
  }
  PP_CALL(pp_scene_read_num(&fr, "damage_threshold", false, &s->mat.fracture.damage_threshold));
  int keep = 0;
  PP_CALL(pp_scene_read_enum(&fr, "broken_bond_fluid_force", false, &keep));
  s->mat.fracture.keep_broken_fluid_force = keep == 1;
  if (keep == 1) c->keep_node = pp_scene_sect_node(&fr, "broken_bond_fluid_force");
  pp_sect he;
  pp_scene_sect_sub(&fr, "heterogeneity", &he);
  s->mat.fracture.heterogeneity.seed = 1;
  if (he.map) {
    PP_CALL(pp_scene_read_num(&he, "spread", true, &s->mat.fracture.heterogeneity.spread));
    s->mat.fracture.heterogeneity.correlation = s->disc.horizon_ratio * s->disc.spacing;
    PP_CALL(pp_scene_read_num(&he, "correlation_length", false,
                              &s->mat.fracture.heterogeneity.correlation));
    PP_CALL(pp_scene_read_int(&he, "seed", false, &s->mat.fracture.heterogeneity.seed));
  }
  return 0;
}

/** material: what is required depends on the physics (moduli with mechanics; porosity,
 * conductivity and retention with flow; fracture with fracture). */
int pp_scene_read_material(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  pp_sect mat;
  pp_scene_sect_sub(root, "material", &mat);
  bool mech = s->physics.mechanics, flow = s->physics.flow;
  PP_CALL(pp_scene_read_num(&mat, "density", false, &s->mat.density));
  PP_CALL(pp_scene_read_num(&mat, "bulk_modulus", mech, &s->mat.bulk_modulus));
  PP_CALL(pp_scene_read_num(&mat, "shear_modulus", mech, &s->mat.shear_modulus));
  s->mat.porosity = 0.3; /* without flow the porosity only scales the (absent) water */
  PP_CALL(pp_scene_read_num(&mat, "porosity", flow, &s->mat.porosity));
  PP_CALL(pp_scene_read_num(&mat, "water_density", false, &s->mat.water_density));
  PP_CALL(pp_scene_read_num(&mat, "water_bulk_modulus", false, &s->mat.water_bulk_modulus));
  PP_CALL(pp_scene_read_num(&mat, "water_viscosity", false, &s->mat.water_viscosity));
  PP_CALL(pp_scene_read_num(&mat, "hydraulic_conductivity", flow, &s->mat.hydraulic_conductivity));
  PP_CALL(read_retention(c, &mat));
  PP_CALL(read_fracture(c, &mat));
  return 0;
}

/** initial: suction s_0 and the effective stress p'_0, computed when not given. */
int pp_scene_read_initial(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  pp_sect in;
  pp_scene_sect_sub(root, "initial", &in);
  PP_CALL(pp_scene_read_num(&in, "suction", false, &s->init.suction));
  int given;
  PP_CALL(given = pp_scene_read_num(&in, "effective_stress", false, &s->init.effective_stress));
  s->init.effective_stress_given = given == 1;
  if (!given) {
    /* p'_0 = -S_r(s_0) s_0 (MODEL.md); S_r = S_sat at zero suction, 0 without a curve */
    double s0 = s->init.suction, sr = 0.0;
    const double n = s->mat.retention.n, m = s->mat.retention.m, sa = s->mat.retention.air_entry;
    if (n > 0 && sa > 0) {
      double se = s0 > 0 ? pow(1.0 + pow(s0 / sa, n), -m) : 1.0;
      sr = s->mat.retention.residual + (s->mat.retention.maximum - s->mat.retention.residual) * se;
    }
    s->init.effective_stress = s0 > 0 ? -sr * s0 : 0.0;
  }
  return 0;
}

/* ---------------------------------------------------------------- geometry */

/** geometry: the boxes (and so the bounding box), then the pre-cracks inside it. */
int pp_scene_read_geometry(pp_scene_ctx *c, const pp_sect *root) {
  pp_sect geo;
  pp_scene_sect_sub(root, "geometry", &geo);
  if (!geo.map) return pp_scene_missing(root, "geometry");
  PP_CALL(read_boxes(c, &geo));
  return read_cracks(c, &geo);
}
