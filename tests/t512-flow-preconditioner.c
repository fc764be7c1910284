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
 *    (measured 7 against 14; 11 when every iteration was counted);
 *  - its Krylov iterations stay within twice the fresh run's plus 14 for each factorisation
 *    it saved (what one is worth by the rule's cost model; measured 237 against a bound of
 *    430).  The first factor kept for good (the behaviour before the rule) took 894
 *    iterations on the bar's first ten adaptive steps, with two factorisations.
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
