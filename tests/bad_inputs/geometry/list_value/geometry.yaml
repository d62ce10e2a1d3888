mechanism: i4
parameters:
  H: [0.4, 0.5]
