/*
 * t905-memory — `check` predicts a run's Cholesky factors and memory; `run` refuses up front a
 * scene that would not fit (argv[1] is the executable).
 *
 *  1. Factor nonzeros.  The prediction analyses the point pattern in the order the solvers
 *     factorise in and expands it to the mechanics' d × d blocks.  Where every point with
 *     unknowns has all d of them free (the bar: its floor is fixed in all three; the wing at
 *     3 mm) it must equal, to the nonzero, the factor the run's own analysis reports in
 *     summary.json.  Where a region prescribes one component only (Mandel's plates) it is an
 *     upper bound: at least the run's, and within 5 % of it (2.2 % measured).
 *  2. Memory.  The predicted total (model, matrices, vectors, factors with their supernodal
 *     padding, the program) against the run's peak resident memory (wait4): between 0.6 and
 *     1.2 of it (0.78 and 0.84 measured at these sizes, where the program's libraries weigh;
 *     0.93 on the bar at 2 mm, 1,180 MB predicted against a 1,275 MB peak).  Under
 *     AddressSanitizer the peak carries its shadow memory, so only the upper bound is held.
 *  3. Refusal.  With PERIPORO_MEMORY_LIMIT below the prediction, `run` stops with exit 1 and a
 *     line naming the need, the factors and the limit, before the output folder exists; a
 *     limit above it runs; a malformed limit is a usage error (exit 2).
 */
#define _DEFAULT_SOURCE /* wait4, putenv */
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "test_files.h"

#if defined(__SANITIZE_ADDRESS__)
#define UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNDER_ASAN 1
#endif
#endif
#ifndef UNDER_ASAN
#define UNDER_ASAN 0
#endif

static const char *exe;

/* Run exe with args (NULL-terminated) and the environment entry `env` (or NULL); stdout to
 * `out`, stderr to `err`.  Returns the exit status (1000 + signal) and the peak resident
 * memory in bytes. */
static int run(const char *const *args, const char *env, const char *out, const char *err,
               double *peak) {
  pid_t pid = fork();
  if (pid == 0) {
    if (env) putenv((char *)env);
    int fo = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644), fe = open(err, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fo >= 0) dup2(fo, 1);
    if (fe >= 0) dup2(fe, 2);
    const char *argv[40];
    int k = 0;
    argv[k++] = exe;
    for (; *args && k < 38; ++args) argv[k++] = *args;
    argv[k] = NULL;
    alarm(600);
    execv(exe, (char *const *)argv);
    _exit(127);
  }
  int st = 0;
  struct rusage ru;
  memset(&ru, 0, sizeof ru);
  wait4(pid, &st, 0, &ru);
  if (peak) *peak = 1024.0 * (double)ru.ru_maxrss;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

typedef struct {
  const char *name, *scene, *set1, *set2;
  int exact; /* every point with unknowns has all of them free */
} scene_case;

int main(int argc, char **argv) {
  if (argc < 2) return fprintf(stderr, "usage: t905-memory PERIPORO\n"), 2;
  exe = argv[1];
  char root[] = "/tmp/periporo-t905-XXXXXX";
  if (!mkdtemp(root)) return perror("mkdtemp"), 1;
  char out[600], err[600], dir[600], path[700];
  snprintf(out, sizeof out, "%s/stdout.txt", root);
  snprintf(err, sizeof err, "%s/stderr.txt", root);
  const scene_case cases[] = {
      {"bar, 4 mm", "../inputs/desiccation_bar_3d.yaml", "discretization.spacing=4mm",
       "output.pictures=false", 1},
      {"wing, 3 mm", "../inputs/oblique_crack_2d.yaml", "discretization.spacing=3mm",
       "output.pictures=false", 1},
      {"Mandel", "../inputs/mandel_2d.yaml", "output.pictures=false", "output.pictures=false", 0},
  };
  double bar_total = 0;
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    const scene_case *sc = &cases[c];
    /* 1. the prediction */
    const char *ca[] = {"check", sc->scene, "--set", sc->set1, "--json", NULL};
    CHECK_EQ(run(ca, NULL, out, err, NULL), 0);
    char *js = slurp(out, NULL);
    const double pred_nnz = json_num(js, "nnz_factor_mechanics");
    const double pred_total = json_num(js, "memory_total_bytes");
    free(js);
    if (c == 0) bar_total = pred_total;
    /* ... against a run of one step */
    snprintf(dir, sizeof dir, "%s/run%zu", root, c);
    const char *ra[] = {"run", sc->scene, "--set", sc->set1, "--set", sc->set2, "--max-steps", "1",
                        "--quiet", "-o", dir, "--threads", "2", NULL};
    double peak = 0;
    CHECK_EQ(run(ra, NULL, out, err, &peak), 0);
    snprintf(path, sizeof path, "%s/summary.json", dir);
    char *sum = slurp(path, NULL);
    const double got_nnz = json_num(sum, "nnz_factor");
    free(sum);
    printf("%s: factor nonzeros predicted %.0f, run %.0f; memory predicted %.1f MB, peak %.1f MB "
           "(%.2f)\n", sc->name, pred_nnz, got_nnz, 1e-6 * pred_total, 1e-6 * peak,
           pred_total / peak);
    CHECK(got_nnz > 0, "%s: the run reports no factor", sc->name);
    if (sc->exact) CHECK(pred_nnz == got_nnz, "%s: %.0f predicted, %.0f", sc->name, pred_nnz, got_nnz);
    else
      CHECK(pred_nnz >= got_nnz && pred_nnz <= 1.05 * got_nnz, "%s: %.0f predicted, %.0f",
            sc->name, pred_nnz, got_nnz);
    /* 2. memory */
    CHECK(pred_total <= 1.2 * peak, "%s: %.1f MB predicted, peak %.1f MB", sc->name,
          1e-6 * pred_total, 1e-6 * peak);
    if (!UNDER_ASAN)
      CHECK(pred_total >= 0.6 * peak, "%s: %.1f MB predicted, peak %.1f MB", sc->name,
            1e-6 * pred_total, 1e-6 * peak);
  }

  /* 3. refusal: below the prediction nothing is written; above it the run goes */
  char env[128];
  snprintf(dir, sizeof dir, "%s/refused", root);
  snprintf(env, sizeof env, "PERIPORO_MEMORY_LIMIT=%.0f", 0.5 * bar_total);
  const char *fa[] = {"run", cases[0].scene, "--set", cases[0].set1, "--max-steps", "1", "-o", dir,
                      NULL};
  CHECK_EQ(run(fa, env, out, err, NULL), 1);
  char *msg = slurp(err, NULL);
  CHECK(msg && strstr(msg, "the run needs about") && strstr(msg, "Cholesky factors") &&
            strstr(msg, "PERIPORO_MEMORY_LIMIT allows") && strstr(msg, "discretization.spacing"),
        "refusal: %s", msg ? msg : "(none)");
  free(msg);
  struct stat sb;
  CHECK(stat(dir, &sb) != 0, "the refused run created %s", dir);
  snprintf(env, sizeof env, "PERIPORO_MEMORY_LIMIT=%.0f", 2.0 * bar_total + 1e9);
  CHECK_EQ(run(fa, env, out, err, NULL), 0);
  CHECK_EQ(run(fa, "PERIPORO_MEMORY_LIMIT=lots", out, err, NULL), 2);
  msg = slurp(err, NULL);
  CHECK(msg && strstr(msg, "PERIPORO_MEMORY_LIMIT='lots' is not a memory size"), "bad limit: %s",
        msg ? msg : "(none)");
  free(msg);

  char cmd[700];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  return check_status("t905-memory");
}
