mechanism: i4
parameters:
  ? [L, D]
  : 1.0
