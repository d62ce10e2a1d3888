mechanism: i4
camera_position: [1, 0, 2]
