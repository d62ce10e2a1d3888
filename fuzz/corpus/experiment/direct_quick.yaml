# A quick Monte Carlo campaign on the I4, direct observations only (no images):
# the built-in I4 scene, the paper's truth, the noise given below.
mechanism: i4
truth:
  parameters: {L: 0.9949, D: 0.0703, q02: 1.3886, q04: 1.3890}
pose_sets: {base_rotation: 20, base_translation: 20, identification: 20, validation: 10, line: 11, locked: 3}
measurement: direct
noise: {board_position: 1.0e-4, board_angle: 5.0e-4, leg_direction: 1.0e-3, leg_moment: 1.0e-3}
seed: 3
methods: [ikm, legs4, legs, jacobian, joint]
trials: 10
