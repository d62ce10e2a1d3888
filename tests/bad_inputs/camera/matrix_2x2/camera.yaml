%YAML:1.0
---
image_width: 1024
image_height: 768
camera_matrix: !!opencv-matrix
   rows: 2
   cols: 2
   dt: d
   data: [ 774.19, 0, 0, 774.19 ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0, 0, 0, 0, 0 ]
