srcs += files('pp_solid.c', 'pp_fluid.c', 'pp_breakage.c')
