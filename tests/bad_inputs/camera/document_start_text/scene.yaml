mechanism: i4
camera: camera.yaml
