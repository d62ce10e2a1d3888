mechanism: i4
measurement: direct
trials: 2.5
