/*
 * src/cli/main.c — the `periporo` command (the only place that exits).
 *
 *   periporo run [SCENE.yaml] [-o DIR] [--set key.path=value]... [--threads N] [--quiet]
 *                [--max-steps N] [--restart DIR]
 *   periporo check SCENE.yaml [--set ...] [--json] [--threads N]
 *   periporo keys              # the scene-file reference (Markdown)
 *   periporo --version | --help
 *
 * `run` with no scene runs the default scene (inputs/oblique_crack_2d.yaml, looked up in
 * ./inputs, then in the source tree the program was built from).  Exit status: 0 success,
 * 2 bad command line or bad scene, 1 any other failure, 128 + the signal's number when
 * SIGINT or SIGTERM stopped the run (after the current step, with a checkpoint); the reason
 * is one line on stderr.  Nothing is written to the output folder until the scene and the
 * model are valid.  `--restart DIR` continues the run whose results are in DIR from its
 * checkpoint (DIR/checkpoint.bin), with the same scene and --set options.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "periporo/cholesky.h"
#include "periporo/error.h"
#include "periporo/model.h"
#include "periporo/output.h"
#include "periporo/picture.h"
#include "periporo/scene.h"
#include "periporo/stepper.h"
#include "pp_config.h"

#define DEFAULT_SCENE "oblique_crack_2d.yaml"
#define MAX_SETS 256

typedef struct {
  const char *cmd;
  const char *scene;
  const char *outdir;
  const char *sets[MAX_SETS];
  int nsets;
  int threads;
  int quiet, json;
  int max_steps;
  const char *restart;
} options;

/* SIGINT / SIGTERM: the run finishes its step, writes a checkpoint and stops; a second
 * signal (the handler is reset by the first) ends the process at once. */
static volatile sig_atomic_t stop_signal = 0;
static void on_stop_signal(int sig) { stop_signal = sig; }

static void usage(FILE *f) {
  fprintf(f,
          "usage:\n"
          "  periporo run [SCENE.yaml] [-o DIR] [--set key.path=value]... [--threads N] [--quiet]\n"
          "               [--max-steps N] [--restart DIR]\n"
          "  periporo check SCENE.yaml [--set key.path=value]... [--json] [--threads N]\n"
          "  periporo keys       print the scene-file reference\n"
          "  periporo --version\n"
          "run with no scene runs the default scene (" DEFAULT_SCENE ").\n");
}

/* One-line failure and the exit status for its kind. */
static int fail(int rc) {
  /* input errors already read FILE:LINE:COL: problem; remedy */
  if (rc == PP_ERR_INPUT) fprintf(stderr, "%s\n", pp_error_message());
  else fprintf(stderr, "periporo: %s: %s\n", pp_error_name(rc), pp_error_message());
  const char *tr = getenv("PERIPORO_TRACE");
  if ((tr && tr[0] == '1') || rc == PP_ERR_INTERNAL) fprintf(stderr, "%s", pp_error_traceback());
  return rc == PP_ERR_INPUT ? 2 : 1;
}

static int bad_usage(const char *fmt, const char *arg) {
  fprintf(stderr, "periporo: ");
  fprintf(stderr, fmt, arg);
  fprintf(stderr, "; see 'periporo --help'\n");
  return 2;
}

