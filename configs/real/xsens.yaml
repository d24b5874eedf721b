# imu_tk's Xsens example log (data/imu_tk_xsens/PROVENANCE.md): 512 s at
# 100 Hz, raw 16-bit counts turned into NOMINAL units ((counts - 32768) x
# 0.0025 m/s^2, x 0.0002 rad/s), so the scales are about 3.6 % (accelerometer)
# and 4.5 % (gyroscope) off and the accelerometer biases about 1 m/s^2. About
# 50 s at rest, then some 40 hand-held poses with moves between them.
#   build/pemcal calibrate configs/real/xsens.yaml
# Relative paths in this file are relative to this file's folder.
#
# Free: the accelerometer's D and b_a, the gyroscope's bias b_g and gain G.
# With G free, D is upper triangular (the frame gauge: the body frame is the
# accelerometer's), which is imu_tk's convention too, so D compares entry by
# entry with imu_tk's (T K)^-1 and G with its gyroscope (T K)^-1.
# The noise covariances stay at the rest estimates: from the nominal start
# (D = I, b_a = 0, innovations over 100 noise s.d.) the first Fisher step
# with the noise blocks free inflates them without bound instead of moving D
# and b_a; on the five MPU-9150 logs freeing them changes no estimate by
# more than its standard error.

data:
  path: ../../data/imu_tk_xsens/xsens.csv
  units:
    accelerometer: m/s^2          # the nominal conversion of the counts
    gyroscope: rad/s
  gap_factor: 5.0                 # steps are 9.0-10.4 ms; no gaps

model:
  name: accgyro
  gravity: 9.81744                # m/s^2, the local value imu_tk's example uses
  free:
    - accelerometer.gain_misalignment       # D (upper triangular: the frame gauge)
    - accelerometer.bias                    # b_a, m/s^2
    - gyroscope.bias                        # b_g, rad/s
    - gyroscope.gain_misalignment           # G in y_g = G omega + b_g
  # The moves between poses are by hand: the samples the detector flags as
  # moving get this much extra accelerometer noise (s.d., m/s^2).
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
  path: ../../results/real/xsens_result.yaml
