mechanism: i4
measurement: direct
trials: 0
