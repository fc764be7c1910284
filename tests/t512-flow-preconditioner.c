/*
 * t512-flow-preconditioner — the flow stage renews the Picard factor that preconditions its
 * GMRES once the iterations on the held one beyond those the first solve on it took have
 * cost a factorisation (rent-or-buy).
 *
 * The desiccation bar at its 2 mm (13,500 flow unknowns, 3D: a factorisation of its Picard
 * matrix costs about 16 Krylov iterations, so the rule has a choice to make; on the drying
 * column a factorisation is cheaper than one iteration and the rule renews it every time),
 * its flow stage driven through its own calls with steps that double from 1 s to 2048 s,
 * as adaptive steps do, and the skeleton rigid.  The Picard matrix is storage + Δt ×
 * conductance, so the factor of the first step goes stale as the step grows.  The same
 * steps run twice:
 *   held:  as the stepper runs them (the factor renewed by the rule);
 *   fresh: with pp_flowstep_reset before every step (a new factorisation every step).
 * What must hold:
 *  - the same answer: both stages stop at a mass residual below 1e-12 of the pore volume, so
 *    the water mass agrees to 1e-12 of the initial water and the pressures to 1e-6 of the
 *    largest suction (measured: 1e-14 kg/m and 3.1e-12);
 *  - the held factor is renewed: more than one factorisation, fewer than the fresh run's
 *    (measured 7 against 13; 11 when every iteration was counted);
 *  - its Krylov iterations stay within twice the fresh run's plus 14 for each factorisation
 *    it saved (what one is worth by the rule's cost model; measured 237 against a bound of
 *    432; with the differenced Jacobian before 2026-12-17, 14 fresh factorisations and a
 *    bound of 430).  The first factor kept for good (the behaviour before the rule) took
 *    894 iterations on the bar's first ten adaptive steps, with two factorisations.
 * And the Jacobian GMRES applies (analytic: storage, conductances and their k_r) against
 * forward differences of the stage's residual after the last step, z = ±1 kPa: at ε = 1e-4
 * (0.1 Pa) within 1e-5 of max |J z| (measured 1.3e-7), and the difference falls as ε, the
 * truncation error of forward differences: at ε = 1e-3 at least 5 times larger (measured 10).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/flowstep.h"
#include "periporo/model.h"
#include "periporo/scene.h"

enum { STEPS = 12 };

typedef struct {
  pp_flowstep_stats st;
  double *p;
} result;

/* The analytic Jacobian product GMRES applies against forward differences of the residual,
 * at the state after the last step: z random over the DOFs (the porous points: the bar
 * prescribes no pressure), ±1 kPa. */
static void jacobian(pp_model *m, pp_flowstep *f) {
  const pp_idx n = m->points->n;
  double *z = calloc((size_t)n, sizeof *z), *wa = calloc((size_t)n, sizeof *wa);
  double *wd = calloc((size_t)n, sizeof *wd);
  unsigned long long seed = 12345;
  int64_t ndof = 0;
  for (pp_idx i = 0; i < n; ++i)
    if (m->points->flags[i] & PP_PT_POROUS) {
      seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
      z[ndof++] = 1e3 * ((double)(seed >> 11) / 9007199254740992.0 * 2.0 - 1.0);
    }
  CHECK(pp_flowstep_jacobian(f, NULL, NULL, NULL, z, wa, 0.0) == 0, "J z: %s", pp_error_message());
  double errs[2] = {0, 0}, big = 0;
  for (int e = 0; e < 2; ++e) {
    CHECK(pp_flowstep_jacobian(f, NULL, NULL, NULL, z, wd, e == 0 ? 1e-3 : 1e-4) == 0,
          "differences: %s", pp_error_message());
    for (int64_t r = 0; r < ndof; ++r) {
      big = fmax(big, fabs(wa[r]));
      errs[e] = fmax(errs[e], fabs(wa[r] - wd[r]));
    }
  }
  printf("J z against forward differences: %.2g and %.2g of max |J z| at eps = 1e-3 and 1e-4 "
         "(%lld unknowns)\n", errs[0] / big, errs[1] / big, (long long)ndof);
  CHECK(big > 0, "J z = 0");
  CHECK(errs[1] <= 1e-5 * big, "J z against differences: %g of %g", errs[1], big);
  CHECK(errs[0] >= 5 * errs[1], "the difference does not fall as eps (%g, %g): the product is "
        "not the derivative", errs[0], errs[1]);
  free(z), free(wa), free(wd);
}

