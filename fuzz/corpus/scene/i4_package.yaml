# The I4's built-in scene (docs/rendering.md): the paper's camera placed as in fig. 7 of
# Renaud et al. 2004. A scene or experiment file naming `mechanism: i4` starts from it.
mechanism: i4
camera: paper
# Above the workspace centre, looking down, tilted slightly along x_B: the planes of the
# four parallelograms all pass below it, so the two rods of every leg stay apart in the
# image over the whole workspace; x_B runs along the image rows (the long side), where the
# legs spread most.
camera_pose: {position: [1.05, 0.0, 1.9], look_at: [0.75, 0.0, -0.4], up: [0.0, 1.0, 0.0]}
board: chessboard:7x4:0.04
# Horizontal, printed face up (z_T = -z_B), centred on a 0.3 m mast above E, where it
# turns with the end-effector without meeting the rods. (The position is minus the board
# centre in T, 0.12 x 0.06 m, in doubles as BoardSpec computes it.)
board_pose:
  position: [-0.12000000000000001, 0.06000000000000001, 0.3]
  rotation_vector: [3.141592653589793, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1}
