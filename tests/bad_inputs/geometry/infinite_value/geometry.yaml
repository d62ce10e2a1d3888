mechanism: i4
parameters:
  H: .inf
