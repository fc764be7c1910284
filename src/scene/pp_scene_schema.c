/*
 * pp_scene_schema.c — the scene's key table: one row per key, the single source of truth for
 * the structural check, the typed readers (dimension, default, range), the override paths and
 * the Markdown reference (pp_scene_reference_markdown).
 *
 * Paths are dotted; "*" stands for the entry name of a named collection, so
 * "boundary.*.evaporation.flux" is the row of `boundary.top.evaporation.flux`.  A row's
 * parent is its path without the last component; the children of a map are the rows whose
 * parent is its path.  Conditional defaults ("total if flow, else kinematic") and cross-key
 * rules live in pp_scene.c; their row carries the default as text only.
 *
 * The structural check walks the tree in document order and reports the first unknown key
 * (with the nearest sibling by edit distance), wrong kind (map / list / value), bad entry
 * name or over-full collection.  Vector lengths and values are left to the typed readers.
 */
#include <stdio.h>
#include <string.h>
#include <threads.h>

#include "pp_scene_schema.h"

/* ---------------------------------------------------------------- the table */

#define D_NONE .dim = {0, 0, 0, 0}
#define D_LEN .dim = {0, 1, 0, 0}
#define D_TIME .dim = {0, 0, 1, 0}
#define D_TEMP .dim = {0, 0, 0, 1}
#define D_PRES .dim = {1, -1, -2, 0}
#define D_VEL .dim = {0, 1, -1, 0}
#define D_RHO .dim = {1, -3, 0, 0}
#define D_GC .dim = {1, 0, -2, 0}
#define D_VISC .dim = {1, -1, -1, 0}
/* ranges: GT0 = (0, inf), GE0 = [0, inf), UNIT_OPEN = (0, 1) ... */
#define GT0 .lo_kind = '(', .lo = 0
#define GE0 .lo_kind = '[', .lo = 0
#define OPEN01 .lo_kind = '(', .lo = 0, .hi_kind = ')', .hi = 1
#define DEF(x) .has_def = true, .def_num = (x)

/* Rows are in the order of the reference.  `def` is what the reference shows; `has_def` /
 * `def_num` is what the readers apply.  Ranges are SI.  `group` ties mutually exclusive
 * siblings (1: critical_stretch / fracture_energy, 2: box / of, 3: suction_limit /
 * relative_humidity, 4: point / line): the validators refuse two of a group, and a --set of
 * one removes the others. */
