# A simulated experiment: `pemcal simulate` writes a log of the poster's
# protocol with known parameters, `pemcal calibrate` estimates them back.
#   build/pemcal simulate configs/accgyro_sim.yaml --output results/sim.csv --truth results/sim_truth.yaml
#   build/pemcal calibrate configs/accgyro_sim.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../results/sim.csv        # the log written by `pemcal simulate`
  units:                          # units of the numbers in the file
    accelerometer: m/s^2          # m/s^2 | g
    gyroscope: rad/s              # rad/s | deg/s

model:
  name: accgyro                   # `pemcal list` shows the models
  gravity: 9.81                   # local |g| in m/s^2 (also used by the simulation)
  free:                           # parameter blocks to estimate; the others stay fixed
    - accelerometer.gain_misalignment   # D (3x3), start: identity
    - accelerometer.bias                # b_a (m/s^2), start: zero
  motion_accel_sigma: 0.0         # m/s^2; extra accelerometer noise while moving (0: the poster's model)
  start: static                   # D, b_a from the static fit of the rests when 10+ rests determine it
                                  # (this profile has 4: the configured start is used); initial: as configured
  ekf:
    rest_batching: true           # each rest after its first samples enters as its mean and scatter
    rest_batching_prefix: 64      # samples of each rest updated one by one first
  stationary:                     # rest detector (first rest -> b_g, Sigma_a, Sigma_g, tilt)
    window_s: 0.5                 # window of the windowed standard deviation (s)
    threshold_factor: 3.0         # rest if below this multiple of the quietest window
    min_duration_s: 0.5           # shortest rest that counts (s)

simulation:
  seed: 1                         # overridden by --seed
  sample_rate_hz: 100
  initial_orientation_deg: [0, 0, 0]   # roll, pitch, yaw (ZYX)
  profile:                        # the poster's protocol: rest, one turn about each body axis
    - {rest: 1.0}
    - {turn: x, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
  repeat: 1                       # repetitions of the profile
  noise:
    accelerometer_sigma: 0.3      # m/s^2 per axis
    gyroscope_sigma: 0.1          # rad/s per axis
  truth:
    accelerometer:
      gain_misalignment: [[1.05, 0.02, -0.03], [0.01, 0.96, 0.04], [-0.02, 0.03, 1.02]]
      bias: [0.1, -0.2, 0.15]     # m/s^2
    gyroscope:
      bias: [0.01, -0.02, 0.015]  # rad/s
  random_truth:                   # per-seed spread added to `truth` (0: fixed truth)
    gain_sigma: 0.0
    acc_bias_sigma: 0.0
    gyro_bias_sigma: 0.0

optimizer:
  name: gauss_newton              # gauss_newton (`pemcal list` shows all backends)
  derivatives: autodiff           # autodiff (exact, ceres::Jet) | numeric (finite differences, the poster's)
  max_iterations: 100
  scaled_gradient_tolerance: 1e-3 # converged: within 1e-3 standard errors of the optimum

output:
  path: ../results/accgyro_sim_result.yaml
