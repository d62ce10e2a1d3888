# Copies the valid dataset of common/ and corrupts it: a joint value outside the stroke the geometry declares
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'g = (d / "geometry.yaml").read_text().replace("q3: [~, ~]", "q3: [-0.3, 0.3]"); (d / "geometry.yaml").write_text(g); cell("joints.csv", 11, 4, "0.31")'
