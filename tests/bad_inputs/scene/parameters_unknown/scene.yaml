mechanism: i4
parameters: {Lx: 1.0}