/* clang-format off */
static const pp_key_def keys[] = {
    /* ---- top level */
    {.path = "name", .kind = PP_K_STR, .def = "required", .example = "my_scene",
     .meaning = "scene name (letters, digits, '_', '-', '.'); output goes to results/<name>"},
    {.path = "dimension", .kind = PP_K_INT, .lo_kind = '[', .lo = 2, .hi_kind = ']', .hi = 3,
     .def = "required", .example = "3", .meaning = "2 (plane strain, per unit thickness) or 3"},

    /* ---- physics switches */
    {.path = "physics", .kind = PP_K_MAP, .def = "-", .meaning = "which physics run"},
    {.path = "physics.mechanics", .kind = PP_K_BOOL, DEF(1), .def = "true",
     .meaning = "peridynamic (LPS) deformation"},
    {.path = "physics.flow", .kind = PP_K_BOOL, DEF(1), .def = "true",
     .meaning = "unsaturated pore-water flow"},
    {.path = "physics.fracture", .kind = PP_K_BOOL, DEF(1), .def = "true",
     .meaning = "bond breaking"},
    {.path = "physics.fracture_flow", .kind = PP_K_BOOL, .def = "flow && fracture",
     .meaning = "flow along cracks (needs flow and fracture)"},
    {.path = "physics.gravity", .kind = PP_K_BOOL, DEF(0), .def = "false",
     .meaning = "body force of gravity"},
    {.path = "physics.dynamics", .kind = PP_K_BOOL, DEF(0), .def = "false",
     .meaning = "inertia (explicit dynamics) instead of quasi-statics"},

    /* ---- geometry: boxes (the body) and pre-cracks */
    {.path = "geometry", .kind = PP_K_MAP, .def = "required", .meaning = "the body"},
    {.path = "geometry.boxes", .kind = PP_K_COLL, .def = "required",
     .example = "{soil: {min: [0, 0, 0], max: [300 mm, 30 mm, 12 mm]}}",
     .meaning = "named boxes whose union is the body (at least one)"},
    {.path = "geometry.boxes.*", .kind = PP_K_MAP, .def = "-", .meaning = "one box"},
    {.path = "geometry.boxes.*.min", .kind = PP_K_VEC, D_LEN, .def = "required",
     .meaning = "lower corner"},
    {.path = "geometry.boxes.*.max", .kind = PP_K_VEC, D_LEN, .def = "required",
     .meaning = "upper corner (> min in every component)"},
    {.path = "geometry.boxes.*.porous", .kind = PP_K_BOOL, DEF(1), .def = "true",
     .meaning = "false: mechanical only, no pore water (e.g. a mould)"},
    {.path = "geometry.boxes.*.stiffness_factor", .kind = PP_K_NUM, D_NONE, GT0, DEF(1),
     .def = "1", .example = "1e4",
     .meaning = "multiplies material.bulk_modulus and shear_modulus for the points of this box "
                "(points in several boxes take the first; the critical stretch stays the base material's)"},
    {.path = "geometry.precracks", .kind = PP_K_COLL, .def = "none",
     .meaning = "named pre-cracks: bonds crossing them start broken"},
    {.path = "geometry.precracks.*", .kind = PP_K_MAP, .def = "-", .meaning = "one pre-crack"},
    {.path = "geometry.precracks.*.from", .kind = PP_K_VEC, D_LEN, .def = "required in 2D",
     .meaning = "2D: start of the crack segment (inside the body)"},
    {.path = "geometry.precracks.*.to", .kind = PP_K_VEC, D_LEN, .def = "required in 2D",
     .meaning = "2D: end of the crack segment (non-zero length)"},
    {.path = "geometry.precracks.*.origin", .kind = PP_K_VEC, D_LEN, .def = "required in 3D",
     .meaning = "3D: a corner of the crack rectangle"},
    {.path = "geometry.precracks.*.edge1", .kind = PP_K_VEC, D_LEN, .def = "required in 3D",
     .meaning = "3D: first edge vector from origin (non-zero)"},
    {.path = "geometry.precracks.*.edge2", .kind = PP_K_VEC, D_LEN, .def = "required in 3D",
     .meaning = "3D: second edge vector (non-zero, not parallel to edge1)"},

    /* ---- discretization */
    {.path = "discretization", .kind = PP_K_MAP, .def = "required", .meaning = "the lattice"},
    {.path = "discretization.spacing", .kind = PP_K_NUM, D_LEN, GT0, .def = "required",
     .meaning = "lattice spacing"},
    {.path = "discretization.horizon_ratio", .kind = PP_K_NUM, D_NONE, .lo_kind = '[', .lo = 1,
     DEF(3.05), .def = "3.05", .meaning = "horizon / spacing"},
    {.path = "discretization.partial_volume", .kind = PP_K_ENUM, .choices = "none,linear",
     .def = "none", .meaning = "partial-volume correction of bonds near the horizon edge"},
    {.path = "discretization.surface_correction", .kind = PP_K_ENUM,
     .choices = "none,moments,moments_solid,moments_flow", .def = "none",
     .meaning = "correction near surfaces: none (the paper's model), moments (bond weights "
                "giving every family the bulk family's moments, in the solid and the flow), "
                "or in one of them only"},
    {.path = "discretization.jitter", .kind = PP_K_NUM, D_LEN, .lo_kind = '[', .lo = 0, DEF(0),
     .def = "0 m",
     .meaning = "largest random shift of a point from its lattice site, per axis (<= spacing/4)"},
    {.path = "discretization.seed", .kind = PP_K_INT, .lo_kind = '[', .lo = 0, .hi_kind = ']',
     .hi = 2147483647, DEF(1),
     .def = "1", .meaning = "seed of the jitter's random shifts"},

    /* ---- material: solid, water, retention, fracture */
    {.path = "material", .kind = PP_K_MAP, .def = "-", .meaning = "solid and water properties"},
    {.path = "material.density", .kind = PP_K_NUM, D_RHO, GT0, DEF(2000), .def = "2000 kg/m^3",
     .meaning = "solid grain density"},
    {.path = "material.bulk_modulus", .kind = PP_K_NUM, D_PRES, GT0,
     .def = "required if mechanics", .meaning = "drained bulk modulus K"},
    {.path = "material.shear_modulus", .kind = PP_K_NUM, D_PRES, GT0,
     .def = "required if mechanics", .meaning = "shear modulus"},
    {.path = "material.porosity", .kind = PP_K_NUM, D_NONE, OPEN01,
     .def = "required if flow (else 0.3)", .meaning = "porosity"},
    {.path = "material.water_density", .kind = PP_K_NUM, D_RHO, GT0, DEF(1000),
     .def = "1000 kg/m^3", .meaning = "pore-water density"},
    {.path = "material.water_bulk_modulus", .kind = PP_K_NUM, D_PRES, GT0, DEF(2.2e9),
     .def = "2.2 GPa", .meaning = "pore-water bulk modulus"},
    {.path = "material.water_viscosity", .kind = PP_K_NUM, D_VISC, GT0, DEF(1.0e-3),
     .def = "1e-3 Pa*s", .meaning = "pore-water dynamic viscosity"},
    {.path = "material.hydraulic_conductivity", .kind = PP_K_NUM, D_VEL, GT0,
     .def = "required if flow", .meaning = "saturated hydraulic conductivity"},
    {.path = "material.retention", .kind = PP_K_MAP, .def = "required if flow",
     .example = "{n: 1.25, air_entry: 100 kPa}",
     .meaning = "van Genuchten retention curve"},
    {.path = "material.retention.n", .kind = PP_K_NUM, D_NONE, .lo_kind = '(', .lo = 1,
     .def = "required", .example = "1.25", .meaning = "van Genuchten n"},
    {.path = "material.retention.m", .kind = PP_K_NUM, D_NONE, OPEN01, .def = "1 - 1/n",
     .meaning = "van Genuchten m (other than 1 - 1/n: not Mualem's closed form)"},
    {.path = "material.retention.air_entry", .kind = PP_K_NUM, D_PRES, GT0, .def = "required",
     .meaning = "air-entry suction s_a"},
    {.path = "material.retention.residual_saturation", .kind = PP_K_NUM, D_NONE, .lo_kind = '[',
     .lo = 0, .hi_kind = ')', .hi = 1, DEF(0), .def = "0", .meaning = "S_res"},
    {.path = "material.retention.max_saturation", .kind = PP_K_NUM, D_NONE, .lo_kind = '(',
     .lo = 0, .hi_kind = ']', .hi = 1, DEF(1), .def = "1",
     .meaning = "S_sat (> residual_saturation)"},
    {.path = "material.fracture", .kind = PP_K_MAP, .def = "required if fracture",
     .example = "{critical_stretch: 0.001}",
     .meaning = "bond breaking"},
    {.path = "material.fracture.critical_stretch", .kind = PP_K_NUM, D_NONE, GT0, .group = 1,
     .def = "one of the two", .example = "0.001",
     .meaning = "critical bond stretch s_cr (or give fracture_energy)"},
    {.path = "material.fracture.fracture_energy", .kind = PP_K_NUM, D_GC, GT0, .group = 1,
     .def = "one of the two", .meaning = "fracture energy G0 (or give critical_stretch)"},
    {.path = "material.fracture.stretch", .kind = PP_K_ENUM, .choices = "kinematic,total",
     .def = "total if flow, else kinematic",
     .meaning = "which stretch breaks bonds (total needs flow)"},
    {.path = "material.fracture.damage_threshold", .kind = PP_K_NUM, D_NONE, .lo_kind = '(',
     .lo = 0, .hi_kind = ']', .hi = 1, DEF(0.5), .def = "0.5",
     .meaning = "damage above which a point counts as fractured"},
    {.path = "material.fracture.broken_bond_fluid_force", .kind = PP_K_ENUM,
     .choices = "drop,keep", .def = "drop",
     .meaning = "keep: the paper's literal text (refused with evaporation, MODEL.md)"},
    {.path = "material.fracture.heterogeneity", .kind = PP_K_MAP, .def = "none",
     .example = "{spread: 0.1, correlation_length: 4 mm, seed: 1}",
     .meaning = "a seeded lognormal random field of the critical stretch"},
    {.path = "material.fracture.heterogeneity.spread", .kind = PP_K_NUM, D_NONE, .lo_kind = '(',
     .lo = 0, .hi_kind = ']', .hi = 1, .def = "required",
     .meaning = "standard deviation of the threshold over its mean"},
    {.path = "material.fracture.heterogeneity.correlation_length", .kind = PP_K_NUM, D_LEN, GT0,
     .def = "the horizon", .meaning = "correlation length of the field (Gaussian covariance)"},
    {.path = "material.fracture.heterogeneity.seed", .kind = PP_K_INT, .lo_kind = '[', .lo = 0,
     .hi_kind = ']', .hi = 2147483647, DEF(1), .def = "1", .meaning = "seed of the field"},

    /* ---- initial state */
    {.path = "initial", .kind = PP_K_MAP, .def = "-", .meaning = "initial state"},
    {.path = "initial.suction", .kind = PP_K_NUM, D_PRES, GE0, DEF(0), .def = "0",
     .meaning = "initial suction s_0"},
    {.path = "initial.effective_stress", .kind = PP_K_NUM, D_PRES, .def = "-S_r(s_0) s_0",
     .meaning = "initial mean effective stress p'_0 (tension positive)"},

    /* ---- boundary regions: selection, then conditions */
    {.path = "boundary", .kind = PP_K_COLL, .def = "none",
     .meaning = "named regions: a selection plus conditions"},
    {.path = "boundary.*", .kind = PP_K_MAP, .def = "-", .meaning = "one region"},
    {.path = "boundary.*.box", .kind = PP_K_MAP, .group = 2, .def = "box or of",
     .meaning = "select the points inside this box"},
    {.path = "boundary.*.box.min", .kind = PP_K_VEC, D_LEN, .def = "required",
     .meaning = "lower corner"},
    {.path = "boundary.*.box.max", .kind = PP_K_VEC, D_LEN, .def = "required",
     .meaning = "upper corner (>= min)"},
    {.path = "boundary.*.of", .kind = PP_K_STR, .group = 2, .def = "box or of",
     .example = "soil", .meaning = "select the points of this geometry box"},
    {.path = "boundary.*.face", .kind = PP_K_ENUM, .choices = "x-,x+,y-,y+,z-,z+",
     .def = "whole selection", .meaning = "narrow to the outer layers of one face (z: 3D)"},
    {.path = "boundary.*.layers", .kind = PP_K_INT, .lo_kind = '[', .lo = 1, .hi_kind = ']',
     .hi = 1000000, DEF(1), .def = "1", .meaning = "layers of points of the face"},
    {.path = "boundary.*.displacement", .kind = PP_K_VECN, D_LEN, .def = "-",
     .meaning = "prescribed displacement per component (null: free)"},
    {.path = "boundary.*.velocity", .kind = PP_K_VECN, D_VEL, .def = "-",
     .meaning = "prescribed velocity per component (null: free)"},
    {.path = "boundary.*.traction", .kind = PP_K_VEC, D_PRES, .def = "-",
     .meaning = "applied traction on the face area"},
    {.path = "boundary.*.rigid", .kind = PP_K_VECB, .def = "-",
     .meaning = "true: the region's points move together in that component (one unknown "
                "displacement; with traction, a force-controlled rigid frictionless plate); not "
                "on a component the region prescribes"},
    {.path = "boundary.*.pressure", .kind = PP_K_NUM, D_PRES, .def = "-",
     .meaning = "prescribed pore-water pressure"},
    {.path = "boundary.*.evaporation", .kind = PP_K_MAP, .def = "-",
     .meaning = "evaporation flux that switches to a held suction limit"},
    {.path = "boundary.*.evaporation.flux", .kind = PP_K_NUM, D_VEL, GT0, .def = "required",
     .meaning = "potential evaporation rate (water leaving)"},
    {.path = "boundary.*.evaporation.suction_limit", .kind = PP_K_NUM, D_PRES, GT0, .group = 3,
     .def = "one of the two", .meaning = "suction held once reached"},
    {.path = "boundary.*.evaporation.relative_humidity", .kind = PP_K_NUM, D_NONE, OPEN01,
     .group = 3, .def = "one of the two", .example = "50 %",
     .meaning = "air humidity; suction limit by Kelvin's law"},
    {.path = "boundary.*.evaporation.temperature", .kind = PP_K_NUM, D_TEMP, GT0, DEF(293.15),
     .def = "293.15 K", .meaning = "temperature for Kelvin's law"},
    {.path = "boundary.*.flux", .kind = PP_K_NUM, D_VEL, .def = "-",
     .meaning = "prescribed water flux (inflow positive)"},
    {.path = "boundary.*.unbreakable", .kind = PP_K_NUM, D_LEN, GE0, DEF(0), .def = "0",
     .meaning = "bonds within this distance of the region never break"},

    /* ---- time, solver, output, probes */
    {.path = "time", .kind = PP_K_MAP, .def = "required", .meaning = "simulated time"},
    {.path = "time.end", .kind = PP_K_NUM, D_TIME, GT0, .def = "required",
     .meaning = "end of the simulation"},
    {.path = "time.step", .kind = PP_K_NUM, D_TIME, GT0, .def = "required",
     .meaning = "time step (<= end); the first step when the step adapts"},
    {.path = "time.max_step", .kind = PP_K_NUM, D_TIME, GE0, DEF(0), .def = "time.step",
     .meaning = "longest step the adaptive step may take"},
    {.path = "time.min_step", .kind = PP_K_NUM, D_TIME, GE0, DEF(0), .def = "time.step / 1000",
     .meaning = "shortest step the adaptive step aims at (failed steps may still be halved "
                "below; a breakage cascade that halving would take below it is followed to "
                "its end)"},
    {.path = "time.pressure_change", .kind = PP_K_NUM, D_NONE, GE0, DEF(0), .def = "0 (off)",
     .example = "0.05",
     .meaning = "adapt: largest pore-pressure change per step, relative to max(|p|, 1 kPa)"},
    {.path = "time.bonds_per_step", .kind = PP_K_INT, .lo_kind = '[', .lo = 0, DEF(0),
     .def = "0 (off)", .example = "200", .meaning = "adapt: directed bonds broken per step"},
    {.path = "time.approach", .kind = PP_K_NUM, D_NONE, GE0, DEF(0), .def = "0 (off)",
     .example = "0.25",
     .meaning = "adapt: a step covers at most this fraction of the time the most stretched bond "
                "needs to reach the critical stretch"},

    {.path = "solver", .kind = PP_K_MAP, .def = "-", .meaning = "solution strategy"},
    {.path = "solver.coupling", .kind = PP_K_ENUM, .choices = "fixed_stress,paper,iterated",
     .def = "fixed_stress", .meaning = "splitting of mechanics and flow"},
    {.path = "solver.flow_solver", .kind = PP_K_ENUM, .choices = "newton,picard", .def = "newton",
     .meaning = "flow stage: Newton (GMRES on the full Jacobian, preconditioned by the Picard "
                "matrix's factor) or modified Picard"},
    {.path = "solver.tolerance", .kind = PP_K_NUM, D_NONE, OPEN01, DEF(1e-8), .def = "1e-8",
     .meaning = "Newton: residual norm relative to the first residual of the step (below the "
                "force of a 1e-9 strain on one point's bonds it is converged anyway)"},
    {.path = "solver.cascade_tolerance", .kind = PP_K_NUM, D_NONE, OPEN01, DEF(1e-4),
     .def = "1e-4",
     .meaning = "Newton tolerance of the re-solves while bonds keep breaking (they decide which "
                "bonds break next; the last is finished to solver.tolerance and checked again)"},
    {.path = "solver.cascade", .kind = PP_K_ENUM, .choices = "strict,inside", .def = "strict",
     .meaning = "breakage cascades: strict re-solves after each generation of broken bonds to "
                "cascade_tolerance; inside breaks bonds after every Newton iteration of the "
                "cascade; both finish to solver.tolerance and check the bonds again"},
    {.path = "solver.max_iterations", .kind = PP_K_INT, .lo_kind = '[', .lo = 1, DEF(20),
     .def = "20", .meaning = "Newton iterations before the step is cut"},
    {.path = "solver.max_resolves", .kind = PP_K_INT, .lo_kind = '[', .lo = 1, DEF(50),
     .def = "50", .meaning = "re-solves after bond breakage before the step is cut"},
    {.path = "solver.max_cuts", .kind = PP_K_INT, .lo_kind = '[', .lo = 0, DEF(10), .def = "10",
     .meaning = "halvings of a step; at the last one a breakage cascade is followed to its end"},
    {.path = "solver.reuse_factor", .kind = PP_K_BOOL, DEF(1), .def = "true",
     .meaning = "after bonds break, try CG preconditioned by the old factorisation first"},
    {.path = "solver.pcg_max_iterations", .kind = PP_K_INT, .lo_kind = '[', .lo = 1, DEF(40),
     .def = "40", .meaning = "CG iterations before refactorising"},
    {.path = "solver.factor_precision", .kind = PP_K_ENUM, .choices = "single,double",
     .def = "single",
     .meaning = "the factorisations of the mechanics tangent and of the flow stage's matrix, "
                "kept in single or double precision (supernodal ones; single streams half the "
                "bytes per solve and solves to about 1e-7 times the condition number: "
                "preconditioners and inexact Newton steps, whose residual stays in double)"},

    {.path = "output", .kind = PP_K_MAP, .def = "-", .meaning = "what is written"},
    {.path = "output.times", .kind = PP_K_LIST, D_TIME, .def = "[time.end]",
     .example = "[1 hr, 6 hr]",
     .meaning = "field output times (strictly increasing, in (0, end], at most 256)"},
    {.path = "output.directory", .kind = PP_K_STR, .def = "results/<name>", .example = "results/x",
     .meaning = "output directory"},
    {.path = "output.pictures", .kind = PP_K_BOOL, DEF(1), .def = "true",
     .meaning = "write PNG pictures"},
    {.path = "output.checkpoint_every", .kind = PP_K_INT, .lo_kind = '[', .lo = 0, DEF(0),
     .def = "0", .example = "100",
     .meaning = "accepted steps between checkpoints that a restart continues bitwise (0: none)"},
    {.path = "output.checkpoint_interval", .kind = PP_K_NUM, D_TIME, GE0, DEF(1800),
     .def = "30 min", .example = "10 min",
     .meaning = "wall-clock time between checkpoints (0: none; see README on restarts)"},

    {.path = "probes", .kind = PP_K_COLL, .def = "none",
     .meaning = "named probes: a point or a line of points"},
    {.path = "probes.*", .kind = PP_K_MAP, .def = "-", .meaning = "one probe"},
    {.path = "probes.*.point", .kind = PP_K_VEC, D_LEN, .group = 4, .def = "point or line",
     .meaning = "probe at one point (inside the body)"},
    {.path = "probes.*.line", .kind = PP_K_MAP, .group = 4, .def = "point or line",
     .meaning = "probe along a segment"},
    {.path = "probes.*.line.from", .kind = PP_K_VEC, D_LEN, .def = "required",
     .meaning = "first point"},
    {.path = "probes.*.line.to", .kind = PP_K_VEC, D_LEN, .def = "required",
     .meaning = "last point"},
    {.path = "probes.*.line.points", .kind = PP_K_INT, .lo_kind = '[', .lo = 2, .hi_kind = ']',
     .hi = 100000, .def = "required", .example = "11",
     .meaning = "number of equally spaced points (>= 2)"},
};
/* clang-format on */
#define NKEYS ((int)(sizeof keys / sizeof keys[0]))

