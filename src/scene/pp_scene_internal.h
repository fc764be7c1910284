/*
 * pp_scene_internal.h — private interface shared by the files of the scene module.
 *
 * Layout of the module (one job per file):
 *   pp_units.c         "value [unit]" → SI, the dimension names used in messages
 *   pp_scene_tree.c    YAML text → a tree of pp_node (libyaml event API), `--set` overrides,
 *                      the arena that owns the tree, error/echo/edit-distance helpers
 *   pp_scene_schema.c  the key table (every key, kind, dimension, default, range, meaning),
 *                      the structural check (unknown keys, kinds, names) and the Markdown
 *                      reference generated from the same table
 *   pp_scene_read.c    typed readers (number with unit, int, bool, enum, vector, list) that
 *                      take dimension, default and range from the key table
 *   pp_scene.c         load / load_string / destroy, the section validators, pp_scene_error_at
 *   pp_scene_json.c    pp_scene_to_json
 *
 * Flow of a load: read bytes (≤ 4 MiB) → parse to a tree (every node keeps its start mark)
 * → apply `--set` overrides to the tree → structural check in document order → typed
 * reading and cross-key validation in schema order → free the tree.  The first error wins.
 *
 * Not part of the public interface: nothing outside src/scene/ includes it.
 */
#ifndef PERIPORO_SCENE_INTERNAL_H
#define PERIPORO_SCENE_INTERNAL_H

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

/* ---------------------------------------------------------------- the tree */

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

/* ---------------------------------------------------------------- the key table */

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

/* ---------------------------------------------------------------- typed reading */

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

/* ---------------------------------------------------------------- validation (pp_scene*.c) */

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
/** Validators of the later sections (pp_scene_bc.c); the earlier ones live in pp_scene.c. */
int pp_scene_read_boundary(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_time_output(pp_scene_ctx *c, const pp_sect *root);
int pp_scene_read_probes(pp_scene_ctx *c, const pp_sect *root);

/* ---------------------------------------------------------------- units (pp_units.c) */

/** "a pressure", "a length", "dimensionless", ... (buf for unnamed dimensions). */
const char *pp_units_dim_phrase(pp_dim d, char *buf, size_t len);
/** "pressure", "length", ... or the SI unit for unnamed dimensions. */
const char *pp_units_dim_name(pp_dim d, char *buf, size_t len);
/** The SI unit symbol of a dimension ("Pa", "m/s", "" for dimensionless), written to buf. */
const char *pp_units_si_symbol(pp_dim d, char *buf, size_t len);
/** An example value with a customary unit ("2 mm", "100 kPa", "0.5"). */
const char *pp_units_example(pp_dim d);

/* The dimensions used by the schema. */
#define PP_DIM_NONE ((pp_dim){0, 0, 0, 0})
#define PP_DIM_LENGTH ((pp_dim){0, 1, 0, 0})
#define PP_DIM_TIME ((pp_dim){0, 0, 1, 0})
#define PP_DIM_TEMPERATURE ((pp_dim){0, 0, 0, 1})
#define PP_DIM_PRESSURE ((pp_dim){1, -1, -2, 0})
#define PP_DIM_VELOCITY ((pp_dim){0, 1, -1, 0})
#define PP_DIM_DENSITY ((pp_dim){1, -3, 0, 0})
#define PP_DIM_ENERGY_AREA ((pp_dim){1, 0, -2, 0})
#define PP_DIM_VISCOSITY ((pp_dim){1, -1, -1, 0})

#endif
