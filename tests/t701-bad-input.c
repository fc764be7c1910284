/*
 * t701-bad-input — every kind of bad input fails cleanly, end to end (argv[1] is the executable).
 *
 * The contract (README, "The command"): a malformed or impossible scene exits 2 with exactly
 * one line `FILE:LINE:COL: problem; remedy` on stderr; an I/O failure exits 1 with one line
 * `periporo: i/o error: ...; remedy`; never a crash, a signal or a hang; and nothing is
 * written into an existing results folder unless the scene and its model are valid.
 *
 * The table: each row edits one line of a small valid 2D scene (a 100 mm square at 5 mm,
 * 20 x 20 = 400 points, a pre-crack between two lattice rows, two loaded corners; written
 * to a temporary folder as bad.yaml) and names the location and a piece of the message it
 * must produce.  Categories: YAML syntax, unknown key, wrong type, unknown unit, unit of the
 * wrong dimension, value out of range, geometry (a region or a pre-crack outside the body),
 * a boundary region that selects no lattice point (a box 1 mm thin between two lattice
 * columns: the model layer's error, still located in the scene), contradictory boundary
 * conditions.  Each row runs `run SCENE -o RESULTS --quiet` into an existing results folder
 * holding one marker file, and `check SCENE`; afterwards RESULTS must hold only the marker.
 * Then, outside the table:
 *  - a missing scene file (exit 2, `PATH:1:1: ...`);
 *  - an output folder that is not writable: a folder of mode 0500 — but root ignores
 *    permissions, so as root (as in CI) a folder under a regular file (`-o FILE/sub`),
 *    which fails for everyone (exit 1);
 *  - a full disk, simulated by a 512-byte file-size limit (RLIMIT_FSIZE, as `ulimit -f 1`)
 *    on a valid run of one step: exit 1 with a write error, not death by SIGXFSZ, no
 *    temporary file left and no torn file (a file left behind ends with a complete line or
 *    is a complete file of the run).
 * Every child runs with an alarm of 120 s, so a hang shows as a SIGALRM death, not a stuck
 * test.  Under ASan/UBSan (CI) a sanitizer report on stderr breaks the one-line check.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"

static const char *exe;
static char dir[] = "/tmp/periporo-t701-XXXXXX";
static char err[1 << 16]; /* the child's stderr */

/* The valid base scene, one line per entry (line numbers are 1-based in the comments). */
static const char *const base[] = {
    "name: t701",                                               /* 1 */
    "dimension: 2",                                             /* 2 */
    "physics: {mechanics: true, flow: false, fracture: true}",  /* 3 */
    "geometry:",                                                /* 4 */
    "  boxes:",                                                 /* 5 */
    "    specimen: {min: [0 mm, 0 mm], max: [100 mm, 100 mm]}", /* 6 */
    "  precracks:",                                             /* 7 */
    "    centre: {from: [40 mm, 50 mm], to: [60 mm, 50 mm]}",   /* 8: between rows 47.5, 52.5 */
    "discretization: {spacing: 5 mm, horizon_ratio: 3.05}",     /* 9 */
    "material:",                                                /* 10 */
    "  bulk_modulus: 70e4 kPa",                                 /* 11 */
    "  shear_modulus: 15e4 kPa",                                /* 12 */
    "  fracture: {critical_stretch: 5e-4}",                     /* 13 */
    "boundary:",                                                /* 14 */
    "  load_low:",                                              /* 15 */
    "    box: {min: [0 mm, 0 mm], max: [10 mm, 10 mm]}",        /* 16 */
    "    velocity: [-10 nm/s, -10 nm/s]",                       /* 17 */
    "  load_high:",                                             /* 18 */
    "    box: {min: [90 mm, 90 mm], max: [100 mm, 100 mm]}",    /* 19 */
    "    velocity: [10 nm/s, 10 nm/s]",                         /* 20 */
    "time: {end: 10 s, step: 1 s}",                             /* 21 */
};
#define BASE_LINES ((int)(sizeof base / sizeof base[0]))

