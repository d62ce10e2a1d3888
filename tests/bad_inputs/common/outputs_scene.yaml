# A small direct-path session of the I4 (pmcal simulate): for the outputs cases.
mechanism: i4
pose_sets: {base_rotation: 10, base_translation: 10, identification: 16, validation: 6, line: 5, locked: 0}
measurement: direct
noise: {board_position: 1.0e-4, board_angle: 5.0e-4, leg_direction: 1.0e-3, leg_moment: 1.0e-3}
seed: 3
