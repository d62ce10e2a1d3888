# a PNG without its IEND chunk
c="$(dirname "$0")/../../common"
head -c 300 "$c/images_board.png" > "$1/view.png"
