# t505 (tests/t505-drying-restraint.c): the square of t505-free-2d.yaml, restrained.
# Same body, material, drying and critical stretch; instead of the symmetry lines, the
# outer 7 layers of points on every side (7 mm > 2 delta = 6.1 mm) are held at u = 0, and
# the 17 x 17 core is free.  Uniform drying then leaves the core where it is (every core
# point and each of its neighbours has a full family with the same q, so u = 0 is the
# solution), every bond's kinematic stretch stays 0 and its total stretch is
# Delta/(d kappa) = 3.215e-3 > s_cr = 1.92e-3.
name: t505_restrained_2d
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
  left: {of: body, face: x-, layers: 7, displacement: [0 m, 0 m]}
  right: {of: body, face: x+, layers: 7, displacement: [0 m, 0 m]}
  bottom: {of: body, face: y-, layers: 7, displacement: [0 m, 0 m]}
  top: {of: body, face: y+, layers: 7, displacement: [0 m, 0 m]}
time: {end: 1 s, step: 1 s}
output: {pictures: false}
probes:
  row: {line: {from: [0.5 mm, 15.5 mm], to: [30.5 mm, 15.5 mm], points: 31}}
  col: {line: {from: [15.5 mm, 0.5 mm], to: [15.5 mm, 30.5 mm], points: 31}}
