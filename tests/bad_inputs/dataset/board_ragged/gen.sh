# Copies the valid dataset of common/ and corrupts it: a board_poses.csv row cut short
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'ls = lines("board_poses.csv"); ls[6] = ",".join(ls[6].split(",")[:8]); put("board_poses.csv", ls)'
