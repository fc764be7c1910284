/*
 * t901-cli — the `periporo` command end to end (argv[1] is the executable).
 *
 * Checks the contract of DESIGN.md: --version; `check --json` on both shipped scenes gives
 * the counts that follow from their geometry (bar: 150 x 15 x 10 = 22,500 points, 13,500
 * soil points x 3 free displacement components, 13,500 pressure unknowns; wing specimen:
 * 141 x 141 = 19,881 points, less 2 x 100 loaded corner points x 2 prescribed components,
 * and 19,881 pressure unknowns once flow is switched on);
 * `--set` changes the model; `run` (two steps) writes fields_00000.vtu, fields.pvd,
 * history.csv and summary.json and leaves no temporary file; bad input exits 2 with a FILE:LINE:COL line and creates no
 * output folder.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"

static const char *exe;
static char out[1 << 16];

/* Run a shell command line, capture stdout+stderr into `out`, return the exit status. */
static int run(const char *fmt, const char *arg) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "%s ", exe);
  size_t l = strlen(cmd);
  snprintf(cmd + l, sizeof cmd - l, fmt, arg);
  strncat(cmd, " 2>&1", sizeof cmd - strlen(cmd) - 1);
  FILE *f = popen(cmd, "r");
  if (!f) return -1;
  size_t n = fread(out, 1, sizeof out - 1, f);
  out[n] = '\0';
  int st = pclose(f);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* The integer value of "key": in the captured JSON (-1 if absent). */
static long long json_int(const char *key) {
  char pat[128];
  snprintf(pat, sizeof pat, "\"%s\": ", key);
  const char *at = strstr(out, pat);
  return at ? atoll(at + strlen(pat)) : -1;
}

