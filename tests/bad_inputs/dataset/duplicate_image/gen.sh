# Copies the valid dataset of common/ and corrupts it: an image named in two rows of joints.csv
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 5, 0, "0001.png")'
