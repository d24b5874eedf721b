base: &m {name: accgyro, gravity: 9.81}
model: *m
data: &d {path: log.csv, units: *m}
optimizer: {<<: *d, name: gauss_newton}
output: {path: *m}
simulation: &s [*m, *d]
