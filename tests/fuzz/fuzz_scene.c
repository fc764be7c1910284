/*
 * fuzz_scene.c — libFuzzer target for the scene loader (pp_scene_load_string + one --set).
 *
 * Input layout: the bytes before the first NUL are the scene text (loaded as "fuzz.yaml");
 * the bytes after it, up to the next NUL, are one `--set key.path=value` override (no NUL:
 * no override).  So a seed "SCENE\0discretization.spacing=4mm" exercises both parsers.
 *
 * Besides "no crash, no leak, no undefined behaviour, no hang" (the sanitizers and
 * libFuzzer's -timeout see to those), the target checks the loader's contract and aborts,
 * printing the input's verdict, when it is broken:
 *   - the return is 0 with a scene, or PP_ERR_INPUT (or PP_ERR_NOMEM) without one;
 *   - an input error is one line "fuzz.yaml:LINE:COL: ..." (LINE within the text, COL >= 1)
 *     or "--set:1:COL: ..." (COL within the override, + 1 for its end);
 *   - a loaded scene converts to JSON (pp_scene_to_json) and is freed.
 * Nothing is printed on success.
 *
 * Build: tests/fuzz/meson.build (meson -Dfuzz=true with CC=clang).  Run:
 *   build-fuzz/tests/fuzz/fuzz_scene -max_total_time=60 CORPUS_COPY/ tests/fuzz/corpus/
 * The same file, linked with tests/t104-scene-fuzz-replay.c instead of libFuzzer, replays
 * the seed corpus and tests/fuzz/regressions/ in the ordinary test suite.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define SCENE_NAME "fuzz.yaml"

/* Report a broken contract and stop: libFuzzer records the input as a crash. */
static void broken(const char *why, const char *msg) {
  fprintf(stderr, "fuzz_scene: %s\n  message: '%s'\n", why, msg ? msg : "(null)");
  abort();
}

/* Parse "DIGITS:" at *p; returns the number (or -1) and advances past the ':'. */
static long number_colon(const char **p) {
  const char *q = *p;
  long v = 0;
  if (*q < '0' || *q > '9') return -1;
  while (*q >= '0' && *q <= '9') {
    v = v * 10 + (*q - '0');
    if (v > 100000000L) return -1;
    ++q;
  }
  if (*q != ':') return -1;
  *p = q + 1;
  return v;
}

/* Lines of the text as YAML (libyaml) counts them: LF, CR LF, a lone CR, NEL (U+0085), LS and
 * PS (U+2028, U+2029) each end a line; a last line without a break counts. */
static long count_lines(const char *text, size_t len) {
  const unsigned char *t = (const unsigned char *)text;
  long n = 1;
  for (size_t k = 0; k < len; ++k) {
    if (t[k] == '\n') ++n;
    else if (t[k] == '\r' && (k + 1 == len || t[k + 1] != '\n')) ++n;
    else if (t[k] == 0xc2 && k + 1 < len && t[k + 1] == 0x85) ++n;
    else if (t[k] == 0xe2 && k + 2 < len && t[k + 1] == 0x80 && (t[k + 2] == 0xa8 || t[k + 2] == 0xa9)) ++n;
  }
  return n;
}

/* The error message of a failed load must locate the error in the scene or the override. */
static void check_message(const char *text, size_t len, const char *set) {
  const char *msg = pp_error_message();
  if (!msg || !msg[0]) broken("input error without a message", msg);
  if (strchr(msg, '\n')) broken("input error message spans several lines", msg);
  const char *p = msg;
  long line, col;
  if (!strncmp(p, SCENE_NAME ":", sizeof SCENE_NAME)) {
    p += sizeof SCENE_NAME;
    line = number_colon(&p);
    col = number_colon(&p);
    if (line < 1 || col < 1) broken("scene error without LINE:COL", msg);
    /* libyaml may point one line past the end (end of stream) */
    if (line > count_lines(text, len) + 1) broken("scene error line past the end of the text", msg);
  } else if (!strncmp(p, "--set:", 6)) {
    if (!set) broken("--set error without an override", msg);
    p += 6;
    line = number_colon(&p);
    col = number_colon(&p);
    if (line != 1 || col < 1) broken("--set error not at override 1 with a column", msg);
    if ((size_t)col > strlen(set) + 1) broken("--set error column past the override", msg);
  } else {
    broken("input error not located at fuzz.yaml:LINE:COL or --set:N:COL", msg);
  }
  if (*p != ' ') broken("no space after FILE:LINE:COL:", msg);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  const char *text = (const char *)data;
  const uint8_t *nul = memchr(data, 0, size);
  size_t tlen = nul ? (size_t)(nul - data) : size;
  char *set = NULL;
  if (nul) {
    const uint8_t *start = nul + 1;
    size_t rest = size - tlen - 1;
    const uint8_t *end = memchr(start, 0, rest);
    size_t slen = end ? (size_t)(end - start) : rest;
    set = malloc(slen + 1);
    if (!set) return 0;
    memcpy(set, start, slen);
    set[slen] = '\0';
  }
  const char *sets[1] = {set};
  pp_scene *s = NULL;
  pp_error_clear();
  int rc = pp_scene_load_string(text, tlen, SCENE_NAME, sets, set ? 1 : 0, &s);
  if (rc == 0) {
    if (!s) broken("success without a scene", NULL);
    char *json = pp_scene_to_json(s);
    if (!json) broken("pp_scene_to_json failed on a loaded scene", NULL);
    free(json);
    pp_scene_destroy(&s);
    if (s) broken("pp_scene_destroy left the pointer set", NULL);
  } else {
    if (s) broken("failure with a scene", pp_error_message());
    if (rc == PP_ERR_INPUT) check_message(text, tlen, set);
    else if (rc != PP_ERR_NOMEM) broken("neither success nor an input error", pp_error_message());
  }
  free(set);
  return 0;
}
