# The 3-RPR seen from above (docs/adding_a_mechanism.md, step 6):
#   pmcal render scene.yaml -o render --overlay-truth
# rpr3 has no built-in scene, so camera_pose and board are required.
mechanism: rpr3
camera: paper                       # 1024 x 768 px, 3.6 mm lens (774 px focal length)
camera_pose:                        # X_BC: 1 m above the plane of motion, looking down,
  position: [0.12, 0.125, 1.0]      # tilted 7 degrees along x_B (no exactly fronto-parallel board),
  look_at: [0.0, 0.125, 0.0]        # over the middle of the base triangle,
  up: [0.0, 1.0, 0.0]               # x_B along the image rows
board: chessboard:7x5:0.025         # 7 x 5 inner corners, 0.25 x 0.2 m with its margin: the legs stay visible
board_pose:                         # X_ET: face up (z_T = -z_B), centred 5 cm above E
  position: [-0.075, 0.05, 0.05]
  rotation_vector: [3.141592653589793, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1, background: 70}
joints:                             # q1..q3 at (x, y, theta) = (0, 0, 0), (0.06, -0.04, 0.25), (-0.05, 0.08, -0.3)
  - [0.238540, 0.233877, 0.222015]
  - [0.323332, 0.197821, 0.283386]
  - [0.170548, 0.281977, 0.122486]
