# The poster's Monte Carlo study: 1,000 simulated logs, each calibrated by
# joint maximum likelihood (D, b_a, b_g and both noise covariances: 27 free
# parameters), and the spread of the estimates against the Fisher bound.
#   build/pemcal experiment configs/poster_montecarlo.yaml --threads 2
# writes results/poster_montecarlo.csv (one row per run) and .md (the table
# beside the poster's); docs/experiments.md has the measured table.
#
# The poster does not give its distributions; ours (per run, seeded):
#   D   = I + N(0, 0.02^2) on each of the 9 entries
#   b_a = N(0, 0.2^2) m/s^2 per axis, b_g = N(0, 0.02^2) rad/s per axis
#   noise s.d. per axis: 0.3 m/s^2 (accelerometer), 0.1 rad/s (gyroscope),
#   each times exp(N(0, 0.2^2)): Sigma_a, Sigma_g diagonal, different per axis
#   motion: a 3 s rest, then one 360 deg turn of 4 s about body x, y and z,
#   each followed by a 1 s rest (18 s, 1,800 samples at 100 Hz), from level
# Relative paths in this file are relative to this file's folder.

model:
  name: accgyro
  gravity: 9.81
  free:
    - accelerometer.gain_misalignment       # D (3x3), start: identity
    - accelerometer.bias                    # b_a, start: zero
    - gyroscope.bias                        # b_g, start: the first rest's mean
    - accelerometer.noise_log_sd            # Sigma_a = L L^T: log of diag(L)
    - accelerometer.noise_cholesky_offdiag  #   and the strict lower triangle of L
    - gyroscope.noise_log_sd                # Sigma_g likewise
    - gyroscope.noise_cholesky_offdiag      # (start: from the rests)

optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 100
  scaled_gradient_tolerance: 1e-3

simulation:
  sample_rate_hz: 100
  initial_orientation_deg: [0, 0, 0]
  profile:
    - {rest: 3.0}
    - {turn: x, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
  noise:
    accelerometer_sigma: 0.3                # m/s^2, before the spread below
    gyroscope_sigma: 0.1                    # rad/s
  truth:                                    # the centre of the random truth
    accelerometer:
      gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
      bias: [0, 0, 0]
    gyroscope:
      bias: [0, 0, 0]
  random_truth:
    gain_sigma: 0.02                        # per entry of D
    acc_bias_sigma: 0.2                     # m/s^2 per axis
    gyro_bias_sigma: 0.02                   # rad/s per axis
    acc_noise_log_sigma: 0.2                # noise s.d. times exp(N(0, 0.2^2)), per axis
    gyro_noise_log_sigma: 0.2

experiment:
  kind: montecarlo
  runs: 1000
  seed: 1                                   # run i: seed SplitMix64(SplitMix64(1) + i)
  output: ../results/poster_montecarlo      # PREFIX.csv, PREFIX.md
  reference:                                # printed beside ours in PREFIX.md
    source: "the poster's Monte Carlo table (RMSE; Sigma_a, Sigma_w in the covariance's units)"
    rmse:
      accelerometer.gain_misalignment: 0.02304
      accelerometer.bias: 0.0858            # m/s^2
      gyroscope.bias: 0.01149               # rad/s
      accelerometer.noise_covariance: 0.01206   # (m/s^2)^2
      gyroscope.noise_covariance: 0.001325      # (rad/s)^2
