# yaml-language-server: $schema=../../schemas/run_spec.schema.json
# Colliding rubber rings (Gray, Monaghan & Swift 2001; PySPH's solid_mech/rings.py): two
# elastic rings, inner radius 3 cm, outer 4 cm, E = 1e7 Pa, nu = 0.3975, rho0 = 1 kg/m^3,
# meeting at 0.059 c0 each. Bulk modulus K = E / (3 (1 - 2 nu)) gives c0 = sqrt(K / rho0);
# G = E / (2 (1 + nu)). The rings bounce off elastically with artificial stress
# (epsilon 0.3, n 4); without it the tensile instability breaks them up.
title: colliding rubber rings with artificial stress
units: si
dimension: 2
materials:
  eos:
    rubber: {model: linear_us_up, c0: 4032.25, s: 0.0, gamma0: 0.0, solid_density: 1.0, pmin: -1.0e+12}
  strength:
    rubber: {model: elastic, shear_modulus: 3.57782e+6}
regions:
  left:
    shape: {type: ring, inner_radius: 0.03, outer_radius: 0.04}
    transforms: [{translate: [-0.041, 0.0]}]
    density: 1.0
    velocity: [237.9, 0.0]
    eos: rubber
    strength: rubber
  right:
    shape: {type: ring, inner_radius: 0.03, outer_radius: 0.04}
    transforms: [{translate: [0.041, 0.0]}]
    density: 1.0
    velocity: [-237.9, 0.0]
    eos: rubber
    strength: rubber
particles: {spacing: 0.001}
smoothing: {h_inp: 1.5, h_vary: false}
artificial_stress: {epsilon: 0.3, n: 4}
control: {max_time: 1.5e-4}
output:
  history: {interval: 1.0e-6}
  snapshots: {interval: 1.0e-5, variables: [pressure, sqrt_J2]}
