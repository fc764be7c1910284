# Oblique (wing) crack — the paper's 2D example ("Oblique crack propagation"): a square
# plane-strain specimen with a centred pre-crack, pulled apart at two opposite corners.
#
# Points: 141 x 141 = 19,881 at 1 mm (the paper's "20,000").  Values the paper gives:
# rho_s, K, mu, phi, rho_w, k_w, n, s_a, s_0 = 50 kPa, p'_0 = -50 kPa, 10 nm/s, 3000 s at
# dt = 0.5 s, impermeable boundaries.  Our choices where it is silent:
#  - pre-crack: 30 mm at 45 degrees to the loading diagonal (so along x), 0.1 mm off the
#    centre (70.6 mm) in both directions, so that no lattice point lies on it at any of the
#    spacings 0.25, 0.5, 1, 2, 3 mm;
#  - loading regions: 10 x 10 mm corner squares, moved apart along the diagonal;
#  - the lattice jittered by up to 0.1 mm per axis (0.1 spacing at 1 mm, 0.05 at 2 mm;
#    discretization.jitter).  On the exact square lattice the crack leaves the tips along
#    the pre-crack's line, which is a lattice axis, and crosses in a shallow S (4-5 degrees
#    off it, 1 mm); with the jitter it turns towards the diagonal opposite to the loading
#    one, as the paper observes (README, Scenes).  `--set discretization.jitter=0` gives the
#    exact lattice (and below 0.4 mm spacing the jitter must shrink to a quarter of it);
#  - fracture energy 0.80 J/m^2 (the paper gives neither it nor a critical stretch): the
#    critical stretch 8.45e-4 at 1 mm (MODEL.md's 2D relation; s_cr goes as
#    1/sqrt(horizon), so 6.0e-4 at 2 mm).  Calibrated at 1 mm with the water on: the
#    cracking times scale with s_cr (exact lattice: first bonds and snap-back at 931 and
#    1,594 s with s_cr = 5e-4, at 1,210 and 2,072 s with 6.5e-4, t proportional to s_cr to
#    0.1 %).  The exact lattice's 0.717 J/m^2 (s_cr 8e-4) snapped back at 2,454 s on the
#    jittered one, before the paper's second snapshot; 0.80 puts the first broken bonds at
#    the tips before its first snapshot (u = 0.021 mm, t = 2100 s), their growth before the
#    second (0.025 mm) and the snap-back that runs the crack across the specimen before the
#    third (0.027 mm); README says what each snapshot shows;
#  - bonds within 10 mm of the loading regions never break (no crushing of the grips; with
#    smaller grips or zones the corners, not the pre-crack tips, crack first);
#  - the run is the paper's coupled one, and the total stretch breaks bonds (the default
#    with water; MODEL.md).  `--set physics.flow=false` runs the dry solid instead (pore
#    water frozen at its initial state, the kinematic stretch).
name: oblique_crack_2d
dimension: 2

physics:
  mechanics: true
  flow: true
  fracture: true

geometry:
  boxes:
    specimen: {min: [0 mm, 0 mm], max: [141 mm, 141 mm]}
  precracks:
    centre: {from: [55.6 mm, 70.6 mm], to: [85.6 mm, 70.6 mm]}

discretization:
  spacing: 1 mm
  horizon_ratio: 3.05
  jitter: 0.1 mm

material:
  density: 2000 kg/m^3
  bulk_modulus: 70e4 kPa
  shear_modulus: 15e4 kPa
  porosity: 0.33
  water_density: 1000 kg/m^3
  hydraulic_conductivity: 1e-8 m/s
  retention:
    n: 1.785
    air_entry: 500 kPa
  fracture:
    fracture_energy: 0.80 J/m^2

initial:
  suction: 50 kPa
  effective_stress: -50 kPa

boundary:
  load_low:
    box: {min: [0 mm, 0 mm], max: [10 mm, 10 mm]}
    velocity: [-10 nm/s, -10 nm/s]
    unbreakable: 10 mm
  load_high:
    box: {min: [131 mm, 131 mm], max: [141 mm, 141 mm]}
    velocity: [10 nm/s, 10 nm/s]
    unbreakable: 10 mm

time:
  end: 3000 s
  step: 0.5 s

output:
  times: [2100 s, 2500 s, 2700 s, 3000 s]

# probes: just beyond each pre-crack tip (where the crack must start), away from the
# pre-crack's line above and below the centre, and just outside the lower grip's
# unbreakable zone (where a too coarse lattice cracks first instead of the tips)
probes:
  tip_left: {point: [52 mm, 70.6 mm]}
  tip_right: {point: [89 mm, 70.6 mm]}
  above: {point: [70.6 mm, 115 mm]}
  below: {point: [70.6 mm, 26 mm]}
  grip_low: {point: [23 mm, 23 mm]}
