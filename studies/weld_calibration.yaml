# yaml-language-server: $schema=../schemas/fit_spec.schema.json
# What a disconnect factor means (issue 12): for explicit welds of seven spall strengths,
# from a fortieth of the bulk iron's (pmin -0.25 GPa against -10 GPa) to twice it, fit the factor
# of the partial-disconnect model without a weld (studies/seed_failure.yaml) to the weld
# run (studies/seed_weld.yaml). Objective: the cone-cylinder centre-of-mass separation
# history over the whole 200 us; the final interface gap and coupled fraction are
# reported beside it. Bounds [-1, 2] admit over-coupling and pushing apart. The grid is
# shared by the seven fits; each then refines its own factor (to 0.02 of the bounds, 0.06).
#   sphstudy fit studies/weld_calibration.yaml -o weld_calibration
title: disconnect factor fitted to explicit welds of the seed scene's cone
base: seed_failure.yaml
parameters:
  - {field: coupling.factor, bounds: [-1.0, 2.0]}
reference:
  run: seed_weld.yaml
  axes:
    - field: materials.eos.weld.pmin
      values: [-2.5e+8, -5.0e+8, -1.0e+9, -1.5e+9, -2.0e+9, -1.0e+10, -2.0e+10]
objective: {variable: com_separation, group_pair: cylinder-cone, window: [0.0, 2.0e-4]}
measures:
  - {variable: interface_gap, group_pair: cylinder-cone}
  - {variable: interface_coupled_fraction, group_pair: cylinder-cone}
search: {grid: 7, tolerance: 0.02, max_evaluations: 20}
