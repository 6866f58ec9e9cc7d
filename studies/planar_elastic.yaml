# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 1D planar impact below yield: strength without plasticity. A linear-elastic Al-like
# solid (s = 0, Grueneisen 0, G of Al 6061-T6, never yields) struck at 20 m/s by a flyer
# of the same material: one elastic wave at c_L = sqrt((K + 4G/3)/rho0) carrying u = V/2.
# Exact reference: the jump conditions (sphstudy.verify.exact.planar_impact).
title: planar impact, linear elastic solid, 20 m/s
units: cgs
dimension: 1
materials:
  eos:
    solid: {model: linear_us_up, c0: 5.24e+5, s: 0.0, gamma0: 0.0, solid_density: 2.703}
  strength:
    elastic: {model: elastic, shear_modulus: 2.76e+11}
regions:
  flyer:
    shape: {type: box, lower: [-3.0], upper: [0.0]}
    density: 2.703
    velocity: [2.0e+3]
    eos: solid
    strength: elastic
  target:
    shape: {type: box, lower: [0.0], upper: [2.5]}
    density: 2.703
    eos: solid
    strength: elastic
particles: {spacing: 0.005}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 3.5e-6}
output:
  history: {interval: 1.0e-8}
  snapshots: {variables: [pressure, stressd]}
verification: {reference: planar_impact, flyer: flyer, target: target}
