/*
 * pp_scene_tree.c — YAML text → a tree of pp_node in an arena; the error and text helpers.
 *
 * Parsing uses libyaml's event API with an explicit stack (no recursion), so deep nesting
 * costs nothing but is refused beyond PP_SCENE_MAX_DEPTH.  Every node keeps the start mark
 * of its value (and of its key, for map members); libyaml marks are 0-based, pp_src 1-based.
 * What a scene never needs is refused with a clear message instead of being half supported:
 * anchors and aliases, tags, more than one document, non-scalar keys, NUL bytes, duplicate
 * keys, huge maps or lists, more than PP_SCENE_MAX_NODES nodes.
 *
 * Memory: nodes and strings live in an arena (pp_tree) freed in one call, so every error
 * path of the loader has a single cleanup.
 */
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#include "pp_scene_tree.h"

/* ---------------------------------------------------------------- arena */

/* Blocks of 64 KiB (larger requests get a block of their own); a typical scene needs one. */
#define ARENA_BLOCK 65536

struct pp_arena_block {
  pp_arena_block *next;
  size_t used, cap;
  max_align_t data[]; /* aligned storage */
};

/* Bump allocation from the newest block; a request that does not fit starts a new block
 * (the rest of the old one is wasted, at most one node's worth). */
void *pp_scene_alloc(pp_tree *t, size_t n) {
  const size_t align = sizeof(max_align_t);
  if (n > SIZE_MAX / 2) {
    pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__, "scene tree: %zu bytes", n);
    return NULL;
  }
  n = (n + align - 1) / align * align;
  pp_arena_block *b = t->head;
  if (!b || b->cap - b->used < n) {
    size_t cap = n > ARENA_BLOCK ? n : ARENA_BLOCK;
    b = malloc(sizeof *b + cap);
    if (!b) {
      pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__,
                   "out of memory reading the scene (%zu bytes)", cap);
      return NULL;
    }
    b->used = 0;
    b->cap = cap;
    b->next = t->head;
    t->head = b;
  }
  void *p = (char *)b->data + b->used;
  b->used += n;
  memset(p, 0, n);
  return p;
}

void pp_scene_tree_free(pp_tree *t) {
  if (!t) return;
  while (t->head) {
    pp_arena_block *next = t->head->next;
    free(t->head);
    t->head = next;
  }
  t->nnodes = 0;
}

char *pp_scene_strndup(pp_tree *t, const char *s, size_t n) {
  char *p = pp_scene_alloc(t, n + 1);
  if (p) {
    memcpy(p, s, n);
    p[n] = '\0';
  }
  return p;
}

/* ---------------------------------------------------------------- errors and text helpers */

/* The location prefix is added here, once, so every message has the same shape; the code
 * location (file, line, func) goes to the traceback only. */
int pp_scene_fail(pp_src src, const char *file, int line, const char *func, const char *fmt, ...) {
  char text[1536];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  return pp_error_set(PP_ERR_INPUT, file, line, func, "%s:%d:%d: %s", src.file ? src.file : "?",
                      src.line, src.col, text);
}

/* Quoting user text in a message must keep the message one line and short. */
const char *pp_scene_echo(const char *text, char buf[PP_ECHO_MAX]) {
  const size_t keep = PP_ECHO_MAX - 4;
  size_t n = text ? strlen(text) : 0;
  size_t k = n < keep ? n : keep;
  while (k > 0 && k < n && ((unsigned char)text[k] & 0xc0) == 0x80) --k; /* UTF-8 boundary */
  if (k) memcpy(buf, text, k);
  for (size_t i = 0; i < k; ++i)
    if ((unsigned char)buf[i] < 0x20 || buf[i] == 0x7f) buf[i] = '?';
  if (k < n) memcpy(buf + k, "...", 3), k += 3;
  buf[k] = '\0';
  return buf;
}