static int parse_args(int argc, char **argv, options *o, int *status) {
  memset(o, 0, sizeof *o);
  *status = -1;
  if (argc < 2) {
    usage(stderr);
    *status = 2;
    return 1;
  }
  const char *a1 = argv[1];
  if (!strcmp(a1, "--version") || !strcmp(a1, "-V")) {
    printf("periporo %s\n", PP_VERSION);
    *status = 0;
    return 1;
  }
  if (!strcmp(a1, "--help") || !strcmp(a1, "-h")) {
    usage(stdout);
    *status = 0;
    return 1;
  }
  if (strcmp(a1, "run") && strcmp(a1, "check") && strcmp(a1, "keys")) {
    *status = bad_usage("unknown command '%s' (commands: run, check, keys)", a1);
    return 1;
  }
  o->cmd = a1;
  for (int k = 2; k < argc; ++k) {
    const char *a = argv[k];
    const char *val = k + 1 < argc ? argv[k + 1] : NULL;
    if (!strcmp(a, "--set") || !strcmp(a, "-s")) {
      if (!val) return *status = bad_usage("%s needs key.path=value", a), 1;
      if (o->nsets == MAX_SETS) return *status = bad_usage("more than 256 %s overrides", a), 1;
      o->sets[o->nsets++] = val;
      ++k;
    } else if (!strncmp(a, "--set=", 6)) {
      if (o->nsets == MAX_SETS) return *status = bad_usage("more than 256 %s overrides", "--set"), 1;
      o->sets[o->nsets++] = a + 6;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
      if (!val) return *status = bad_usage("%s needs a folder", a), 1;
      o->outdir = val;
      ++k;
    } else if (!strcmp(a, "--threads")) {
      char *end = NULL;
      long t = val ? strtol(val, &end, 10) : 0;
      if (!val || *end || t < 1 || t > 4096)
        return *status = bad_usage("--threads needs a whole number >= 1, not '%s'", val ? val : ""), 1;
      o->threads = (int)t;
      ++k;
    } else if (!strcmp(a, "--max-steps")) {
      char *end = NULL;
      long t = val ? strtol(val, &end, 10) : 0;
      if (!val || *end || t < 1)
        return *status = bad_usage("--max-steps needs a whole number >= 1, not '%s'", val ? val : ""), 1;
      o->max_steps = (int)t;
      ++k;
    } else if (!strcmp(a, "--restart")) {
      if (!val) return *status = bad_usage("%s needs the results folder of the run to continue", a), 1;
      o->restart = val;
      ++k;
    } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
      o->quiet = 1;
    } else if (!strcmp(a, "--json")) {
      o->json = 1;
    } else if (a[0] == '-' && a[1]) {
      return *status = bad_usage("unknown option '%s'", a), 1;
    } else if (!o->scene) {
      o->scene = a;
    } else {
      return *status = bad_usage("more than one scene given ('%s')", a), 1;
    }
  }
  if (!strcmp(o->cmd, "check") && !o->scene)
    return *status = bad_usage("%s needs a scene file", "check"), 1;
  if (o->restart && strcmp(o->cmd, "run"))
    return *status = bad_usage("%s is an option of 'run'", "--restart"), 1;
  if (o->restart && o->outdir && strcmp(o->restart, o->outdir))
    return *status = bad_usage("--restart continues in its own folder; drop -o %s", o->outdir), 1;
  if (o->json && strcmp(o->cmd, "check"))
    return *status = bad_usage("%s is an option of 'check'", "--json"), 1;
  return 0;
}

/* The default scene: ./inputs first, then the source tree's inputs/. */
static const char *default_scene(char *buf, size_t len) {
  snprintf(buf, len, "inputs/%s", DEFAULT_SCENE);
  if (access(buf, R_OK) == 0) return buf;
  snprintf(buf, len, "%s/%s", PP_INPUTS_DIR, DEFAULT_SCENE);
  return buf;
}

