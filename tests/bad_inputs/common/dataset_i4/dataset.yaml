# pmcal dataset (docs/dataset.md)
mechanism: i4
geometry: geometry.yaml
camera: camera.yaml
board: chessboard:7x4:0.04
