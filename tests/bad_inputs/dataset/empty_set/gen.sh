# Copies the valid dataset of common/ and corrupts it: an empty pose set
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 4, 1, "  ")'
