# Copies the valid dataset of common/ and corrupts it: a negative board standard deviation
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("board_poses.csv", 2, 8, "-1e-3")'
