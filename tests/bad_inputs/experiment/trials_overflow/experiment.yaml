mechanism: i4
measurement: direct
trials: 1500000000