static int exists(const char *dir, const char *name) {
  char path[1024];
  struct stat st;
  snprintf(path, sizeof path, "%s/%s", dir, name);
  return stat(path, &st) == 0 && st.st_size > 0;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: t901-cli PATH/TO/periporo\n");
    return 1;
  }
  exe = argv[1];

  CHECK_EQ(run("--version", ""), 0);
  CHECK_CONTAINS(out, "periporo ");

  /* the bar */
  CHECK_EQ(run("check %s --json", "../inputs/desiccation_bar_3d.yaml"), 0);
  CHECK_EQ(json_int("points"), 22500);
  CHECK_EQ(json_int("dofs_mechanics"), 13500 * 3);
  CHECK_EQ(json_int("dofs_flow"), 13500);
  long long bonds = json_int("bonds");
  CHECK(bonds > 22500LL * 60 && bonds < 22500LL * 122, "bar bonds %lld", bonds);
  CHECK(json_int("nnz_mechanics") > json_int("nnz_flow") * 9, "nnz %lld vs %lld",
        json_int("nnz_mechanics"), json_int("nnz_flow"));
  CHECK(json_int("nnz_flow") > 13500, "flow nonzeros %lld", json_int("nnz_flow"));
  CHECK(json_int("memory_bytes") > json_int("nnz_mechanics") * 12, "memory %lld",
        json_int("memory_bytes"));

  /* the wing-crack specimen */
  CHECK_EQ(run("check %s --json", "../inputs/oblique_crack_2d.yaml"), 0);
  CHECK_EQ(json_int("points"), 19881);
  CHECK_EQ(json_int("dofs_mechanics"), 2 * 19881 - 2 * 100 * 2);
  CHECK_EQ(json_int("dofs_flow"), 19881); /* the shipped scene is the coupled one */
  CHECK(json_int("bonds_cut") > 0, "the pre-crack cut no bond");
  CHECK_EQ(run("check %s --json --set physics.flow=false", "../inputs/oblique_crack_2d.yaml"), 0);
  CHECK_EQ(json_int("dofs_flow"), 0);

  /* --set: 4 mm spacing: 75 x 8 x 5 lattice sites (y centres 2..30 mm, the last on the wall) */
  CHECK_EQ(run("check %s --json --set discretization.spacing=4mm",
               "../inputs/desiccation_bar_3d.yaml"),
           0);
  CHECK_EQ(json_int("points"), 75 * 8 * 5);

  /* run writes the three files through temporary names */
  char dir[] = "/tmp/periporo-t901-XXXXXX";
  CHECK(mkdtemp(dir) != NULL, "mkdtemp");
  char args[2048];
  snprintf(args, sizeof args, "run ../inputs/oblique_crack_2d.yaml --quiet --max-steps 2 -o %s/out", dir);
  CHECK_EQ(run("%s", args), 0);
  char outdir[1100];
  snprintf(outdir, sizeof outdir, "%s/out", dir);
  CHECK(exists(outdir, "fields_00000.vtu"), "no fields_00000.vtu");
  CHECK(exists(outdir, "fields.pvd"), "no fields.pvd");
  CHECK(exists(outdir, "summary.json"), "no summary.json");
  CHECK(exists(outdir, "history.csv"), "no history.csv");
  DIR *d = opendir(outdir);
  int tmp_left = 0;
  for (struct dirent *e; d && (e = readdir(d));) tmp_left += strstr(e->d_name, ".tmp") != NULL;
  if (d) closedir(d);
  CHECK_EQ(tmp_left, 0);
  {
    char path[1200];
    snprintf(path, sizeof path, "%s/summary.json", outdir);
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(out, 1, sizeof out - 1, f) : 0;
    out[n] = '\0';
    if (f) fclose(f);
    CHECK_EQ(json_int("points"), 19881);
    CHECK_EQ(json_int("steps"), 2);
    CHECK_CONTAINS(out, "\"scene\": {");
    CHECK_CONTAINS(out, "\"spacing\":0.001");
  }

  /* bad input: exit 2, located message, no output folder */
  snprintf(args, sizeof args,
           "run ../inputs/oblique_crack_2d.yaml -o %s/never --set discretization.spacing=-1mm", dir);
  CHECK_EQ(run("%s", args), 2);
  CHECK_CONTAINS(out, "--set:1:");
  snprintf(outdir, sizeof outdir, "%s/never", dir);
  struct stat st;
  CHECK(stat(outdir, &st) != 0, "an output folder was created for a bad scene");
  CHECK_EQ(run("check %s", "no-such-scene.yaml"), 2);
  CHECK_CONTAINS(out, "no-such-scene.yaml");
  CHECK_EQ(run("frobnicate %s", ""), 2);
  CHECK_EQ(run("check %s --threads 0", "../inputs/oblique_crack_2d.yaml"), 2);

  /* thread count does not change the model */
  CHECK_EQ(run("check %s --json --threads 1", "../inputs/desiccation_bar_3d.yaml"), 0);
  long long b1 = json_int("bonds"), n1 = json_int("nnz_mechanics");
  CHECK_EQ(run("check %s --json --threads 2", "../inputs/desiccation_bar_3d.yaml"), 0);
  CHECK_EQ(json_int("bonds"), b1);
  CHECK_EQ(json_int("nnz_mechanics"), n1);

  /* the scene reference (inputs/README.md) lists every key the program knows */
  CHECK_EQ(run("keys%s", ""), 0);
  {
    static char readme[1 << 17];
    FILE *f = fopen("../inputs/README.md", "r");
    size_t n = f ? fread(readme, 1, sizeof readme - 1, f) : 0;
    readme[n] = '\0';
    if (f) fclose(f);
    int missing = 0, keys = 0;
    for (char *line = strtok(out, "\n"); line; line = strtok(NULL, "\n")) {
      if (strncmp(line, "| `", 3) != 0) continue;
      char *end = strchr(line + 3, '`');
      if (!end) continue;
      char key[256];
      snprintf(key, sizeof key, "| `%.*s` |", (int)(end - line - 3), line + 3);
      ++keys;
      if (!strstr(readme, key)) {
        fprintf(stderr, "inputs/README.md lacks %s\n", key);
        ++missing;
      }
    }
    CHECK(keys > 50, "periporo keys listed only %d keys", keys);
    CHECK_EQ(missing, 0);
  }

  snprintf(args, sizeof args, "rm -rf %s", dir);
  if (system(args) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return check_status("t901-cli");
}
