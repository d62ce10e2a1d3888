mechanism: i4
camera_pose: {position: [1, 0, 2], look_at: [1, 0, 2], up: [0, 1, 0]}
