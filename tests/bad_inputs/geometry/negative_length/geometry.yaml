mechanism: i4
parameters:
  L: -0.99
  D: 0.0703
