/*
 * pp_scene_read.c — typed readers over the checked tree.
 *
 * A reader takes a section (pp_sect: a map node with its concrete and schema path) and a
 * key, finds the key's row in the schema table, and returns the value in SI: numbers through
 * pp_units_parse with the row's dimension, then the row's range; absent keys get the row's
 * default.  Messages name the full key path and quote what the user wrote:
 *   bad.yaml:7:12: discretization.spacing: 'abc' is not a number; write a length such as '2 mm'
 *   bad.yaml:7:12: discretization.horizon_ratio = '0.5' is out of range; use a value >= 1
 *   bad.yaml:3:1: missing key 'spacing' in 'discretization'; add e.g. 'spacing: 2 mm'
 * The structural check (pp_scene_schema.c) has already vetted node kinds, so the readers only
 * re-check what they rely on.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pp_scene_read.h"

/* ---------------------------------------------------------------- sections */

/* A section carries three things besides its node: the concrete path for messages, the
 * schema path for table lookups, and `where`, the location cited when one of its keys is
 * missing — its own key, or the nearest enclosing one when it is absent (1:1 at the top). */

void pp_scene_sect_root(const pp_node *root, const char *file, pp_sect *out) {
  memset(out, 0, sizeof *out);
  out->map = root;
  out->where = (pp_src){file, 1, 1};
}

/** Join "a.b" + "." + "c" into buf (truncating safely; paths are short). */
static void join(char *buf, size_t len, const char *a, const char *b) {
  size_t la = strlen(a), lb = strlen(b), o = 0;
  if (la >= len) la = len - 1;
  memmove(buf, a, la); /* buf may alias a */
  o = la;
  if (la && o + 1 < len) buf[o++] = '.';
  if (lb > len - 1 - o) lb = len - 1 - o;
  memcpy(buf + o, b, lb);
  buf[o + lb] = '\0';
}

/* A null or non-map value leaves map NULL: the readers then see an absent section (the
 * structural check has already refused non-map values where a map belongs). */
void pp_scene_sect_sub(const pp_sect *parent, const char *key, pp_sect *out) {
  const pp_node *n = pp_scene_node_get(parent->map, key);
  const pp_node *map = n && n->kind == PP_NODE_MAP ? n : NULL;
  pp_sect s;
  memset(&s, 0, sizeof s);
  s.map = map;
  join(s.path, sizeof s.path, parent->path, key);
  join(s.schema, sizeof s.schema, parent->schema, key);
  s.where = n ? n->key_src : parent->where; /* a null "key:" still locates the section */
  s.dim = parent->dim;
  *out = s;
}

/* An entry of a named collection: schema path gets "*", messages get the entry's name. */
void pp_scene_sect_entry(const pp_sect *coll, const pp_node *entry, pp_sect *out) {
  pp_sect s;
  memset(&s, 0, sizeof s);
  s.map = entry->kind == PP_NODE_MAP ? entry : NULL;
  join(s.path, sizeof s.path, coll->path, entry->key);
  join(s.schema, sizeof s.schema, coll->schema, "*");
  s.where = entry->key_src;
  s.dim = coll->dim;
  *out = s;
}

/* Null values ("key:", "key: ~") read as absent, so `--set a.b=~` restores a default. */
const pp_node *pp_scene_sect_node(const pp_sect *s, const char *key) {
  const pp_node *n = pp_scene_node_get(s->map, key);
  return n && !pp_scene_node_is_null(n) ? n : NULL;
}

const char *pp_scene_sect_key_path(const pp_sect *s, const char *key, char *buf, size_t len) {
  join(buf, len, s->path, key);
  return buf;
}

/* Three wordings: key written without a value, key missing from a present section, or the
 * whole section absent; each with an example taken from the key table. */
int pp_scene_missing(const pp_sect *s, const char *key) {
  const pp_key_def *d = pp_scene_key_find(s->schema, key);
  char ex[128] = "...";
  if (d) pp_scene_key_example(d, s->dim, ex, sizeof ex);
  /* a key written with no value ("spacing:") is cited where it stands */
  const pp_node *n = pp_scene_node_get(s->map, key);
  if (n) {
    char p[PP_SCENE_PATH_MAX];
    return SCENE_ERR(n->key_src, "'%s' has no value; write e.g. '%s: %s'",
                     pp_scene_sect_key_path(s, key, p, sizeof p), key, ex);
  }
  if (!*s->path)
    return SCENE_ERR(s->where, "missing key '%s' at the top level; add e.g. '%s: %s'", key, key,
                     ex);
  if (s->map)
    return SCENE_ERR(s->where, "missing key '%s' in '%s'; add e.g. '%s: %s'", key, s->path, key,
                     ex);
  const char *last = strrchr(s->path, '.');
  last = last ? last + 1 : s->path;
  return SCENE_ERR(s->where,
                   "missing key '%s.%s' (there is no '%s' section); add e.g. "
                   "'%s: {%s: %s}'",
                   s->path, key, s->path, last, key, ex);
}

