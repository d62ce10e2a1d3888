# Copies the valid dataset of common/ and corrupts it: joints.csv with a header and no row
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'put("joints.csv", lines("joints.csv")[:1])'
