mechanism: i4
measurement: direct
truth:
  tolerances: {L: -0.001}