/** The node and row of `key`: 0 absent, 1 present; PP_ERR_INPUT if required and absent.
 * A reader asking for a key the table lacks is a bug (PP_ERR_INTERNAL), not user error. */
static int lookup(const pp_sect *s, const char *key, bool required, const pp_node **n,
                  const pp_key_def **d) {
  *d = pp_scene_key_find(s->schema, key);
  if (!*d)
    return pp_error_set(PP_ERR_INTERNAL, __FILE__, __LINE__, __func__, "no schema row for '%s.%s'",
                        s->schema, key);
  *n = pp_scene_sect_node(s, key);
  if (*n) return 1;
  if (required) return pp_scene_missing(s, key);
  return 0;
}

/* ---------------------------------------------------------------- numbers */

/** Is v inside the row's range?  Written with negations so that NaN is never in range. */
static bool in_range(const pp_key_def *d, double v) {
  if (d->lo_kind == '(' && !(v > d->lo)) return false;
  if (d->lo_kind == '[' && !(v >= d->lo)) return false;
  if (d->hi_kind == ')' && !(v < d->hi)) return false;
  if (d->hi_kind == ']' && !(v <= d->hi)) return false;
  return true;
}

/** "PATH = 'TEXT' is out of range; use a value > 0": quotes what the user wrote, not SI. */
static int range_error(const pp_node *n, const pp_key_def *d, const char *path) {
  char r[128], e[PP_ECHO_MAX];
  pp_scene_key_range(d, r, sizeof r);
  return SCENE_ERR(n->src, "%s = '%s' is out of range; use a value %s", path,
                   pp_scene_echo(n->text, e), r);
}

/* The one place numbers are converted: unit (with the row's dimension) then range. */
int pp_scene_read_num_node(const pp_node *n, const pp_key_def *d, const char *path, double *out) {
  char why[512];
  if (n->kind != PP_NODE_SCALAR)
    return SCENE_ERR(n->src, "%s must be a single value; write e.g. '%s'", path,
                     pp_units_example(d->dim));
  double v;
  if (pp_units_parse(n->text, d->dim, &v, why, sizeof why) < 0)
    return SCENE_ERR(n->src, "%s: %s", path, why);
  if (!in_range(d, v)) return range_error(n, d, path);
  *out = v;
  return 0;
}

/* Absent: the row's default if it has one, else *out is left as the caller set it (for
 * defaults that depend on other keys). */
int pp_scene_read_num(const pp_sect *s, const char *key, bool required, double *out) {
  const pp_node *n;
  const pp_key_def *d;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) {
    if (rc == 0 && d && d->has_def) *out = d->def_num;
    return rc;
  }
  char path[PP_SCENE_PATH_MAX];
  PP_CALL(pp_scene_read_num_node(n, d, pp_scene_sect_key_path(s, key, path, sizeof path), out));
  return 1;
}

/* Whole numbers: base 10, nothing after the digits but blanks, then the row's range. */
int pp_scene_read_int(const pp_sect *s, const char *key, bool required, int *out) {
  const pp_node *n;
  const pp_key_def *d;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) {
    if (rc == 0 && d && d->has_def) *out = (int)d->def_num;
    return rc;
  }
  char path[PP_SCENE_PATH_MAX], e[PP_ECHO_MAX], r[128];
  pp_scene_sect_key_path(s, key, path, sizeof path);
  pp_scene_key_range(d, r, sizeof r);
  const char *t = n->text;
  char *end = NULL;
  errno = 0;
  long v = strtol(t, &end, 10);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  if (end == t || *end != '\0' || *t == ' ')
    return SCENE_ERR(n->src, "%s = '%s' is not a whole number; write a whole number %s", path,
                     pp_scene_echo(t, e), r);
  if (errno == ERANGE || !in_range(d, (double)v)) return range_error(n, d, path);
  *out = (int)v;
  return 1;
}

/* YAML 1.2 core booleans only: yes/no/on/off are refused rather than guessed. */
int pp_scene_read_bool(const pp_sect *s, const char *key, bool required, bool *out) {
  const pp_node *n;
  const pp_key_def *d;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) {
    if (rc == 0 && d && d->has_def) *out = d->def_num != 0;
    return rc;
  }
  const char *t = n->text;
  if (!strcmp(t, "true") || !strcmp(t, "True") || !strcmp(t, "TRUE")) {
    *out = true;
  } else if (!strcmp(t, "false") || !strcmp(t, "False") || !strcmp(t, "FALSE")) {
    *out = false;
  } else {
    char path[PP_SCENE_PATH_MAX], e[PP_ECHO_MAX];
    return SCENE_ERR(n->src, "%s = '%s' is not a boolean; write true or false",
                     pp_scene_sect_key_path(s, key, path, sizeof path), pp_scene_echo(t, e));
  }
  return 1;
}

