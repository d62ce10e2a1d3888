mechanism: i4
measurement: direct
truth:
  parameters: {L: -0.9949}
