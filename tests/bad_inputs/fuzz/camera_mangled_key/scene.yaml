mechanism: i4
camera: camera.yaml
joints:
  - [-0.0525, 0.1293, -0.0525, 0.1317]