static int threads_in_use(void) {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

static void print_sizes_text(const pp_scene *s, const pp_model_sizes *z) {
  printf("scene            %s (%s, %dD)\n", s->name, s->path, s->dim);
  printf("points           %lld\n", (long long)z->points);
  printf("bonds            %lld directed (%lld cut by pre-cracks), %.1f bytes each\n",
         (long long)z->bonds, (long long)z->bonds_cut, z->bytes_per_bond);
  printf("bonds per point  %.2f\n", z->points ? (double)z->bonds / (double)z->points : 0.0);
  printf("dofs             mechanics %lld, flow %lld\n", (long long)z->dofs_mechanics,
         (long long)z->dofs_flow);
  printf("nonzeros         mechanics %lld, flow %lld (upper triangles)\n",
         (long long)z->nnz_mechanics, (long long)z->nnz_flow);
  printf("factors          mechanics %lld nonzeros (%.3g GFlop), flow %lld (%.3g GFlop)\n",
         (long long)z->nnz_factor_mechanics, 1e-9 * z->flops_factor_mechanics,
         (long long)z->nnz_factor_flow, 1e-9 * z->flops_factor_flow);
  printf("memory           %.1f MB: %.1f MB points, bonds, matrices and vectors, %.1f MB factors\n",
         (double)z->memory_total_bytes / 1e6, (double)z->memory_bytes / 1e6,
         (double)z->memory_factors_bytes / 1e6);
  printf("model built in   %.3f s (points %.3f, cells %.3f, bonds %.3f, prediction %.3f) on %d "
         "threads\n",
         z->time_points_s + z->time_cells_s + z->time_bonds_s + z->time_predict_s,
         z->time_points_s, z->time_cells_s, z->time_bonds_s, z->time_predict_s, threads_in_use());
}

static void sizes_json(pp_json *j, const pp_model_sizes *z) {
  pp_json_key(j, "points");
  pp_json_int(j, z->points);
  pp_json_key(j, "bonds");
  pp_json_int(j, z->bonds);
  pp_json_key(j, "bonds_cut");
  pp_json_int(j, z->bonds_cut);
  pp_json_key(j, "bytes_per_bond");
  pp_json_num(j, z->bytes_per_bond);
  pp_json_key(j, "dofs_mechanics");
  pp_json_int(j, z->dofs_mechanics);
  pp_json_key(j, "dofs_flow");
  pp_json_int(j, z->dofs_flow);
  pp_json_key(j, "nnz_mechanics");
  pp_json_int(j, z->nnz_mechanics);
  pp_json_key(j, "nnz_flow");
  pp_json_int(j, z->nnz_flow);
  pp_json_key(j, "memory_bytes");
  pp_json_int(j, z->memory_bytes);
  pp_json_key(j, "nnz_factor_mechanics");
  pp_json_int(j, z->nnz_factor_mechanics);
  pp_json_key(j, "nnz_factor_flow");
  pp_json_int(j, z->nnz_factor_flow);
  pp_json_key(j, "flops_factor_mechanics");
  pp_json_num(j, z->flops_factor_mechanics);
  pp_json_key(j, "flops_factor_flow");
  pp_json_num(j, z->flops_factor_flow);
  pp_json_key(j, "memory_factors_bytes");
  pp_json_int(j, z->memory_factors_bytes);
  pp_json_key(j, "memory_total_bytes");
  pp_json_int(j, z->memory_total_bytes);
}

static int cmd_check(const options *o) {
  pp_scene *s = NULL;
  pp_model *m = NULL;
  int rc = pp_scene_load(o->scene, o->sets, o->nsets, &s);
  if (rc == 0) rc = pp_model_build(s, 1, &m);
  if (rc < 0) {
    pp_scene_destroy(&s);
    return fail(rc);
  }
  if (o->json) {
    pp_json j;
    pp_json_begin(&j);
    pp_json_key(&j, "scene");
    pp_json_str(&j, s->name);
    pp_json_key(&j, "dimension");
    pp_json_int(&j, s->dim);
    sizes_json(&j, &m->sizes);
    pp_json_key(&j, "threads");
    pp_json_int(&j, threads_in_use());
    const char *text = pp_json_end(&j);
    if (text) fputs(text, stdout);
    pp_json_free(&j);
  } else {
    print_sizes_text(s, &m->sizes);
  }
  pp_model_destroy(&m);
  pp_scene_destroy(&s);
  return 0;
}

/* The run summary: sizes, timings, threads, version, and the whole resolved scene. */
static char *summary_text(const pp_scene *s, const pp_model *m, const pp_run_result *r,
                          double wall_total) {
  pp_json j;
  pp_json_begin(&j);
  pp_json_key(&j, "version");
  pp_json_str(&j, PP_VERSION);
  pp_json_key(&j, "threads");
  pp_json_int(&j, threads_in_use());
  sizes_json(&j, &m->sizes);
  pp_json_key(&j, "t_end");
  pp_json_num(&j, r->t_end);
  struct {
    const char *k;
    int64_t v;
  } counts[] = {{"steps", r->steps},
                {"step_cuts", r->cuts},
                {"newton_iterations", r->newton_iterations},
                {"resolves", r->resolves},
                {"bonds_broken", r->bonds_broken},
                {"held_points", r->held_points},
                {"snapbacks", r->snapbacks},
                {"assemblies", r->assemblies},
                {"factorisations", r->factorisations},
                {"pcg_solves", r->pcg_solves},
                {"pcg_iterations", r->pcg_iterations},
                {"nnz_matrix", r->nnz_matrix},
                {"nnz_factor", r->nnz_factor},
                {"outputs", r->outputs},
                {"checkpoints", r->checkpoints},
                {"restarted", r->restarted}};
  for (size_t k = 0; k < sizeof counts / sizeof counts[0]; ++k) {
    pp_json_key(&j, counts[k].k);
    pp_json_int(&j, counts[k].v);
  }
  pp_json_key(&j, "damage_max");
  pp_json_num(&j, r->damage_max);
  pp_json_key(&j, "cracks");
  pp_json_num(&j, (double)r->cracks);
  pp_json_key(&j, "flow_iterations");
  pp_json_int(&j, r->flow_iterations);
  pp_json_key(&j, "flow_factorisations");
  pp_json_int(&j, r->flow_factorisations);
  pp_json_key(&j, "water_mass");
  pp_json_num(&j, r->water_mass);
  pp_json_key(&j, "boundary_water");
  pp_json_num(&j, r->boundary_water);
  pp_json_key(&j, "water_balance_error");
  pp_json_num(&j, r->water_balance);
  pp_json_key(&j, "wall_s");
  pp_json_object(&j);
  pp_json_key(&j, "points");
  pp_json_num(&j, m->sizes.time_points_s);
  pp_json_key(&j, "neighbours");
  pp_json_num(&j, m->sizes.time_cells_s + m->sizes.time_bonds_s);
  pp_json_key(&j, "prediction");
  pp_json_num(&j, m->sizes.time_predict_s);
  pp_json_key(&j, "assembly");
  pp_json_num(&j, r->wall_assembly);
  pp_json_key(&j, "factorisation");
  pp_json_num(&j, r->wall_factorise);
  pp_json_key(&j, "solve");
  pp_json_num(&j, r->wall_solve);
  pp_json_key(&j, "kernels");
  pp_json_num(&j, r->wall_residual);
  pp_json_key(&j, "flow");
  pp_json_num(&j, r->wall_flow);
  pp_json_key(&j, "output");
  pp_json_num(&j, r->wall_output);
  pp_json_key(&j, "total");
  pp_json_num(&j, wall_total);
  pp_json_close(&j, '}');
  char *scene_json = pp_scene_to_json(s);
  pp_json_key(&j, "scene");
  pp_json_raw(&j, scene_json ? scene_json : "null");
  free(scene_json);
  const char *text = pp_json_end(&j);
  char *copy = text ? strdup(text) : NULL;
  pp_json_free(&j);
  return copy;
}

/* The memory a run may use, bytes, and what says so: PERIPORO_MEMORY_LIMIT (a number of
 * bytes, or with k, M or G: 1e3, 1e6, 1e9), else the machine's physical memory; never more
 * than the process's address-space limit (ulimit -v). */
static int memory_limit(double *bytes, const char **from) {
  const char *env = getenv("PERIPORO_MEMORY_LIMIT");
  *bytes = (double)sysconf(_SC_PHYS_PAGES) * (double)sysconf(_SC_PAGESIZE);
  *from = "this machine has";
  if (env) {
    char *end = NULL;
    double v = strtod(env, &end);
    const char *units = "kMG";
    const char *u = end && *end ? strchr(units, *end) : NULL;
    if (u) v *= u == units ? 1e3 : u == units + 1 ? 1e6 : 1e9, ++end;
    PP_CHECK(end != env && *end == '\0' && v > 0, PP_ERR_INPUT,
             "PERIPORO_MEMORY_LIMIT='%.40s' is not a memory size; write bytes, e.g. 8G or "
             "500M, or unset it to use the machine's memory", env);
    *bytes = v;
    *from = "PERIPORO_MEMORY_LIMIT allows";
  }
  struct rlimit rl;
  if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY &&
      (double)rl.rlim_cur < *bytes) {
    *bytes = (double)rl.rlim_cur;
    *from = "the address-space limit (ulimit -v) allows";
  }
  return 0;
}

