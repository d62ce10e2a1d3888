mechanism: i4
parameters: {L: 1e308, H: -0.0}
free: [nope]