/* ---------------------------------------------------------------- lookups */

/** Split a row's path: length of its parent part and its last component. */
static const char *last_component(const char *path, size_t *parent_len) {
  const char *dot = strrchr(path, '.');
  *parent_len = dot ? (size_t)(dot - path) : 0;
  return dot ? dot + 1 : path;
}

/** Is row `d` a direct child of schema path `parent`? */
static bool is_child(const pp_key_def *d, const char *parent) {
  size_t plen;
  last_component(d->path, &plen);
  return plen == strlen(parent) && strncmp(d->path, parent, plen) == 0;
}

/* A linear scan: ~90 rows, called a few hundred times per load. */
const pp_key_def *pp_scene_key_find(const char *parent, const char *key) {
  for (int i = 0; i < NKEYS; ++i) {
    size_t plen;
    const char *last = last_component(keys[i].path, &plen);
    if (strcmp(last, key) == 0 && is_child(&keys[i], parent)) return &keys[i];
  }
  return NULL;
}

/** A row's path for people: "*" shown as "<name>". */
static void display_path(const char *path, char *buf, size_t len) {
  size_t o = 0;
  for (const char *p = path; *p && o + 7 < len; ++p) {
    if (*p == '*') {
      memcpy(buf + o, "<name>", 6);
      o += 6;
    } else {
      buf[o++] = *p;
    }
  }
  buf[o] = '\0';
}

