mechanism: i4
camera_pose: {position: [.nan, 0, 2], look_at: [0.75, 0, -0.4], up: [0, 1, 0]}
