mechanism: i4
board: chessboard:2x2:0.04
