name: flow3d
dimension: 3
geometry:
  boxes:
    soil: {min: [0, 0, 0], max: [10 mm, 10 mm, 10 mm]}
  precracks:
    c: {origin: [5 mm, 0, 0], edge1: [0, 10 mm, 0], edge2: [0, 0, 5 mm]}
discretization: {spacing: 1 mm, partial_volume: linear}
material:
  bulk_modulus: 1 GPa
  shear_modulus: 0.5 GPa
  porosity: 0.4
  hydraulic_conductivity: 1e-8 m/s
  retention: {n: 1.5, air_entry: 10 kPa, residual_saturation: 0.1, max_saturation: 0.95}
  fracture: {critical_stretch: 0.01, stretch: total}
initial: {suction: 5 kPa}
boundary:
  wet:
    of: soil
    face: x-
    layers: 2
    pressure: -1 kPa
  dry:
    of: soil
    face: x+
    evaporation: {flux: 1e-7 m/s, suction_limit: 1 MPa, temperature: 300 K}
  inflow:
    box: {min: [0, 0, 9 mm], max: [10 mm, 10 mm, 10 mm]}
    flux: 1 nm/s
    traction: [0, 0, -1 kPa]
probes:
  p: {point: [5 mm, 5 mm, 5 mm]}
time: {end: 1 hr, step: 1 min}
solver: {coupling: paper, tolerance: 1e-6, max_iterations: 5, reuse_factor: false}
output: {times: [30 min, 1 hr], directory: out/flow3d, pictures: false}
