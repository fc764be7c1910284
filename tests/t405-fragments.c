/*
 * t405-fragments — pieces without support are held, not left singular.
 *
 * A 30 × 20 mm plate (Δ = 1 mm) whose upper-right 10 × 10 mm corner is cut off completely by
 * two pre-cracks: that piece (exactly 10 × 10 = 100 points) has no displacement constraint.
 * The left edge is clamped and a strip of the right edge is pulled until bonds tear there.
 * Asserted: the run completes all 4 steps (no singular matrix), summary.json reports the
 * 100 held points, bonds broke, and no NaN appears in the history.  A scene with no
 * constraint at all is refused as an input error before any file is written.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "check.h"

static const char *scene =
    "name: frag\n"
    "dimension: 2\n"
    "physics: {mechanics: true, flow: false, fracture: true}\n"
    "geometry:\n"
    "  boxes: {plate: {min: [0 mm, 0 mm], max: [30 mm, 20 mm]}}\n"
    "  precracks:\n"
    "    cut_x: {from: [20 mm, 10 mm], to: [30 mm, 10 mm]}\n"
    "    cut_y: {from: [20 mm, 10 mm], to: [20 mm, 20 mm]}\n"
    "discretization: {spacing: 1 mm}\n"
    "material: {bulk_modulus: 2.2e6 Pa, shear_modulus: 1.67e6 Pa, fracture: {critical_stretch: 0.05}}\n"
    "boundary:\n"
    "%s"
    "  pull: {box: {min: [28 mm, 0 mm], max: [30 mm, 8 mm]}, %s}\n"
    "time: {end: 1 s, step: 0.25 s}\n";

static char out[1 << 16];

static int run(const char *exe, const char *dir, const char *tag, const char *left,
               const char *pull) {
  char path[1200], cmd[4096];
  snprintf(path, sizeof path, "%s/%s.yaml", dir, tag);
  FILE *f = fopen(path, "w");
  fprintf(f, scene, left, pull);
  fclose(f);
  snprintf(cmd, sizeof cmd, "%s run %s --quiet -o %s/%s 2>&1", exe, path, dir, tag);
  FILE *p = popen(cmd, "r");
  size_t n = fread(out, 1, sizeof out - 1, p);
  out[n] = '\0';
  int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t405-XXXXXX", path[1200];
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  CHECK_EQ(run(argv[1], dir, "held",
               "  left: {box: {min: [0 mm, 0 mm], max: [2 mm, 20 mm]}, displacement: [0 mm, 0 mm]}\n",
               "velocity: [1 mm/s, 0 m/s]"),
           0);
  snprintf(path, sizeof path, "%s/held/summary.json", dir);
  FILE *f = fopen(path, "r");
  size_t n = f ? fread(out, 1, sizeof out - 1, f) : 0;
  out[n] = '\0';
  if (f) fclose(f);
  const char *h = strstr(out, "\"held_points\": "), *s = strstr(out, "\"steps\": ");
  const char *b = strstr(out, "\"bonds_broken\": ");
  CHECK(h && atoll(h + 15) == 100, "held points %s", h ? h + 15 : "missing");
  CHECK(s && atoll(s + 9) == 4, "steps %s", s ? s + 9 : "missing");
  CHECK(b && atoll(b + 16) > 0, "no bond broke");
  snprintf(path, sizeof path, "%s/held/history.csv", dir);
  f = fopen(path, "r");
  n = f ? fread(out, 1, sizeof out - 1, f) : 0;
  out[n] = '\0';
  if (f) fclose(f);
  CHECK(n > 0 && strstr(out, "nan") == NULL && strstr(out, "inf") == NULL, "NaN in the history");
  /* no constraint at all: refused, nothing written */
  CHECK_EQ(run(argv[1], dir, "free", "", "traction: [1 kPa, 0 Pa], face: x+"), 2);
  CHECK_CONTAINS(out, "no displacement constraint");
  struct stat st;
  snprintf(path, sizeof path, "%s/free", dir);
  CHECK(stat(path, &st) != 0, "an output folder was created for a refused scene");
  char cmd[1300];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return check_status("t405-fragments");
}
