/*
 * pp_fluid.c — water retention (see fluid.h).
 */
#include "periporo/fluid.h"

#include <math.h>

double pp_fluid_saturation(const pp_retention *r, double p) {
  if (p >= 0) return r->maximum;
  double se = pow(1.0 + pow(-p / r->air_entry, r->n), -r->m);
  return r->residual + (r->maximum - r->residual) * se;
}
