# A simulated magnetometer experiment: `pemcal simulate` writes a log with
# an accelerometer, a gyroscope and a magnetometer (known parameters),
# `pemcal calibrate` estimates them jointly in one filter.
#   build/pemcal simulate configs/magnetometer_sim.yaml --output results/mag_sim.csv --truth results/mag_sim_truth.yaml
#   build/pemcal calibrate configs/magnetometer_sim.yaml
# Relative paths in this file are relative to this file's folder.

data:
  path: ../results/mag_sim.csv    # the log written by `pemcal simulate`

model:
  name: magnetometer              # accgyro + magnetometer in one EKF (`pemcal list`)
  gravity: 9.81
  free:
    - accelerometer.gain_misalignment   # D
    - accelerometer.bias                # b_a (m/s^2)
    - gyroscope.bias                    # b_g (rad/s)
    - magnetometer.gain_misalignment    # D_m (uT here): soft iron, scale, misalignment, |m|
    - magnetometer.bias                 # o_m (uT): hard iron
    - magnetometer.dip_angle            # delta (rad)
  magnetometer:
    repeats_are_held: true        # an exact repeat is the sensor holding its last value
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

simulation:
  seed: 1
  sample_rate_hz: 100
  initial_orientation_deg: [20, -30, 40]   # roll, pitch, yaw (ZYX), yaw from magnetic north
  profile:                        # a rest, then turns about every body axis, twice (the
    - {rest: 3.0}                 # second time from another attitude): the field and
    - {turn: x, angle_deg: 360, duration: 4.0}   # gravity are seen in many directions
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: x, angle_deg: 90, duration: 1.5}
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: y, angle_deg: 90, duration: 1.5}
    - {rest: 1.0}
    - {turn: x, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
  noise:
    accelerometer_sigma: 0.05     # m/s^2 per axis
    gyroscope_sigma: 0.005        # rad/s per axis
  truth:
    accelerometer:
      gain_misalignment: [[1.02, 0.01, -0.02], [0.0, 0.98, 0.015], [0.0, 0.0, 1.01]]
      bias: [0.1, -0.2, 0.15]     # m/s^2
    gyroscope:
      bias: [0.01, -0.02, 0.015]  # rad/s
  magnetometer:
    gain_misalignment: [[28.0, 1.5, -0.8], [0.6, 25.5, 1.1], [-1.2, 0.4, 27.0]]   # uT
    bias: [3.0, -5.0, 2.0]        # uT (hard iron)
    dip_angle_deg: -68.0          # the field points 68 deg below the horizon
    sigma: 0.2                    # uT per axis
    hold_samples: 2               # the magnetometer runs at half the log's rate (held values)

optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 100

output:
  path: ../results/mag_sim_result.yaml