static int drive(pp_scene *s, pp_model *m, int fresh, result *out) {
  pp_flowstep *f = NULL;
  int ok = pp_flowstep_create(s, m->points, m->bonds, 0.0, NULL, &f) == 0;
  CHECK(ok, "flow: %s", pp_error_message());
  if (!ok) return 0;
  double *theta = calloc((size_t)m->points->n, sizeof *theta);
  double dt = 1.0;
  for (int k = 0; k < STEPS && ok; ++k, dt *= 2) {
    if (fresh) pp_flowstep_reset(f);
    pp_flowstep_begin(f, dt);
    ok = pp_flowstep_solve(f, theta, NULL, NULL, NULL) == 0;
    CHECK(ok, "step %d (%g s): %s", k, dt, pp_error_message());
    pp_flowstep_accept(f);
  }
  if (ok && !fresh) jacobian(m, f);
  out->st = pp_flowstep_get_stats(f);
  out->p = malloc((size_t)m->points->n * sizeof *out->p);
  memcpy(out->p, pp_flowstep_pressure(f), (size_t)m->points->n * sizeof *out->p);
  free(theta);
  pp_flowstep_destroy(&f);
  return ok;
}

int main(void) {
  pp_scene *s = NULL;
  pp_model *m = NULL;
  const char *sets[] = {"discretization.spacing=2mm"};
  CHECK(pp_scene_load("../inputs/desiccation_bar_3d.yaml", sets, 1, &s) == 0, "scene: %s",
        pp_error_message());
  if (s) CHECK(pp_model_build(s, 0, &m) == 0, "model: %s", pp_error_message());
  result held = {0}, fresh = {0};
  if (m && drive(s, m, 0, &held) && drive(s, m, 1, &fresh)) {
    const pp_idx n = m->points->n;
    double dp = 0, pmax = 0;
    for (pp_idx i = 0; i < n; ++i) {
      dp = fmax(dp, fabs(held.p[i] - fresh.p[i]));
      pmax = fmax(pmax, fabs(fresh.p[i]));
    }
    const double dm = fabs(held.st.water_mass - fresh.st.water_mass);
    printf("held: %lld factorisations, %lld Krylov iterations; fresh: %lld, %lld; water mass "
           "differs by %.2g kg/m, pressure by %.2g of the largest suction\n",
           (long long)held.st.factorisations, (long long)held.st.krylov_iterations,
           (long long)fresh.st.factorisations, (long long)fresh.st.krylov_iterations, dm,
           dp / pmax);
    CHECK(dm <= 1e-12 * fresh.st.water_mass0, "water mass differs by %g", dm);
    CHECK(dp <= 1e-6 * pmax, "pressure differs by %g of %g", dp, pmax);
    CHECK(held.st.factorisations > 1 && held.st.factorisations < fresh.st.factorisations,
          "%lld factorisations (fresh: %lld)", (long long)held.st.factorisations,
          (long long)fresh.st.factorisations);
    const double bound = 2.0 * (double)fresh.st.krylov_iterations +
                         14.0 * (double)(fresh.st.factorisations - held.st.factorisations);
    CHECK((double)held.st.krylov_iterations <= bound, "%lld Krylov iterations, bound %g",
          (long long)held.st.krylov_iterations, bound);
  }
  free(held.p), free(fresh.p);
  pp_model_destroy(&m);
  pp_scene_destroy(&s);
  return check_status("t512-flow-preconditioner");
}
