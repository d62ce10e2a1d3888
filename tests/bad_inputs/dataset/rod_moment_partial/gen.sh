# Copies the valid dataset of common/ and corrupts it: a moment given in part
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("leg_lines.csv", 5, 6, "")'
