# Mandel's problem (verification of the coupled step and of the rigid plate): a saturated
# specimen 0.1 m wide between two rigid, frictionless plates that carry a mean vertical stress
# of 10 kPa applied suddenly at t = 0; lateral edges drained (p = 0), plates impermeable;
# plane strain.  The solution does not depend on y (frictionless plates: the vertical strain is
# uniform), so the height only has to keep the read-out row clear of the lattice's surface skin
# under the plates, whose pressure diffuses in y: the model is the half above the mid-plane
# (held there in y: a fixed frictionless plate), 31 rows of 2.5 mm, the middle row (y =
# 38.75 mm) 15 rows, 5 horizons, from the plate and from the base (with 15 rows the skin's
# pressure reaches the middle within a second and the centre shows no rise).  The full width is
# kept (no symmetry cut at x = 0): the centre, where the pressure is read, is then interior to
# the lattice instead of in the free-surface skin of a cut; one point by the centre is held in
# x against rigid sliding (it carries no force).
# The plate is `rigid: [~, true]` (its points share one vertical displacement: a penalty tie in
# the Newton solver, newton.h) with the load as its traction: a force-controlled rigid plate,
# 1000 N/m over the 0.1 m width.
# Analytic (incompressible constituents, stiff water: B = 1, ν_u = 1/2; tests/t507 derives it):
#   p(x, t) = 2 p0 Σ sin α_n / (α_n − sin α_n cos α_n) (cos(α_n x/a) − cos α_n) exp(−α_n² c t/a²)
#   tan α_n = (1 − ν)/(ν_u − ν) α_n,  p0 = σ0/2 = 5 kPa,  c = k_w (K + 4μ/3)/(ρ_w g) = 4.51e-5 m²/s,
#   a = 50 mm (a²/c = 55.4 s), ν = (3K − 2μ)/(2(3K + μ)) = 0.197.  The centre pressure rises above
#   p0 early on (Mandel–Cryer: 5.51 kPa near t = 4 s) and then decays.
# Default coupling at 0.5 s (this file) and 5 s: the centre within 6 % and 8 % of p0 of the
# series (the lattice's bound), peak 5.40 kPa at 3 s.  At 0.05 s the default is 0.2 p0 low (its
# one-pass rule; tests/t507 reports it); `paper` needs steps of ~5 ms.
name: mandel_2d
dimension: 2
physics: {mechanics: true, flow: true, fracture: false}
geometry:
  boxes:
    specimen: {min: [-50 mm, 0 mm], max: [50 mm, 77.5 mm]}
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
  base: {of: specimen, face: y-, displacement: [~, 0 mm]}
  pin: {box: {min: [-2 mm, 0 mm], max: [-0.5 mm, 2 mm]}, displacement: [0 mm, ~]}
  plate: {of: specimen, face: y+, traction: [0 Pa, -10 kPa], rigid: [~, true]}
  left: {of: specimen, face: x-, pressure: 0 Pa}
  right: {of: specimen, face: x+, pressure: 0 Pa}
time: {end: 90 s, step: 0.5 s}
output:
  times: [0.5 s, 1 s, 2 s, 3 s, 5 s, 10 s, 15 s, 20 s, 30 s, 45 s, 60 s, 90 s]
probes:
  centre: {point: [1.25 mm, 38.75 mm]}
  midline: {line: {from: [1.25 mm, 38.75 mm], to: [48.75 mm, 38.75 mm], points: 20}}
  plate: {line: {from: [-48.75 mm, 76.25 mm], to: [48.75 mm, 76.25 mm], points: 40}}
