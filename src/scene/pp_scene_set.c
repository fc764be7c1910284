/*
 * pp_scene_set.c — `--set key.path=value` overrides applied to the parsed tree.
 *
 * Overrides: "a.b.c=value" walks the schema (pp_scene_key_find) and the tree together.
 * Fixed sections missing from the file are created; named collection entries must exist
 * (only a whole new entry, "boundary.new={...}", may be added).  The value is parsed as YAML
 * and replaces the node; setting one key of a mutually exclusive group (critical_stretch /
 * fracture_energy, ...) removes its siblings.  Locations are --set:N:COL, COL 1-based in the
 * override text, both for errors in the path and for values later found invalid.
 */
#include <stdio.h>
#include <string.h>

#include "pp_scene_schema.h"
#include "pp_scene_set.h"

/* ---------------------------------------------------------------- --set overrides */

/** List the entry names of a collection map into buf ("top, bottom" or "none"). */
static void list_names(const pp_node *coll, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  if (!coll || coll->kind != PP_NODE_MAP || coll->n == 0) {
    snprintf(buf, len, "the scene has none");
    return;
  }
  used = (size_t)snprintf(buf, len, "existing names: ");
  for (const pp_node *c = coll->first; c && used < len; c = c->next) {
    char e[PP_ECHO_MAX];
    int w = snprintf(buf + used, len - used, "%s%s", c == coll->first ? "" : ", ",
                     pp_scene_echo(c->key, e));
    if (w < 0) break;
    used += (size_t)w;
  }
}

/** Remove the members of `map` that share the exclusive group of `d` (other than `key`). */
static void drop_exclusive(pp_node *map, const char *schema_parent, const pp_key_def *d,
                           const char *key) {
  if (!d->group) return;
  pp_node *c = map->first;
  while (c) {
    pp_node *next = c->next;
    const pp_key_def *o = pp_scene_key_find(schema_parent, c->key);
    if (o && o->group == d->group && strcmp(c->key, key) != 0) pp_scene_node_remove(map, c);
    c = next;
  }
}

/* The last component of override `index`: parse its value (after `eq` in `set`) and put it
 * under key `comp` (located at csrc) of map `cur`, whose schema path is `schema` and
 * definition d (in_coll: an entry of a named collection). */
static int put_value(pp_tree *t, pp_node *cur, const char *set, const char *eq, int index,
                     const char *comp, pp_src csrc, const char *schema, const pp_key_def *d,
                     bool in_coll) {
  /* --- parse the value and put it in place; its locations are columns of the override
   * text (voff = the value's offset in it) */
  size_t voff = (size_t)(eq - set) + 1;
  pp_node *v = NULL;
  PP_CALL(pp_scene_tree_parse(t, eq + 1, strlen(eq + 1), index, (int)voff, &v));
  if (!v) { /* empty value: a null scalar */
    int rc = 0;
    v = pp_scene_node_new(t, PP_NODE_SCALAR, (pp_src){"--set", index, (int)voff + 1}, &rc);
    if (!v) return rc;
    v->plain = true;
  }
  char *key = pp_scene_strndup(t, comp, strlen(comp));
  if (!key) return PP_ERR_NOMEM;
  v->key = key;
  v->key_src = csrc;
  if (!in_coll) {
    /* setting one of a mutually exclusive group removes the others; the group is looked
     * up under the schema parent = schema without its last component */
    char sp[PP_SCENE_PATH_MAX];
    snprintf(sp, sizeof sp, "%s", schema);
    char *ld = strrchr(sp, '.');
    if (ld)
      *ld = '\0';
    else
      sp[0] = '\0';
    drop_exclusive(cur, sp, d, key);
  }
  pp_scene_node_put(cur, v);
  return 0;
}

/* Phases: split "path=value" and trim the path; walk the path component by component
 * (fixed keys are checked against the schema, collection entries against the tree); parse
 * the value and put it in place. */
