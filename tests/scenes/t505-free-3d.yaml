# t505 (tests/t505-drying-restraint.c): a free 3D cube dried uniformly.
# 11 x 11 x 11 points at 1 mm (small: the LPS tangent couples neighbours of neighbours,
# so a 15^3 cube takes ~20 s to factorise).  Drying as in t505-free-2d.yaml (prescribed
# pressure -100 kPa on every point, initial suction 10 kPa).  Free: u_x = 0 on the plane
# x = 5.5 mm, u_y = 0 on y = 5.5 mm, u_z = 0 on z = 5.5 mm (symmetry planes: they remove
# the rigid motions and do not restrain a shrinkage about the centre).
# Critical stretch 1.92e-3 < Delta/(d K) = 77.16 kPa / 30 MPa = 2.572e-3.
name: t505_free_3d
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
  symx: {box: {min: [5.5 mm, 0 mm, 0 mm], max: [5.5 mm, 11 mm, 11 mm]}, displacement: [0 m, null, null]}
  symy: {box: {min: [0 mm, 5.5 mm, 0 mm], max: [11 mm, 5.5 mm, 11 mm]}, displacement: [null, 0 m, null]}
  symz: {box: {min: [0 mm, 0 mm, 5.5 mm], max: [11 mm, 11 mm, 5.5 mm]}, displacement: [null, null, 0 m]}
time: {end: 1 s, step: 1 s}
output: {pictures: false}
probes:
  xline: {line: {from: [0.5 mm, 5.5 mm, 5.5 mm], to: [10.5 mm, 5.5 mm, 5.5 mm], points: 11}}
  yline: {line: {from: [5.5 mm, 0.5 mm, 5.5 mm], to: [5.5 mm, 10.5 mm, 5.5 mm], points: 11}}
  zline: {line: {from: [5.5 mm, 5.5 mm, 0.5 mm], to: [5.5 mm, 5.5 mm, 10.5 mm], points: 11}}
