name: m
dimension: 2
physics: {flow: false, fracture: false, dynamics: true, gravity: true}
geometry: {boxes: {a: {min: [0, 0], max: [1, 1]}}}
discretization: {spacing: 0.1}
material: {bulk_modulus: 1 GPa, shear_modulus: 1 GPa, density: 2 g/cm^3}
time: {end: 1 ms, step: 1 us}
