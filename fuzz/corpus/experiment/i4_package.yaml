# The paper's I4 experiment (Renaud et al. 2004, section IV), simulated.
# Scene: pmcal's built-in I4 scene (the paper's 1024 x 768 camera, 3.6 mm lens,
# placed as in fig. 7); nominal geometry: the a priori values of Table I.
mechanism: i4
# A ChArUco board (8 x 6 squares of 5 cm), face up on a 0.3 m mast above the end-effector
# and centred on it, like the built-in scene's chessboard: seen whole, above the rods.
# (Centred on E, under the rods, half of its images had most corners hidden, and the
# corners refined beside a rod biased the pose by up to 10 sd.)
board: charuco:8x6:0.05:0.037
board_pose: {position: [-0.15, 0.1, 0.3], rotation_vector: [3.141592653589793, 0.0, 0.0]}
truth:  # the combinations the paper identified with the proposed method (Table I)
  parameters: {L: 0.9949, D: 0.0703, q02: 1.3886, q04: 1.3890}
pose_sets: {base_rotation: 20, base_translation: 20, identification: 20, validation: 10,
            line: 11, line_length: 0.5, locked: 3}
measurement: images   # trial 0 through rendered images and the observers
noise: matched        # Monte Carlo trials: the noise the observers achieved in trial 0
seed: 1
methods: [ikm, legs4, legs, jacobian, joint]
proposed: jacobian
trials: 200
noise_scales: [1]