/* Levenshtein plus adjacent transposition (the commonest typo), O(64^2) on the stack. */
int pp_scene_distance(const char *a, const char *b) {
  enum { N = 64 };
  int la = 0, lb = 0;
  while (la < N && a[la]) ++la;
  while (lb < N && b[lb]) ++lb;
  int d[N + 1][N + 1];
  for (int i = 0; i <= la; ++i) d[i][0] = i;
  for (int j = 0; j <= lb; ++j) d[0][j] = j;
  for (int i = 1; i <= la; ++i) {
    for (int j = 1; j <= lb; ++j) {
      int cost = a[i - 1] != b[j - 1];
      int v = d[i - 1][j] + 1;
      if (d[i][j - 1] + 1 < v) v = d[i][j - 1] + 1;
      if (d[i - 1][j - 1] + cost < v) v = d[i - 1][j - 1] + cost;
      /* transposition of two neighbours ("spcaing") */
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && d[i - 2][j - 2] + 1 < v)
        v = d[i - 2][j - 2] + 1;
      d[i][j] = v;
    }
  }
  return d[la][lb];
}

/* ---------------------------------------------------------------- nodes */

/* Maps are short (a few dozen keys at most): a linear search. */
pp_node *pp_scene_node_get(const pp_node *map, const char *key) {
  if (!map || map->kind != PP_NODE_MAP) return NULL;
  for (pp_node *c = map->first; c; c = c->next)
    if (strcmp(c->key, key) == 0) return c;
  return NULL;
}

/* YAML 1.2 core nulls; a quoted "null" is a string. */
bool pp_scene_node_is_null(const pp_node *n) {
  if (!n || n->kind != PP_NODE_SCALAR || !n->plain) return false;
  const char *t = n->text;
  return !strcmp(t, "") || !strcmp(t, "~") || !strcmp(t, "null") || !strcmp(t, "Null") ||
         !strcmp(t, "NULL");
}

/* Every node of the file and of the overrides counts against one budget. */
pp_node *pp_scene_node_new(pp_tree *t, pp_node_kind kind, pp_src src, int *rc) {
  if (t->nnodes >= PP_SCENE_MAX_NODES) {
    *rc = SCENE_ERR(src,
                    "the scene has more than %d YAML nodes; a scene needs a few hundred, "
                    "check that this is the right file",
                    PP_SCENE_MAX_NODES);
    return NULL;
  }
  pp_node *n = pp_scene_alloc(t, sizeof *n);
  if (!n) {
    *rc = PP_ERR_NOMEM;
    return NULL;
  }
  ++t->nnodes;
  n->kind = kind;
  n->text = "";
  n->src = src;
  return n;
}

void pp_scene_node_append(pp_node *parent, pp_node *child) {
  child->next = NULL;
  if (parent->last)
    parent->last->next = child;
  else
    parent->first = child;
  parent->last = child;
  ++parent->n;
}

void pp_scene_node_remove(pp_node *parent, pp_node *child) {
  pp_node *prev = NULL;
  for (pp_node *c = parent->first; c; prev = c, c = c->next) {
    if (c != child) continue;
    if (prev)
      prev->next = c->next;
    else
      parent->first = c->next;
    if (parent->last == c) parent->last = prev;
    --parent->n;
    return;
  }
}

void pp_scene_node_put(pp_node *map, pp_node *value) {
  pp_node *prev = NULL;
  for (pp_node *c = map->first; c; prev = c, c = c->next) {
    if (strcmp(c->key, value->key) != 0) continue;
    value->next = c->next;
    if (prev)
      prev->next = value;
    else
      map->first = value;
    if (map->last == c) map->last = value;
    return;
  }
  pp_scene_node_append(map, value);
}

/* ---------------------------------------------------------------- YAML events → tree */

/** The state of one parse: the stack of open collections and their pending keys. */
typedef struct {
  pp_tree *t;
  int set_index, col_base; /* 0: file locations; N: --set:N:(col_base + column) */
  const char *text;        /* the input, to locate reader errors by byte offset */
  size_t len;
  pp_node *stack[PP_SCENE_MAX_DEPTH + 1];
  const char *pend_key[PP_SCENE_MAX_DEPTH + 1];
  pp_src pend_src[PP_SCENE_MAX_DEPTH + 1];
  int depth;
  int ndocs;
  pp_node *root;
} builder;

/** Marks are size_t; locations are int (a 4 MiB file never overflows, but be safe). */
static int clamp_int(size_t v) { return v >= INT_MAX - 1 ? INT_MAX - 1 : (int)v; }

