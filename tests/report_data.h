/*
 * tests/report_data.h — the data behind tests/report's figures, written by the tests that
 * assert on it (one source: the numbers drawn are the numbers checked).
 *
 * With PERIPORO_REPORT_DIR set, report_open("name") opens DIR/name.csv for rows
 * `series,x,y` (the header written); without it, it returns NULL and the test writes nothing.
 */
#ifndef PERIPORO_TESTS_REPORT_DATA_H
#define PERIPORO_TESTS_REPORT_DATA_H

#include <stdio.h>
#include <stdlib.h>

static inline FILE *report_open(const char *name) {
  const char *dir = getenv("PERIPORO_REPORT_DIR");
  if (!dir || !*dir) return NULL;
  char path[1024];
  snprintf(path, sizeof path, "%s/%s.csv", dir, name);
  FILE *f = fopen(path, "w");
  if (f) fputs("series,x,y\n", f);
  return f;
}

#endif
