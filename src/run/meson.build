srcs += files('pp_flowstep.c', 'pp_stepper.c')
