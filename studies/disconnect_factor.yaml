# yaml-language-server: $schema=../schemas/study_spec.schema.json
# The seed scene (an aluminium plate at 1 km/s striking an iron cone welded to an iron
# cylinder, 3000 particles to 200 us) under every coupling of the cone to the cylinder:
# welded, disconnected, and partial at ten disconnect factors from -1 to 5. Cases with the
# same coupling table are one run (welded is partial at factor 0, disconnected partial at
# 1, whatever the factor axis says): 30 cases, 10 unique runs.
#   sphstudy study studies/disconnect_factor.yaml -o disconnect_factor
#   sphstudy report disconnect_factor
title: seed scene, disconnect factor sweep
base: seed_scene.yaml
axes:
  - field: coupling.mode
    values: [welded, disconnected, partial]
  - field: coupling.factor
    values: [-1, -0.5, 0, 0.25, 0.5, 0.75, 1, 1.5, 2, 5]
