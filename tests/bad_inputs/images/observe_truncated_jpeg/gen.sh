# The valid dataset of common/ with an images folder whose first image is truncated.
set -e
c="$(dirname "$0")/../../common"
cp -r "$c/dataset_i4" "$1/ds"
echo "images: images" >> "$1/ds/dataset.yaml"
mkdir "$1/ds/images"
head -c 2600 "$c/images_board.jpg" > "$1/ds/images/0000.png"
