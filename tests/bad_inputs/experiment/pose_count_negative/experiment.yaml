mechanism: i4
measurement: direct
pose_sets: {validation: -1}