/* Choices are the row's comma-separated list; the result is the index (0 = the default). */
int pp_scene_read_enum(const pp_sect *s, const char *key, bool required, int *out) {
  const pp_node *n;
  const pp_key_def *d;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) {
    if (rc == 0) *out = 0; /* the first choice is the default */
    return rc;
  }
  size_t tlen = strlen(n->text);
  int idx = 0;
  for (const char *c = d->choices; *c; ++idx) {
    const char *comma = strchr(c, ',');
    size_t clen = comma ? (size_t)(comma - c) : strlen(c);
    if (clen == tlen && !strncmp(c, n->text, clen)) {
      *out = idx;
      return 1;
    }
    c += clen + (comma ? 1 : 0);
  }
  /* not found: list the choices as "a, b, c" */
  char path[PP_SCENE_PATH_MAX], e[PP_ECHO_MAX], list[128];
  size_t o = 0;
  for (const char *c = d->choices; *c && o + 3 < sizeof list; ++c) {
    if (*c == ',')
      list[o++] = ',', list[o++] = ' ';
    else
      list[o++] = *c;
  }
  list[o] = '\0';
  return SCENE_ERR(n->src, "%s = '%s' is not allowed; use one of: %s",
                   pp_scene_sect_key_path(s, key, path, sizeof path), pp_scene_echo(n->text, e),
                   list);
}

/* Strings are copied whole or refused: a silently cut name or directory would surprise. */
int pp_scene_read_str(const pp_sect *s, const char *key, bool required, char *out, size_t len) {
  const pp_node *n;
  const pp_key_def *d;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) return rc;
  if (strlen(n->text) >= len) {
    char path[PP_SCENE_PATH_MAX];
    return SCENE_ERR(n->src, "%s is too long; use at most %zu characters",
                     pp_scene_sect_key_path(s, key, path, sizeof path), len - 1);
  }
  memcpy(out, n->text, strlen(n->text) + 1);
  return 1;
}

/* Exactly s->dim components (unused ones stay 0); items are named PATH[i] in messages. */
/* A per-component value must be a list of `dimension` entries. */
static int check_components(const pp_sect *s, const pp_node *n, const char *path, const char *ex) {
  if (n->kind != PP_NODE_SEQ)
    return SCENE_ERR(n->src, "%s must be a list of %d components; write e.g. %s", path, s->dim, ex);
  if (n->n != s->dim)
    return SCENE_ERR(n->src,
                     "%s has %d component%s but the scene is %dD; write %d components, "
                     "e.g. %s",
                     path, n->n, n->n == 1 ? "" : "s", s->dim, s->dim, ex);
  return 0;
}

int pp_scene_read_vec(const pp_sect *s, const char *key, bool required, double out[3],
                      bool comp[3]) {
  const pp_node *n;
  const pp_key_def *d;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) return rc;
  char path[PP_SCENE_PATH_MAX], ex[96];
  pp_scene_sect_key_path(s, key, path, sizeof path);
  pp_scene_key_example(d, s->dim, ex, sizeof ex);
  PP_CALL(check_components(s, n, path, ex));
  out[0] = out[1] = out[2] = 0.0;
  if (comp) comp[0] = comp[1] = comp[2] = false;
  int i = 0;
  for (const pp_node *c = n->first; c; c = c->next, ++i) {
    char cp[PP_SCENE_PATH_MAX + 16];
    snprintf(cp, sizeof cp, "%s[%d]", path, i);
    if (comp && pp_scene_node_is_null(c)) continue; /* a free component */
    PP_CALL(pp_scene_read_num_node(c, d, cp, &out[i]));
    if (comp) comp[i] = true;
  }
  return 1;
}

/* Booleans per component, null = false (e.g. `rigid: [~, true]`). */
int pp_scene_read_vecb(const pp_sect *s, const char *key, bool required, bool out[3]) {
  const pp_node *n;
  const pp_key_def *d;
  out[0] = out[1] = out[2] = false;
  int rc = lookup(s, key, required, &n, &d);
  if (rc <= 0) return rc;
  char path[PP_SCENE_PATH_MAX], ex[96], e[PP_ECHO_MAX];
  pp_scene_sect_key_path(s, key, path, sizeof path);
  pp_scene_key_example(d, s->dim, ex, sizeof ex);
  PP_CALL(check_components(s, n, path, ex));
  int i = 0;
  for (const pp_node *c = n->first; c; c = c->next, ++i) {
    if (pp_scene_node_is_null(c)) continue;
    const char *t = c->text;
    if (!strcmp(t, "true") || !strcmp(t, "True") || !strcmp(t, "TRUE"))
      out[i] = true;
    else if (strcmp(t, "false") && strcmp(t, "False") && strcmp(t, "FALSE"))
      return SCENE_ERR(c->src, "%s[%d] = '%s' is not a boolean; write true, false or ~, e.g. %s",
                       path, i, pp_scene_echo(t, e), ex);
  }
  return 1;
}
