# Copies the valid dataset of common/ and corrupts it: a board pose for an image joints.csv does not have
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("board_poses.csv", 4, 0, "9999.png")'
