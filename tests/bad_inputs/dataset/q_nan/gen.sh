# Copies the valid dataset of common/ and corrupts it: a NaN joint value
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 3, 3, "NaN")'
