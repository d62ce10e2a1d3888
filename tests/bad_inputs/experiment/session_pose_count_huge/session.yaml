mechanism: i4
pose_sets: {base_rotation: 1000000000}
