# yaml-language-server: $schema=../schemas/run_spec.schema.json
# The seed report's target (Wingate, "Modeling Partially Coupled Objects with SPH"; the
# iron cone on the iron cylinder of its SPHINX deck) struck along its axis, 2D
# axisymmetric (r-z about y; SPHINX's cylindrical TRUE), CGS. The projectile is the
# report's aluminium plate (0.75 cm by 0.2 cm) as a disc of diameter 0.75 cm at 1 km/s
# toward -y, starting 0.05 cm above the apex. Materials are the deck's, as in
# seed_scene.yaml. The cone and the cylinder are in separate groups; this spec runs them
# welded. 2972 rings; measured on 2 cores (docs/choices.md, "Axisymmetric runs"): 200 us
# in about 36800 steps, energy to 3e-6. The disc sticks to the apex and caps it; the
# apex particle is squeezed out between the disc and the cone at about 1.4 km/s and
# lands on the cone's flank (plot with --xlim/--ylim).
title: seed target struck along its axis by a disc, axisymmetric, welded
units: cgs
dimension: 2
geometry: axisymmetric
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e5, s: 1.55, gamma0: 2.10, gamma1: 0.0, solid_density: 2.7, pmin: -6.0e9}
    fe: {model: linear_us_up, c0: 5.958e5, s: 1.5175, gamma0: 2.035, gamma1: 0.0, solid_density: 7.85, pmin: -10.0e9}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.65e11, yield: 2.75e9}
    fe_armco: {model: elastic_perfectly_plastic, shear_modulus: 8.0e11, yield: 6.0e9}
regions:
  disc:
    shape: {type: cylinder, radius: 0.375, length: 0.2}
    density: 2.7
    velocity: [0.0, -1.0e5, 0.0]
    eos: al
    strength: al_6061_t6
    transforms: [{translate: [0, 3.15, 0]}]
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
particles: {nparticles: 3000}
smoothing: {h_inp: 1.5, h_vary: true, average_nn: 40}
control: {max_time: 2.0e-4}
output:
  history: {interval: 0}
  probes: [{name: lagrangian_1, kind: lagrangian, position: [0, 0, 0], variables: [yield, shear_modulus, sigma_th, sqrt_J2]}]
  snapshots: {interval: 2.0e-5, variables: [csq, nn_per_point, J1, sqrt_J2, maxps, eps_equiv, epsdot_equiv, yield, shear_modulus, stressd]}
  restart: {interval: 5.0e-7}
