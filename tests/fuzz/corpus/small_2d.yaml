name: small_2d
dimension: 2
physics: {mechanics: true, flow: false, fracture: true}
geometry:
  boxes:
    specimen: {min: [0 mm, 0 mm], max: [100 mm, 100 mm]}
  precracks:
    centre: {from: [40 mm, 50 mm], to: [60 mm, 50 mm]}
discretization: {spacing: 5 mm, horizon_ratio: 3.05}
material:
  bulk_modulus: 70e4 kPa
  shear_modulus: 15e4 kPa
  fracture: {critical_stretch: 5e-4}
boundary:
  load_low:
    box: {min: [0 mm, 0 mm], max: [10 mm, 10 mm]}
    velocity: [-10 nm/s, -10 nm/s]
  load_high:
    box: {min: [90 mm, 90 mm], max: [100 mm, 100 mm]}
    velocity: [10 nm/s, 10 nm/s]
time: {end: 10 s, step: 1 s}
