mechanism: i4
camera: nowhere.yaml
