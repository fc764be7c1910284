# Linearly restrained desiccation bar — the paper's 3D example ("Linearly restrained soil
# bar"): a clay bar dried from its top face in a 300 x 30 x 12 mm mould whose floor holds it.
#
# Points: 150 x 15 x 6 = 13,500 soil points at 2 mm, on 4 layers of fixed, impermeable
# points under the floor (150 x 15 x 4 = 9,000) that model the base restraint through
# their bonds: 22,500 points in all, the paper's count (MODEL.md, "What the paper leaves open").
#
# Values the paper gives: rho_s, K, mu, phi, k_w, n, s_a, the initial suction and S_r,
# p'_0 = -73 kPa, 6 h at dt = 1 s.  Values it leaves open, our choices:
#  - m = 0.45403 (not 1 - 1/n = 0.2): keeps the paper's S_r(100 kPa) = 0.73 with its n and s_a;
#  - critical stretch, evaporation flux and suction limit: provisional values, to be
#    calibrated against the paper's crack pattern (the paper-scenes work documents them).
name: desiccation_bar_3d
dimension: 3

physics:
  mechanics: true
  flow: true
  fracture: true

geometry:
  boxes:
    soil:        {min: [0 mm, 0 mm, 0 mm],  max: [300 mm, 30 mm, 12 mm]}
    mould_floor: {min: [0 mm, 0 mm, -8 mm], max: [300 mm, 30 mm, 0 mm], porous: false}

discretization:
  spacing: 2 mm
  horizon_ratio: 3.05

material:
  density: 2000 kg/m^3
  bulk_modulus: 2.2e3 kPa
  shear_modulus: 1.67e3 kPa
  porosity: 0.25
  water_density: 1000 kg/m^3
  hydraulic_conductivity: 1e-7 m/s
  retention:
    n: 1.25
    m: 0.45403
    air_entry: 100 kPa
  fracture:
    critical_stretch: 0.01
    stretch: total

initial:
  suction: 100 kPa
  effective_stress: -73 kPa

boundary:
  base:
    of: mould_floor
    displacement: [0 mm, 0 mm, 0 mm]
  top:
    of: soil
    face: z+
    evaporation:
      flux: 5e-8 m/s
      suction_limit: 10 MPa

time:
  end: 6 hr
  step: 1 s

output:
  times: [1 hr, 2 hr, 3.5 hr, 5.5 hr, 6 hr]
