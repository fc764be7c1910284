/*
 * profiling/plot_csv.c — the speed-against-error picture of speed_vs_error.sh.
 *
 *   periporo-plot-csv TABLE.csv OUT.png
 *   periporo-plot-csv --curves TABLE.csv OUT.png TITLE XLABEL YLABEL
 *
 * TABLE.csv: a header, then rows `case,setting,wall_s,error` (error relative, > 0).  One
 * curve per case, log10 of wall time against log10 of error, through periporo's own
 * picture module (cairo), so no plotting package is needed.
 * --curves (tests/report's figures): rows `series,x,y`, one curve per series in the order
 * they first appear, drawn as they are.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/picture.h"

#define MAXC 10 /* the picture module's colour cycle (tab10) */
#define MAXP 64

/* --curves: `series,x,y` rows, one curve per series. */
static int curves(int argc, char **argv) {
  if (argc != 7)
    return fprintf(stderr, "usage: periporo-plot-csv --curves TABLE.csv OUT.png TITLE XLABEL YLABEL\n"), 2;
  FILE *f = fopen(argv[2], "r");
  if (!f) return fprintf(stderr, "periporo-plot-csv: cannot read %s\n", argv[2]), 1;
  static char names[MAXC][64];
  static double x[MAXC][MAXP * 4], y[MAXC][MAXP * 4];
  int np[MAXC] = {0}, nc = 0;
  char line[512];
  if (!fgets(line, sizeof line, f)) return fclose(f), 1;
  while (fgets(line, sizeof line, f)) {
    char *c = strtok(line, ","), *xs = strtok(NULL, ","), *ys = strtok(NULL, ",\n");
    if (!c || !xs || !ys) continue;
    int k = 0;
    while (k < nc && strcmp(names[k], c)) ++k;
    if (k == nc) {
      if (nc == MAXC) continue;
      snprintf(names[nc++], sizeof names[0], "%s", c);
    }
    if (np[k] < MAXP * 4) x[k][np[k]] = atof(xs), y[k][np[k]] = atof(ys), np[k]++;
  }
  fclose(f);
  if (nc == 0) return fprintf(stderr, "periporo-plot-csv: no rows in %s\n", argv[2]), 1;
  pp_series s[MAXC];
  for (int k = 0; k < nc; ++k) s[k] = (pp_series){x[k], y[k], np[k], names[k]};
  int rc = pp_picture_curves(argv[3], s, nc, argv[4], argv[5], argv[6]);
  pp_picture_cleanup();
  if (rc < 0) return fprintf(stderr, "periporo-plot-csv: %s\n", pp_error_message()), 1;
  return 0;
}

int main(int argc, char **argv) {
  if (argc > 1 && !strcmp(argv[1], "--curves")) return curves(argc, argv);
  if (argc != 3) return fprintf(stderr, "usage: periporo-plot-csv TABLE.csv OUT.png\n"), 2;
  FILE *f = fopen(argv[1], "r");
  if (!f) return fprintf(stderr, "periporo-plot-csv: cannot read %s\n", argv[1]), 1;
  static char names[MAXC][64];
  static double x[MAXC][MAXP], y[MAXC][MAXP];
  int np[MAXC] = {0}, nc = 0;
  char line[512];
  if (!fgets(line, sizeof line, f)) return fclose(f), 1;
  while (fgets(line, sizeof line, f)) {
    char *c = strtok(line, ","), *set = strtok(NULL, ","), *w = strtok(NULL, ","), *e = strtok(NULL, ",\n");
    if (!c || !set || !w || !e) continue;
    double wall = atof(w), err = atof(e);
    if (!(wall > 0) || !(err > 0)) continue;
    int k = 0;
    while (k < nc && strcmp(names[k], c)) ++k;
    if (k == nc) {
      if (nc == MAXC) {
        fprintf(stderr, "periporo-plot-csv: more than %d cases; '%s' is not drawn\n", MAXC, c);
        continue;
      }
      snprintf(names[nc++], sizeof names[0], "%s", c);
    }
    if (np[k] < MAXP) x[k][np[k]] = log10(wall), y[k][np[k]] = log10(err), np[k]++;
  }
  fclose(f);
  pp_series s[MAXC];
  for (int k = 0; k < nc; ++k) s[k] = (pp_series){x[k], y[k], np[k], names[k]};
  if (nc == 0) return fprintf(stderr, "periporo-plot-csv: no rows in %s\n", argv[1]), 1;
  int rc = pp_picture_curves(argv[2], s, nc, "speed against error", "log10 wall time (s)",
                             "log10 relative error");
  pp_picture_cleanup();
  if (rc < 0) return fprintf(stderr, "periporo-plot-csv: %s\n", pp_error_message()), 1;
  return 0;
}
