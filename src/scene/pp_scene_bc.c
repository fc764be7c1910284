/*
 * pp_scene_bc.c — validators of the later scene sections: boundary regions, the check of
 * `broken_bond_fluid_force: keep` against drying, time, output and probes.
 *
 * A boundary region is a selection (`box: {min, max}` or `of: <geometry box>`, optionally a
 * `face` and its outer `layers`) plus at least one condition.  Rules enforced here:
 *   - selection: exactly one of box / of; an explicit box must touch the body's bounding box
 *   - displacement and velocity may not prescribe the same component
 *   - rigid (the points move together in a component) may not be on a prescribed component:
 *     a prescribed component is already one value for all the points, and the pair would
 *     fight over it
 *   - pressure excludes evaporation and flux; evaporation excludes flux
 *   - flow conditions need physics.flow, mechanical ones physics.mechanics
 *   - evaporation: flux > 0 and exactly one of suction_limit / relative_humidity; a humidity
 *     becomes a suction by Kelvin's law  s = -(rho_w R T / M_w) ln(RH)
 *     (R = 8.314462618 J/(mol K), CODATA 2018 exact; M_w = 0.018015 kg/mol, molar mass of water)
 * Contradictions are reported at the later of the two keys, naming the location of the first.
 *
 * Output times default to [time.end] and must increase strictly within (0, end].
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pp_scene_bc.h"

#define GAS_CONSTANT 8.314462618  /* J/(mol K), CODATA 2018 (exact since the 2019 SI) */
#define WATER_MOLAR_MASS 0.018015 /* kg/mol */

static const char axis[3] = {'x', 'y', 'z'};

/** Of two nodes, the one written later (for contradiction messages): overrides come after the
 * file, otherwise by line and column. */
static bool later(const pp_node *a, const pp_node *b) {
  if (strcmp(a->key_src.file, b->key_src.file) != 0) return a->key_src.file[0] == '-'; /* --set */
  return a->key_src.line > b->key_src.line ||
         (a->key_src.line == b->key_src.line && a->key_src.col > b->key_src.col);
}

/** "X contradicts Y (at FILE:L:C); remedy" at the later key. */
static int contradiction(const pp_sect *s, const pp_node *a, const pp_node *b, const char *fix) {
  const pp_node *l = later(a, b) ? a : b, *f = l == a ? b : a;
  return SCENE_ERR(l->key_src, "%s.%s contradicts %s.%s (at %s:%d:%d); %s", s->path, l->key,
                   s->path, f->key, f->key_src.file, f->key_src.line, f->key_src.col, fix);
}

/* ---------------------------------------------------------------- regions */

/** The selection of a region: `box` (min <= max; a flat box selects a plane of points, and it
 * must touch the body) or `of` (a geometry box by name); then face and layers. */
