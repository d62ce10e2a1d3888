mechanism: i4
camera: paper
joints: [[1e308, 0, 0, 0], [.nan]]
board: charuco:7x5:0.04:0.05
render: {supersampling: -1, seed: -7}