/** 0-based libyaml line/column → 1-based pp_src, in the file or in override N. */
static pp_src make_src(const builder *b, size_t line0, size_t col0) {
  pp_src s;
  if (b->set_index > 0) {
    s.file = "--set";
    s.line = b->set_index;
    s.col = clamp_int((line0 == 0 ? (size_t)b->col_base : 0) + col0 + 1);
  } else {
    s.file = b->t->file;
    s.line = clamp_int(line0 + 1);
    s.col = clamp_int(col0 + 1);
  }
  return s;
}

/* In an override the text is one line of a command: count columns by character index, so a
 * mark past the end ("[1, 2" unclosed) points just after the text. */
static pp_src mark_src(const builder *b, yaml_mark_t m) {
  return b->set_index > 0 ? make_src(b, 0, m.index) : make_src(b, m.line, m.column);
}

/** Locate a byte offset (reader errors carry no mark). */
static pp_src offset_src(const builder *b, size_t off) {
  size_t line = 0, col = 0;
  for (size_t i = 0; i < off && i < b->len; ++i) {
    if (b->text[i] == '\n')
      ++line, col = 0;
    else
      ++col;
  }
  return make_src(b, line, col);
}

/** Record libyaml's own complaint at its problem mark. */
static int syntax_error(const builder *b, const yaml_parser_t *p) {
  const char *problem = p->problem ? p->problem : "unreadable input";
  switch (p->error) {
    case YAML_MEMORY_ERROR:
      return pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__,
                          "out of memory parsing the scene");
    case YAML_READER_ERROR:
      return SCENE_ERR(
          b->set_index > 0 ? make_src(b, 0, p->problem_offset) : offset_src(b, p->problem_offset),
          "YAML syntax error: %s (byte 0x%02x); save the file as UTF-8 text", problem,
          (unsigned)(p->problem_value & 0xff));
    default: {
      pp_src at = mark_src(b, p->problem_mark);
      if (p->context) {
        pp_src ctx = mark_src(b, p->context_mark);
        if (b->set_index > 0)
          return SCENE_ERR(at,
                           "YAML syntax error: %s (%s at column %d); check quoting and "
                           "brackets here",
                           problem, p->context, ctx.col);
        return SCENE_ERR(at,
                         "YAML syntax error: %s (%s at %d:%d); check indentation, quoting "
                         "and brackets here",
                         problem, p->context, ctx.line, ctx.col);
      }
      return SCENE_ERR(at, "YAML syntax error: %s; check indentation, quoting and brackets here",
                       problem);
    }
  }
}

/** Hang a finished node under the innermost open collection (or make it the root). */
static int attach(builder *b, pp_node *n) {
  if (b->depth == 0) {
    b->root = n;
    return 0;
  }
  pp_node *parent = b->stack[b->depth - 1];
  if (parent->n >= PP_SCENE_MAX_CHILDREN)
    return SCENE_ERR(n->src, "more than %d entries in one %s; a scene never needs that many",
                     PP_SCENE_MAX_CHILDREN, parent->kind == PP_NODE_MAP ? "map" : "list");
  if (parent->kind == PP_NODE_MAP) {
    const char *key = b->pend_key[b->depth - 1];
    pp_src ksrc = b->pend_src[b->depth - 1];
    for (pp_node *c = parent->first; c; c = c->next) {
      if (strcmp(c->key, key) == 0) {
        char e[PP_ECHO_MAX];
        return SCENE_ERR(ksrc,
                         "duplicate key '%s' (first at line %d, column %d); remove one of "
                         "them",
                         pp_scene_echo(key, e), c->key_src.line, c->key_src.col);
      }
    }
    n->key = key;
    n->key_src = ksrc;
    b->pend_key[b->depth - 1] = NULL;
  }
  pp_scene_node_append(parent, n);
  return 0;
}

/** True when the innermost open collection is a map waiting for a key. */
static bool want_key(const builder *b) {
  return b->depth > 0 && b->stack[b->depth - 1]->kind == PP_NODE_MAP &&
         b->pend_key[b->depth - 1] == NULL;
}

/** Refuse anchors and tags on a node-start event. */
static int check_props(const builder *b, pp_src at, const yaml_char_t *anchor,
                       const yaml_char_t *tag) {
  char e[PP_ECHO_MAX];
  if (anchor)
    return SCENE_ERR(at, "YAML anchors ('&%s') are not supported; write the value out in full",
                     pp_scene_echo((const char *)anchor, e));
  if (tag)
    return SCENE_ERR(at, "YAML tags ('%s') are not supported; remove the tag",
                     pp_scene_echo((const char *)tag, e));
  (void)b;
  return 0;
}

