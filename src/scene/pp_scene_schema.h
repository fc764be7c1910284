/*
 * pp_scene_schema.h — the key table (every key: kind, dimension, default, range, meaning), its
 * look-ups and the structural check of a tree against it (pp_scene_schema.c).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_SCENE_SCHEMA_H
#define PERIPORO_SCENE_SCHEMA_H

#include "pp_scene_tree.h"
#include "pp_units.h"

typedef enum {
  PP_K_MAP,  /**< a map of fixed keys */
  PP_K_COLL, /**< a named collection: map of name → entry (schema child "*") */
  PP_K_STR,  /**< a string */
  PP_K_INT,  /**< a whole number */
  PP_K_BOOL, /**< true / false */
  PP_K_NUM,  /**< a number with an optional unit of dimension `dim` */
  PP_K_ENUM, /**< one of `choices` */
  PP_K_VEC,  /**< a list of `dimension` numbers of dimension `dim` */
  PP_K_VECN, /**< as PP_K_VEC, each component may be null (free) */
  PP_K_LIST, /**< a list of numbers (any length) of dimension `dim` */
  PP_K_VECB  /**< a list of `dimension` booleans, each may be null (= false) */
} pp_key_kind;

/** One key of the scene schema: the single source for checks, defaults and the reference. */
typedef struct {
  const char *path; /**< schema path; "*" stands for an entry name ("boundary.*.flux") */
  pp_key_kind kind;
  pp_dim dim;            /**< PP_K_NUM, PP_K_VEC(N), PP_K_LIST */
  char lo_kind, hi_kind; /**< 0 no bound, '[' / ']' closed, '(' / ')' open */
  double lo, hi;         /**< the allowed range (SI) */
  bool has_def;          /**< `def_num` is the default of a number / int / bool */
  double def_num;
  const char *def;     /**< the default as shown in the reference ("required", "-", ...) */
  const char *choices; /**< PP_K_ENUM: "none,linear" */
  int group;           /**< mutually exclusive siblings share a group number (0: none) */
  const char *example; /**< an example value for remedies (NULL: from the dimension) */
  const char *meaning;
} pp_key_def;

/** The definition of `key` under schema path `parent` ("" = top level), or NULL. */
const pp_key_def *pp_scene_key_find(const char *parent, const char *key);
/** Write a remedy for an unknown `key` under `parent` ("did you mean ...?" / known keys). */
void pp_scene_key_suggest(const char *parent, const char *key, char *buf, size_t len);
/** An example value for a key, for remedies ("2 mm", "[0 mm, 0 mm, 0 mm]", "true"). */
void pp_scene_key_example(const pp_key_def *d, int dim, char *buf, size_t len);
/** The range of a key as text ("> 0", "in (0, 1)", ...), "" when unbounded. */
void pp_scene_key_range(const pp_key_def *d, char *buf, size_t len);
/** Structural check of the whole tree in document order: keys, kinds, entry names. */
int pp_scene_check_tree(const pp_node *root);

#endif
