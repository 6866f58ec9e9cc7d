# yaml-language-server: $schema=../schemas/run_spec.schema.json
# The Taylor bar of taylor_bar_rz.yaml in 3D at the same spacing (8 particles per radius,
# 33696 particles): the reference for the axisymmetric run. Measured on 2 cores with the
# two bars' groups welded (no coupling block; across the symmetry plane no pair went
# into tension in the axisymmetric run, where factor 0 and welded give the same): 100 us
# in about 7 minutes (AMD EPYC), stable, energy to 2.1e-5, final length 2.18 cm, foot's
# contact face 0.68 cm and outline 0.71 cm (sphstudy.verify.taylor). The foot is not
# resolved here: at 12 per radius (spacing 0.02667, 27 minutes) it is 0.72 and 0.77 cm.
title: Taylor bar, copper at 227 m/s, 3D
units: cgs
dimension: 3
materials:
  eos:
    cu: {model: linear_us_up, c0: 3.815e+5, s: 0.0, gamma0: 0.0, solid_density: 8.93, pmin: -1.0e+12}
  strength:
    cu: {model: elastic_perfectly_plastic, shear_modulus: 4.33e+11, yield: 4.0e+9}
regions:
  bar:
    shape: {type: cylinder, radius: 0.32, length: 3.24}
    transforms: [{translate: [0, 1.62, 0]}]
    density: 8.93
    velocity: [0.0, -2.27e+4, 0.0]
    eos: cu
    strength: cu
  mirror:
    shape: {type: cylinder, radius: 0.32, length: 3.24}
    transforms: [{translate: [0, -1.62, 0]}]
    density: 8.93
    velocity: [0.0, 2.27e+4, 0.0]
    eos: cu
    strength: cu
groups: {bar: [bar], mirror: [mirror]}
particles: {spacing: 0.04}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 1.0e-4}
output:
  history: {interval: 1.0e-6}
  snapshots: {interval: 1.0e-5, variables: [pressure, stressd, sqrt_J2, eps_equiv]}
