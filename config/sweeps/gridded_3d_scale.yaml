# Monte Carlo sweep in the gridded ocean-model current (docs/SWEEPS.md): the same eddy, shear
# and tide file, 50-150 % as strong, and targets around the scenario's. Flown on the scalar
# loop (the compiled twin has no gridded field).
# Run: glider-sweep config/sweeps/gridded_3d_scale.yaml
sweep:
  description: "gridded_3d: the field's strength x 0.5-1.5, targets in a box."
  scenario: gridded_3d
  samples: 20
  seed: 15
parameters:
  current.scale: {uniform: [0.5, 1.5]}                 # x the file's velocities
  target.position_ned: {box: {north: [400.0, 600.0], east: [0.0, 120.0]}}
