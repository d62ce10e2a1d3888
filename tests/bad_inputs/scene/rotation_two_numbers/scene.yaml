mechanism: i4
board_pose: {position: [0, 0, 0.3], rotation_vector: [3.14, 0]}
