/*
 * pp_scene_read.h — typed readers over the checked tree: a section (pp_sect) and a key give a
 * value in SI, with the key table's dimension, default and range (pp_scene_read.c).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_SCENE_READ_H
#define PERIPORO_SCENE_READ_H

#include "pp_scene_schema.h"

/** A map being read: its node (NULL when absent), concrete path and schema path. */
typedef struct {
  const pp_node *map;             /**< NULL: the section is not in the scene */
  char path[PP_SCENE_PATH_MAX];   /**< concrete path ("boundary.top"), "" at top level */
  char schema[PP_SCENE_PATH_MAX]; /**< schema path ("boundary.*") */
  pp_src where;                   /**< cited for missing keys: the section's key, or 1:1 */
  int dim;                        /**< the scene's dimension (vector lengths), 0 if unknown */
} pp_sect;

/** The root section of a tree. */
void pp_scene_sect_root(const pp_node *root, const char *file, pp_sect *out);
/** The sub-map (or collection) `key` of `parent`; absent → out->map == NULL. */
void pp_scene_sect_sub(const pp_sect *parent, const char *key, pp_sect *out);
/** The entry `entry` (a member node) of collection section `coll`. */
void pp_scene_sect_entry(const pp_sect *coll, const pp_node *entry, pp_sect *out);
/** The member `key` of the section, NULL if absent or null. */
const pp_node *pp_scene_sect_node(const pp_sect *s, const char *key);
/** The full dotted path of `key` in `s` (into `buf`). */
const char *pp_scene_sect_key_path(const pp_sect *s, const char *key, char *buf, size_t len);
/** Record the "missing key" error for `key` of `s`. */
int pp_scene_missing(const pp_sect *s, const char *key);

/* The readers return 1 when the key was given, 0 when absent (the table's default, if any, is
 * stored), or PP_ERR_INPUT.  `required` turns absence into a "missing key" error. */
int pp_scene_read_num(const pp_sect *s, const char *key, bool required, double *out);
int pp_scene_read_int(const pp_sect *s, const char *key, bool required, int *out);
int pp_scene_read_bool(const pp_sect *s, const char *key, bool required, bool *out);
int pp_scene_read_enum(const pp_sect *s, const char *key, bool required, int *out);
int pp_scene_read_str(const pp_sect *s, const char *key, bool required, char *out, size_t len);
/** A vector of s->dim components; `comp` non-NULL for PP_K_VECN (false = null component). */
int pp_scene_read_vec(const pp_sect *s, const char *key, bool required, double out[3],
                      bool comp[3]);
/** A vector of s->dim booleans (null = false). */
int pp_scene_read_vecb(const pp_sect *s, const char *key, bool required, bool out[3]);
/** One number node against the definition `d`; `path` names it in messages. */
int pp_scene_read_num_node(const pp_node *n, const pp_key_def *d, const char *path, double *out);

#endif
