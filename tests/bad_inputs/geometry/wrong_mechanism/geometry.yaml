mechanism: gough
parameters:
  L: 1.0
