/*
 * pp_scene_tree.h — the YAML tree of one load (nodes in an arena, parsed by libyaml) and the
 * error and text helpers every later file of the reader uses (pp_scene_tree.c).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_SCENE_TREE_H
#define PERIPORO_SCENE_TREE_H

#include <stdbool.h>
#include <stddef.h>

#include "periporo/error.h"
#include "periporo/scene.h"

/* Limits that keep arbitrary input cheap (a real scene is a few kB with a few hundred nodes). */
#define PP_SCENE_MAX_BYTES (4u << 20) /**< largest scene file, bytes */
#define PP_SCENE_MAX_DEPTH 32         /**< deepest nesting of maps and lists */
#define PP_SCENE_MAX_NODES 65536      /**< most YAML nodes (file + overrides) */
#define PP_SCENE_MAX_CHILDREN 512     /**< most entries of one map or list */
#define PP_SCENE_PATH_MAX 256         /**< longest dotted key path we build */

typedef enum { PP_NODE_SCALAR, PP_NODE_SEQ, PP_NODE_MAP } pp_node_kind;

/** One YAML node.  Children (list items, map values) form a singly linked list. */
typedef struct pp_node pp_node;
struct pp_node {
  pp_node_kind kind;
  bool plain;       /**< scalar written without quotes (only then is it null / a bool) */
  const char *text; /**< scalar text (NUL-terminated), "" for collections */
  const char *key;  /**< key in the parent map; NULL for list items and the root */
  pp_src src;       /**< where the value starts */
  pp_src key_src;   /**< where the key starts (map members) */
  pp_node *first, *last, *next;
  int n; /**< number of children */
};

typedef struct pp_arena_block pp_arena_block;

/** The arena owning all nodes and strings of one load, plus the node budget. */
typedef struct {
  pp_arena_block *head;
  int nnodes;
  const char *file; /**< the scene name used in locations (owned by the caller) */
} pp_tree;

/** Zeroed memory from the arena; NULL (PP_ERR_NOMEM recorded) when out of memory. */
void *pp_scene_alloc(pp_tree *t, size_t n);
/** Free every block of the arena (the tree dies with it). */
void pp_scene_tree_free(pp_tree *t);

/**
 * Parse YAML text into a tree.  set_index 0: locations are t->file:LINE:COL; set_index N > 0:
 * locations are --set:N:(col_base + column) for the first line of the text.
 * @param[out] root  the document's root node, or NULL for an empty document
 */
int pp_scene_tree_parse(pp_tree *t, const char *text, size_t len, int set_index, int col_base,
                        pp_node **root);

/** Apply override number `index` (1-based) "key.path=value" to the tree rooted at `root`. */
int pp_scene_tree_set(pp_tree *t, pp_node *root, const char *set, int index);

/** A new node counted against PP_SCENE_MAX_NODES; NULL with *rc set on failure. */
pp_node *pp_scene_node_new(pp_tree *t, pp_node_kind kind, pp_src src, int *rc);
/** The member `key` of map `map` (NULL if absent or `map` is not a map). */
pp_node *pp_scene_node_get(const pp_node *map, const char *key);
/** True for a plain "", "~", "null", "Null", "NULL" scalar (a free / absent value). */
bool pp_scene_node_is_null(const pp_node *n);
/** Append `child` to the children of `parent`. */
void pp_scene_node_append(pp_node *parent, pp_node *child);
/** Unlink `child` from `parent` (the memory stays in the arena). */
void pp_scene_node_remove(pp_node *parent, pp_node *child);
/** Put `value` under its key in `map`, replacing a member of the same key in place. */
void pp_scene_node_put(pp_node *map, pp_node *value);
/** Copy n bytes of s into the arena, NUL-terminated; NULL when out of memory. */
char *pp_scene_strndup(pp_tree *t, const char *s, size_t n);

/* ---------------------------------------------------------------- errors */

/** Record "FILE:LINE:COL: text" as PP_ERR_INPUT, naming the caller in the traceback. */
int pp_scene_fail(pp_src src, const char *file, int line, const char *func, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
#define SCENE_ERR(src, ...) pp_scene_fail((src), __FILE__, __LINE__, __func__, __VA_ARGS__)

/** Size of the buffers handed to pp_scene_echo. */
#define PP_ECHO_MAX 64
/** `text` made safe to quote in a one-line message: control bytes → '?', long text cut. */
const char *pp_scene_echo(const char *text, char buf[PP_ECHO_MAX]);

/** Optimal-string-alignment edit distance of the first 64 bytes of a and b. */
int pp_scene_distance(const char *a, const char *b);

#endif