int pp_scene_tree_set(pp_tree *t, pp_node *root, const char *set, int index) {
  pp_src at = {"--set", index, 1};
  char e[PP_ECHO_MAX], e2[PP_ECHO_MAX];
  const char *eq = strchr(set, '=');
  if (!eq)
    return SCENE_ERR(at,
                     "missing '=' in '%s'; write key.path=value, e.g. "
                     "discretization.spacing=2mm",
                     pp_scene_echo(set, e));
  size_t plen = (size_t)(eq - set);
  if (plen >= PP_SCENE_PATH_MAX) return SCENE_ERR(at, "key path is too long; write key.path=value");
  char path[PP_SCENE_PATH_MAX];
  memcpy(path, set, plen);
  path[plen] = '\0';
  /* trim blanks around the path ("a.b =v" is forgiven) */
  size_t start = 0;
  while (path[start] == ' ') ++start;
  while (plen > start && path[plen - 1] == ' ') path[--plen] = '\0';
  if (plen == start)
    return SCENE_ERR(at, "no key path before '='; write key.path=value, e.g. time.end=6hr");
  char orig[PP_SCENE_PATH_MAX];
  memcpy(orig, path + start, plen - start + 1);
  /* the path is echoed in messages: keep them one line */
  for (size_t i = start; i < plen; ++i)
    if ((unsigned char)path[i] < 0x20 || path[i] == 0x7f)
      return SCENE_ERR(((pp_src){"--set", index, (int)i + 1}),
                       "control character in the key path; write key.path=value");

  /* --- walk the path: schema and tree side by side.  `schema` is the schema path so far
   * (entry names replaced by "*"), `done` the concrete path so far (for messages), `cur` the
   * map node the current component is looked up in.  Both strings stay shorter than the
   * path itself, so the strcat calls below cannot overflow. */
  char schema[PP_SCENE_PATH_MAX] = "", done[PP_SCENE_PATH_MAX] = "";
  pp_node *cur = root;
  const pp_key_def *d = NULL, *parent_def = NULL;
  char *comp = path + start;
  for (;;) {
    /* cut the next component out of the path; csrc is its column in the override */
    char *dot = strchr(comp, '.');
    bool last = dot == NULL;
    if (dot) *dot = '\0';
    pp_src csrc = {"--set", index, (int)(comp - path) + 1};
    if (*comp == '\0')
      return SCENE_ERR(csrc, "empty key in path '%s'; separate keys by single dots",
                       pp_scene_echo(set, e));
    bool in_coll = parent_def && parent_def->kind == PP_K_COLL;
    pp_node *child = pp_scene_node_get(cur, comp);
    if (in_coll) {
      /* an entry name of a named collection: it must exist unless it is the whole value */
      d = pp_scene_key_find(schema, "*");
      if (!child && !last) {
        char names[512];
        list_names(cur, names, sizeof names);
        return SCENE_ERR(csrc, "'%s' has no entry named '%s'; %s", done, pp_scene_echo(comp, e),
                         names);
      }
      strcat(schema, ".*");
    } else {
      /* a fixed key: it must be in the schema (the tree need not have it yet) */
      d = pp_scene_key_find(schema, comp);
      if (!d) {
        char fix[512];
        pp_scene_key_suggest(schema, comp, fix, sizeof fix);
        if (*done)
          return SCENE_ERR(csrc, "unknown key '%s' in '%s'; %s", pp_scene_echo(comp, e), done, fix);
        return SCENE_ERR(csrc, "unknown key '%s' at the top level; %s", pp_scene_echo(comp, e),
                         fix);
      }
      if (*schema) strcat(schema, ".");
      strcat(schema, comp);
    }
    if (*done) strcat(done, ".");
    strcat(done, comp);
    if (last) return put_value(t, cur, set, eq, index, comp, csrc, schema, d, in_coll);
    /* --- descend: the key must name a map or a collection */
    if (d->kind != PP_K_MAP && d->kind != PP_K_COLL)
      return SCENE_ERR(csrc, "'%s' takes a value and has no keys; write --set %s=<value>", done,
                       done);
    if (!child) { /* a fixed section the file does not have: create it */
      int rc = 0;
      child = pp_scene_node_new(t, PP_NODE_MAP, csrc, &rc);
      if (!child) return rc;
      char *key = pp_scene_strndup(t, comp, strlen(comp));
      if (!key) return PP_ERR_NOMEM;
      child->key = key;
      child->key_src = csrc;
      pp_scene_node_append(cur, child);
    } else if (pp_scene_node_is_null(child)) {
      child->kind = PP_NODE_MAP; /* "physics:" with no value becomes an empty map */
      child->text = "";
    } else if (child->kind != PP_NODE_MAP) {
      return SCENE_ERR(csrc, "cannot set '%s': '%s' at %s:%d:%d is not a map; fix the file",
                       pp_scene_echo(orig, e2), done, child->src.file, child->src.line,
                       child->src.col);
    }
    cur = child;
    parent_def = d;
    comp = dot + 1;
  }
}
