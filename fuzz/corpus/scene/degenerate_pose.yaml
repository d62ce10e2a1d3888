mechanism: i4
camera_pose: {position: [0, 0, 0], look_at: [0, 0, 0], up: [0, 0, 1]}
joints: joints.csv
