# t505 (tests/t505-drying-restraint.c): a free 2D square (plane strain) dried uniformly.
# 31 x 31 points at 1 mm (odd counts: a lattice column and row lie on the centre lines).
# Drying: the pore pressure is prescribed at every point (region `dry` selects the whole
# body), so the suction is exactly uniform: 10 kPa initially (p'_0 = -S_r(s_0) s_0), 100 kPa
# from t = 0 on.  The test also swaps it for a uniform sink (`flux` without a face acts on
# every point of the region: r_i = flux * spacing^(d-1) / V_i = flux / spacing).
# Free: only the symmetry lines are held, u_x = 0 on the column x = 15.5 mm and u_y = 0 on
# the row y = 15.5 mm.  A homogeneous shrinkage about the centre satisfies both, so they
# remove the rigid motions (2 translations, the rotation) and restrain nothing; periporo
# refuses a body without any displacement condition.
# Critical stretch 1.92e-3: below the restrained total stretch Delta/(d kappa) = 3.215e-3
# (Delta = S_r(100 kPa) 100 kPa - S_r(10 kPa) 10 kPa = 77.16 kPa, kappa = K + mu/3 = 12 MPa)
# and far above the free body's total stretch (0 up to round-off).
name: t505_free_2d
dimension: 2
physics: {mechanics: true, flow: true, fracture: true}
geometry:
  boxes:
    body: {min: [0 mm, 0 mm], max: [31 mm, 31 mm]}
discretization: {spacing: 1 mm}
material:
  bulk_modulus: 10 MPa
  shear_modulus: 6 MPa
  porosity: 0.4
  hydraulic_conductivity: 1e-7 m/s
  retention: {n: 1.25, air_entry: 100 kPa}
  fracture: {critical_stretch: 1.92e-3, stretch: total}
initial: {suction: 10 kPa}
boundary:
  dry: {of: body, pressure: -100 kPa}
  symx: {box: {min: [15.5 mm, 0 mm], max: [15.5 mm, 31 mm]}, displacement: [0 m, null]}
  symy: {box: {min: [0 mm, 15.5 mm], max: [31 mm, 15.5 mm]}, displacement: [null, 0 m]}
time: {end: 1 s, step: 1 s}
output: {pictures: false}
probes:
  row: {line: {from: [0.5 mm, 15.5 mm], to: [30.5 mm, 15.5 mm], points: 31}}
  col: {line: {from: [15.5 mm, 0.5 mm], to: [15.5 mm, 30.5 mm], points: 31}}
