srcs += files('pp_solid.c', 'pp_solid_tangent.c', 'pp_surface.c', 'pp_fluid.c', 'pp_breakage.c')
