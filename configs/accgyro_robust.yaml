# The bundled real log (data/mikoff_mpu9150, unit #1) with the robust
# likelihood: a hand-held log has centripetal and linear acceleration during
# the turns and occasional knocks that the gravity-only model does not
# explain.
#   build/pemcal calibrate configs/accgyro_robust.yaml
# Relative paths in this file are relative to this file's folder.
#
# - motion_detector: calibrated flags a sample as moving when its calibrated
#   rate or the deviation of its calibrated norm from g exceeds
#   motion_threshold_sigma noise s.d.; moving samples get motion_accel_sigma
#   of extra accelerometer noise. The mask follows the estimate: it is
#   recomputed between minimisations.
# - robust.loss: student_t gives every accelerometer innovation a weight
#   (nu + 3) / (nu + d^2), frozen during a minimisation and recomputed at its
#   estimate, until no weight moves by more than weight_tolerance.
# docs/model.md, "Robust estimation", shows what each buys on simulated hand-held logs.

data:
  path: ../data/mikoff_mpu9150/imu0.csv
  units:
    accelerometer: m/s^2
    gyroscope: rad/s
  gap_factor: 5.0

model:
  name: accgyro
  gravity: 9.81
  free:
    - accelerometer.gain_misalignment
    - accelerometer.bias
  motion_accel_sigma: 1.0         # m/s^2, extra s.d. on moving samples
  motion_detector: calibrated     # stationary | calibrated
  motion_threshold_sigma: 5.0
  robust:
    loss: student_t               # gaussian | student_t | huber
    dof: 4                        # Student-t degrees of freedom
    max_outer_iterations: 10
    weight_tolerance: 0.01
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 50

output:
  path: ../results/accgyro_robust_result.yaml
