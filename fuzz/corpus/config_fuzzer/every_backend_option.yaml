data:
  path: /tmp/log.csv
  units: {accelerometer: g, gyroscope: deg/s, time: ms}
  gap_factor: 1.5
model:
  name: accgyro
  gravity: 9.80665
  free: [accelerometer.gain_misalignment, gyroscope.gain_misalignment, initial_tilt]
  initial:
    accelerometer: {gain_misalignment: [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]], bias: [0, 0, 0]}
    gyroscope: {gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
  pool_rests: false
  hold_attitude_at_rest: false
  ekf: {covariance_update: joseph}
optimizer:
  name: nlopt
  derivatives: numeric
  algorithm: GD_MLSL
  local_algorithm: LD_LBFGS
  bounds: {relative_box: 0.5}
  max_evaluations: 100
  max_time_s: 10
output: {path: out/result.yaml, calibrated_csv: out/calibrated.csv}
