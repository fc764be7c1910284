/*
 * periporo/fluid.h — unsaturated pore water: water retention (this file so far), later
 * relative conductivity, storage and the nonlocal flow state (MODEL.md "Unsaturated flow").
 *
 * Conventions: pore-water pressure p is positive in compression, suction s = max(0, −p),
 * pressures in Pa.  van Genuchten: S_r = S_res + (S_sat − S_res) S_e,
 * S_e = [1 + (s / s_a)^n]^(−m); S_r = S_sat for p ≥ 0.
 *
 * Thread-safety: pure functions.
 */
#ifndef PERIPORO_FLUID_H
#define PERIPORO_FLUID_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double n, m, air_entry, residual, maximum;
} pp_retention;

/** Degree of saturation S_r(p). */
double pp_fluid_saturation(const pp_retention *r, double p);

#ifdef __cplusplus
}
#endif
#endif
