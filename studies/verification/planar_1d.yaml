# yaml-language-server: $schema=../../schemas/study_spec.schema.json
# Verification in 1D (uniaxial strain): planar impact without strength (impedance match),
# with strength (elastic precursor and plastic shock), below yield (one elastic wave) and
# Al onto Fe with strength (two materials, each with precursor and plastic shock), each
# at five resolutions, with two kernels, two smoothing lengths (h = 1.5 and 2 spacings)
# and without and with the gradient correction. Every run compares itself with its exact
# reference at the end (run spec `verification`); `sphstudy report` draws error against
# run time and fits the convergence order.
title: verification, 1D planar impact
cases:
  - name: hydro
    base: ../planar_al_al.yaml
  - name: strength
    base: ../planar_al_al_strength.yaml
  - name: elastic
    base: ../planar_elastic.yaml
  - name: al_fe_strength
    base: ../planar_al_fe_strength.yaml
axes:
  - field: particles.spacing
    values: [0.02, 0.01, 0.005, 0.0025, 0.00125]
  - field: kernel
    values: [cubic_spline, wendland_c2]
  - field: smoothing.h_inp
    values: [1.5, 2.0]
  - field: gradient_correction
    values: [false, true]
