/*
 * pp_scene_set.h — `--set key.path=value` overrides applied to a tree (pp_scene_set.c).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_SCENE_SET_H
#define PERIPORO_SCENE_SET_H

#include "pp_scene_tree.h"

/** Apply override number `index` (1-based) "key.path=value" to the tree rooted at `root`. */
int pp_scene_tree_set(pp_tree *t, pp_node *root, const char *set, int index);

#endif
