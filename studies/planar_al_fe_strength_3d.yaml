# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 3D planar impact with strength: an Al 6061-T6 slab at 1 km/s onto Armco iron (the LASL
# fit of planar_al_fe_strength.yaml), 32 spacings wide in y and z. Near the centre line,
# until the release from the slab's sides arrives, the state is uniaxial strain with no
# plane-strain assumption anywhere: the shocked state must be the exact one (11.195 GPa,
# u = 0.3346 km/s; sphstudy.verify.exact.planar_impact; tests/test_planar.py).
title: planar impact Al on Fe, 1 km/s, elastic-perfectly-plastic, 3D slab
units: cgs
dimension: 3
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
    fe: {model: linear_us_up, c0: 3.574e+5, s: 1.92, gamma0: 1.8, solid_density: 7.85}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.76e+11, yield: 2.9e+9}
    fe_armco: {model: elastic_perfectly_plastic, shear_modulus: 8.18e+11, yield: 3.5e+9}
regions:
  flyer:
    shape: {type: box, lower: [-0.16, -0.32, -0.32], upper: [0.0, 0.32, 0.32]}
    density: 2.703
    velocity: [1.0e+5, 0.0, 0.0]
    eos: al
    strength: al_6061_t6
  target:
    shape: {type: box, lower: [0.0, -0.32, -0.32], upper: [0.4, 0.32, 0.32]}
    density: 7.85
    eos: fe
    strength: fe_armco
particles: {spacing: 0.02}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 3.2e-7}
output:
  history: {interval: 1.0e-8}
  snapshots: {interval: 1.6e-7, variables: [pressure, stressd, sqrt_J2]}
verification: {reference: planar_impact, flyer: flyer, target: target}
