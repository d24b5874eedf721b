# Optimizer comparison on a simulated log of the poster's protocol: every
# backend of `compare.optimizers` estimates D and b_a from the same start, and
# the table reports the work done, the cost reached and the error against the
# known truth.
#   build/pemcal compare configs/compare_optimizers.yaml
# Relative paths in this file are relative to this file's folder.

model:
  name: accgyro                   # `pemcal list` shows the models
  gravity: 9.81                   # local |g| in m/s^2 (also used by the simulation)
  free:                           # parameter blocks to estimate; the others stay fixed
    - accelerometer.gain_misalignment   # D (3x3), start: identity
    - accelerometer.bias                # b_a (m/s^2), start: zero
  motion_accel_sigma: 0.0         # m/s^2; extra accelerometer noise while moving (0: the poster's model)
  stationary:                     # rest detector (first rest -> b_g, Sigma_a, Sigma_g, tilt)
    window_s: 0.5                 # window of the windowed standard deviation (s)
    threshold_factor: 3.0         # rest if below this multiple of the quietest window
    min_duration_s: 0.5           # shortest rest that counts (s)

simulation:                       # the log of the comparison (compare.simulate: true)
  seed: 1                         # random seed of the noise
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
  truth:                          # the parameters the rms_error columns compare against
    accelerometer:
      gain_misalignment: [[1.05, 0.02, -0.03], [0.01, 0.96, 0.04], [-0.02, 0.03, 1.02]]
      bias: [0.1, -0.2, 0.15]     # m/s^2
    gyroscope:
      bias: [0.01, -0.02, 0.015]  # rad/s
  random_truth:                   # per-seed spread added to `truth` (0: fixed truth)
    gain_sigma: 0.0
    acc_bias_sigma: 0.0
    gyro_bias_sigma: 0.0

compare:
  simulate: true                  # true: simulate the log from `simulation`; false: read `data`
  output_prefix: ../results/compare_optimizers   # writes PREFIX.csv and PREFIX.md (--output-prefix)
  iteration_log: false            # true: print every backend's iteration table to stderr
  optimizers:                     # one row each; every entry is an `optimizer` section
                                  # (see `pemcal list`), plus an optional `label` for the table
    - {name: gauss_newton, label: gauss_newton}                       # Fisher scoring, trust region
    - {name: gauss_newton, derivatives: numeric, label: gauss_newton_numeric}  # finite differences
    - {name: nlopt, algorithm: LD_LBFGS}       # NLopt algorithms by NLopt's names
    - {name: nlopt, algorithm: LD_SLSQP}
    - {name: nlopt, algorithm: LD_MMA}
    - {name: nlopt, algorithm: LD_TNEWTON}
    - {name: nlopt, algorithm: LN_BOBYQA, max_evaluations: 5000, xtol_rel: 1e-13, ftol_rel: 0}    # derivative-free; its default stops sit at the edge of scaled_gradient_tolerance
    - {name: ceres, line_search_direction: LBFGS}                   # Ceres GradientProblemSolver
    - {name: ceres, line_search_direction: BFGS}
    - {name: ceres, line_search_direction: NONLINEAR_CONJUGATE_GRADIENT, max_num_iterations: 1000, function_tolerance: 1e-16}  # stops on small cost changes too early by default
