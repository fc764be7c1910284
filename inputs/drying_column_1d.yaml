# 1D drying of an unsaturated column (verification of the flow stage): a 12 mm column of
# rigid soil dried from its top face, impermeable base and sides.  2D strip one horizon
# wide (lateral sides impermeable, so the flow is one-dimensional).
# Suction profiles are compared in the tests with a fine local finite-volume solution.
name: drying_column_1d
dimension: 2
physics: {mechanics: false, flow: true, fracture: false}
geometry:
  boxes:
    column: {min: [0 mm, 0 mm], max: [4 mm, 12 mm]}
discretization: {spacing: 0.5 mm}
material:
  porosity: 0.25
  water_density: 1000 kg/m^3
  hydraulic_conductivity: 1e-7 m/s
  retention: {n: 1.25, air_entry: 100 kPa}
initial: {suction: 100 kPa}
boundary:
  top:
    of: column
    face: y+
    evaporation: {flux: 1e-7 m/s, suction_limit: 10 MPa}
time: {end: 1 hr, step: 10 s}
output:
  times: [10 min, 30 min, 1 hr]
probes:
  axis: {line: {from: [2 mm, 0.25 mm], to: [2 mm, 11.75 mm], points: 24}}
