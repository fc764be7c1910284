/*
 * pp_units.h — dimension names and the dimensions the schema uses (pp_units.c;
 * pp_units_parse itself is public, in periporo/scene.h).
 *
 * Private to src/scene/ (src/README.md: the order of its files).
 */
#ifndef PERIPORO_UNITS_INTERNAL_H
#define PERIPORO_UNITS_INTERNAL_H

#include <stddef.h>

#include "periporo/scene.h"

/** "a pressure", "a length", "dimensionless", ... (buf for unnamed dimensions). */
const char *pp_units_dim_phrase(pp_dim d, char *buf, size_t len);
/** "pressure", "length", ... or the SI unit for unnamed dimensions. */
const char *pp_units_dim_name(pp_dim d, char *buf, size_t len);
/** The SI unit symbol of a dimension ("Pa", "m/s", "" for dimensionless), written to buf. */
const char *pp_units_si_symbol(pp_dim d, char *buf, size_t len);
/** An example value with a customary unit ("2 mm", "100 kPa", "0.5"). */
const char *pp_units_example(pp_dim d);

/* The dimensions used by the schema. */
#define PP_DIM_NONE ((pp_dim){0, 0, 0, 0})
#define PP_DIM_LENGTH ((pp_dim){0, 1, 0, 0})
#define PP_DIM_TIME ((pp_dim){0, 0, 1, 0})
#define PP_DIM_TEMPERATURE ((pp_dim){0, 0, 0, 1})
#define PP_DIM_PRESSURE ((pp_dim){1, -1, -2, 0})
#define PP_DIM_VELOCITY ((pp_dim){0, 1, -1, 0})
#define PP_DIM_DENSITY ((pp_dim){1, -3, 0, 0})
#define PP_DIM_ENERGY_AREA ((pp_dim){1, 0, -2, 0})
#define PP_DIM_VISCOSITY ((pp_dim){1, -1, -1, 0})

#endif
