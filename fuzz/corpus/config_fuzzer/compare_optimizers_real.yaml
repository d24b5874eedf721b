# Optimizer comparison on the bundled real log: an InvenSense MPU-9150 (unit #1
# of Mikov et al., data/mikoff_mpu9150/PROVENANCE.md), 160 s at 100 Hz, hand
# rotations with standstills. Every backend of `compare.optimizers` estimates
# D and b_a from the same start; there is no truth, so the table compares the
# work done and the cost reached.
#   build/pemcal compare configs/compare_optimizers_real.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../data/mikoff_mpu9150/imu0.csv   # the log (--data FILE overrides)
  units:                          # units of the numbers in the file
    accelerometer: m/s^2          # m/s^2 | g
    gyroscope: rad/s              # rad/s | deg/s
  gap_factor: 5.0                 # a step longer than 5x the median period starts a new part

model:
  name: accgyro                   # `pemcal list` shows the models
  gravity: 9.81                   # local |g| in m/s^2
  free:                           # parameter blocks to estimate; the others stay fixed
    - accelerometer.gain_misalignment   # D (3x3), start: identity
    - accelerometer.bias                # b_a (m/s^2), start: zero
  # Hand-held turns add centripetal and linear acceleration that the
  # gravity-only model does not explain; samples the detector flags as moving
  # get this much extra accelerometer noise (s.d., m/s^2).
  motion_accel_sigma: 1.0
  stationary:                     # rest detector (first rest -> b_g, Sigma_a, Sigma_g, tilt)
    window_s: 0.5                 # window of the windowed standard deviation (s)
    threshold_factor: 3.0         # rest if below this multiple of the quietest window
    min_duration_s: 0.5           # shortest rest that counts (s)

compare:
  simulate: false                 # false: read the log of `data`; true: simulate from `simulation`
  output_prefix: ../results/compare_optimizers_real   # writes PREFIX.csv and PREFIX.md (--output-prefix)
  iteration_log: false            # true: print every backend's iteration table to stderr
  optimizers:                     # one row each; every entry is an `optimizer` section
                                  # (see `pemcal list`), plus an optional `label` for the table
    - {name: gauss_newton}                       # Fisher scoring, Armijo line search
    - {name: nlopt, algorithm: LD_LBFGS}         # NLopt algorithms by NLopt's names
    - {name: nlopt, algorithm: LD_SLSQP}
    - {name: nlopt, algorithm: LD_TNEWTON}
    - {name: nlopt, algorithm: LN_BOBYQA, max_evaluations: 5000}   # derivative-free
    - {name: ceres, line_search_direction: LBFGS}                  # Ceres GradientProblemSolver
    - {name: ceres, line_search_direction: BFGS}