static int read_selection(pp_scene_ctx *c, const pp_sect *rs, pp_region_def *r) {
  pp_scene *s = c->s;
  const pp_node *box = pp_scene_sect_node(rs, "box"), *of = pp_scene_sect_node(rs, "of");
  if (box && of)
    return contradiction(rs, box, of, "select either a box or a geometry box, not both");
  if (!box && !of)
    return SCENE_ERR(rs->where,
                     "region '%s' has no selection; add 'of: <geometry box>' or "
                     "'box: {min: [...], max: [...]}'",
                     r->name);
  if (box) {
    /* an explicit box: it may be flat (min == max selects a plane of points) but not
     * inverted, and it must overlap the body's bounding box (closed, with slack) */
    pp_sect bs;
    pp_scene_sect_sub(rs, "box", &bs);
    r->sel_box = true;
    PP_CALL(pp_scene_read_vec(&bs, "min", true, r->min, NULL));
    PP_CALL(pp_scene_read_vec(&bs, "max", true, r->max, NULL));
    bool touches = true;
    for (int d = 0; d < s->dim; ++d) {
      if (r->min[d] > r->max[d])
        return SCENE_ERR(pp_scene_sect_node(&bs, "min")->src,
                         "%s: min %c = %g m is above max %c = %g m; make min <= max in every "
                         "component",
                         bs.path, axis[d], r->min[d], axis[d], r->max[d]);
      if (r->min[d] > c->hi[d] + c->tol || r->max[d] < c->lo[d] - c->tol) touches = false;
    }
    if (!touches) {
      char bb[160];
      pp_scene_bbox_text(c, bb, sizeof bb);
      return SCENE_ERR(box->src,
                       "region '%s' lies outside the body; the body spans %s, move the "
                       "box so that it overlaps it",
                       r->name, bb);
    }
  } else {
    /* a geometry box by name; a name too long to be one simply matches nothing */
    char name[PP_NAME_MAX + 1] = "", e[PP_ECHO_MAX];
    const pp_node *n = of;
    if (strlen(n->text) < sizeof name) memcpy(name, n->text, strlen(n->text) + 1);
    /* look the name up among the geometry boxes; list them if it is not there */
    r->of_box = -1;
    for (int i = 0; i < s->nboxes; ++i)
      if (!strcmp(s->boxes[i].name, name)) r->of_box = i;
    if (r->of_box < 0) {
      char list[512];
      size_t o = 0;
      list[0] = '\0';
      for (int i = 0; i < s->nboxes && o < sizeof list; ++i)
        o += (size_t)snprintf(list + o, sizeof list - o, "%s%s", i ? ", " : "", s->boxes[i].name);
      return SCENE_ERR(n->src, "%s.of = '%s' names no geometry box; the boxes are: %s", rs->path,
                       pp_scene_echo(n->text, e), list);
    }
  }
  /* the face enum is ordered as pp_face (x-, x+, y-, y+, z-, z+) */
  int face = 0;
  int given;
  PP_CALL(given = pp_scene_read_enum(rs, "face", false, &face));
  r->face = given ? (pp_face)face : PP_FACE_NONE;
  if (given && face >= PP_FACE_ZMIN && s->dim == 2)
    return SCENE_ERR(pp_scene_sect_node(rs, "face")->src,
                     "%s.face = '%s' needs a 3D scene; in 2D use x-, x+, y- or y+", rs->path,
                     pp_scene_sect_node(rs, "face")->text);
  /* layers without a face is harmless: later layers ignore it for whole selections */
  PP_CALL(pp_scene_read_int(rs, "layers", false, &r->layers));
  return 0;
}

/** Evaporation: flux, and the suction limit given directly or by relative humidity. */
static int read_evaporation(pp_scene_ctx *c, const pp_sect *rs, pp_region_def *r) {
  pp_sect ev;
  pp_scene_sect_sub(rs, "evaporation", &ev);
  PP_CALL(pp_scene_read_num(&ev, "flux", true, &r->evap_flux));
  /* the suction limit: exactly one of the direct value and the humidity */
  const pp_node *sl = pp_scene_sect_node(&ev, "suction_limit");
  const pp_node *rh = pp_scene_sect_node(&ev, "relative_humidity");
  if (sl && rh)
    return contradiction(&ev, sl, rh, "give only one of suction_limit and relative_humidity");
  if (!sl && !rh)
    return SCENE_ERR(ev.where,
                     "missing key 'suction_limit' or 'relative_humidity' in '%s'; add "
                     "e.g. 'relative_humidity: 50 %%' or 'suction_limit: 90 MPa'",
                     ev.path);
  PP_CALL(pp_scene_read_num(&ev, "temperature", false, &r->evap_temperature));
  if (sl) {
    PP_CALL(pp_scene_read_num(&ev, "suction_limit", true, &r->evap_suction_limit));
  } else {
    PP_CALL(pp_scene_read_num(&ev, "relative_humidity", true, &r->evap_relative_humidity));
    /* Kelvin's law: s = -(rho_w R T / M_w) ln(RH) */
    r->evap_suction_limit =
        -(c->s->mat.water_density * GAS_CONSTANT * r->evap_temperature / WATER_MOLAR_MASS) *
        log(r->evap_relative_humidity);
  }
  return 0;
}

/** The conditions of a region and the rules between them.  A condition counts as given when
 * its key has a non-null value; each sets its PP_BC_* bit. */