/* Three tiers, first match wins: a typo of a sibling, the same key in another section, or
 * the list of what this section knows.  The typo limit grows with the key's length so that
 * short keys ("of") are not "corrected" into unrelated ones. */
void pp_scene_key_suggest(const char *parent, const char *key, char *buf, size_t len) {
  /* 1. the nearest sibling, if close enough to be a typo */
  size_t klen = strlen(key);
  int limit = klen <= 3 ? 1 : klen <= 6 ? 2 : 3;
  const pp_key_def *best = NULL;
  int bestd = 1 << 30;
  for (int i = 0; i < NKEYS; ++i) {
    if (!is_child(&keys[i], parent)) continue;
    size_t plen;
    const char *last = last_component(keys[i].path, &plen);
    if (!strcmp(last, "*")) continue;
    int d = pp_scene_distance(key, last);
    if (d < bestd) bestd = d, best = &keys[i];
  }
  if (best && bestd <= limit) {
    size_t plen;
    snprintf(buf, len, "did you mean '%s'?", last_component(best->path, &plen));
    return;
  }
  /* 2. the same key elsewhere ("spacing" at the top → discretization.spacing); the first
   * row wins, which for duplicated leaf names (min, max, flux) is the top-most section */
  for (int i = 0; i < NKEYS; ++i) {
    size_t plen;
    if (strcmp(last_component(keys[i].path, &plen), key) != 0) continue;
    char shown[PP_SCENE_PATH_MAX];
    display_path(keys[i].path, shown, sizeof shown);
    snprintf(buf, len, "did you mean '%s'?", shown);
    return;
  }
  /* 3. the list of what is known here */
  size_t used = (size_t)snprintf(buf, len, "known keys here: ");
  bool first = true;
  for (int i = 0; i < NKEYS && used < len; ++i) {
    if (!is_child(&keys[i], parent)) continue;
    size_t plen;
    int w = snprintf(buf + used, len - used, "%s%s", first ? "" : ", ",
                     last_component(keys[i].path, &plen));
    if (w < 0) break;
    used += (size_t)w;
    first = false;
  }
}

