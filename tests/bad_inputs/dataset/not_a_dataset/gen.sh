# Copies the valid dataset of common/ and corrupts it: a folder without dataset.yaml
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  '(d / "dataset.yaml").unlink()'
