# Gauss-Newton (Fisher scoring), NLopt's L-BFGS and Ceres' L-BFGS over 50
# simulated logs of the poster's protocol, each estimating D and b_a from
# the same start: per backend the converged count, iterations, time, the gap
# to the least cost any backend reached on the log, and the RMS error
# against the truth (docs/experiments.md, "compare").
#   build/pemcal experiment configs/compare_montecarlo.yaml
# writes results/compare_montecarlo.csv (one row per log and backend) and .md.
# Run i simulates with RunSeed(experiment.seed, i), as montecarlo does.
# Relative paths in this file are relative to this file's folder.

model:
  name: accgyro
  gravity: 9.81
  free:
    - accelerometer.gain_misalignment       # D (3x3), start: identity
    - accelerometer.bias                    # b_a, start: zero
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

simulation:
  sample_rate_hz: 100
  initial_orientation_deg: [0, 0, 0]
  profile:
    - {rest: 1.0}
    - {turn: x, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
  noise:
    accelerometer_sigma: 0.3                # m/s^2 per axis
    gyroscope_sigma: 0.1                    # rad/s per axis
  truth:
    accelerometer:
      gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
      bias: [0, 0, 0]
    gyroscope:
      bias: [0, 0, 0]
  random_truth:                             # per run
    gain_sigma: 0.02                        # per entry of D
    acc_bias_sigma: 0.2                     # m/s^2 per axis
    gyro_bias_sigma: 0.02                   # rad/s per axis

experiment:
  kind: compare
  runs: 50
  seed: 1
  output: ../results/compare_montecarlo
  threads: 0
  optimizers:                               # as compare.optimizers of `pemcal compare`
    - {name: gauss_newton}
    - {name: nlopt, algorithm: LD_LBFGS}
    - {name: ceres, line_search_direction: LBFGS}
