# The built-in Gough-Stewart scene written out (docs/rendering.md):
# `pmcal render examples/gough/scene.yaml -o out`.
mechanism: gough
camera: paper
camera_pose:                        # 1.8 m above the base, looking down, +x_B up in the image
  position: [0.2, 0.1, 1.8]
  look_at: [0.0, 0.0, 0.4]
  up: [1.0, 0.0, 0.0]
board: chessboard:7x4:0.025
board_pose:                         # X_ET: face up, centred 2 cm above the platform origin
  position: [-0.075, 0.0375, 0.02]
  rotation_vector: [3.141592, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1, background: 70}
joints:                             # q1..q6 at the workspace centre and at two other poses
  - [0.162516, 0.162516, 0.162516, 0.162516, 0.162516, 0.162516]
  - [0.100735, 0.130506, 0.147275, 0.123471, 0.074142, 0.136091]
  - [0.251675, 0.193248, 0.165549, 0.193225, 0.255378, 0.216830]
