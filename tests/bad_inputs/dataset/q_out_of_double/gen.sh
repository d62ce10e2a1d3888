# Copies the valid dataset of common/ and corrupts it: a joint value beyond the range of a double
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 7, 5, "-1e400")'