/* A run whose predicted memory (check's, factors included) exceeds what it may use is
 * refused before anything is allocated for it or written. */
static int check_memory(const pp_scene *s, const pp_model_sizes *z) {
  double limit = 0;
  const char *from = "";
  PP_CALL(memory_limit(&limit, &from));
  if ((double)z->memory_total_bytes <= limit) return 0;
  return pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__,
                      "%s: the run needs about %.3g GB (%.3g GB of points, bonds, matrices and "
                      "vectors; %.3g GB of Cholesky factors, %.3g and %.3g nonzeros), more than "
                      "the %.3g GB %s; increase discretization.spacing, or run where more "
                      "memory is free ('periporo check' prints the sizes)",
                      s->path, 1e-9 * (double)z->memory_total_bytes, 1e-9 * (double)z->memory_bytes,
                      1e-9 * (double)z->memory_factors_bytes, (double)z->nnz_factor_mechanics,
                      (double)z->nnz_factor_flow, 1e-9 * limit, from);
}

static int cmd_run(const options *o) {
  char buf[1200], dir[1100];
  const char *scene = o->scene ? o->scene : default_scene(buf, sizeof buf);
  double t0 = pp_wtime();
  pp_scene *s = NULL;
  pp_model *m = NULL;
  char *summary = NULL;
  pp_run_result res;
  memset(&res, 0, sizeof res);
  pp_checkpoint ck;
  memset(&ck, 0, sizeof ck);
  int rc = pp_scene_load(scene, o->sets, o->nsets, &s);
  if (rc < 0) return fail(rc);
  if (!o->quiet) fprintf(stderr, "periporo: scene %s (%dD), building the model\n", s->name, s->dim);
  PP_TRY(rc, pp_model_build(s, 1, &m));
  if (!o->quiet)
    fprintf(stderr, "periporo: %lld points, %lld bonds, %lld + %lld unknowns; built in %.2f s on %d thread%s\n",
            (long long)m->sizes.points, (long long)m->sizes.bonds, (long long)m->sizes.dofs_mechanics,
            (long long)m->sizes.dofs_flow,
            m->sizes.time_points_s + m->sizes.time_cells_s + m->sizes.time_bonds_s,
            threads_in_use(), threads_in_use() == 1 ? "" : "s");
  PP_TRY(rc, check_memory(s, &m->sizes));
  snprintf(dir, sizeof dir, "%s",
           o->restart ? o->restart : o->outdir ? o->outdir : s->output.directory);
  if (o->restart) {
    snprintf(buf, sizeof buf, "%s/checkpoint.bin", dir);
    PP_TRY(rc, pp_checkpoint_read(buf, &ck));
  }
  pp_run_opts ro = {o->quiet, o->max_steps, o->restart ? &ck : NULL, &stop_signal};
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_stop_signal;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  const double run0 = pp_wtime();
  int run_rc = pp_run(s, m, dir, &ro, &res);
  const double run_wall = pp_wtime() - run0;
  pp_checkpoint_free(&ck);
  if (run_rc < 0 && !res.started) { /* nothing written: a scene or set-up error */
    rc = run_rc;
    goto fail;
  }
  char reason[2048] = "";
  if (run_rc < 0) snprintf(reason, sizeof reason, "%s", pp_error_message());
  /* the summary is written whether or not the run completed; when the run failed, its
   * error is the one reported (a full disk fails the summary too) */
  /* the run's wall (its earlier processes included, as its phase times are) and this
   * process's own before and after it (loading, the model) */
  summary = summary_text(s, m, &res, res.wall_total + (pp_wtime() - t0 - run_wall));
  snprintf(buf, sizeof buf, "%s/summary.json", dir);
  int sum_rc = summary ? pp_output_text(buf, summary) : PP_ERR_NOMEM;
  if (run_rc >= 0 && sum_rc < 0) {
    rc = summary ? sum_rc : pp_error_set(PP_ERR_NOMEM, __FILE__, __LINE__, __func__,
                                         "out of memory writing the summary");
    goto fail;
  }
  if (run_rc < 0) {
    rc = pp_error_set(run_rc, __FILE__, __LINE__, __func__, "%s (results so far are in %s/)", reason, dir);
    goto fail;
  }
  if (!o->quiet)
    fprintf(stderr, "periporo: %lld steps to t = %.6g s, %lld bonds broken, %.1f s wall\n",
            (long long)res.steps, res.t_end, (long long)res.bonds_broken, res.wall_total);
  if (s->output.pictures)
    printf("pictures in %s/: damage_*.png%s%s\n", dir, s->physics.flow ? ", pressure_*.png, water_mass.png" : "",
           s->physics.mechanics ? ", reaction.png" : "");
  printf("results in %s/ (fields.pvd opens in ParaView; history.csv; summary.json)\n", dir);
fail:
  free(summary);
  pp_checkpoint_free(&ck);
  pp_model_destroy(&m);
  pp_scene_destroy(&s);
  if (rc == PP_ERR_INTERRUPTED) {
    fprintf(stderr, "periporo: interrupted by %s: %s\n", stop_signal == SIGTERM ? "SIGTERM" : "SIGINT",
            pp_error_message());
    return 128 + (stop_signal ? stop_signal : SIGINT);
  }
  return rc < 0 ? fail(rc) : 0;
}

