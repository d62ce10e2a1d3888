# Copies the valid dataset of common/ and corrupts it: joint values no assembly has: the two legs of a pair would cross
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 12, 3, "1.5")'
