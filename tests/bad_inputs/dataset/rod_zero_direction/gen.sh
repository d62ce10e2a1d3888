# Copies the valid dataset of common/ and corrupts it: a zero rod direction
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("leg_lines.csv", 5, 2, "0"); cell("leg_lines.csv", 5, 3, "0"); cell("leg_lines.csv", 5, 4, "0")'