/*
 * OpenMP threads that spin while waiting fight with anything else on the machine: on the
 * 2-core development machine a small breakage run took 1.8 s with the default (active) wait
 * policy and 0.37 s with a passive one (measured while OpenBLAS still ran its own pool of
 * threads inside CHOLMOD; it now runs on one, pp_chol_serial_blas).
 * libgomp reads OMP_WAIT_POLICY before main runs, so when the user has not chosen a policy
 * the program restarts itself once with OMP_WAIT_POLICY=passive.
 */
static void prefer_passive_waiting(char **argv) {
  if (getenv("OMP_WAIT_POLICY") || getenv("PERIPORO_NO_REEXEC")) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 0) != 0) return;
  execv("/proc/self/exe", argv); /* returns only on failure: carry on as we are */
}

int main(int argc, char **argv) {
  options o;
  int status;
  prefer_passive_waiting(argv);
  /* a full disk or a file-size limit must surface as a write error (EFBIG), not kill us */
  signal(SIGXFSZ, SIG_IGN);
  if (parse_args(argc, argv, &o, &status)) return status;
#ifdef _OPENMP
  if (o.threads > 0) omp_set_num_threads(o.threads);
#endif
  pp_chol_serial_blas();
  if (!strcmp(o.cmd, "keys")) {
    fputs(pp_scene_reference_markdown(), stdout);
    return 0;
  }
  if (!strcmp(o.cmd, "check")) return cmd_check(&o);
  int rc = cmd_run(&o);
  pp_picture_cleanup(); /* font caches: keeps leak checkers quiet */
  return rc;
}
