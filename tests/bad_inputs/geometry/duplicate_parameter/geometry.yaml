mechanism: i4
parameters:
  L: 0.9949
  D: 0.0703
  L: 1.2