/* The row's own example when it has one, else one derived from its kind and dimension. */
void pp_scene_key_example(const pp_key_def *d, int dim, char *buf, size_t len) {
  if (d->example) {
    snprintf(buf, len, "%s", d->example);
    return;
  }
  switch (d->kind) {
    case PP_K_BOOL:
      snprintf(buf, len, "true");
      return;
    case PP_K_ENUM: {
      const char *comma = strchr(d->choices, ',');
      snprintf(buf, len, "%.*s", (int)(comma ? comma - d->choices : (int)strlen(d->choices)),
               d->choices);
      return;
    }
    case PP_K_INT:
      snprintf(buf, len, "%g", d->lo);
      return;
    case PP_K_VEC:
    case PP_K_VECN: {
      /* "[0 mm, 0 mm, 0 mm]": zeros in the dimension's customary unit */
      const char *ex = pp_units_example(d->dim);
      const char *unit = strchr(ex, ' ');
      unit = unit ? unit : "";
      if (dim == 2)
        snprintf(buf, len, "[0%s, 0%s]", unit, unit);
      else
        snprintf(buf, len, "[0%s, 0%s, 0%s]", unit, unit, unit);
      return;
    }
    case PP_K_VECB:
      snprintf(buf, len, dim == 2 ? "[~, true]" : "[~, ~, true]");
      return;
    case PP_K_MAP:
    case PP_K_COLL:
      snprintf(buf, len, "{...}");
      return;
    default:
      snprintf(buf, len, "%s", pp_units_example(d->dim));
      return;
  }
}

