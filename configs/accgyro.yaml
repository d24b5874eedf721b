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
  # D and b_a are always free; every other block is kept only when the
  # recording determines it and a likelihood-ratio test supports it (0.999
  # and BIC's penalty; docs/model.md, "Which blocks the recording supports"): the
  # gyroscope bias, the initial tilt, the lever arm (the accelerometer's
  # offset from the centre of the hand's turns), the gyroscope gain and the
  # extra noise of the turns. The table of
  # what was tried is printed and written to the result. To fix the model
  # instead, list its blocks here (`pemcal list` shows them).
  free: auto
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
  report: ../results/accgyro_report.html               # figures, parameters, uncertainty (docs/user-guide.md, "The report")
