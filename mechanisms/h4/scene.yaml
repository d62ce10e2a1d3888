# The H4's built-in scene (docs/rendering.md). A scene or experiment file naming
# `mechanism: h4` starts from it.
mechanism: h4
camera: paper
# Above the workspace, looking down a little off-centre along x_B: the four legs as an X
# around the board, the two rods of each leg apart.
camera_pose: {position: [0.25, 0.0, 1.6], look_at: [0.0, 0.0, -0.3], up: [0.0, 1.0, 0.0]}
board: chessboard:7x4:0.04
# Horizontal, printed face up (z_T = -z_B), centred 0.1 m above E.
board_pose:
  position: [-0.12000000000000001, 0.06000000000000001, 0.1]
  rotation_vector: [3.141592653589793, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1}
