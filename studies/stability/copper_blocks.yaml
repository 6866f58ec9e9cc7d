# yaml-language-server: $schema=../../schemas/run_spec.schema.json
# Two copper blocks of one group collide head-on at 2 x 200 m/s under a copper cone of
# another group; 2D plane strain, SI, 1200 particles, no failure model, 5 us. The
# collision loads the cone's base in compression, then its release puts the cone-block
# interface in tension: the geometry of issue 12 where disconnect factors above 1
# (negative pair weights) ran away while every weight multiplied every pair term.
title: copper blocks colliding under a copper cone (two groups)
units: si
dimension: 2
materials:
  eos:
    cu: {model: linear_us_up, c0: 3940.0, s: 1.49, gamma0: 2.0, solid_density: 8930.0, pmin: -1.0e+10}
  strength:
    cu: {model: elastic_perfectly_plastic, shear_modulus: 4.5e+10, yield: 1.2e+8}
regions:
  left:
    shape: {type: box, lower: [-0.02, -0.01], upper: [0.0, 0.0]}
    density: 8930.0
    velocity: [200.0, 0.0]
    eos: cu
    strength: cu
  right:
    shape: {type: box, lower: [0.0, -0.01], upper: [0.02, 0.0]}
    density: 8930.0
    velocity: [-200.0, 0.0]
    eos: cu
    strength: cu
  cone:
    shape: {type: cone, radius: 0.015, length: 0.015}
    transforms: [{translate: [0.0, 0.0075]}]
    density: 8930.0
    eos: cu
    strength: cu
groups: {blocks: [left, right], cone: [cone]}
coupling: {mode: partial, factor: 0.5}
particles: {nparticles: 1200}
control: {max_time: 5.0e-6}
output:
  history: {interval: 0}
