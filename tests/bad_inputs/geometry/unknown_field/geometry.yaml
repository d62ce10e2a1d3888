mechanism: i4
parameters:
  L: 1.0
tolerance: 3
