/*
 * periporo/state.h — a module's run state as named byte ranges, for checkpoints.
 *
 * A module that carries state from step to step lists it as parts (name, address, size);
 * the stepper gathers the parts of every module and hands them to the checkpoint writer
 * (output.h), and on a restart the reader copies each part back by name.  Only the state
 * of accepted steps is listed: scratch and what is rebuilt from the scene is not.
 */
#ifndef PERIPORO_STATE_H
#define PERIPORO_STATE_H

#include <stddef.h>

typedef struct {
  const char *name; /**< unique within a checkpoint, at most 31 characters */
  void *data;
  size_t bytes;
} pp_state_part;

#define PP_STATE_MAX_PARTS 64

#endif
