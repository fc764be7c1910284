srcs += files('pp_output.c', 'pp_picture.c')