typedef struct {
  const char *what; /* the category, for the log */
  int line;         /* the base line replaced (1-based) */
  const char *repl; /* its replacement (may hold '\n' to add lines) */
  const char *where; /* "LINE:COL:" after the scene path */
  const char *says;  /* a piece of the message */
} bad_row;

static const bad_row rows[] = {
    {"YAML syntax: ']' closes a '{'", 9, "discretization: {spacing: 5 mm, horizon_ratio: 3.05]",
     "9:52:", "YAML syntax error"},
    {"unknown key", 12, "  shear_modulus: 15e4 kPa\n  sheer_modulus: 15e4 kPa", "13:3:",
     "did you mean 'shear_modulus'?"},
    {"wrong type", 2, "dimension: two", "2:12:", "is not a whole number"},
    {"unknown unit", 11, "  bulk_modulus: 70e4 kPascal", "11:17:", "unknown unit 'kPascal'"},
    {"unit of the wrong dimension", 21, "time: {end: 10 mm, step: 1 s}", "21:13:",
     "is a length but this key needs a time"},
    {"out of range", 9, "discretization: {spacing: 5 mm, horizon_ratio: 0.5}", "9:48:",
     "out of range"},
    {"geometry: region outside the body", 19,
     "    box: {min: [150 mm, 150 mm], max: [160 mm, 160 mm]}", "19:10:",
     "region 'load_high' lies outside the body"},
    {"geometry: pre-crack outside the body", 8,
     "    centre: {from: [40 mm, 50 mm], to: [160 mm, 50 mm]}", "8:40:",
     "pre-crack 'centre' lies outside the body"},
    /* x in [50, 51] mm lies between the lattice columns at 47.5 and 52.5 mm */
    {"boundary region on no points", 19, "    box: {min: [50 mm, 50 mm], max: [51 mm, 100 mm]}",
     "18:3:", "region 'load_high' selects no points"},
    {"contradictory boundary conditions", 20,
     "    velocity: [10 nm/s, 10 nm/s]\n    displacement: [0, 0]", "21:5:",
     "displacement contradicts boundary.load_high.velocity"},
};

/* Write text to path; 0 on success. */
static int write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  int bad = fputs(text, f) < 0;
  return (fclose(f) != 0 || bad) ? -1 : 0;
}

/* The base scene with line `line` replaced by `repl` (line 0: unchanged), into path. */
static int write_scene(const char *path, int line, const char *repl) {
  static char text[8192];
  text[0] = '\0';
  for (int k = 1; k <= BASE_LINES; ++k) {
    strncat(text, k == line ? repl : base[k - 1], sizeof text - strlen(text) - 2);
    strcat(text, "\n");
  }
  return write_file(path, text);
}

/*
 * Run the executable with argv (NULL-terminated, argv[0] excluded), stdout to /dev/null,
 * stderr captured into `err`.  fsize > 0: the child's file-size limit in bytes.
 * Returns the exit status, or 128 + signal if the child died of a signal.
 */
static int run(long fsize, const char *const *args) {
  char errpath[1100];
  snprintf(errpath, sizeof errpath, "%s/stderr.txt", dir);
  const char *argv[32];
  int n = 0;
  argv[n++] = exe;
  for (; args[n - 1] && n < 31; ++n) argv[n] = args[n - 1];
  argv[n] = NULL;
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    int fe = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int fo = open("/dev/null", O_WRONLY);
    if (fe < 0 || fo < 0) _exit(126);
    dup2(fo, 1);
    dup2(fe, 2);
    close(fo);
    close(fe);
    signal(SIGXFSZ, SIG_DFL); /* as a shell would leave it */
    if (fsize > 0) {
      struct rlimit rl = {(rlim_t)fsize, (rlim_t)fsize};
      if (setrlimit(RLIMIT_FSIZE, &rl) != 0) _exit(126);
    }
    alarm(120); /* survives exec: a hang becomes SIGALRM */
    execv(exe, (char *const *)argv);
    _exit(127);
  }
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  FILE *f = fopen(errpath, "r");
  size_t got = f ? fread(err, 1, sizeof err - 1, f) : 0;
  err[got] = '\0';
  if (f) fclose(f);
  remove(errpath);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Lines in `err` (a last line without '\n' counts). */
