/*
 * t903-restart — a long run survives being killed: checkpoints, --restart, SIGTERM
 * (argv[1] is the executable).
 *
 * The scene: the wing-crack scene at 3 mm, 300 steps of 10 s (bonds break from about step
 * 100 on), field output at 1000, 2000 and 3000 s, a checkpoint every 25 steps.
 *  1. An uninterrupted run A.
 *  2. Run B is killed with SIGKILL once its history holds 60 steps (its last checkpoint is
 *     at step 50, so steps 51..60 are written and lost); `run --restart` continues it.  The
 *     checkpoints every 25 steps are sync points, so B must equal A bitwise: every
 *     fields_*.vtu file byte for byte, and history.csv byte for byte except the wall_s
 *     column (the clock).  The lost rows must not appear twice.  The clock carries on
 *     across the restart: wall_s never falls from one row to the next, and summary.json's
 *     total is at least the sum of its phases (which carry on from the checkpoint).
 *  3. Run C gets SIGTERM mid-way: it must finish its step, write a checkpoint, say so in
 *     one line and exit with 128 + 15; `--restart` then completes it, with
 *     `solver.factor_precision=double` (a restart may change it).  That checkpoint is not a
 *     sync point, so the result is compared with A to the solver tolerance only: the same
 *     steps (history rows numbered 1..300 once each), final damage equal to 1e-3 absolute
 *     (a bond whose stretch sits at the limit within the tolerance may break one step
 *     earlier or later) and the final reaction to 1e-4 relative.
 *  4. Bad restarts fail cleanly with exit 2 and a located line: another scene (a changed
 *     modulus) is refused by the fingerprint; a damaged checkpoint (one byte flipped) by
 *     its checksum; a folder without a checkpoint is an i/o error (exit 1).
 *  5. A restart may change the step controls: run D stops after 150 steps (--max-steps) and
 *     is continued with `time.step=5s`.  It must say which controls it changed, keep D's
 *     first 150 rows (equal to A's, bitwise but for the clock), and take the remaining
 *     1500 s in 300 steps of 5 s: steps numbered 1..450 once, none after step 150 longer
 *     than 5 s, the last at 3000 s.
 */
#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "test_files.h"

static const char *exe;
static const char *const SETS[] = {
    "--set", "discretization.spacing=3mm", "--set", "time.step=10s",
    "--set", "output.times=[1000s,2000s,3000s]", "--set", "output.checkpoint_every=25",
    "--set", "output.checkpoint_interval=0", "--set", "output.pictures=false"};
#define NSETS (int)(sizeof SETS / sizeof SETS[0])

/* Start `periporo run` with the scene's settings plus `extra` (NULL-terminated); stderr to
 * `errpath`. */
static pid_t start(const char *const *extra, const char *errpath) {
  const char *argv[64];
  int k = 0;
  argv[k++] = exe;
  argv[k++] = "run";
  argv[k++] = "../inputs/oblique_crack_2d.yaml";
  for (int i = 0; i < NSETS; ++i) argv[k++] = SETS[i];
  for (; *extra; ++extra) argv[k++] = *extra;
  argv[k++] = "--threads";
  argv[k++] = "2";
  argv[k] = NULL;
  pid_t pid = fork();
  if (pid == 0) {
    int fd = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) dup2(fd, 2);
    int nul = open("/dev/null", O_WRONLY);
    if (nul >= 0) dup2(nul, 1);
    alarm(300);
    execv(exe, (char *const *)argv);
    _exit(127);
  }
  return pid;
}

static int finish(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return st;
}

