mechanism: i4
parameters:
  L: 0.9949
parameters:
  D: 0.07
