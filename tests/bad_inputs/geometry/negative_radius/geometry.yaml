mechanism: i4
parameters:
  rod_radius: -0.008
