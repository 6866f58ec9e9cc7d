# yaml-language-server: $schema=../../schemas/study_spec.schema.json
# Verification in a 2D plane-strain strip: the Al on Al impact at 1 km/s with and without
# strength at five resolutions, without and with the gradient correction. Errors are measured on the two lattice rows next to the
# centre line, where the state is uniaxial strain until lateral release arrives (0.78 us).
title: verification, 2D strip planar impact
cases:
  - name: hydro
    base: ../planar_al_al_strip.yaml
    set:
      regions.flyer.strength: null
      regions.target.strength: null
      output.snapshots.variables: [pressure]
  - name: strength
    base: ../planar_al_al_strip.yaml
axes:
  - field: particles.spacing
    values: [0.04, 0.028, 0.02, 0.014, 0.01]
  - field: gradient_correction
    values: [false, true]
