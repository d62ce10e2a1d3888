mechanism: i4
measurement: direct
trials: 99999999999
