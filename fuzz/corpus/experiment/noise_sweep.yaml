# For which noise levels does the ranking of the methods hold? Direct observations
# only (fast), the base noise being what the observers achieved on the default
# experiment's images (docs/experiments.md), scaled from a tenth to ten times.
mechanism: i4
truth:
  parameters: {L: 0.9949, D: 0.0703, q02: 1.3886, q04: 1.3890}
pose_sets: {base_rotation: 20, base_translation: 20, identification: 20, validation: 10,
            line: 0, locked: 3}
measurement: direct
noise: {board_position: 1.0e-4, board_angle: 5.0e-4, leg_direction: 1.0e-3, leg_moment: 1.0e-3}
seed: 2
methods: [ikm, legs4, legs, jacobian, joint]
trials: 40
noise_scales: [0.1, 0.3, 1, 3, 10]
noise_scaled: all   # all, legs or boards: which measurements the factors scale
