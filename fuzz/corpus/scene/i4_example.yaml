# The built-in I4 scene written out (docs/rendering.md): `pmcal render examples/i4/scene.yaml -o out`.
mechanism: i4
geometry: true-geometry.yaml        # relative to this file; omit for the nominal geometry
camera: paper                       # 1024 x 768, 3.6 mm lens; or an OpenCV intrinsics file
camera_pose:                        # above the workspace, looking down, x_B along the rows
  position: [1.05, 0.0, 1.9]
  look_at: [0.75, 0.0, -0.4]
  up: [0.0, 1.0, 0.0]
board: chessboard:7x4:0.04
board_pose:                         # X_ET: face up on a 0.3 m mast, centred on E
  position: [-0.12, 0.06, 0.3]
  rotation_vector: [3.141592653589793, 0.0, 0.0]
render: {supersampling: 4, blur_sigma_px: 0.5, noise_sd: 1.0, seed: 1, background: 70}
joints:                             # encoder values q1..q4, or a CSV file with columns q1..q4
  - [-0.0525, 0.1293, -0.0525, 0.1317]
  - [-0.1, 0.1, -0.05, 0.15]
