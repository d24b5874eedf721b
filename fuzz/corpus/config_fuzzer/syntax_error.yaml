model: {name: accgyro
optimizer: [