static int read_conditions(pp_scene_ctx *c, const pp_sect *rs, pp_region_def *r) {
  pp_scene *s = c->s;
  /* displacement and velocity: per component, null = free; never both on one component */
  bool cd[3] = {false, false, false}, cv[3] = {false, false, false};
  int g;
  PP_CALL(g = pp_scene_read_vec(rs, "displacement", false, r->disp, cd));
  if (g) r->has |= PP_BC_DISPLACEMENT;
  PP_CALL(g = pp_scene_read_vec(rs, "velocity", false, r->vel, cv));
  if (g) r->has |= PP_BC_VELOCITY;
  for (int d = 0; d < s->dim; ++d) {
    if (cd[d] && cv[d])
      return contradiction(rs, pp_scene_sect_node(rs, "displacement"),
                           pp_scene_sect_node(rs, "velocity"),
                           "prescribe each component by displacement or by velocity (write null "
                           "for the free one)");
    r->comp[d] = cd[d] || cv[d];
    r->disp_comp[d] = cd[d];
    r->vel_comp[d] = cv[d];
  }
  /* rigid: per component, null or false = the points move independently */
  PP_CALL(g = pp_scene_read_vecb(rs, "rigid", false, r->rigid_comp));
  for (int d = 0; d < s->dim; ++d)
    if (r->rigid_comp[d]) r->has |= PP_BC_RIGID;
  for (int d = 0; d < s->dim; ++d)
    if (r->rigid_comp[d] && r->comp[d]) {
      const pp_node *rg = pp_scene_sect_node(rs, "rigid");
      const pp_node *pr = cd[d] ? pp_scene_sect_node(rs, "displacement")
                                : pp_scene_sect_node(rs, "velocity");
      char fix[160];
      snprintf(fix, sizeof fix,
               "component %c is prescribed already, so its points move together; write ~ for "
               "it in one of the two",
               axis[d]);
      return contradiction(rs, rg, pr, fix);
    }
  /* traction: every component given (0 where nothing pulls) */
  PP_CALL(g = pp_scene_read_vec(rs, "traction", false, r->traction, NULL));
  if (g) r->has |= PP_BC_TRACTION;
  PP_CALL(g = pp_scene_read_num(rs, "pressure", false, &r->pressure));
  if (g) r->has |= PP_BC_PRESSURE;
  /* pore-water conditions */
  if (pp_scene_sect_node(rs, "evaporation")) {
    PP_CALL(read_evaporation(c, rs, r));
    r->has |= PP_BC_EVAPORATION;
  }
  PP_CALL(g = pp_scene_read_num(rs, "flux", false, &r->flux));
  if (g) r->has |= PP_BC_FLUX;
  /* unbreakable alone is a valid region (it only protects bonds near e.g. a grip) */
  int unb;
  PP_CALL(unb = pp_scene_read_num(rs, "unbreakable", false, &r->unbreakable));

  /* --- rules between conditions: something to do, no two conditions fixing one quantity */
  if (!r->has && !unb)
    return SCENE_ERR(rs->where,
                     "region '%s' has no condition; add displacement, velocity, "
                     "traction, rigid, pressure, evaporation, flux or unbreakable",
                     r->name);
  const pp_node *pr = pp_scene_sect_node(rs, "pressure"),
                *ev = pp_scene_sect_node(rs, "evaporation"), *fx = pp_scene_sect_node(rs, "flux");
  if (pr && ev) return contradiction(rs, pr, ev, "a held pressure leaves no room for evaporation");
  if (pr && fx) return contradiction(rs, pr, fx, "prescribe either the pressure or the flux");
  if (ev && fx) return contradiction(rs, ev, fx, "evaporation already prescribes the flux");
  /* conditions of physics that are switched off would be silently ignored: refuse them */
  static const char *const flow_keys[] = {"pressure", "evaporation", "flux"};
  static const char *const mech_keys[] = {"displacement", "velocity", "traction", "rigid"};
  for (int i = 0; i < 4; ++i) {
    const pp_node *n = i < 3 ? pp_scene_sect_node(rs, flow_keys[i]) : NULL;
    if (n && !s->physics.flow)
      return SCENE_ERR(n->key_src,
                       "%s.%s needs physics.flow, which is off; remove it or set "
                       "physics.flow: true",
                       rs->path, flow_keys[i]);
    n = pp_scene_sect_node(rs, mech_keys[i]);
    if (n && !s->physics.mechanics)
      return SCENE_ERR(n->key_src,
                       "%s.%s needs physics.mechanics, which is off; remove it or "
                       "set physics.mechanics: true",
                       rs->path, mech_keys[i]);
  }
  return 0;
}

