# yaml-language-server: $schema=../schemas/fit_spec.schema.json
# What a disconnect factor means (issue 12): for explicit welds of five spall strengths,
# from a tenth of the bulk iron's (pmin -1 GPa against -10 GPa) to twice it, fit the factor
# of the partial-disconnect model without a weld (studies/seed_failure.yaml) to the weld
# run (studies/seed_weld.yaml). Objective: the cone-cylinder centre-of-mass separation
# history over the whole 200 us; the final interface gap and coupled fraction are
# reported beside it. Bounds [-1, 2] admit over-coupling and pushing apart. The grid is
# shared by the five fits; each then refines its own factor.
#   sphstudy fit studies/weld_calibration.yaml -o weld_calibration
title: disconnect factor fitted to explicit welds of the seed scene's cone
base: seed_failure.yaml
parameters:
  - {field: coupling.factor, bounds: [-1.0, 2.0]}
reference:
  run: seed_weld.yaml
  axes:
    - field: materials.eos.weld.pmin
      values: [-1.0e+9, -2.0e+9, -5.0e+9, -1.0e+10, -2.0e+10]
objective: {variable: com_separation, group_pair: cylinder-cone, window: [0.0, 2.0e-4]}
measures:
  - {variable: interface_gap, group_pair: cylinder-cone}
  - {variable: interface_coupled_fraction, group_pair: cylinder-cone}
search: {grid: 7, tolerance: 0.01, max_evaluations: 16}
