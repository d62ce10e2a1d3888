# Copies the valid dataset of common/ and corrupts it: an infinite board translation
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("board_poses.csv", 9, 4, "inf")'