/** Grow the tree by one libyaml event.  Scalars are keys or values depending on the state
 * of the innermost map; collection starts push, ends pop. */
static int on_event(builder *b, const yaml_event_t *ev) {
  pp_src at = mark_src(b, ev->start_mark);
  int rc = 0;
  switch (ev->type) {
    case YAML_DOCUMENT_START_EVENT:
      if (++b->ndocs > 1)
        return SCENE_ERR(at,
                         "a second YAML document starts here; a scene is one document, "
                         "remove the '---' separator or split the file");
      return 0;
    case YAML_ALIAS_EVENT:
      return SCENE_ERR(at,
                       "YAML aliases ('*name') are not supported; write the value out in "
                       "full");
    case YAML_SCALAR_EVENT: {
      PP_CALL(check_props(b, at, ev->data.scalar.anchor, ev->data.scalar.tag));
      const char *v = (const char *)ev->data.scalar.value;
      size_t len = ev->data.scalar.length;
      if (memchr(v, '\0', len))
        return SCENE_ERR(at, "text contains a NUL character; remove the '\\0' escape");
      char *copy = pp_scene_strndup(b->t, v, len);
      if (!copy) return PP_ERR_NOMEM;
      if (want_key(b)) { /* a key of the innermost map */
        b->pend_key[b->depth - 1] = copy;
        b->pend_src[b->depth - 1] = at;
        return 0;
      }
      pp_node *n = pp_scene_node_new(b->t, PP_NODE_SCALAR, at, &rc);
      if (!n) return rc;
      n->text = copy;
      n->plain = ev->data.scalar.style == YAML_PLAIN_SCALAR_STYLE;
      return attach(b, n);
    }
    case YAML_SEQUENCE_START_EVENT:
    case YAML_MAPPING_START_EVENT: {
      bool seq = ev->type == YAML_SEQUENCE_START_EVENT;
      PP_CALL(check_props(b, at,
                          seq ? ev->data.sequence_start.anchor : ev->data.mapping_start.anchor,
                          seq ? ev->data.sequence_start.tag : ev->data.mapping_start.tag));
      if (want_key(b))
        return SCENE_ERR(at, "a %s cannot be a key; keys are plain names such as 'spacing'",
                         seq ? "list" : "map");
      if (b->depth >= PP_SCENE_MAX_DEPTH)
        return SCENE_ERR(at, "nesting deeper than %d levels; a scene nests only a few levels",
                         PP_SCENE_MAX_DEPTH);
      pp_node *n = pp_scene_node_new(b->t, seq ? PP_NODE_SEQ : PP_NODE_MAP, at, &rc);
      if (!n) return rc;
      PP_CALL(attach(b, n));
      b->stack[b->depth] = n;
      b->pend_key[b->depth] = NULL;
      ++b->depth;
      return 0;
    }
    case YAML_SEQUENCE_END_EVENT:
    case YAML_MAPPING_END_EVENT:
      if (b->depth > 0) --b->depth;
      return 0;
    default:
      return 0;
  }
}

/* The event loop: each event is handled and freed before the next is read, so libyaml
 * holds at most one event; on any error the parser is deleted on the one exit path. */
int pp_scene_tree_parse(pp_tree *t, const char *text, size_t len, int set_index, int col_base,
                        pp_node **root) {
  *root = NULL;
  yaml_parser_t p;
  if (!yaml_parser_initialize(&p))
    return pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__, "cannot start libyaml");
  yaml_parser_set_input_string(&p, (const unsigned char *)(text ? text : ""), text ? len : 0);
  builder b = {.t = t, .set_index = set_index, .col_base = col_base, .text = text, .len = len};
  int rc = 0;
  for (;;) {
    yaml_event_t ev;
    if (!yaml_parser_parse(&p, &ev)) {
      rc = syntax_error(&b, &p);
      goto fail;
    }
    rc = on_event(&b, &ev);
    bool done = ev.type == YAML_STREAM_END_EVENT;
    yaml_event_delete(&ev);
    if (rc < 0) goto fail;
    if (done) break;
  }
  *root = b.root;
fail:
  yaml_parser_delete(&p);
  return rc < 0 ? pp_error_trace(rc, __FILE__, __LINE__, __func__) : 0;
}
