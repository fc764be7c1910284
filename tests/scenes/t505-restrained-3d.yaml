# t505 (tests/t505-drying-restraint.c): the cube of t505-free-3d.yaml, fully restrained:
# every point is held at u = 0 (the cube is too small for a free core at 2 delta from a
# held skin).  Every bond's total stretch is Delta/(d K) = 2.572e-3 > s_cr = 1.92e-3.
name: t505_restrained_3d
dimension: 3
physics: {mechanics: true, flow: true, fracture: true}
geometry:
  boxes:
    body: {min: [0 mm, 0 mm, 0 mm], max: [11 mm, 11 mm, 11 mm]}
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
  held: {of: body, displacement: [0 m, 0 m, 0 m]}
time: {end: 1 s, step: 1 s}
output: {pictures: false}
probes:
  xline: {line: {from: [0.5 mm, 5.5 mm, 5.5 mm], to: [10.5 mm, 5.5 mm, 5.5 mm], points: 11}}
