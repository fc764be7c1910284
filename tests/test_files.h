/*
 * tests/test_files.h — reading results files in the end-to-end tests.
 */
#ifndef PERIPORO_TESTS_TEST_FILES_H
#define PERIPORO_TESTS_TEST_FILES_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/** The whole file, NUL-terminated (free it), or NULL; its length in *len when len is given. */
static char *slurp(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *b = n >= 0 ? malloc((size_t)n + 1) : NULL;
  if (b && fread(b, 1, (size_t)n, f) != (size_t)n) n = 0;
  fclose(f);
  if (b) b[n] = '\0';
  if (len) *len = b ? (size_t)n : 0;
  return b;
}

/** The number after "key": in summary.json text (NULL json allowed), NAN when missing. */
static inline double json_num(const char *json, const char *key) {
  char pat[128];
  snprintf(pat, sizeof pat, "\"%s\":", key);
  const char *at = json ? strstr(json, pat) : NULL;
  return at ? atof(at + strlen(pat)) : NAN;
}

#endif
