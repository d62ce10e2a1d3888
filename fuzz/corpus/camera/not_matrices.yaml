%YAML:1.0
---
image_width: 1280
image_height: 960
camera_matrix: [1, 2, 3]
distortion_coefficients: {a: 1}
