mechanism: i4
parameters:
  L: long
