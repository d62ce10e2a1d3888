# The 3-RPR's built-in scene (docs/adding_a_mechanism.md, step 6), shipped with the plugin
# in <prefix>/share/pmcal/mechanisms/rpr3/: a scene, session or experiment file naming
# `mechanism: rpr3` starts from it.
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
