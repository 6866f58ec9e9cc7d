# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 1D planar impact with strength: Al 6061-T6 flyer at 1 km/s onto Armco iron (LASL Us-Up
# fit above the phase transition; G 81.8 GPa, Y 0.35 GPa), both elastic-perfectly-plastic.
# Exact reference: the jump conditions on each side, an elastic precursor and a plastic
# shock into each (sphstudy.verify.exact.planar_impact: u = 0.3346 km/s, 11.195 GPa).
title: planar impact Al on Fe, 1 km/s, elastic-perfectly-plastic
units: cgs
dimension: 1
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
    fe: {model: linear_us_up, c0: 3.574e+5, s: 1.92, gamma0: 1.8, solid_density: 7.85}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.76e+11, yield: 2.9e+9}
    fe_armco: {model: elastic_perfectly_plastic, shear_modulus: 8.18e+11, yield: 3.5e+9}
regions:
  flyer:
    shape: {type: box, lower: [-3.0], upper: [0.0]}
    density: 2.703
    velocity: [1.0e+5]
    eos: al
    strength: al_6061_t6
  target:
    shape: {type: box, lower: [0.0], upper: [2.5]}
    density: 7.85
    eos: fe
    strength: fe_armco
particles: {spacing: 0.005}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 3.0e-6}
output:
  history: {interval: 1.0e-8}
  snapshots: {interval: 5.0e-7, variables: [pressure, density, stressd, sqrt_J2]}
verification: {reference: planar_impact, flyer: flyer, target: target}
