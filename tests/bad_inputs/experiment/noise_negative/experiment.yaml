mechanism: i4
measurement: direct
noise: {board_position: 1e-4, board_angle: 1e-3, leg_direction: -1e-3, leg_moment: 1e-3}
