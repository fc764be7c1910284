srcs += files('pp_csr.c', 'pp_symv.c', 'pp_cholesky.c', 'pp_cholesky_single.c', 'pp_newton.c')
