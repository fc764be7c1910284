/*
 * t902-run-threads — a whole run does not depend on the thread count beyond round-off.
 *
 * The wing-crack scene at 3 mm spacing, 60 steps of 50 s to the paper's final displacement
 * (bonds break along the way), run with --threads 1 and --threads 2.  history.csv must have
 * the same steps, times and bonds broken per step (Newton iteration counts may differ: a
 * residual at the tolerance can fall either side of it), equal damage (both are counts of broken
 * bonds, so any round-off difference that flipped a bond would show), and reactions equal
 * to 1e-9 relative (sums in the sparse factorisation's BLAS may be blocked differently at
 * another thread count; everything else is owner-computes and bitwise equal).
 * Then the two flow cases: the drying column (flow stage by Newton–Krylov) and Terzaghi at
 * 11.1 s steps (the coupled step with its fixed-stress passes): the same number of steps and
 * probe pressures equal to 1e-9 of the scene's pressure scale (100 kPa, 10 kPa).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"

#define MAXROWS 512
#define MAXCOLS 64

typedef struct {
  int rows, cols;
  double v[MAXROWS][MAXCOLS];
} table;

static int load(const char *path, table *t) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  char line[8192];
  t->rows = t->cols = 0;
  if (!fgets(line, sizeof line, f)) return fclose(f), -1; /* header */
  while (t->rows < MAXROWS && fgets(line, sizeof line, f)) {
    int c = 0;
    for (char *tok = strtok(line, ",\n"); tok && c < MAXCOLS; tok = strtok(NULL, ",\n"))
      t->v[t->rows][c++] = atof(tok);
    t->cols = c;
    t->rows++;
  }
  fclose(f);
  return 0;
}

/* Runs `args` at 1 and 2 threads; compares history rows and probes.csv's pressure column. */
static void flow_case(const char *exe, const char *dir, const char *name, const char *args,
                      double pscale) {
  table h[2], pr[2];
  for (int th = 1; th <= 2; ++th) {
    char cmd[4096], path[1200];
    snprintf(cmd, sizeof cmd, "%s run %s --quiet --threads %d -o %s/%s%d > /dev/null 2>&1", exe, args,
             th, dir, name, th);
    int st = system(cmd);
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "%s at %d threads failed", name, th);
    snprintf(path, sizeof path, "%s/%s%d/history.csv", dir, name, th);
    CHECK(load(path, &h[th - 1]) == 0, "no history for %s", name);
    snprintf(path, sizeof path, "%s/%s%d/probes.csv", dir, name, th);
    CHECK(load(path, &pr[th - 1]) == 0, "no probes for %s", name);
  }
  CHECK(h[0].rows > 0 && h[0].rows == h[1].rows, "%s: %d vs %d steps", name, h[0].rows, h[1].rows);
  CHECK(pr[0].rows > 0 && pr[0].rows == pr[1].rows, "%s: %d vs %d probe rows", name, pr[0].rows,
        pr[1].rows);
  double worst = 0;
  for (int r = 0; r < pr[0].rows && r < pr[1].rows; ++r) /* time,probe,x,y,p,... */
    worst = fmax(worst, fabs(pr[0].v[r][4] - pr[1].v[r][4]));
  printf("%s: %d steps, largest pressure difference between 1 and 2 threads %.3g Pa\n", name,
         h[0].rows, worst);
  CHECK(worst <= 1e-9 * pscale, "%s: pressures differ by %g Pa", name, worst);
}

int main(int argc, char **argv) {
  if (argc < 2) return 1;
  char dir[] = "/tmp/periporo-t902-XXXXXX";
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  table t1, t2;
  for (int th = 1; th <= 2; ++th) {
    char cmd[4096];
    snprintf(cmd, sizeof cmd,
             "%s run ../inputs/oblique_crack_2d.yaml --quiet --threads %d -o %s/t%d "
             "--set discretization.spacing=3mm --set time.step=50s "
             "--set 'output.times=[3000 s]' > /dev/null 2>&1",
             argv[1], th, dir, th);
    int st = system(cmd);
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "run at %d threads failed", th);
    char path[1200];
    snprintf(path, sizeof path, "%s/t%d/history.csv", dir, th);
    CHECK(load(path, th == 1 ? &t1 : &t2) == 0, "no history at %d threads", th);
  }
  CHECK_EQ(t1.rows, 60);
  CHECK_EQ(t1.rows, t2.rows);
  CHECK_EQ(t1.cols, t2.cols);
  double broken = 0;
  int bad = 0;
  for (int r = 0; r < t1.rows && r < t2.rows; ++r) {
    /* step, time, dt, newton, newton_flow, resolves, bonds_broken, damage_max exact */
    for (int c = 0; c < 8; ++c) bad += t1.v[r][c] != t2.v[r][c] && c != 3;
    broken += t1.v[r][6];
    for (int c = 10; c < t1.cols; ++c) {
      double a = t1.v[r][c], b = t2.v[r][c];
      if (fabs(a - b) > 1e-9 * fmax(fabs(a), 1e-3)) bad++;
    }
  }
  CHECK_EQ(bad, 0);
  CHECK(broken > 0, "no bond broke: the comparison did not cover breakage");
  flow_case(argv[1], dir, "dry", "../inputs/drying_column_1d.yaml", 1e5);
  flow_case(argv[1], dir, "tz", "../inputs/terzaghi_1d.yaml --set time.step=11.1s", 1e4);
  char cmd[1200];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return check_status("t902-run-threads");
}
