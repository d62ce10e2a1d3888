# One simulated calibration session of the 3-RPR, written as a dataset
# (docs/adding_a_mechanism.md, step 7):
#   pmcal simulate session.yaml -o session     then   pmcal observe session
# The scene is scene.yaml's (without its joints: the pose sets below make them).
mechanism: rpr3
camera: paper
camera_pose: {position: [0.12, 0.125, 1.0], look_at: [0.0, 0.125, 0.0], up: [0.0, 1.0, 0.0]}
board: chessboard:7x5:0.025
board_pose: {position: [-0.075, 0.05, 0.05], rotation_vector: [3.141592653589793, 0.0, 0.0]}
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1, background: 70}
truth:    # the robot as built: the free parameters off their nominal values by 1 to 2.5 mm
  parameters: {a2_x: 0.4520, a3_x: -0.0015, a3_y: 0.5025, b2_y: 0.1288, b3_x: -0.1512,
               b3_y: 0.0010, l0_1: 0.3020, l0_2: 0.2985, l0_3: 0.3012}
# No base_rotation / base_translation sets (only the jacobian method reads them) and no
# locked sets (legs4 is the I4's); a short line along x_B for the straightness check.
pose_sets: {base_rotation: 0, base_translation: 0, identification: 15, validation: 6,
            line: 5, line_length: 0.15, locked: 0}
measurement: images
seed: 1
