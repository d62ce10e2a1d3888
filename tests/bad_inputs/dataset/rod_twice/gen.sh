# Copies the valid dataset of common/ and corrupts it: two lines for one rod of one image
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("leg_lines.csv", 3, 1, "1")'
