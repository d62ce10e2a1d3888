# A quick experiment on the out-of-tree 3-RPR (docs/adding_a_mechanism.md, step 9;
# scripts/check_walkthrough.sh runs it in CI):
#   pmcal experiment experiment.yaml -o report
# Trial 0 renders the session below and measures it with the built-in board and legs
# observers; the Monte Carlo trials use direct observations with the noise those
# observers achieved. The scene and the session are those of session.yaml.
mechanism: rpr3
camera: paper
camera_pose: {position: [0.12, 0.125, 1.0], look_at: [0.0, 0.125, 0.0], up: [0.0, 1.0, 0.0]}
board: chessboard:7x5:0.025
board_pose: {position: [-0.075, 0.05, 0.05], rotation_vector: [3.141592653589793, 0.0, 0.0]}
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1, background: 70}
truth:
  parameters: {a2_x: 0.4520, a3_x: -0.0015, a3_y: 0.5025, b2_y: 0.1288, b3_x: -0.1512,
               b3_y: 0.0010, l0_1: 0.3020, l0_2: 0.2985, l0_3: 0.3012}
pose_sets: {base_rotation: 0, base_translation: 0, identification: 15, validation: 6,
            line: 5, line_length: 0.15, locked: 0}
measurement: images
noise: matched
seed: 1
# ikm: board poses only; legs: leg lines only; joint: both; jacobian: J from the leg
# lines (each row of a 3-RPR's J is its leg's line, rpr3.cpp). A method that pmcal
# refuses for this mechanism is reported in results.json, the others still run.
methods: [ikm, legs, joint, jacobian]
proposed: legs
trials: 20
noise_scales: [1]
