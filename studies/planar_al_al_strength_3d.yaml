# yaml-language-server: $schema=../schemas/run_spec.schema.json
# 3D planar impact with strength: an Al 6061-T6 slab at 1 km/s onto another, 32 spacings
# wide in y and z. Near the centre line, until the release from the slab's sides arrives,
# the state is uniaxial strain with no plane-strain assumption anywhere: the HEL of
# yield onset must be the 1D one (K + 4G/3) Y / (2G), and the plastic state the exact
# one (sphstudy.verify.exact.planar_impact; tests/test_planar.py). At 0.32 us the elastic
# front is 10 spacings into the target and the side release still 5 spacings from the
# centre line.
title: planar impact Al on Al, 1 km/s, elastic-perfectly-plastic, 3D slab
units: cgs
dimension: 3
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
  strength:
    al_6061_t6: {model: elastic_perfectly_plastic, shear_modulus: 2.76e+11, yield: 2.9e+9}
regions:
  flyer:
    shape: {type: box, lower: [-0.16, -0.32, -0.32], upper: [0.0, 0.32, 0.32]}
    density: 2.703
    velocity: [1.0e+5, 0.0, 0.0]
    eos: al
    strength: al_6061_t6
  target:
    shape: {type: box, lower: [0.0, -0.32, -0.32], upper: [0.4, 0.32, 0.32]}
    density: 2.703
    eos: al
    strength: al_6061_t6
particles: {spacing: 0.02}
smoothing: {h_inp: 1.5, h_vary: true}
control: {max_time: 3.2e-7}
output:
  history: {interval: 1.0e-8}
  snapshots: {interval: 1.6e-7, variables: [pressure, stressd, sqrt_J2]}
verification: {reference: planar_impact, flyer: flyer, target: target}
