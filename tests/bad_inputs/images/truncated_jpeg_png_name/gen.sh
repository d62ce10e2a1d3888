# a truncated JPEG under a .png name: the bytes decide
c="$(dirname "$0")/../../common"
head -c 4000 "$c/images_board.jpg" > "$1/view.png"
