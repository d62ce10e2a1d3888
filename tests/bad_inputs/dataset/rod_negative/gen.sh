# Copies the valid dataset of common/ and corrupts it: a negative rod index
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("leg_lines.csv", 3, 1, "-1")'
