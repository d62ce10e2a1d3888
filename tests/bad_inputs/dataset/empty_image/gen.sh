# Copies the valid dataset of common/ and corrupts it: an empty image name
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 4, 0, "")'
