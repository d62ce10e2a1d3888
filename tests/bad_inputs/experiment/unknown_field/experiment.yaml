mechanism: i4
measurement: direct
trails: 10
