# Terzaghi's consolidation (verification of the coupled step): a saturated column 0.1 m tall,
# laterally confined (every point's horizontal displacement held: oedometric), base fixed and
# impermeable, top drained (p = 0) and loaded suddenly at t = 0 by 10 kPa of compression.
# Analytic: p(z, t) = Σ 2 p0 / M sin(M z' / h) exp(−M² c_v t / h²), M = π (2m + 1) / 2, z' the
# depth below the drained top, c_v = k_w (K + 4μ/3) / (ρ_w g), p0 = 10 kPa (incompressible
# grains, water stiff enough to be irrelevant).  c_v = 4.5e-5 m²/s: T = 1 at 222 s.
# The strip is 40 mm wide (16 points, 5 horizons) and read along its middle: a strip one
# horizon wide is all surface skin and takes only ~8 of the 10 kPa at loading.
# Default coupling (fixed_stress with its extra passes): stable and accurate at every step;
# tests/t506 sweeps the step and runs `solver.coupling: paper` beside it.
name: terzaghi_1d
dimension: 2
physics: {mechanics: true, flow: true, fracture: false}
geometry:
  boxes:
    column: {min: [0 mm, 0 mm], max: [40 mm, 100 mm]}
discretization: {spacing: 2.5 mm}
material:
  density: 2000 kg/m^3
  bulk_modulus: 2.2e6 Pa
  shear_modulus: 1.67e6 Pa
  porosity: 0.3
  water_density: 1000 kg/m^3
  water_bulk_modulus: 2.2e9 Pa
  hydraulic_conductivity: 1e-7 m/s
  retention: {n: 2, air_entry: 1 GPa}   # stays saturated: S_r = 1 over every pressure reached
initial: {suction: 0 Pa, effective_stress: 0 Pa}
boundary:
  confined: {of: column, displacement: [0 mm, ~]}
  base: {of: column, face: y-, displacement: [~, 0 mm]}
  load: {of: column, face: y+, traction: [0 Pa, -10 kPa]}
  drained: {of: column, face: y+, pressure: 0 Pa}
time: {end: 222 s, step: 1 s}
output:
  times: [22.2 s, 111 s, 222 s]
probes:
  axis: {line: {from: [18.75 mm, 1.25 mm], to: [18.75 mm, 98.75 mm], points: 40}}
