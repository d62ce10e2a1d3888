# The built-in H4 scene written out (docs/rendering.md): `pmcal render examples/h4/scene.yaml -o out`.
mechanism: h4
camera: paper
camera_pose:                        # above the workspace, looking down, x_B along the rows
  position: [0.25, 0.0, 1.6]
  look_at: [0.0, 0.0, -0.3]
  up: [0.0, 1.0, 0.0]
board: chessboard:7x4:0.04
board_pose:                         # X_ET: face up, centred 0.1 m above E
  position: [-0.12, 0.06, 0.1]
  rotation_vector: [3.141592653589793, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1, background: 70}
joints:                             # q1..q4 at (0, 0, -0.6, 0) and (0.1, -0.05, -0.5, 0.3)
  - [0.108237, 0.108237, 0.108237, 0.108237]
  - [0.175782, 0.121832, 0.247243, 0.235104]