/* The SI unit is appended to non-zero bounds only ("> 0", "in (0, 1)", ">= 1 m"). */
void pp_scene_key_range(const pp_key_def *d, char *buf, size_t len) {
  char si[64], sym[70] = "";
  pp_units_si_symbol(d->dim, si, sizeof si);
  if (*si && d->kind != PP_K_INT) snprintf(sym, sizeof sym, " %s", si);
  const char *lo_sym = (d->lo != 0) ? sym : "", *hi_sym = (d->hi != 0) ? sym : "";
  if (d->lo_kind && d->hi_kind)
    snprintf(buf, len, "in %c%.15g%s, %.15g%s%c", d->lo_kind, d->lo, lo_sym, d->hi, hi_sym,
             d->hi_kind);
  else if (d->lo_kind)
    snprintf(buf, len, "%s %.15g%s", d->lo_kind == '(' ? ">" : ">=", d->lo, lo_sym);
  else if (d->hi_kind)
    snprintf(buf, len, "%s %.15g%s", d->hi_kind == ')' ? "<" : "<=", d->hi, hi_sym);
  else
    buf[0] = '\0';
}

/* ---------------------------------------------------------------- structural check */

/** What a node is, in words. */
static const char *kind_word(const pp_node *n) {
  return n->kind == PP_NODE_MAP ? "a map" : n->kind == PP_NODE_SEQ ? "a list" : "a single value";
}

