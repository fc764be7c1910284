# t507: a rigid region whose points fall into two pieces (two columns 20 mm apart, more than
# two horizons): the tie cannot hold them together, so the run refuses the scene.
name: t507-split-plate
dimension: 2
physics: {mechanics: true, flow: false, fracture: false}
geometry:
  boxes:
    left: {min: [0 mm, 0 mm], max: [20 mm, 20 mm]}
    right: {min: [40 mm, 0 mm], max: [60 mm, 20 mm]}
discretization: {spacing: 2.5 mm}
material: {bulk_modulus: 2.2e6 Pa, shear_modulus: 1.67e6 Pa}
boundary:
  base: {box: {min: [0 mm, 0 mm], max: [60 mm, 2 mm]}, displacement: [0 mm, 0 mm]}
  plate: {box: {min: [0 mm, 18 mm], max: [60 mm, 20 mm]}, face: y+, traction: [0 Pa, -10 kPa], rigid: [~, true]}
time: {end: 1 s, step: 1 s}
