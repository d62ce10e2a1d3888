# Copies the valid dataset of common/ and corrupts it: joints.csv without its q4 column
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'ls = lines("joints.csv"); put("joints.csv", [",".join(l.split(",")[:5]) for l in ls])'
