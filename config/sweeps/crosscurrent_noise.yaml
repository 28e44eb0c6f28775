# Monte Carlo sweep flown on the scalar loop (docs/SWEEPS.md): the glider navigates on its
# estimate (crosscurrent_short_3d), each run with its own sensor-noise streams, the cross
# current 0.05-0.15 m/s, +-10 % on the drag coefficient. The compiled twin has no navigator,
# so every row says loop: scalar. Run: glider-sweep config/sweeps/crosscurrent_noise.yaml
sweep:
  description: "crosscurrent_short_3d on the estimate: noise seeds, current, drag errors."
  scenario: crosscurrent_short_3d
  samples: 20
  seed: 21
  loop: fast                # the runs the compiled twin cannot fly go to the scalar loop
parameters:
  sensors.seed: {integers: [1, 1000000]}               # the noise streams of the run
  current: {speed: {uniform: [0.05, 0.15]}, direction_deg: {value: 90.0}}
  vehicle.K_D: {uniform: [0.9, 1.1], relative: true}
