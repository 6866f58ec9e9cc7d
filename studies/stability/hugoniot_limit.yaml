# yaml-language-server: $schema=../../schemas/run_spec.schema.json
# Compression driven toward the Hugoniot singularity s eta = 1 (docs/model.md section 3): an Al
# slab struck from both sides at 100 km/s. Each shock alone compresses to eta = u/Us = 0.66
# (s eta = 0.93); where the two meet at the centre the exact doubly shocked state has
# s eta = 0.990, at the guard, and the overshoot of the collision goes beyond it, so the
# solver must hold eta below the singularity and count it, and the stability check must
# report it instead of producing NaN. (At 12 km/s, this case's speed under the earlier
# thermal term Gamma rho (e - e_H), the usual rho0 Gamma (e - e_H) stiffens the double
# shock to s eta = 0.83: far from the guard.)
title: Al slab struck from both sides at 100 km/s (double shock toward s eta = 1)
units: cgs
dimension: 1
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
regions:
  left:
    shape: {type: box, lower: [-1.0], upper: [0.0]}
    density: 2.703
    velocity: [1.0e+7]
    eos: al
  slab:
    shape: {type: box, lower: [0.0], upper: [1.0]}
    density: 2.703
    eos: al
  right:
    shape: {type: box, lower: [1.0], upper: [2.0]}
    density: 2.703
    velocity: [-1.0e+7]
    eos: al
particles: {spacing: 0.005}
control: {max_time: 1.0e-7}
output:
  history: {interval: 1.0e-8}
