# yaml-language-server: $schema=../schemas/run_spec.schema.json
# The seed scene (studies/seed_scene.yaml) with pmin failure and damage disconnects on, the
# cone partially coupled to the cylinder: the model whose factor studies/weld_calibration.yaml
# fits to an explicit weld (studies/seed_weld.yaml). History every microsecond only.
title: seed scene, cone partially coupled to the cylinder, pmin failure
units: cgs
dimension: 2
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e5, s: 1.55, gamma0: 2.10, gamma1: 0.0, solid_density: 2.7, pmin: -6.0e9}
    fe: {model: linear_us_up, c0: 5.958e5, s: 1.5175, gamma0: 2.035, gamma1: 0.0, solid_density: 7.85, pmin: -10.0e9}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.65e11, yield: 2.75e9}
    fe_armco: {model: elastic_perfectly_plastic, shear_modulus: 8.0e11, yield: 6.0e9}
regions:
  projectile:
    shape: {type: cylinder, radius: 0.1, length: 0.75}
    density: 2.7
    velocity: [0.0, 1.0e5, 0.0]
    eos: al
    strength: al_6061_t6
    transforms: [{rotate: [0, 0, 90]}, {translate: [0, 0.25, 0]}, {translate: [0, 1.5, 0]}, {translate: [1.5, 0, 0]}]
  cylinder:
    shape: {type: cylinder, radius: 1.0, length: 5.0}
    density: 7.85
    eos: fe
    strength: fe_armco
    transforms: [{translate: [0, -2.5, 0]}]
  cone:
    shape: {type: cone, radius: 1.0, length: 3.0}
    density: 7.85
    eos: fe
    strength: fe_armco
    transforms: [{translate: [0, 1.5, 0]}]
groups: {cylinder: [cylinder], cone: [cone]}
coupling: {mode: partial, factor: 0.5, failure: pmin, disconnect_damage: true}
particles: {nparticles: 3000}
smoothing: {h_inp: 1.5, h_vary: true, average_nn: 40}
control: {max_time: 2.0e-4}
output:
  history: {interval: 1.0e-6}
