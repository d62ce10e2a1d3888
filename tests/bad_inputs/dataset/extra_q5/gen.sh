# Copies the valid dataset of common/ and corrupts it: a q5 column for a 4-actuator mechanism
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'ls = lines("joints.csv"); put("joints.csv", [l + (",q5" if i == 0 else ",0") if l else l for i, l in enumerate(ls)])'
