mechanism: i4
parameters: {L: -1.0}
