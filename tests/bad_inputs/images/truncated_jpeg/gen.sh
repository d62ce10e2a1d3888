# a JPEG cut at half its length (decoded as a partly grey image with exit 0 before)
c="$(dirname "$0")/../../common"
head -c 2600 "$c/images_board.jpg" > "$1/view.jpg"
