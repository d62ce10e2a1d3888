# Copies the valid dataset of common/ and corrupts it: one corrupt encoder value, q1 = 1e308, in a base_rotation row (calibrate exited 0 with L = 2.64 m)
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 3, 2, "1e308")'
