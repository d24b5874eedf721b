# The bundled real example: an InvenSense MPU-9150 (unit #1 of Mikov et al.,
# data/mikoff_mpu9150/PROVENANCE.md), 160 s at 100 Hz: about 7 s at rest, then
# hand rotations, each followed by a standstill.
#   build/pemcal calibrate configs/accgyro.yaml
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
    - accelerometer.gain_misalignment
    - accelerometer.bias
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
  path: ../results/accgyro_result.yaml
  calibrated_csv: ../results/accgyro_calibrated.csv   # D^-1 (y_a - b_a), y_g - b_g
