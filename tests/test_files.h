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
static inline char *slurp(const char *path, size_t *len) {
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

/** DIR/history.csv without its wall_s column (the 10th: the clock), to compare runs byte for
 *  byte (free it), or NULL. */
static inline char *history_without_clock(const char *dir) {
  char path[1200];
  snprintf(path, sizeof path, "%s/history.csv", dir);
  size_t n = 0;
  char *b = slurp(path, &n);
  if (!b) return NULL;
  char *out = malloc(n + 1), *o = out;
  int col = 0;
  for (const char *q = b; *q; ++q) {
    if (*q == '\n') col = -1;
    else if (*q == ',') ++col;
    if (col != 9) *o++ = *q; /* column 9 runs from its leading comma to the next one */
    if (col == -1) col = 0;
  }
  *o = '\0';
  free(b);
  return out;
}

/** The number after "key": in summary.json text (NULL json allowed), NAN when missing. */
static inline double json_num(const char *json, const char *key) {
  char pat[128];
  snprintf(pat, sizeof pat, "\"%s\":", key);
  const char *at = json ? strstr(json, pat) : NULL;
  return at ? atof(at + strlen(pat)) : NAN;
}

/**
 * The rows of probe `name` at time t in probes.csv text (time,probe,x,y[,z],...,damage): field
 * `col` of each (0 the time, 2 x, 3 y, ...) into v[] and the last field, the damage, into
 * zeta[] (either may be NULL), at most max rows; returns how many were found.
 */
static inline int probe_samples(const char *csv, double t, const char *name, int col, double *v,
                                double *zeta, int max) {
  char pat[128];
  snprintf(pat, sizeof pat, ",%s,", name);
  int cnt = 0;
  for (const char *q = csv; csv && cnt < max && (q = strstr(q, pat)) != NULL; q += strlen(pat)) {
    const char *ls = q, *le = strchr(q, '\n');
    while (ls > csv && ls[-1] != '\n') --ls;
    if (fabs(atof(ls) - t) > 1e-6) continue;
    if (!le) le = q + strlen(q);
    const char *f = ls, *last = ls;
    for (int k = 0; k < col && f; ++k) f = strchr(f, ','), f = f ? f + 1 : NULL;
    for (const char *c = ls; c < le; ++c)
      if (*c == ',') last = c + 1;
    if (v) v[cnt] = f ? atof(f) : NAN;
    if (zeta) zeta[cnt] = atof(last);
    ++cnt;
  }
  return cnt;
}

/** Column `name` of a CSV file with a header row (history.csv) into v[], at most max rows;
 *  returns how many rows were read, or −1 when the file or the column is missing. */
static inline int csv_column(const char *path, const char *name, double *v, int max) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  static char line[1 << 14];
  int col = -1, n = 0;
  if (fgets(line, sizeof line, f)) {
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c)
      if (!strcmp(tok, name)) col = c;
  }
  while (col >= 0 && n < max && fgets(line, sizeof line, f)) {
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++c)
      if (c == col) v[n] = atof(tok);
    ++n;
  }
  fclose(f);
  return col >= 0 ? n : -1;
}

#endif