static int run_to_end(const char *const *extra, const char *errpath) {
  int st = finish(start(extra, errpath));
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

static int lines_of(const char *path) {
  char *b = slurp(path, NULL);
  int n = 0;
  for (char *q = b; q && *q; ++q) n += *q == '\n';
  free(b);
  return n;
}


static int same_file(const char *a, const char *b) {
  size_t na = 0, nb = 0;
  char *x = slurp(a, &na), *y = slurp(b, &nb);
  int same = x && y && na == nb && memcmp(x, y, na) == 0;
  free(x);
  free(y);
  return same;
}

/* The last history row's columns. */
static int last_row(const char *dir, double *v, int maxc) {
  char path[512];
  snprintf(path, sizeof path, "%s/history.csv", dir);
  char *b = slurp(path, NULL);
  if (!b) return 0;
  size_t n = strlen(b);
  while (n && b[n - 1] == '\n') b[--n] = '\0';
  char *line = strrchr(b, '\n');
  line = line ? line + 1 : b;
  int c = 0;
  for (char *tok = strtok(line, ","); tok && c < maxc; tok = strtok(NULL, ",")) v[c++] = atof(tok);
  free(b);
  return c;
}

/* The first `n` rows of history.csv without the clock (NULL when it has fewer). */
static char *first_rows(const char *dir, int n) {
  char *h = history_without_clock(dir);
  char *q = h;
  for (int k = 0; q && k <= n; ++k) { /* the header and n rows */
    q = strchr(q, '\n');
    if (q) ++q;
  }
  if (!q) {
    free(h);
    return NULL;
  }
  *q = '\0';
  return h;
}

/* The longest dt (column 3) of the history rows after step `from`, and the last time. */
static double longest_after(const char *dir, int from, double *t_last) {
  char path[1024];
  snprintf(path, sizeof path, "%s/history.csv", dir);
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  char line[8192];
  double worst = 0;
  *t_last = 0;
  if (fgets(line, sizeof line, f))
    while (fgets(line, sizeof line, f)) {
      char *e = NULL;
      long step = strtol(line, &e, 10);
      double t = strtod(e + 1, &e), dt = strtod(e + 1, NULL);
      if (step > from && dt > worst) worst = dt;
      *t_last = t;
    }
  fclose(f);
  return worst;
}

/* Steps numbered 1..n, each once. */
static int steps_once(const char *dir, int n) {
  char path[512];
  snprintf(path, sizeof path, "%s/history.csv", dir);
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  char line[8192];
  int expect = 1, ok = fgets(line, sizeof line, f) != NULL;
  while (ok && fgets(line, sizeof line, f)) ok = atoi(line) == expect++;
  fclose(f);
  return ok && expect == n + 1;
}

/* wall_s (the 10th column) never falls from one row of DIR/history.csv to the next. */
static int clock_rises(const char *dir) {
  char path[800];
  snprintf(path, sizeof path, "%s/history.csv", dir);
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  char line[4096];
  double prev = -1;
  int ok = fgets(line, sizeof line, f) != NULL; /* the header */
  while (ok && fgets(line, sizeof line, f)) {
    const char *c = line;
    for (int k = 0; k < 9 && c; ++k) c = strchr(c, ',') ? strchr(c, ',') + 1 : NULL;
    double w = c ? atof(c) : -1;
    if (!c || w < prev) ok = 0;
    prev = w;
  }
  fclose(f);
  return ok;
}

/* The number after "KEY": in summary.json's "wall_s" object, or -1. */
static double wall_phase(const char *summary, const char *key) {
  const char *w = summary ? strstr(summary, "\"wall_s\"") : NULL;
  char k[64];
  snprintf(k, sizeof k, "\"%s\":", key);
  const char *p = w ? strstr(w, k) : NULL;
  return p ? atof(p + strlen(k)) : -1;
}

static void sleep_ms(int ms) {
  struct timespec ts = {0, ms * 1000000L};
  nanosleep(&ts, NULL);
}

int main(int argc, char **argv) {
  if (argc < 2) return fprintf(stderr, "usage: t903-restart PERIPORO\n"), 2;
  exe = argv[1];
  char root[] = "/tmp/periporo-t903-XXXXXX";
  if (!mkdtemp(root)) return perror("mkdtemp"), 1;
  char A[600], B[600], C[600], err[700], path[800], path2[800];
  snprintf(A, sizeof A, "%s/A", root);
  snprintf(B, sizeof B, "%s/B", root);
  snprintf(C, sizeof C, "%s/C", root);
  snprintf(err, sizeof err, "%s/stderr.txt", root);

  /* 1. uninterrupted */
  const char *ea[] = {"-o", A, "--quiet", NULL};
  CHECK_EQ(run_to_end(ea, err), 0);
  CHECK_EQ(lines_of(strcat(strcpy(path, A), "/history.csv")), 301);

  /* 2. SIGKILL after 60 steps, restart, bitwise equal */
  const char *eb[] = {"-o", B, "--quiet", NULL};
  pid_t pid = start(eb, err);
  snprintf(path, sizeof path, "%s/history.csv", B);
  int rows = 0;
  for (int w = 0; w < 60000 && rows < 61; ++w) { /* ≤ 5 min of 5 ms polls */
    sleep_ms(5);
    rows = lines_of(path);
    if (waitpid(pid, NULL, WNOHANG) == pid) break;
  }
  kill(pid, SIGKILL);
  int st = finish(pid);
  CHECK(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL, "run B was not killed mid-way (status %d)", st);
  int killed_rows = lines_of(path) - 1;
  printf("run B killed after %d steps\n", killed_rows);
  CHECK(killed_rows >= 60 && killed_rows < 300, "killed at %d steps", killed_rows);
  const char *eb2[] = {"--restart", B, "--quiet", NULL};
  CHECK_EQ(run_to_end(eb2, err), 0);
  for (int k = 0; k < 4; ++k) {
    snprintf(path, sizeof path, "%s/fields_%05d.vtu", A, k);
    snprintf(path2, sizeof path2, "%s/fields_%05d.vtu", B, k);
    CHECK(same_file(path, path2), "%s and %s differ", path, path2);
  }
  snprintf(path, sizeof path, "%s/fields.pvd", A);
  snprintf(path2, sizeof path2, "%s/fields.pvd", B);
  CHECK(same_file(path, path2), "%s and %s differ", path, path2);
  char *ha = history_without_clock(A), *hb = history_without_clock(B);
  CHECK(ha && hb && strcmp(ha, hb) == 0, "history.csv of the restarted run differs");
  CHECK(steps_once(B, 300), "restarted history does not number its steps 1..300 once");
  CHECK(clock_rises(B), "wall_s of %s/history.csv falls across the restart", B);
  {
    snprintf(path, sizeof path, "%s/summary.json", B);
    char *sum = slurp(path, NULL);
    static const char *const phases[] = {"assembly", "factorisation", "solve", "kernels",
                                         "flow", "output"};
    double parts = 0;
    for (int k = 0; k < 6; ++k) parts += wall_phase(sum, phases[k]);
    const double total = wall_phase(sum, "total");
    printf("restarted run B: phases %.3f s, total %.3f s\n", parts, total);
    CHECK(total > 0 && parts > 0 && parts <= total, "summary.json of B: phases %.3f s > total %.3f s",
          parts, total);
    free(sum);
  }
  free(ha);
  free(hb);

  /* 3. SIGTERM: finish the step, checkpoint, exit 143; restart completes */
  const char *ec[] = {"-o", C, NULL}; /* not quiet: the message is checked */
  pid = start(ec, err);
  snprintf(path, sizeof path, "%s/history.csv", C);
  rows = 0;
  for (int w = 0; w < 60000 && rows < 81; ++w) {
    sleep_ms(5);
    rows = lines_of(path);
    if (waitpid(pid, NULL, WNOHANG) == pid) break;
  }
  kill(pid, SIGTERM);
  st = finish(pid);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 128 + SIGTERM, "SIGTERM exit status %d", st);
  char *msg = slurp(err, NULL);
  CHECK(msg && strstr(msg, "interrupted by SIGTERM") && strstr(msg, "--restart"),
        "SIGTERM message: %s", msg ? msg : "(none)");
  free(msg);
  snprintf(path2, sizeof path2, "%s/checkpoint.bin", C);
  struct stat sb;
  CHECK(stat(path2, &sb) == 0, "no checkpoint after SIGTERM");
  printf("run C stopped by SIGTERM after %d steps\n", lines_of(path) - 1);
  /* ... with the other factor precision, which a restart may change (the answer moves
   * within the solver tolerance only: the comparisons below hold) */
  const char *ec2[] = {"--restart", C, "--quiet", "--set", "solver.factor_precision=double",
                       NULL};
  CHECK_EQ(run_to_end(ec2, err), 0);
  CHECK(steps_once(C, 300), "history of C does not number its steps 1..300 once");
  double va[64], vc[64];
  int na = last_row(A, va, 64), nc = last_row(C, vc, 64);
  CHECK(na == nc && na > 11, "last rows: %d vs %d columns", na, nc);
  if (na == nc && na > 11) {
    CHECK_NEAR(vc[1], va[1], 1e-9);             /* time */
    CHECK_NEAR(vc[7], va[7], 1e-3);             /* damage_max */
    CHECK_NEAR(vc[10], va[10], 1e-4 * fabs(va[10]) + 1e-12); /* reaction_x */
  }

  /* 4. bad restarts */
  const char *ed[] = {"--restart", B, "--quiet", "--set", "material.bulk_modulus=3MPa", NULL};
  CHECK_EQ(run_to_end(ed, err), 2);
  msg = slurp(err, NULL);
  CHECK(msg && strstr(msg, "checkpoint.bin:1:1:") && strstr(msg, "another scene"), "mismatch: %s",
        msg ? msg : "(none)");
  free(msg);
  snprintf(path, sizeof path, "%s/checkpoint.bin", B);
  {
    size_t n = 0;
    char *b = slurp(path, &n);
    if (b && n > 1000) {
      b[n / 2] ^= 0x40;
      FILE *f = fopen(path, "wb");
      if (f) fwrite(b, 1, n, f), fclose(f);
    }
    free(b);
  }
  const char *ee[] = {"--restart", B, "--quiet", NULL};
  CHECK_EQ(run_to_end(ee, err), 2);
  msg = slurp(err, NULL);
  CHECK(msg && strstr(msg, "checksum"), "damaged: %s", msg ? msg : "(none)");
  free(msg);
  snprintf(path, sizeof path, "%s/empty", root);
  mkdir(path, 0755);
  const char *ef[] = {"--restart", path, "--quiet", NULL};
  CHECK_EQ(run_to_end(ef, err), 1);

  /* 5. other step controls on a restart */
  char D[600];
  snprintf(D, sizeof D, "%s/D", root);
  const char *eg[] = {"-o", D, "--quiet", "--max-steps", "150", NULL};
  CHECK_EQ(run_to_end(eg, err), 0);
  const char *eg2[] = {"--restart", D, "--set", "time.step=5s", NULL}; /* not quiet */
  CHECK_EQ(run_to_end(eg2, err), 0);
  msg = slurp(err, NULL);
  CHECK(msg && strstr(msg, "checkpoint's step controls: step 10 s") &&
            strstr(msg, "continues with step controls: step 5 s") &&
            strstr(msg, "with other step controls"),
        "the restart does not say what it changed: %s", msg ? msg : "(none)");
  free(msg);
  CHECK(steps_once(D, 450), "history of D does not number its steps 1..450 once");
  char *fa = first_rows(A, 150), *fd = first_rows(D, 150);
  CHECK(fa && fd && strcmp(fa, fd) == 0, "D's first 150 rows differ from A's");
  free(fa);
  free(fd);
  double t_last = 0, longest = longest_after(D, 150, &t_last);
  printf("run D after the restart: longest step %.9g s, last time %.9g s\n", longest, t_last);
  CHECK(longest > 0 && longest <= 5.0 + 1e-9, "a step after the restart is %.9g s long", longest);
  CHECK_NEAR(t_last, 3000.0, 1e-9);

  char cmd[700];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  return check_status("t903-restart");
}
