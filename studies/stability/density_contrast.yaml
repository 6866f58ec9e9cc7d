# yaml-language-server: $schema=../../schemas/run_spec.schema.json
# Large density contrast: a gold flyer (19.3 g/cm^3) at 300 m/s into a foam-like solid of
# 0.1 g/cm^3 (c0 = 200 m/s, s = 1.1): a factor 193 in density and in particle mass
# across the interface, the regime where SPH interfaces ring and particles interpenetrate.
title: gold flyer into 0.1 g/cm3 foam at 300 m/s (density contrast 193)
units: cgs
dimension: 1
materials:
  eos:
    gold: {model: linear_us_up, c0: 3.08e+5, s: 1.56, gamma0: 2.97, solid_density: 19.3}
    foam: {model: linear_us_up, c0: 2.0e+4, s: 1.1, gamma0: 1.0, solid_density: 0.1}
regions:
  flyer:
    shape: {type: box, lower: [-1.0], upper: [0.0]}
    density: 19.3
    velocity: [3.0e+4]
    eos: gold
  target:
    shape: {type: box, lower: [0.0], upper: [3.0]}
    density: 0.1
    eos: foam
particles: {spacing: 0.005}
control: {max_time: 2.0e-5}
output:
  history: {interval: 1.0e-7}
verification: {reference: planar_impact, flyer: flyer, target: target}