static int err_lines(void) {
  int n = 0;
  for (const char *p = err; *p; ++p) n += *p == '\n';
  size_t l = strlen(err);
  return n + (l > 0 && err[l - 1] != '\n');
}

/* Entries of folder d other than "." and ".." and `keep`; names of up to the first few. */
static int extra_entries(const char *d, const char *keep, char *names, size_t len) {
  DIR *h = opendir(d);
  int n = 0;
  names[0] = '\0';
  if (!h) return -1;
  for (struct dirent *e; (e = readdir(h));) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    if (keep && !strcmp(e->d_name, keep)) continue;
    ++n;
    if (strlen(names) + strlen(e->d_name) + 2 < len) {
      strcat(names, e->d_name);
      strcat(names, " ");
    }
  }
  closedir(h);
  return n;
}

/* Size of a file, -1 if absent. */
static long long file_size(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 ? (long long)st.st_size : -1;
}

/* A fresh results folder holding one marker file with known content. */
static void make_results(const char *res) {
  char marker[1200];
  mkdir(res, 0755);
  snprintf(marker, sizeof marker, "%s/marker", res);
  CHECK(write_file(marker, "marker\n") == 0, "cannot write %s", marker);
}

/* The results folder still holds exactly the marker, unchanged. */
static void check_results_untouched(const char *what, const char *res) {
  char names[512], marker[1200];
  int extra = extra_entries(res, "marker", names, sizeof names);
  CHECK(extra == 0, "%s: results folder %s gained %d entries: %s", what, res, extra, names);
  snprintf(marker, sizeof marker, "%s/marker", res);
  CHECK(file_size(marker) == 7, "%s: the marker file changed (size %lld)", what,
        file_size(marker));
}

