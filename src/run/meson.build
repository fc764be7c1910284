srcs += files('pp_flowstep.c', 'pp_run_setup.c', 'pp_fragments.c', 'pp_step_control.c',
  'pp_record.c', 'pp_checkpoint.c', 'pp_stepper.c')
