mechanism: i4
parameters:
  Lx: 0.9949
