srcs += files('pp_points.c', 'pp_cells.c', 'pp_bonds.c', 'pp_model.c')