/* One line on stderr, starting with `prefix`, holding `says` and a "; remedy". */
static void check_one_line(const char *what, const char *prefix, const char *says) {
  CHECK(err_lines() == 1, "%s: %d lines on stderr:\n%s", what, err_lines(), err);
  CHECK(strncmp(err, prefix, strlen(prefix)) == 0, "%s: '%s' does not start with '%s'", what,
        err, prefix);
  CHECK(strstr(err, says) != NULL, "%s: '%s' does not say '%s'", what, err, says);
  const char *rest = err + (strncmp(err, prefix, strlen(prefix)) == 0 ? strlen(prefix) : 0);
  CHECK(strstr(rest, "; ") != NULL, "%s: no '; remedy' in '%s'", what, err);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: t701-bad-input PATH/TO/periporo\n");
    return 1;
  }
  exe = argv[1];
  if (!mkdtemp(dir)) {
    perror("mkdtemp");
    return 1;
  }
  char scene[1100], res[1100], prefix[1200];
  snprintf(scene, sizeof scene, "%s/bad.yaml", dir);
  snprintf(res, sizeof res, "%s/results", dir);

  /* --- the base scene is valid: its check and a one-step run succeed */
  CHECK(write_scene(scene, 0, NULL) == 0, "cannot write %s", scene);
  {
    char good[1100];
    snprintf(good, sizeof good, "%s/good", dir);
    CHECK_EQ(run(0, (const char *[]){"check", scene, NULL}), 0);
    int rc = run(0, (const char *[]){"run", scene, "-o", good, "--quiet", "--max-steps", "1", NULL});
    CHECK(rc == 0, "the base scene does not run (status %d): %s", rc, err);
    snprintf(prefix, sizeof prefix, "%s/summary.json", good);
    CHECK(file_size(prefix) > 0, "the base run wrote no summary.json");
  }

  /* --- the table: exit 2, one located line, the results folder untouched */
  make_results(res);
  for (size_t k = 0; k < sizeof rows / sizeof rows[0]; ++k) {
    const bad_row *r = &rows[k];
    CHECK(write_scene(scene, r->line, r->repl) == 0, "cannot write %s", scene);
    snprintf(prefix, sizeof prefix, "%s:%s ", scene, r->where);
    int rc = run(0, (const char *[]){"run", scene, "-o", res, "--quiet", NULL});
    CHECK(rc == 2, "%s: run exited %d, not 2", r->what, rc);
    check_one_line(r->what, prefix, r->says);
    check_results_untouched(r->what, res);
    rc = run(0, (const char *[]){"check", scene, NULL});
    CHECK(rc == 2, "%s: check exited %d, not 2", r->what, rc);
    check_one_line(r->what, prefix, r->says);
  }

  /* --- a missing scene file: an input error at 1:1 of that path */
  {
    char missing[1100];
    snprintf(missing, sizeof missing, "%s/no-such-scene.yaml", dir);
    snprintf(prefix, sizeof prefix, "%s:1:1: ", missing);
    int rc = run(0, (const char *[]){"run", missing, "-o", res, "--quiet", NULL});
    CHECK(rc == 2, "missing scene: exit %d, not 2", rc);
    check_one_line("missing scene", prefix, "cannot open the scene file");
    check_results_untouched("missing scene", res);
  }

  /* --- an output folder that cannot be written: exit 1, one i/o line */
  CHECK(write_scene(scene, 0, NULL) == 0, "cannot write %s", scene);
  if (geteuid() != 0) {
    char ro[1100];
    snprintf(ro, sizeof ro, "%s/readonly", dir);
    make_results(ro);
    chmod(ro, 0500);
    int rc = run(0, (const char *[]){"run", scene, "-o", ro, "--quiet", "--max-steps", "1", NULL});
    CHECK(rc == 1, "read-only folder: exit %d, not 1", rc);
    check_one_line("read-only folder", "periporo: i/o error: ", ro);
    chmod(ro, 0755);
    check_results_untouched("read-only folder", ro);
  } else {
    /* root writes into mode 0500 folders; nobody can make a folder under a regular file */
    char file[1100], sub[1200];
    snprintf(file, sizeof file, "%s/plain-file", dir);
    snprintf(sub, sizeof sub, "%s/sub", file);
    CHECK(write_file(file, "") == 0, "cannot write %s", file);
    int rc = run(0, (const char *[]){"run", scene, "-o", sub, "--quiet", "--max-steps", "1", NULL});
    CHECK(rc == 1, "folder under a file: exit %d, not 1", rc);
    check_one_line("folder under a file", "periporo: i/o error: ", file);
    CHECK(file_size(file) == 0, "the regular file changed");
  }
  check_results_untouched("unwritable output", res);

  /* --- a full disk: a 512-byte file-size limit on a valid one-step run */
  {
    char full[1100];
    snprintf(full, sizeof full, "%s/full", dir);
    make_results(full);
    int rc = run(512, (const char *[]){"run", scene, "-o", full, "--quiet", "--max-steps", "1", NULL});
    CHECK(rc != 128 + SIGXFSZ, "disk full: killed by SIGXFSZ instead of reporting a write error");
    CHECK(rc == 1, "disk full: exit %d, not 1", rc);
    check_one_line("disk full", "periporo: i/o error: ", "cannot write");
    /* whatever is left is whole: no temporary file, text files end with a full line */
    DIR *h = opendir(full);
    for (struct dirent *e; h && (e = readdir(h));) {
      if (e->d_name[0] == '.') continue;
      CHECK(strstr(e->d_name, ".tmp") == NULL, "disk full: temporary file %s left", e->d_name);
      char path[1400];
      snprintf(path, sizeof path, "%s/%s", full, e->d_name);
      long long sz = file_size(path);
      CHECK(sz <= 512, "disk full: %s has %lld bytes, over the limit", e->d_name, sz);
      FILE *f = fopen(path, "rb");
      int last = EOF;
      if (f && sz > 0 && fseek(f, -1, SEEK_END) == 0) last = fgetc(f);
      if (f) fclose(f);
      CHECK(sz <= 0 || last == '\n' || last == '>' || last == '}',
            "disk full: %s is torn (last byte %d)", e->d_name, last);
    }
    if (h) closedir(h);
  }

  char cmd[1200];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return check_status("t701-bad-input");
}