/** What a key wants, in words (the example in the remedy shows the details). */
static const char *want_word(const pp_key_def *d) {
  switch (d->kind) {
    case PP_K_MAP:
      return "a map of keys";
    case PP_K_COLL:
      return "a map of named entries";
    case PP_K_VEC:
    case PP_K_VECN:
    case PP_K_VECB:
    case PP_K_LIST:
      return "a list";
    default:
      return "a single value";
  }
}

/** Check an entry name of a named collection: it becomes part of key paths, CSV columns and
 * file names later, so only [A-Za-z0-9_-] and shorter than PP_NAME_MAX. */
static int check_name(const pp_node *entry, const char *coll_path) {
  char e[PP_ECHO_MAX];
  const char *name = entry->key;
  size_t n = strlen(name);
  bool ok = n > 0 && n < PP_NAME_MAX;
  for (size_t i = 0; ok && i < n; ++i) {
    char c = name[i];
    ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
  }
  if (!ok)
    return SCENE_ERR(entry->key_src,
                     "bad name '%s' in '%s'; names use letters, digits, '_' and "
                     "'-' (1 to %d characters)",
                     pp_scene_echo(name, e), coll_path, PP_NAME_MAX - 1);
  return 0;
}

/** Check node `n` (value of the row `d`) found at concrete path `path`, then its children in
 * document order.  Recursion follows the schema (at most five levels), never the input. */
static int check_node(const pp_node *n, const pp_key_def *d, const char *path) {
  char ex[96];
  if (pp_scene_node_is_null(n)) return 0; /* absent; the readers decide if it was needed */
  /* --- the kind of node the row wants */
  bool ok;
  switch (d->kind) {
    case PP_K_MAP:
    case PP_K_COLL:
      ok = n->kind == PP_NODE_MAP;
      break;
    case PP_K_VEC:
    case PP_K_VECN:
    case PP_K_VECB:
      ok = n->kind == PP_NODE_SEQ;
      break;
    case PP_K_LIST:
      ok = n->kind != PP_NODE_MAP;
      break;
    default:
      ok = n->kind == PP_NODE_SCALAR;
      break;
  }
  if (!ok) {
    pp_scene_key_example(d, 3, ex, sizeof ex);
    return SCENE_ERR(n->src, "'%s' must be %s, not %s; write e.g. %s: %s", path, want_word(d),
                     kind_word(n), strrchr(path, '.') ? strrchr(path, '.') + 1 : path, ex);
  }
  /* --- lists hold single values */
  if (n->kind == PP_NODE_SEQ) {
    for (const pp_node *c = n->first; c; c = c->next) {
      if (c->kind != PP_NODE_SCALAR) {
        return SCENE_ERR(c->src,
                         "'%s' must be a list of single values; this item is %s, write "
                         "a single value here",
                         path, kind_word(c));
      }
    }
    return 0;
  }
  /* --- maps: collections are capped at PP_MAX_ITEMS (the pp_scene arrays); every key must
   * be a valid entry name (collections) or a known key (fixed maps) */
  if (n->kind != PP_NODE_MAP) return 0;
  if (d->kind == PP_K_COLL && n->n > PP_MAX_ITEMS) {
    const pp_node *c = n->first;
    for (int i = 0; i < PP_MAX_ITEMS; ++i) c = c->next;
    return SCENE_ERR(c->key_src, "'%s' has more than %d entries; merge some", path, PP_MAX_ITEMS);
  }
  /* all entries of a collection share the row "<collection>.*" */
  const pp_key_def *entry_def = d->kind == PP_K_COLL ? pp_scene_key_find(d->path, "*") : NULL;
  for (const pp_node *c = n->first; c; c = c->next) {
    char sub[PP_SCENE_PATH_MAX], e[PP_ECHO_MAX];
    const pp_key_def *cd = entry_def;
    if (d->kind == PP_K_COLL) {
      PP_CALL(check_name(c, path));
    } else {
      cd = pp_scene_key_find(d->path, c->key);
      if (!cd) {
        char fix[512];
        pp_scene_key_suggest(d->path, c->key, fix, sizeof fix);
        return SCENE_ERR(c->key_src, "unknown key '%s' in '%s'; %s", pp_scene_echo(c->key, e), path,
                         fix);
      }
    }
    /* the concrete path of the child, for its messages (refuse absurdly long keys) */
    if (snprintf(sub, sizeof sub, "%s.%s", path, c->key) >= (int)sizeof sub)
      return SCENE_ERR(c->key_src, "key path '%s...' is too long; shorten the names",
                       pp_scene_echo(path, e));
    PP_CALL(check_node(c, cd, sub));
  }
  return 0;
}

