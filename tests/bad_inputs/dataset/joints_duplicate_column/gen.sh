# Copies the valid dataset of common/ and corrupts it: joints.csv naming q2 twice
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 0, 4, "q2")'