/* Regions in file order (the order later layers apply them in); remembers the first drying
 * region for the broken-bond fluid-force rule. */
int pp_scene_read_boundary(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  pp_sect bs;
  pp_scene_sect_sub(root, "boundary", &bs);
  const pp_node *evaporating = NULL;
  for (const pp_node *e = bs.map ? bs.map->first : NULL; e; e = e->next) {
    pp_region_def *r = &s->regions[s->nregions++];
    pp_sect rs;
    pp_scene_sect_entry(&bs, e, &rs);
    snprintf(r->name, sizeof r->name, "%s", e->key);
    r->src = e->key_src;
    r->face = PP_FACE_NONE;
    r->layers = 1;
    /* "name:" with nothing under it */
    if (!rs.map)
      return SCENE_ERR(e->key_src,
                       "region '%s' is empty; give a selection (of: or box:) and a "
                       "condition",
                       r->name);
    PP_CALL(read_selection(c, &rs, r));
    PP_CALL(read_conditions(c, &rs, r));
    if ((r->has & PP_BC_EVAPORATION) && !evaporating) evaporating = e;
  }
  /* the literal reading of the paper keeps a fluid force on broken bonds, which pulls drying
   * crack faces together (MODEL.md): refuse it for scenes that dry */
  if (c->keep_node && evaporating)
    return SCENE_ERR(c->keep_node->src,
                     "material.fracture.broken_bond_fluid_force = keep with evaporation (region "
                     "'%s' at %s:%d:%d): the literal 'keep' closes drying cracks (MODEL.md); use "
                     "'drop'",
                     evaporating->key, evaporating->key_src.file, evaporating->key_src.line,
                     evaporating->key_src.col);
  return 0;
}

/* ---------------------------------------------------------------- time, solver, output */

