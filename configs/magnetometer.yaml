# The magnetometer model on a real recording: BROAD trial 01 (a myon aktos-t
# IMU turned slowly by hand, 199 s at 285.7 Hz, motion-capture reference;
# data/broad/PROVENANCE.md). The accelerometer, gyroscope and magnetometer
# are calibrated jointly in one filter; the magnetometer is in uT (any unit
# works: D_m absorbs it). Any log with mx,my,mz columns: --data FILE.
#   build/pemcal calibrate configs/magnetometer.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../data/broad/01_undisturbed_slow_rotation_A.csv

model:
  name: magnetometer
  gravity: 9.813                  # m/s^2, Berlin
  free:
    - accelerometer.gain_misalignment   # D
    - accelerometer.bias                # b_a (m/s^2)
    - gyroscope.bias                    # b_g (rad/s)
    - magnetometer.gain_misalignment    # D_m (uT): soft iron, scale, misalignment, |m|
    - magnetometer.bias                 # o_m (uT): hard iron
    - magnetometer.dip_angle            # delta (rad)
    - magnetometer.noise_log_sd         # Sigma_m: the rest's spread understates the turns'
    - magnetometer.noise_cholesky_offdiag   #   (held values, field changes); estimated
    - initial_tilt                      # roll/pitch at the start, refined by the turns
  # On faster turns or a disturbed field, also free accelerometer.lever_arm and
  # accelerometer.motion_noise_log_sd (README, "The magnetometer model": trial 07
  # 6.8 -> 3.9 deg, trial 33 9.4 -> 4.2 deg; trial 01 2.1 -> 4.5 deg).
  magnetometer:
    repeats_are_held: true        # BROAD's magnetometer repeats its last value ~29 % of the time
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

optimizer:
  name: gauss_newton
  max_iterations: 50

output:
  path: ../results/magnetometer_result.yaml
  orientation_csv: ../results/magnetometer_orientation.csv   # the filtered attitude at the estimate
  orientation_frame: east_north_up  # north_west_up (the model's: x along the horizontal field) | east_north_up
