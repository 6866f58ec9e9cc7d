# yaml-language-server: $schema=../../schemas/study_spec.schema.json
# Stability survey over stiff and extreme cases. Every case ends `stable` or
# `unstable: <reason>` with the step and time the failed check was detected
# (sphstudy/stability.py); `sphstudy report` draws the stability map.
#   seed_f*        the seed scene (3000 particles, 200 us) at disconnect factors outside [0, 1]
#   al_10kms       1D Al on Al at 10 km/s (about 165 GPa), checked against its impedance match
#   stiff_c0x10    1D Al on Al at 1 km/s with c0 ten times Al's
#   density_193    1D gold (19.3 g/cm3) into a 0.1 g/cm3 foam at 300 m/s
#   hugoniot       1D double shock driven toward s eta = 1
#   rings_*        colliding rubber rings without and with artificial stress (eps 0.3, n 4)
#   pairing_*      40 neighbours, jittered compressed block released: cubic spline vs Wendland C2
#   copper_*       copper blocks colliding under a copper cone of another group at factors
#                  above 1: stress_only weighting (the default), every_term, the separation
#                  criterion and summation density (docs/choices.md, "Weights outside [0, 1]")
# Every case runs without and with the gradient correction (docs/choices.md, "Gradient
# correction"): does it cure or cause clumping, the tensile instability or free-surface
# trouble?
title: stability of SPH with strength on stiff and extreme cases
cases:
  - {name: seed_f-1, base: ../seed_scene.yaml, set: {coupling.mode: partial, coupling.factor: -1.0}}
  - {name: seed_f-0.5, base: ../seed_scene.yaml, set: {coupling.mode: partial, coupling.factor: -0.5}}
  - {name: seed_f1.5, base: ../seed_scene.yaml, set: {coupling.mode: partial, coupling.factor: 1.5}}
  - {name: seed_f2, base: ../seed_scene.yaml, set: {coupling.mode: partial, coupling.factor: 2.0}}
  - {name: seed_f5, base: ../seed_scene.yaml, set: {coupling.mode: partial, coupling.factor: 5.0}}
  - name: al_10kms
    base: ../planar_al_al.yaml
    set: {regions.flyer.velocity: [1.0e+6], control.max_time: 1.5e-6}
  - name: stiff_c0x10
    base: ../planar_al_al.yaml
    set: {materials.eos.al.c0: 5.24e+6, control.max_time: 3.0e-7}
  - {name: density_193, base: density_contrast.yaml}
  - {name: hugoniot, base: hugoniot_limit.yaml}
  - {name: rings_plain, base: rings.yaml, set: {artificial_stress: null}}
  - {name: rings_artificial_stress, base: rings.yaml}
  - {name: pairing_cubic, base: pairing.yaml}
  - {name: pairing_wendland, base: pairing.yaml, set: {kernel: wendland_c2}}
  - {name: copper_f2, base: copper_blocks.yaml, set: {coupling.factor: 2.0}}
  - {name: copper_f5, base: copper_blocks.yaml, set: {coupling.factor: 5.0}}
  - {name: copper_f5_every_term, base: copper_blocks.yaml, set: {coupling.factor: 5.0, coupling.weighting: every_term}}
  - {name: copper_f5_separation, base: copper_blocks.yaml, set: {coupling.factor: 5.0, coupling.tension: separation}}
  - {name: copper_f2_sum_mW, base: copper_blocks.yaml, set: {coupling.factor: 2.0, density_method: sum_mW}}
  - {name: copper_f2_sum_mW_every_term, base: copper_blocks.yaml, set: {coupling.factor: 2.0, density_method: sum_mW, coupling.weighting: every_term}}
axes:
  - field: gradient_correction
    values: [false, true]
