# a PNG header claiming 100000 x 100000 pixels: refused before decoding
c="$(dirname "$0")/../../common"
cp "$c/images_board.png" "$1/view.png"; printf "\000\001\206\240\000\001\206\240" | dd of="$1/view.png" bs=1 seek=16 conv=notrunc 2>/dev/null
