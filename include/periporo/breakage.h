/*
 * periporo/breakage.h — which bonds break, and the undo of a step's breakage (MODEL.md "Bond
 * breakage and damage").
 *
 * The solid (solid.h) owns the bonds' state bits and the stretch of a bond; this module
 * decides and records.  pp_breakage_break flips every intact, breakable pair whose stretch is
 * at or above the critical stretch (both directions at once), in CSR order of the lower-index
 * owner, and keeps the directed bonds it flipped together with their owner rows, so that
 * their tangent rows (pp_breakage_rows) are known without a search and a step that is cut can
 * be undone (pp_breakage_undo).  The record covers the step since the last pp_breakage_begin.
 *
 * The critical stretch is the scene's, or follows from its fracture energy G0 by MODEL.md's
 * LPS relations (pp_breakage_critical_stretch).
 *
 * Thread-safety: one breakage record per run; serial (its cost is one stretch per candidate
 * bond, below a kernel pass).
 */
#ifndef PERIPORO_BREAKAGE_H
#define PERIPORO_BREAKAGE_H

#include <stdint.h>

#include "periporo/bonds.h"
#include "periporo/scene.h"
#include "periporo/solid.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pp_breakage pp_breakage;

/**
 * Heterogeneity (material.fracture.heterogeneity): a threshold factor h_i per point from a
 * lognormal random field of mean 1 and standard deviation `spread`,
 *   h = exp(σ g − σ²/2),  σ² = ln(1 + spread²),
 * g a stationary Gaussian field of unit variance and covariance exp(−r²/(2 ℓ²)), ℓ = corr,
 * by the spectral method: g(x) = sqrt(2/M) Σ_m cos(κ_m·x + φ_m) over M = 256 modes, κ_m drawn
 * from N(0, I/ℓ²) and φ_m from U(0, 2π) by a generator seeded with `seed` alone.  g is a
 * function of the position, so the field is the same at any thread count, in any point order
 * and after a restart.  A bond i–j breaks at s_cr (h_i + h_j)/2 (solid.h).  The field is
 * a model choice (MODEL.md "Heterogeneity"): the scene gives its spread, length and seed.
 * @param[out] h  n factors
 * @return 0
 */
int pp_breakage_field(const pp_points *p, double spread, double corr, int seed, double *h);

/** The scene's critical stretch, or the one of its fracture energy (MODEL.md; dim 2 or 3). */
double pp_breakage_critical_stretch(const pp_scene *s, int dim);

/**
 * A breakage record for the bonds of `b`, broken at stretch `s_cr` (`total`: the total
 * stretch measure of solid.h, else kinematic).
 * @return 0 or PP_ERR_NOMEM
 */
int pp_breakage_create(const pp_bonds *b, double s_cr, int total, pp_breakage **out);

/** Free; accepts NULL and nulls *bk. */
void pp_breakage_destroy(pp_breakage **bk);

/** Start a step: forget the bonds recorded so far (they stay broken). */
void pp_breakage_begin(pp_breakage *bk);

/**
 * Break every intact breakable bond of `solid` at or above the critical stretch under the
 * displacements u, and record it.
 * @return the directed bonds broken (even), or -1 when out of memory (nothing lost: the
 *         bonds broken before are recorded)
 */
int64_t pp_breakage_break(pp_breakage *bk, pp_solid *solid, const double *u);

/**
 * Mend the bonds recorded since pp_breakage_begin (the step is cut).
 * @return how many directed bonds were mended
 */
int64_t pp_breakage_undo(pp_breakage *bk, pp_solid *solid);

/**
 * The points whose tangent rows the last `last` recorded bonds change: the two ends of each
 * and their neighbours, each once, in the order the bonds were broken.
 * @param[out] pts  room for every point of the model
 * @return the number of points written
 */
int64_t pp_breakage_rows(pp_breakage *bk, int64_t last, pp_idx *pts);

#ifdef __cplusplus
}
#endif
#endif
