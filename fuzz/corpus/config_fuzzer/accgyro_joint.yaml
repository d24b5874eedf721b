# Joint maximum likelihood on the bundled real log: every parameter block is
# estimated together (the accelerometer's D and b_a, the gyroscope's bias,
# gain and misalignment, both noise covariances), instead of taking the
# nuisance parameters from the rests. With the gyroscope gain free, D is held
# upper triangular: the body frame is the accelerometer's (x along its x
# axis, y in its x-y plane), and G carries the gyroscope's misalignment.
#
# The log: an InvenSense MPU-9150 (unit #1 of Mikov et al.,
# data/mikoff_mpu9150/PROVENANCE.md), 160 s at 100 Hz: about 7 s at rest, then
# hand rotations, each followed by a standstill.
#   build/pemcal calibrate configs/accgyro_joint.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../data/mikoff_mpu9150/imu0.csv
  units:
    accelerometer: m/s^2          # m/s^2 | g
    gyroscope: rad/s              # rad/s | deg/s
  gap_factor: 5.0                 # a step longer than 5x the median period starts a new part

model:
  name: accgyro
  gravity: 9.81                   # m/s^2
  free:
    - accelerometer.gain_misalignment       # D (upper triangular here: the frame gauge)
    - accelerometer.bias                    # b_a, m/s^2
    - gyroscope.bias                        # b_g, rad/s
    - gyroscope.gain_misalignment           # G in y_g = G omega + b_g
    - accelerometer.noise_log_sd            # Sigma_a = L L^T: log of diag(L)
    - accelerometer.noise_cholesky_offdiag  #   and the strict lower triangle of L
    - gyroscope.noise_log_sd                # Sigma_g likewise
    - gyroscope.noise_cholesky_offdiag
  # Hand-held turns add centripetal and linear acceleration that the
  # gravity-only model does not explain; samples the detector flags as moving
  # get this much extra accelerometer noise (s.d., m/s^2), so that the rests
  # carry the scale and bias and the turns the orientation.
  motion_accel_sigma: 1.0
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 50

output:
  path: ../results/accgyro_joint_result.yaml
