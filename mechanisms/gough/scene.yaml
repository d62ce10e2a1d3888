# The Gough-Stewart platform's built-in scene (docs/rendering.md). A scene or experiment
# file naming `mechanism: gough` starts from it.
mechanism: gough
camera: paper
# 1.8 m above the base, 0.95 m above the platform's mid height, looking down: the six legs
# spread around the board, none in front of another.
camera_pose: {position: [0.2, 0.1, 1.8], look_at: [0.0, 0.0, 0.4], up: [1.0, 0.0, 0.0]}
board: chessboard:7x4:0.025
# Horizontal, printed face up (z_T = -z_B), centred 2 cm above the platform origin.
board_pose:
  position: [-0.075, 0.037500000000000006, 0.02]
  rotation_vector: [3.141592653589793, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1}
