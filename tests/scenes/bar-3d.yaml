name: bar
dimension: 3
geometry:
  boxes:
    soil: {min: [0, 0, 0], max: [300 mm, 30 mm, 12 mm]}
    mould: {min: [-2 mm, 0, 0], max: [0, 30 mm, 12 mm], porous: false}
  precracks:
    notch: {origin: [150 mm, 0, 0], edge1: [0, 0, 12 mm], edge2: [0, 5 mm, 0]}
discretization: {spacing: 2 mm, horizon_ratio: 3.015, partial_volume: linear}
material:
  density: 2.65 g/cm^3
  bulk_modulus: 70e4 kPa
  shear_modulus: 300 MPa
  porosity: 40 %
  hydraulic_conductivity: 10 nm/s
  retention: {n: 1.25, m: 0.45403, air_entry: 100 kPa}
  fracture: {fracture_energy: 10 J/m^2, damage_threshold: 0.4}
initial: {suction: 100 kPa}
boundary:
  top:
    of: soil
    face: z+
    evaporation: {flux: 1e-7 m/s, relative_humidity: 50 %}
  ends:
    box: {min: [0, 0, 0], max: [0, 30 mm, 12 mm]}
    displacement: [0, ~, null]
    velocity: [null, 1 mm/s, null]
    unbreakable: 4 mm
time: {end: 6 hr, step: 1 s}
solver: {coupling: iterated, cascade: inside}
output: {times: [1 hr, 6 hr], pictures: false}
probes:
  mid: {point: [150 mm, 15 mm, 6 mm]}
  axis: {line: {from: [0, 15 mm, 6 mm], to: [300 mm, 15 mm, 6 mm], points: 31}}
