mechanism: i4
measurement: direct
pose_sets: {identification: 100000000}
