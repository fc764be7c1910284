srcs += files('pp_error.c')
