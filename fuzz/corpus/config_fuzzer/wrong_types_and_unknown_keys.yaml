data:
  path: [not, a, string]
  units: {accelerometer: furlongs, time: 12}
  gap_factor: -3
modle: {name: accgyro}
model:
  name: accgyro
  gravity: heavy
  free: [accelerometer.bias, no.such.block]
  initial: {accelerometer: {gain_misalignment: [[1, 0], [0, 1]], bias: [1, 2, .nan]}}
  stationary: {window_s: 1e9, threshold_factor: [], min_duration_s: {}}
  pool_rests: maybe
optimizer: {name: gauss_newton, max_iterations: 1.5, line_search: wolfe, scaled_gradient_tolerance: -1, min_trust_radius: 1e300}
output: 3
