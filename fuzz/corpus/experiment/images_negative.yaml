mechanism: i4
measurement: images
pose_sets: {identification: -3}
trials: 0
