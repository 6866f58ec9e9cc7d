# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 1D planar impact, hydrodynamic: Al 6061-T6 flyer at 1 km/s onto Al 6061-T6.
# Exact answer: the impedance match of docs/model.md section 10 (tests/test_planar.py).
title: planar impact Al on Al, 1 km/s, hydro
units: cgs
dimension: 1
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
regions:
  flyer:
    shape: {type: box, lower: [-2.0], upper: [0.0]}
    density: 2.703
    velocity: [1.0e+5]
    eos: al
  target:
    shape: {type: box, lower: [0.0], upper: [2.5]}
    density: 2.703
    eos: al
particles: {spacing: 0.005}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 3.0e-6}
output:
  history: {interval: 1.0e-8}
  snapshots: {interval: 5.0e-7, variables: [pressure, density]}
verification: {reference: planar_impact, flyer: flyer, target: target}
