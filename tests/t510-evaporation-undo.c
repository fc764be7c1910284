/*
 * t510-evaporation-undo — undoing a step releases the points it held at their suction limit.
 *
 * The drying column (inputs/drying_column_1d.yaml, rigid, 0.5 mm) with its suction limit
 * lowered to 150 kPa, driven through the flow stage's own calls:
 *  1. a step of 1 h is tried: the top layer passes 150 kPa and is held there (stats.limited
 *     counts it); the step is undone, as the stepper undoes a step it cuts;
 *  2. a step of 1 s is taken and accepted.  Starting from 100 kPa the top cannot reach
 *     150 kPa in 1 s, so every evaporating point must evaporate: the water mass falls by
 *     q_e × (face width) × ρ_w × 1 s (4e-7 kg per metre), to 1e-4 relative (the stage's mass
 *     residual is below 1e-12 of the pore volume, 1.2e-11 kg per metre: 3e-5 of the loss;
 *     measured 2.5e-9), and the top's suction rises.
 * Before the fix, undo restored p ← p_n but kept the held flags, so the top stayed a
 * prescribed pressure at 100 kPa: no water left in step 2 (and, on the bar, springs at the
 * wetter p_n fed the drying neighbours for the rest of the run).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/flowstep.h"
#include "periporo/model.h"
#include "periporo/scene.h"

int main(void) {
  const char *sets[] = {"boundary.top.evaporation.suction_limit=150kPa"};
  pp_scene *s = NULL;
  pp_model *m = NULL;
  pp_flowstep *f = NULL;
  double *theta = NULL;
  CHECK(pp_scene_load("../inputs/drying_column_1d.yaml", sets, 1, &s) == 0, "scene: %s",
        pp_error_message());
  if (!s) return check_status("t510-evaporation-undo");
  CHECK(pp_model_build(s, 0, &m) == 0, "model: %s", pp_error_message());
  if (m) CHECK(pp_flowstep_create(s, m->points, m->bonds, 0.0, NULL, &f) == 0, "flow: %s",
               pp_error_message());
  if (f) {
    const pp_points *p = m->points;
    theta = calloc((size_t)p->n, sizeof *theta);
    /* the top layer: the points within half a spacing of the highest */
    double ytop = -INFINITY;
    for (pp_idx i = 0; i < p->n; ++i) ytop = fmax(ytop, p->x[1][i]);
    pp_idx top = -1;
    for (pp_idx i = 0; i < p->n && top < 0; ++i)
      if (p->x[1][i] > ytop - 0.5 * p->spacing) top = i;
    const double s0 = -pp_flowstep_pressure(f)[top];

    /* 1. the long step, tried and undone */
    pp_flowstep_begin(f, 3600.0);
    CHECK(pp_flowstep_solve(f, theta, NULL, NULL, NULL) == 0, "long step: %s", pp_error_message());
    const pp_flowstep_stats a = pp_flowstep_get_stats(f);
    printf("1 h step tried: %lld points held at the limit, top suction %.1f kPa\n",
           (long long)a.limited, -pp_flowstep_pressure(f)[top] / 1e3);
    CHECK(a.limited > 0, "the 1 h step should hold the top at 150 kPa");
    pp_flowstep_undo(f);
    CHECK(fabs(-pp_flowstep_pressure(f)[top] - s0) <= 1e-9 * s0, "undo left p at %g",
          pp_flowstep_pressure(f)[top]);

    /* 2. one second, accepted */
    pp_flowstep_begin(f, 1.0);
    CHECK(pp_flowstep_solve(f, theta, NULL, NULL, NULL) == 0, "1 s step: %s", pp_error_message());
    pp_flowstep_accept(f);
    const pp_flowstep_stats b = pp_flowstep_get_stats(f);
    const double width = 4e-3, q = 1e-7, rho = 1000.0;
    const double want = -q * width * rho * 1.0, got = b.water_mass - b.water_mass0;
    const double s1 = -pp_flowstep_pressure(f)[top];
    printf("1 s step: water mass change %.6e kg/m (evaporation %.6e), top suction %.6f -> %.6f "
           "kPa\n", got, want, s0 / 1e3, s1 / 1e3);
    CHECK(fabs(got - want) <= 1e-4 * fabs(want), "water lost %.9g, the flux takes %.9g", got,
          want);
    CHECK(s1 > s0, "the top's suction did not rise (%.9g -> %.9g Pa)", s0, s1);
  }
  free(theta);
  pp_flowstep_destroy(&f);
  pp_model_destroy(&m);
  pp_scene_destroy(&s);
  return check_status("t510-evaporation-undo");
}
