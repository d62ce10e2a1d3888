mechanism: i4
parameters:
  L: -0.5
