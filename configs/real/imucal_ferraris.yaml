# imucal's annotated example session (data/imucal_annotated/PROVENANCE.md):
# a Ferraris protocol at 204.8 Hz, six static poses (each axis up, then down)
# and three 360 deg turns, each about the axis pointing up. Only the
# annotated parts were kept; the log marks each cut with a 10 s time jump, so
# it is read as nine parts (data.gap_factor), each filtered on its own with
# the shared parameters. Rest statistics (b_g, Sigma_a, Sigma_g) come from
# the first part, the 5 s x-up pose.
#   build/pemcal calibrate configs/real/imucal_ferraris.yaml
# Relative paths in this file are relative to this file's folder.
#
# Free: the accelerometer's D and b_a. The static parts give the scales and
# biases (the calibrated norm must be g in six opposite poses); D's
# off-diagonal entries rest on the small tilts of the hand-held turns only
# (the poses are axis-aligned) and shift with motion_accel_sigma, so compare
# only scales and biases (docs/results.md, "Real recordings"). The gyroscope gain is
# not free: every turn is about the vertical, which the accelerometer cannot
# see, so nothing in this session determines G.

data:
  path: ../../data/imucal_annotated/annotated_session_canonical.csv
  units:
    accelerometer: m/s^2          # the nominal conversion of the a.u. (2048 per g)
    gyroscope: rad/s              # (16.4 a.u. per deg/s)
  gap_factor: 5.0                 # the 10 s jumps are 2048 median periods: nine parts

model:
  name: accgyro
  gravity: 9.81                   # m/s^2, imucal's default for the Ferraris fit
  free:
    - accelerometer.gain_misalignment       # D (full: the gyroscope frame is the reference)
    - accelerometer.bias                    # b_a, m/s^2
  # The turns are by hand about a vertical axis that does not pass through
  # the sensor: centripetal acceleration, covered by this much extra
  # accelerometer noise (s.d., m/s^2) on the moving samples.
  motion_accel_sigma: 1.0
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 50

output:
  path: ../../results/real/imucal_ferraris_result.yaml
