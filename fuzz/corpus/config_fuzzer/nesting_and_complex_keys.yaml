model:
  name: accgyro
  free: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[x]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
? [complex, key]
: value
"": empty key
