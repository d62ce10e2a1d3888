# Copies the valid dataset of common/ and corrupts it: two board poses for one image
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("board_poses.csv", 4, 0, "0002.png")'
