/*
 * periporo/index.h — the index type of points, degrees of freedom and matrix rows.
 *
 * Its own header so that the linear algebra (csr, cholesky, newton), which knows nothing of
 * points, shares the type with the geometry without including it.
 */
#ifndef PERIPORO_INDEX_H
#define PERIPORO_INDEX_H

#include <stdint.h>

typedef int32_t pp_idx; /**< point / DOF index (must match CHOLMOD's int flavour) */

#endif
