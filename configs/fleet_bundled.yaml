# A fleet of the bundled real logs: the five InvenSense MPU-9150 units of
# data/mikoff_mpu9150, imu_tk's Xsens log (data/imu_tk_xsens) and imucal's
# annotated Ferraris session (data/imucal_annotated), each calibrated with
# the sections its own configs/real/*.yaml (configs/accgyro.yaml for imu0)
# uses: the shared sections below, and per log the keys in which that
# config differs (Xsens: its local gravity; imucal: only D and b_a free, as
# nothing in the session determines G; imu0: free: auto and no extra motion
# noise, as configs/accgyro.yaml).
#   build/pemcal experiment configs/fleet_bundled.yaml
# writes results/fleet_bundled.csv (one row per log), results/fleet_bundled.md
# (verdicts and parameters per sensor) and results/fleet_bundled/<sensor>.yaml
# (each log's result, as `pemcal calibrate` writes it).
# Relative paths in this file are relative to this file's folder.

data:                             # every log's; an entry's `data` overrides keys of it
  units:
    accelerometer: m/s^2
    gyroscope: rad/s
  gap_factor: 5.0

model:                            # every log's; an entry's `model` overrides keys of it
  name: accgyro
  gravity: 9.81
  free:
    - accelerometer.gain_misalignment
    - accelerometer.bias
    - gyroscope.bias
    - gyroscope.gain_misalignment
  motion_accel_sigma: 1.0
  stationary:
    window_s: 0.5
    threshold_factor: 3.0
    min_duration_s: 0.5

optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 50

experiment:
  kind: fleet
  output: ../results/fleet_bundled
  threads: 0                      # logs at once (0: one per core); --threads overrides
  logs:
    - {sensor: imu0, path: ../data/mikoff_mpu9150/imu0.csv,
       model: {free: auto, motion_accel_sigma: 0.0}}
    - ../data/mikoff_mpu9150/imu1.csv           # sensor: the file's stem, imu1
    - ../data/mikoff_mpu9150/imu2.csv
    - ../data/mikoff_mpu9150/imu3.csv
    - ../data/mikoff_mpu9150/imu4.csv
    - {sensor: xsens, path: ../data/imu_tk_xsens/xsens.csv, model: {gravity: 9.81744}}
    - {sensor: imucal, path: ../data/imucal_annotated/annotated_session_canonical.csv,
       model: {free: [accelerometer.gain_misalignment, accelerometer.bias]}}
