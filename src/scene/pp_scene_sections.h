/*
 * pp_scene_sections.h — the state of one load's section readers and the readers of the first
 * sections: top level, physics, geometry, discretization, material, initial state
 * (pp_scene_sections.c).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_SCENE_SECTIONS_H
#define PERIPORO_SCENE_SECTIONS_H

#include "pp_scene_read.h"

/** State shared by the section validators of one load. */
typedef struct {
  pp_scene *s;
  double lo[3], hi[3];      /**< bounding box of all geometry boxes (m) */
  double tol;               /**< slack of inside-the-body tests: 1e-9 of the largest extent */
  const pp_node *keep_node; /**< `broken_bond_fluid_force: keep`, checked after the boundary */
} pp_scene_ctx;

/** Is point p (s->dim components) inside the bounding box (closed, with tol)? */
bool pp_scene_inside(const pp_scene_ctx *c, const double p[3]);
/** "[0, 0.3] x [0, 0.03] m": the body's bounding box for messages. */
void pp_scene_bbox_text(const pp_scene_ctx *c, char *buf, size_t len);
/* The first sections, in the order pp_scene.c reads them. */
int pp_scene_read_top(pp_scene_ctx *c, pp_sect *root);
int pp_scene_read_physics(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_geometry(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_disc(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_material(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_initial(pp_scene_ctx *c, const pp_sect *root);

#endif
