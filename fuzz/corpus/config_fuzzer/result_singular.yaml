pemcal_result: 1
model: accgyro
parameters:
  accelerometer: {gain_misalignment: [[1, 2, 3], [2, 4, 6], [0, 0, 1]], bias: [0, 0, 0]}
  gyroscope: {bias: [0, 0]}
