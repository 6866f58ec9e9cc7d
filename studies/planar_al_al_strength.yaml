# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 1D planar impact with strength: Al 6061-T6 flyer at 1 km/s onto Al 6061-T6.
# Exact answers: elastic precursor speed c_L and HEL (docs/model.md section 10; tests/test_planar.py).
title: planar impact Al on Al, 1 km/s, elastic-perfectly-plastic
units: cgs
dimension: 1
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.76e+11, yield: 2.9e+9}
regions:
  flyer:
    shape: {type: box, lower: [-3.0], upper: [0.0]}
    density: 2.703
    velocity: [1.0e+5]
    eos: al
    strength: al_6061_t6
  target:
    shape: {type: box, lower: [0.0], upper: [2.5]}
    density: 2.703
    eos: al
    strength: al_6061_t6
particles: {spacing: 0.005}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 3.5e-6}
output:
  history: {interval: 1.0e-8}
  snapshots: {interval: 5.0e-7, variables: [pressure, density, stressd, sqrt_J2]}
verification: {reference: planar_impact, flyer: flyer, target: target}