/* The root is a fixed map with schema path "" (its rows have no dot). */
int pp_scene_check_tree(const pp_node *root) {
  for (const pp_node *c = root->first; c; c = c->next) {
    char e[PP_ECHO_MAX];
    const pp_key_def *d = pp_scene_key_find("", c->key);
    if (!d) {
      char fix[512];
      pp_scene_key_suggest("", c->key, fix, sizeof fix);
      return SCENE_ERR(c->key_src, "unknown key '%s' at the top level; %s",
                       pp_scene_echo(c->key, e), fix);
    }
    PP_CALL(check_node(c, d, c->key));
  }
  return 0;
}

/* ---------------------------------------------------------------- the reference */

/* Built once on first use (call_once makes that thread-safe); ~13 kB for ~90 rows. */
static char reference[24576];
static once_flag reference_once = ONCE_FLAG_INIT;

/** Build the Markdown table from the key table (once). */
static void build_reference(void) {
  size_t used = 0, cap = sizeof reference;
  int w = snprintf(reference, cap,
                   "| key | type / unit | default | allowed | meaning |\n"
                   "|---|---|---|---|---|\n");
  used = w > 0 ? (size_t)w : 0;
  for (int i = 0; i < NKEYS && used < cap; ++i) {
    const pp_key_def *d = &keys[i];
    char path[PP_SCENE_PATH_MAX], type[96], allowed[128], b[64], si[64];
    /* "type / unit": kind, with the dimension in words and its SI unit for numbers */
    display_path(d->path, path, sizeof path);
    pp_units_si_symbol(d->dim, si, sizeof si);
    const char *dn = pp_units_dim_name(d->dim, b, sizeof b);
    if (strchr(dn, '(')) si[0] = '\0'; /* "fracture energy (J/m^2)" names its unit already */
    switch (d->kind) {
      case PP_K_MAP:
        snprintf(type, sizeof type, "map");
        break;
      case PP_K_COLL:
        snprintf(type, sizeof type, "map of named entries");
        break;
      case PP_K_STR:
        snprintf(type, sizeof type, "string");
        break;
      case PP_K_INT:
        snprintf(type, sizeof type, "integer");
        break;
      case PP_K_BOOL:
        snprintf(type, sizeof type, "bool");
        break;
      case PP_K_ENUM:
        snprintf(type, sizeof type, "choice");
        break;
      case PP_K_NUM:
        snprintf(type, sizeof type, "%s%s%s%s", dn, *si ? " (" : "", si, *si ? ")" : "");
        break;
      case PP_K_VEC:
        snprintf(type, sizeof type, "vector of %s (%s)", dn, si);
        break;
      case PP_K_VECN:
        snprintf(type, sizeof type, "vector of %s (%s), null = free", dn, si);
        break;
      case PP_K_LIST:
        snprintf(type, sizeof type, "list of %s (%s)", dn, si);
        break;
      case PP_K_VECB:
        snprintf(type, sizeof type, "vector of bool, null = false");
        break;
    }
    /* "allowed": choices, booleans, vector length, or the numeric range */
    allowed[0] = '\0';
    if (d->kind == PP_K_ENUM) {
      size_t o = 0;
      for (const char *c = d->choices; *c && o + 3 < sizeof allowed; ++c) {
        if (*c == ',')
          allowed[o++] = ',', allowed[o++] = ' ';
        else
          allowed[o++] = *c;
      }
      allowed[o] = '\0';
    } else if (d->kind == PP_K_BOOL) {
      snprintf(allowed, sizeof allowed, "true, false");
    } else if (d->kind == PP_K_VEC || d->kind == PP_K_VECN || d->kind == PP_K_VECB) {
      snprintf(allowed, sizeof allowed, "`dimension` components");
    } else {
      pp_scene_key_range(d, allowed, sizeof allowed);
    }
    if (d->group) { /* name the mutually exclusive siblings */
      size_t o = strlen(allowed), plen;
      o += (size_t)snprintf(allowed + o, sizeof allowed - o, "%sonly one of", o ? "; " : "");
      last_component(d->path, &plen);
      for (int j = 0; j < NKEYS && o < sizeof allowed; ++j) {
        size_t qlen;
        const char *last = last_component(keys[j].path, &qlen);
        if (keys[j].group != d->group || qlen != plen || strncmp(keys[j].path, d->path, plen))
          continue;
        o += (size_t)snprintf(allowed + o, sizeof allowed - o, " `%s`", last);
      }
    }
    /* one row: | key | type / unit | default | allowed | meaning | */
    w = snprintf(reference + used, cap - used, "| `%s` | %s | %s | %s | %s |\n", path, type,
                 d->def ? d->def : "-", *allowed ? allowed : "-", d->meaning);
    if (w < 0) break;
    used += (size_t)w;
  }
  if (used >= cap) /* never expected: the buffer is sized for the table with room to spare */
    snprintf(reference + cap - 32, 32, "\n| (table truncated) |\n");
}

const char *pp_scene_reference_markdown(void) {
  call_once(&reference_once, build_reference);
  return reference;
}
