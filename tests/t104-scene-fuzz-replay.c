/*
 * t104-scene-fuzz-replay — the scene fuzz target (tests/fuzz/fuzz_scene.c) run over its seed
 * corpus and over every input the fuzzer ever crashed on (tests/fuzz/regressions/), without
 * libFuzzer: each input must load or fail with a located one-line input error (the target
 * aborts otherwise), and under ASan/UBSan (CI) without a leak or an overrun.
 *
 * Arguments: folders to replay (default: fuzz/corpus fuzz/regressions, relative to tests/,
 * the working directory meson gives).  Files whose names start with '.' or end in ".md"
 * are skipped (notes, not inputs).  Fails if no input was replayed at all.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Read a whole file; NULL on failure. */
static uint8_t *read_all(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 4096, n = 0;
  uint8_t *buf = malloc(cap);
  for (size_t got; buf && (got = fread(buf + n, 1, cap - n, f)) > 0;) {
    n += got;
    if (n == cap) {
      uint8_t *nb = realloc(buf, cap *= 2);
      if (!nb) free(buf);
      buf = nb;
    }
  }
  fclose(f);
  *len = n;
  return buf;
}

static int by_name(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Replay every input file of `dir` in name order; returns how many. */
static int replay(const char *dir) {
  DIR *d = opendir(dir);
  CHECK(d != NULL, "cannot open %s", dir);
  if (!d) return 0;
  char *names[4096];
  int n = 0;
  for (struct dirent *e; (e = readdir(d)) && n < 4096;) {
    size_t l = strlen(e->d_name);
    if (e->d_name[0] == '.' || (l > 3 && !strcmp(e->d_name + l - 3, ".md"))) continue;
    names[n++] = strdup(e->d_name);
  }
  closedir(d);
  qsort(names, (size_t)n, sizeof names[0], by_name);
  int done = 0;
  for (int k = 0; k < n; ++k) {
    char path[2048];
    struct stat st;
    snprintf(path, sizeof path, "%s/%s", dir, names[k]);
    if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
      size_t len = 0;
      uint8_t *data = read_all(path, &len);
      CHECK(data != NULL, "cannot read %s", path);
      if (data) {
        LLVMFuzzerTestOneInput(data, len); /* aborts on a broken contract */
        ++done;
      }
      free(data);
    }
    free(names[k]);
  }
  printf("%s: %d inputs\n", dir, done);
  return done;
}

int main(int argc, char **argv) {
  int total = 0;
  if (argc > 1) {
    for (int k = 1; k < argc; ++k) total += replay(argv[k]);
  } else {
    total += replay("fuzz/corpus");
    total += replay("fuzz/regressions");
  }
  CHECK(total > 0, "no input replayed");
  return check_status("t104-scene-fuzz-replay");
}