/* time (end, step <= end), solver.coupling and output (times, directory, pictures). */
int pp_scene_read_time_output(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  char e[PP_ECHO_MAX], e2[PP_ECHO_MAX];
  pp_sect ts, ss, os;
  pp_scene_sect_sub(root, "time", &ts);
  PP_CALL(pp_scene_read_num(&ts, "end", true, &s->time.end));
  PP_CALL(pp_scene_read_num(&ts, "step", true, &s->time.step));
  const pp_node *step = pp_scene_sect_node(&ts, "step");
  s->time.src = step->src;
  if (s->time.step > s->time.end)
    return SCENE_ERR(step->src,
                     "time.step = '%s' is longer than time.end = '%s'; use a step "
                     "<= end",
                     pp_scene_echo(step->text, e),
                     pp_scene_echo(pp_scene_sect_node(&ts, "end")->text, e2));

  PP_CALL(pp_scene_read_num(&ts, "max_step", false, &s->time.max_step));
  PP_CALL(pp_scene_read_num(&ts, "min_step", false, &s->time.min_step));
  PP_CALL(pp_scene_read_num(&ts, "pressure_change", false, &s->time.pressure_change));
  PP_CALL(pp_scene_read_int(&ts, "bonds_per_step", false, &s->time.bonds_per_step));
  PP_CALL(pp_scene_read_num(&ts, "approach", false, &s->time.approach));
  if (s->time.max_step == 0) s->time.max_step = s->time.step;
  if (s->time.min_step == 0) s->time.min_step = 1e-3 * s->time.step;
  {
    const pp_node *mx = pp_scene_sect_node(&ts, "max_step"), *mn = pp_scene_sect_node(&ts, "min_step");
    if (s->time.max_step < s->time.step)
      return SCENE_ERR(mx->src, "time.max_step = '%s' is shorter than time.step; give a longest "
                       "step >= time.step", pp_scene_echo(mx->text, e));
    if (s->time.min_step > s->time.step)
      return SCENE_ERR(mn->src, "time.min_step = '%s' is longer than time.step; give a shortest "
                       "step <= time.step", pp_scene_echo(mn->text, e));
  }
  s->time.adaptive = s->time.pressure_change > 0 || s->time.bonds_per_step > 0 ||
                     s->time.approach > 0 || s->time.max_step > s->time.step;

  /* the coupling enum is ordered as pp_coupling */
  pp_scene_sect_sub(root, "solver", &ss);
  int cp = 0;
  PP_CALL(pp_scene_read_enum(&ss, "coupling", false, &cp));
  s->solver.coupling = (pp_coupling)cp;
  int fsol = 0; /* newton, picard */
  PP_CALL(pp_scene_read_enum(&ss, "flow_solver", false, &fsol));
  s->solver.flow_newton = fsol == 0;
  PP_CALL(pp_scene_read_num(&ss, "tolerance", false, &s->solver.tolerance));
  PP_CALL(pp_scene_read_num(&ss, "cascade_tolerance", false, &s->solver.cascade_tolerance));
  PP_CALL(pp_scene_read_int(&ss, "max_iterations", false, &s->solver.max_iterations));
  PP_CALL(pp_scene_read_int(&ss, "max_resolves", false, &s->solver.max_resolves));
  PP_CALL(pp_scene_read_int(&ss, "max_cuts", false, &s->solver.max_cuts));
  PP_CALL(pp_scene_read_bool(&ss, "reuse_factor", false, &s->solver.reuse_factor));
  PP_CALL(pp_scene_read_int(&ss, "pcg_max_iterations", false, &s->solver.pcg_max_iterations));
  int fprec = 0; /* single, double */
  PP_CALL(pp_scene_read_enum(&ss, "factor_precision", false, &fprec));
  s->solver.factor_single = fprec == 0;
  int casc = 0; /* ordered as pp_cascade */
  PP_CALL(pp_scene_read_enum(&ss, "cascade", false, &casc));
  s->solver.cascade = (pp_cascade)casc;

  /* output.times: a list (or one value), each in (0, end] (a relative 1e-12 of slack for
   * "6 hr" against 21600 s), strictly increasing, at most PP_MAX_TIMES */
  pp_scene_sect_sub(root, "output", &os);
  const pp_node *tn = pp_scene_sect_node(&os, "times");
  if (!tn) {
    s->output.ntimes = 1;
    s->output.times[0] = s->time.end;
  } else {
    const pp_key_def *d = pp_scene_key_find("output", "times");
    if (tn->kind == PP_NODE_SEQ && tn->n == 0)
      return SCENE_ERR(tn->src, "output.times is empty; list at least one time, e.g. [%s]", "6 hr");
    const pp_node *it = tn->kind == PP_NODE_SEQ ? tn->first : tn;
    for (int i = 0; it; ++i, it = tn->kind == PP_NODE_SEQ ? it->next : NULL) {
      char p[64];
      snprintf(p, sizeof p, "output.times[%d]", i);
      if (i >= PP_MAX_TIMES)
        return SCENE_ERR(it->src, "output.times has more than %d times; thin the list",
                         PP_MAX_TIMES);
      double v;
      PP_CALL(pp_scene_read_num_node(it, d, p, &v));
      if (!(v > 0) || v > s->time.end * (1 + 1e-12))
        return SCENE_ERR(it->src,
                         "%s = '%s' is not in (0, time.end]; use times after 0 and "
                         "up to the end (%g s)",
                         p, pp_scene_echo(it->text, e), s->time.end);
      if (i > 0 && !(v > s->output.times[i - 1]))
        return SCENE_ERR(it->src,
                         "%s = '%s' does not come after the previous time (%g s); list "
                         "the times in strictly increasing order",
                         p, pp_scene_echo(it->text, e), s->output.times[i - 1]);
      s->output.times[i] = v;
      s->output.ntimes = i + 1;
    }
  }
  /* the directory defaults to results/<name>; an explicit empty one is a mistake */
  int g;
  PP_CALL(g = pp_scene_read_str(&os, "directory", false, s->output.directory,
                                sizeof s->output.directory));
  if (!g) snprintf(s->output.directory, sizeof s->output.directory, "results/%s", s->name);
  if (!s->output.directory[0])
    return SCENE_ERR(pp_scene_sect_node(&os, "directory")->src,
                     "output.directory is empty; give a directory or leave the key out");
  PP_CALL(pp_scene_read_bool(&os, "pictures", false, &s->output.pictures));
  PP_CALL(pp_scene_read_int(&os, "checkpoint_every", false, &s->output.checkpoint_every));
  PP_CALL(pp_scene_read_num(&os, "checkpoint_interval", false, &s->output.checkpoint_interval));
  return 0;
}

