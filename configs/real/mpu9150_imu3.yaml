# Unit #4 of the five InvenSense MPU-9150 of Mikov et al. (ICINS 2020;
# data/mikoff_mpu9150/PROVENANCE.md, log imu3.csv): 160 s at 100 Hz, about
# 7 s hand-held, then hand rotations, each followed by a standstill. Unit #1
# (imu0.csv) is configs/accgyro.yaml and configs/accgyro_joint.yaml.
#   build/pemcal calibrate configs/real/mpu9150_imu3.yaml
# Relative paths in this file are relative to this file's folder.
#
# Free: the accelerometer's D and b_a, the gyroscope's bias b_g and gain G.
# With G free, D is upper triangular (the frame gauge: the body frame is the
# accelerometer's), as in the authors' model, so D's entries are their
# accelerometer scales and non-orthogonalities and G = (I + [eps]x) M_g holds
# their gyroscope's. The noise covariances stay at the rest estimates: on
# these logs freeing them too (configs/accgyro_joint.yaml) changes no
# estimate by more than a tenth of its standard error and takes 5x longer.

data:
  path: ../../data/mikoff_mpu9150/imu3.csv
  units:
    accelerometer: m/s^2          # m/s^2 | g
    gyroscope: rad/s              # rad/s | deg/s
  gap_factor: 5.0                 # a step longer than 5x the median period starts a new part

model:
  name: accgyro
  gravity: 9.81                   # m/s^2
  free:
    - accelerometer.gain_misalignment       # D (upper triangular: the frame gauge)
    - accelerometer.bias                    # b_a, m/s^2
    - gyroscope.bias                        # b_g, rad/s
    - gyroscope.gain_misalignment           # G in y_g = G omega + b_g
  # Hand-held turns add centripetal and linear acceleration that the
  # gravity-only model does not explain; samples the detector flags as moving
  # get this much extra accelerometer noise (s.d., m/s^2), as for unit #1.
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
  path: ../../results/real/mpu9150_imu3_result.yaml
