# The magnetometer model on a real recording: BROAD trial 01 (a myon aktos-t
# IMU turned slowly by hand, 199 s at 285.7 Hz, motion-capture reference;
# data/broad/PROVENANCE.md). The magnetometer (aligned to the IMU) and the
# gyroscope bias are calibrated in one filter with the accelerometer; the
# magnetometer is in uT (any unit works: D_m absorbs it). Any log with
# mx,my,mz columns: --data FILE.
#   build/pemcal calibrate configs/magnetometer.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../data/broad/01_undisturbed_slow_rotation_A.csv

model:
  name: magnetometer
  gravity: 9.813                  # m/s^2, Berlin
  # The accelerometer as the log has it (a factory calibration, or pemcal's
  # accgyro result applied): on hand-held turns the hand's own acceleration
  # leaves D and b_a poorly determined, and freeing them here moved b_a by up
  # to 7 m/s^2 on BROAD trials and tripled the orientation error (docs/results.md,
  # "BROAD with the magnetometer"). Add accelerometer.gain_misalignment and
  # accelerometer.bias to calibrate them jointly on a log that supports them.
  start: initial
  initial:
    accelerometer: {gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], bias: [0, 0, 0]}
  free:
    - gyroscope.bias                    # b_g (rad/s)
    - magnetometer.gain_misalignment    # D_m (uT): soft iron, scale, misalignment, |m|
    - magnetometer.bias                 # o_m (uT): hard iron
    - magnetometer.dip_angle            # delta (rad)
    - magnetometer.noise_log_sd         # Sigma_m: the rest's spread understates the turns'
    - magnetometer.noise_cholesky_offdiag   #   (held values, field changes); estimated
    - initial_tilt                      # roll/pitch at the start, refined by the turns
  magnetometer:
    repeats_are_held: true        # BROAD's magnetometer repeats its last value ~29 % of the time
    # Samples of another field (a magnet or steel near the sensor) are set
    # aside where the calibrated norm is off by more than 10 % (the default).
    disturbance_gate: {norm_tolerance: 0.1, window_s: 0.5, hold_s: 2.0}
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

optimizer:
  name: gauss_newton
  max_iterations: 50

output:
  path: ../results/magnetometer_result.yaml
  orientation_csv: ../results/magnetometer_orientation.csv   # the filtered (causal) attitude
  smoothed_orientation_csv: ../results/magnetometer_smoothed.csv   # RTS-smoothed (whole log)
  orientation_frame: east_north_up  # north_west_up (the model's: x along the horizontal field) | east_north_up
