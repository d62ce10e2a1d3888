mechanism: i4
board: chessboard:7x4:0.04
board: chessboard:9x6:0.03
