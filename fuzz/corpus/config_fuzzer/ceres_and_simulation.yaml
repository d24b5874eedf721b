model: {name: accgyro, free: gyroscope.bias}
optimizer:
  name: ceres
  line_search_direction: BFGS
  line_search_type: ARMIJO
  max_lbfgs_rank: 5
simulation:
  seed: 7
  sample_rate_hz: 50
  repeat: 2
  initial_orientation_deg: [10, -5, 0]
  profile:
    - rest: 1.5
    - {turn: y, angle_deg: -90, duration: 2}
    - {angle_deg: 90}
  noise: {accelerometer_sigma: 0.01, gyroscope_sigma: 0.001}
  truth:
    accelerometer: {gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], bias: [0, 0, 0]}
    gyroscope: {bias: [0, 0, 0]}
  random_truth: {gain_sigma: 0.01, acc_bias_sigma: 0.1, gyro_bias_sigma: 0.01}
output: {path: r.yaml}
data: {path: d.csv}
