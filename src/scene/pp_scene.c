/*
 * pp_scene.c — loading a scene: the public entry points, the pipeline that reads the
 * sections in order (pp_scene_sections.c, pp_scene_bc.c), and pp_scene_error_at.
 *
 * pp_scene_load_string is the one pipeline (pp_scene_load reads the file and calls it):
 *   1. parse the YAML into a tree (pp_scene_tree.c)        — syntax, anchors, depth, size
 *   2. apply the `--set` overrides in order                — paths, entries, '='
 *   3. structural check in document order (schema.c)       — unknown keys, kinds, names
 *   4. typed reading and cross-key rules, in this order:
 *      name, dimension → physics → geometry (bounding box) → discretization → material →
 *      initial → boundary → (broken-bond fluid force vs evaporation) → time → output → probes
 * The first error is recorded ("FILE:LINE:COL: problem; remedy", PP_ERR_INPUT) and the tree
 * and the half-built scene are freed on the single `fail` path.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pp_scene_bc.h"
#include "pp_scene_set.h"

/* ---------------------------------------------------------------- the pipeline */

/** Typed reading of a structurally checked tree into `s`, section by section (the order
 * matters: later sections use the dimension, physics, bounding box and water density). */
static int validate(const pp_node *root, const char *file, pp_scene *s) {
  pp_scene_ctx c;
  memset(&c, 0, sizeof c);
  c.s = s;
  pp_sect top;
  pp_scene_sect_root(root, file, &top);
  PP_CALL(pp_scene_read_top(&c, &top));
  PP_CALL(pp_scene_read_physics(&c, &top));
  PP_CALL(pp_scene_read_geometry(&c, &top));
  PP_CALL(pp_scene_read_disc(&c, &top));
  PP_CALL(pp_scene_read_material(&c, &top));
  PP_CALL(pp_scene_read_initial(&c, &top));
  PP_CALL(pp_scene_read_boundary(&c, &top));
  PP_CALL(pp_scene_read_time_output(&c, &top));
  PP_CALL(pp_scene_read_probes(&c, &top));
  return 0;
}

int pp_scene_load_string(const char *text, size_t len, const char *name, const char *const *sets,
                         int nsets, pp_scene **out) {
  if (!out) return pp_error_set(PP_ERR_INTERNAL, __FILE__, __LINE__, __func__, "out is NULL");
  *out = NULL;
  if (!name) name = "<scene>";
  if ((!text && len) || nsets < 0 || (nsets > 0 && !sets))
    return pp_error_set(PP_ERR_INTERNAL, __FILE__, __LINE__, __func__,
                        "bad arguments (text %p, len %zu, sets %p, nsets %d)", (const void *)text,
                        len, (const void *)sets, nsets);
  /* --- 0. the scene, and the file name it keeps (every pp_src.file points at it) */
  int rc = 0;
  pp_tree t = {0};
  size_t nlen = strlen(name);
  pp_scene *s = calloc(1, sizeof *s);
  char *file = malloc(nlen + 1);
  if (!s || !file) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory for a scene");
  memcpy(file, name, nlen + 1);
  t.file = file;
  pp_src at = {file, 1, 1};
  if (nlen >= sizeof s->path)
    PP_FAIL(rc, PP_ERR_INPUT,
            "%.100s...: the scene path is longer than %zu characters; move or "
            "rename the file",
            name, sizeof s->path - 1);
  memcpy(s->path, name, nlen + 1);
  if (len > PP_SCENE_MAX_BYTES) {
    rc = SCENE_ERR(at,
                   "the scene is larger than %u MiB; a scene is a few kB of YAML, check the "
                   "file",
                   PP_SCENE_MAX_BYTES >> 20);
    goto fail;
  }

  /* --- 1. parse; an empty document is an empty map (and fails on 'name' below) */
  pp_node *root = NULL;
  PP_TRY(rc, pp_scene_tree_parse(&t, text, len, 0, 0, &root));
  if (!root || pp_scene_node_is_null(root)) {
    root = pp_scene_node_new(&t, PP_NODE_MAP, at, &rc);
    if (!root) goto fail;
  }
  if (root->kind != PP_NODE_MAP) {
    rc = SCENE_ERR(root->src,
                   "the scene must be a map of keys (name:, dimension:, geometry:, "
                   "...), not a %s; start each line with a key",
                   root->kind == PP_NODE_SEQ ? "list" : "single value");
    goto fail;
  }
  /* --- 2. overrides */
  for (int i = 0; i < nsets; ++i) {
    if (!sets[i]) PP_FAIL(rc, PP_ERR_INTERNAL, "--set %d is NULL", i + 1);
    PP_TRY(rc, pp_scene_tree_set(&t, root, sets[i], i + 1));
  }
  /* --- 3. structure, 4. values */
  PP_TRY(rc, pp_scene_check_tree(root));
  PP_TRY(rc, validate(root, file, s));

  s->priv = file; /* keeps every pp_src.file valid for the scene's life */
  pp_scene_tree_free(&t);
  *out = s;
  return 0;
fail:
  pp_scene_tree_free(&t);
  free(s);
  free(file);
  return rc;
}

int pp_scene_load(const char *path, const char *const *sets, int nsets, pp_scene **out) {
  if (!out || !path)
    return pp_error_set(PP_ERR_INTERNAL, __FILE__, __LINE__, __func__, "path or out is NULL");
  *out = NULL;
  int rc = 0;
  char *buf = NULL;
  size_t n = 0, cap = 0;
  /* a file that cannot be opened is an input error at 1:1 of that file */
  FILE *f = fopen(path, "rb");
  if (!f) PP_FAIL(rc, PP_ERR_INPUT, "%.900s:1:1: cannot open the scene file; check the path", path);
  /* read in doubling chunks, at most one byte past the limit */
  for (;;) {
    if (n == cap) {
      cap = cap ? 2 * cap : 65536;
      if (cap > PP_SCENE_MAX_BYTES + 1) cap = PP_SCENE_MAX_BYTES + 1;
      if (n == cap) break;
      char *nb = realloc(buf, cap);
      if (!nb) PP_FAIL(rc, PP_ERR_NOMEM, "out of memory reading %.900s", path);
      buf = nb;
    }
    size_t got = fread(buf + n, 1, cap - n, f);
    n += got;
    if (got == 0) break;
  }
  if (ferror(f))
    PP_FAIL(rc, PP_ERR_INPUT,
            "%.900s:1:1: cannot read the scene file (is it a directory?); "
            "check the path",
            path);
  if (n > PP_SCENE_MAX_BYTES)
    PP_FAIL(rc, PP_ERR_INPUT,
            "%.900s:1:1: the scene is larger than %u MiB; a scene is a few kB "
            "of YAML, check the file",
            path, PP_SCENE_MAX_BYTES >> 20);
  PP_TRY(rc, pp_scene_load_string(buf, n, path, sets, nsets, out));
fail:
  if (f) fclose(f);
  free(buf);
  return rc;
}

/* The scene owns one allocation besides itself: the file name that its pp_src point at. */
void pp_scene_destroy(pp_scene **s) {
  if (!s || !*s) return;
  free((*s)->priv);
  free(*s);
  *s = NULL;
}

/* For later layers (points, bonds): the same one-line format as the loader's own errors. */
int pp_scene_error_at(pp_src src, const char *fmt, ...) {
  char text[1536];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  return pp_error_set(PP_ERR_INPUT, __FILE__, __LINE__, __func__, "%s:%d:%d: %s",
                      src.file ? src.file : "?", src.line, src.col, text);
}
