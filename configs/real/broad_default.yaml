# The default config (configs/accgyro.yaml, model.free: auto) on BROAD trial
# 01 (data/broad/PROVENANCE.md: a myon aktos-t IMU turned by hand, 285.7 Hz,
# motion-capture orientation), with the filtered attitude written for
# scripts/broad_orientation.py. Only the log, the local gravity and the
# outputs differ from the default config. Without the magnetometer the
# heading is free (its error is meaningless here); the inclination is the
# figure to compare (docs/results.md, "The default config on BROAD's trials").
#   build/pemcal calibrate configs/real/broad_default.yaml
#   python3 scripts/broad_orientation.py results/broad_default_orientation.csv \
#       data/broad/01_undisturbed_slow_rotation_A_reference.csv
# Other trials: --data data/broad/07_undisturbed_fast_rotation_B.csv, ...
# Relative paths in this file are relative to this file's folder.

data:
  path: ../../data/broad/01_undisturbed_slow_rotation_A.csv
  units:
    accelerometer: m/s^2
    gyroscope: rad/s
  gap_factor: 5.0

model:
  name: accgyro
  gravity: 9.813                  # m/s^2, Berlin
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
  path: ../../results/broad_default_result.yaml
  orientation_csv: ../../results/broad_default_orientation.csv   # filtered (causal) attitude
  orientation_frame: east_north_up