/* ---------------------------------------------------------------- probes */

/** A probe point outside the body: the error at the key that placed it. */
static int probe_outside(const pp_scene_ctx *c, const pp_node *n, const char *name,
                         const char *what) {
  char bb[160];
  pp_scene_bbox_text(c, bb, sizeof bb);
  return SCENE_ERR(n->src,
                   "probe '%s' lies outside the body: its %s is not in %s; move it "
                   "inside",
                   name, what, bb);
}

/* Probes: exactly one of point / line; every point inside the body; a line has length. */
int pp_scene_read_probes(pp_scene_ctx *c, const pp_sect *root) {
  pp_scene *s = c->s;
  pp_sect ps;
  pp_scene_sect_sub(root, "probes", &ps);
  for (const pp_node *e = ps.map ? ps.map->first : NULL; e; e = e->next) {
    pp_probe_def *p = &s->probes[s->nprobes++];
    pp_sect es;
    pp_scene_sect_entry(&ps, e, &es);
    snprintf(p->name, sizeof p->name, "%s", e->key);
    p->src = e->key_src;
    /* a point probe stores a == b and one point */
    const pp_node *pt = pp_scene_sect_node(&es, "point"), *ln = pp_scene_sect_node(&es, "line");
    if (pt && ln) return contradiction(&es, pt, ln, "a probe is either a point or a line");
    if (!pt && !ln)
      return SCENE_ERR(e->key_src,
                       "probe '%s' has neither 'point' nor 'line'; add e.g. 'point: "
                       "%s'",
                       p->name, s->dim == 2 ? "[0 mm, 0 mm]" : "[0 mm, 0 mm, 0 mm]");
    if (pt) {
      PP_CALL(pp_scene_read_vec(&es, "point", true, p->a, NULL));
      memcpy(p->b, p->a, sizeof p->b);
      p->points = 1;
      if (!pp_scene_inside(c, p->a)) return probe_outside(c, pt, p->name, "point");
      continue;
    }
    /* a line probe: both ends inside (the body is convex enough for the bounding-box test
     * to be the contract here; points in holes between boxes are the probe layer's concern) */
    pp_sect ls;
    pp_scene_sect_sub(&es, "line", &ls);
    PP_CALL(pp_scene_read_vec(&ls, "from", true, p->a, NULL));
    PP_CALL(pp_scene_read_vec(&ls, "to", true, p->b, NULL));
    PP_CALL(pp_scene_read_int(&ls, "points", true, &p->points));
    if (!pp_scene_inside(c, p->a))
      return probe_outside(c, pp_scene_sect_node(&ls, "from"), p->name, "start");
    if (!pp_scene_inside(c, p->b))
      return probe_outside(c, pp_scene_sect_node(&ls, "to"), p->name, "end");
    if (p->a[0] == p->b[0] && p->a[1] == p->b[1] && p->a[2] == p->b[2])
      return SCENE_ERR(ln->src,
                       "probe line '%s' has zero length; make 'from' and 'to' differ or "
                       "use 'point'",
                       p->name);
  }
  return 0;
}
