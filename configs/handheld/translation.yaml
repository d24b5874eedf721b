# A simulated hand-held calibration: the hand moves along a path during each turn (0.1-0.3 m,
# 1-3 out-and-back excursions, acceleration at 0.25-1.5 Hz), which the model does not describe,
# on the poster's protocol of configs/accgyro_sim.yaml (here a 3 s first rest and 2 s rests).
# It is calibrated with the model section of configs/accgyro.yaml (free: auto), as a user would:
#   build/pemcal simulate configs/handheld/translation.yaml --output results/handheld_translation.csv --truth results/handheld_translation_truth.yaml
#   build/pemcal calibrate configs/handheld/translation.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../../results/handheld_translation.csv   # the log written by `pemcal simulate`
  units:
    accelerometer: m/s^2          # m/s^2 | g
    gyroscope: rad/s              # rad/s | deg/s

model:                            # as configs/accgyro.yaml
  name: accgyro
  gravity: 9.81                   # m/s^2 (also used by the simulation)
  free: auto                      # D, b_a and the blocks the recording supports (docs/model.md)
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

simulation:
  seed: 1                         # overridden by --seed
  sample_rate_hz: 100
  initial_orientation_deg: [0, 0, 0]   # roll, pitch, yaw (ZYX)
  profile:                        # rest, one 360 deg turn about each body axis
    - {rest: 3.0}
    - {turn: x, angle_deg: 360, duration: 4.0}
    - {rest: 2.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 2.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 2.0}
  noise:                          # a MEMS unit, as configs/accgyro_sim.yaml
    accelerometer_sigma: 0.3      # m/s^2 per axis
    gyroscope_sigma: 0.1          # rad/s per axis
  truth:
    accelerometer:
      gain_misalignment: [[1.05, 0.02, -0.03], [0.01, 0.96, 0.04], [-0.02, 0.03, 1.02]]
      bias: [0.1, -0.2, 0.15]     # m/s^2
    gyroscope:
      bias: [0.01, -0.02, 0.015]  # rad/s
  translation:                    # per turn: p(t) = A d sin^4(pi n t / T), d a random direction
    amplitude_m: [0.1, 0.3]       # A uniform in [min, max] (m, within [0, 0.5])
    cycles: [1, 3]                # n, out-and-back excursions, a whole number in [min, max]
                                  # content at n/T and 2n/T Hz: 0.25-1.5 Hz for these 4 s turns

optimizer:                        # as configs/accgyro.yaml
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 50

output:
  path: ../../results/handheld_translation_result.yaml
