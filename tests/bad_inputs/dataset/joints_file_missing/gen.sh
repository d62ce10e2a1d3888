# Copies the valid dataset of common/ and corrupts it: dataset.yaml names a joints file that does not exist
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  '(d / "dataset.yaml").write_text((d / "dataset.yaml").read_text() + "joints: nothere.csv\n")'
