pemcal_result: 1
model: accgyro
parameters:
  accelerometer:
    gain_misalignment: [[1.01, 0.002, -0.003], [0, 0.99, 0.001], [0, 0, 1.02]]
    bias: [0.1, -0.2, 0.15]
  gyroscope:
    bias: [0.01, -0.02, 0.015]
    gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
