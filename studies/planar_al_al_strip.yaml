# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 2D plane-strain strip of the Al on Al impact with strength (1 km/s). Near the centre
# line, until lateral release arrives (0.78 us), the state is uniaxial strain: the HEL must be the
# 1D one (tests/test_planar.py). Catches a plane-strain S_zz left out of J2.
title: planar impact Al on Al, 1 km/s, elastic-perfectly-plastic, 2D strip
units: cgs
dimension: 2
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.76e+11, yield: 2.9e+9}
regions:
  flyer:
    shape: {type: box, lower: [-0.4, -0.5], upper: [0.0, 0.5]}
    density: 2.703
    velocity: [1.0e+5, 0.0]
    eos: al
    strength: al_6061_t6
  target:
    shape: {type: box, lower: [0.0, -0.5], upper: [0.6, 0.5]}
    density: 2.703
    eos: al
    strength: al_6061_t6
particles: {spacing: 0.01}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 6.0e-7}
output:
  history: {interval: 1.0e-8}
  snapshots: {interval: 2.0e-7, variables: [pressure, stressd, sqrt_J2]}
verification: {reference: planar_impact, flyer: flyer, target: target}
