mechanism: i4
measurement: direct
pose_sets: {line_length: 0}
