# a PNG whose compressed data is overwritten (its CRC fails)
c="$(dirname "$0")/../../common"
cp "$c/images_board.png" "$1/view.png"; printf "\377\377\377\377\377\377\377\377" | dd of="$1/view.png" bs=1 seek=60 conv=notrunc 2>/dev/null
