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
#  - the bonds of the mould floor's points never break: "the base of the mold is fixed", so
#    the soil stays stuck to it (with breakable floor bonds the soil tears off the floor
#    first, from 1,958 s at 4 mm, and the bar cracks from its base);
#  - evaporation flux 3e-7 m/s: the bar's 2.2 mm of water would last 2 h at that rate.  It is
#    the slowest of those tried (5e-8, 3e-7, 1e-6, 1e-5) that dries the top faster than water
#    can follow from below (k_r = 0.06 at S_r = 0.73, falling to 3e-4 at 1 MPa), so the
#    bar cracks from its top, first at 2,660-2,770 s (4 mm).  At 5e-8 m/s the 12 mm dry
#    uniformly (suction equal to 1-3 % across the layers) and restraint alone decides where;
#    at 1e-5 m/s the top layer reaches the suction limit in 40 s;
#  - suction limit 10 MPa (S_r = 0.07): evaporation stops where the surface is that dry;
#  - critical stretch 0.01, not calibrated further (the paper gives no value and no time of
#    first cracking; the crack pattern over 6 h is in README).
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
    unbreakable: 0.1 mm   # the bonds of the floor's points: the mould holds the soil
  top:
    of: soil
    face: z+
    evaporation:
      flux: 3e-7 m/s
      suction_limit: 10 MPa

time:
  end: 6 hr
  step: 1 s

output:
  times: [1 hr, 2 hr, 3.5 hr, 5.5 hr, 6 hr]

# line probes along the bar (75 samples, every 4 mm): the top layer at the outer (y = 0)
# face and on the long axis, and the lowest soil layer on the axis
probes:
  top_edge: {line: {from: [2 mm, 0 mm, 12 mm], to: [298 mm, 0 mm, 12 mm], points: 75}}
  top_axis: {line: {from: [2 mm, 15 mm, 12 mm], to: [298 mm, 15 mm, 12 mm], points: 75}}
  bottom_axis: {line: {from: [2 mm, 15 mm, 0.5 mm], to: [298 mm, 15 mm, 0.5 mm], points: 75}}
