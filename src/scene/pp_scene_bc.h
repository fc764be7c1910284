/*
 * pp_scene_bc.h — the readers of the later sections: boundary regions, time and output,
 * probes (pp_scene_bc.c).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_SCENE_BC_H
#define PERIPORO_SCENE_BC_H

#include "pp_scene_sections.h"

/** Validators of the later sections (pp_scene_bc.c); the earlier ones live in pp_scene.c. */
int pp_scene_read_boundary(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_time_output(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_probes(pp_scene_ctx *c, const pp_sect *root);

#endif
