mechanism: i4
parameters:
  ~: 1.0
