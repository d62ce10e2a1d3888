# Copies the valid dataset of common/ and corrupts it: a BOM and CRLF line ends are accepted; the bad cell is named with its row
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'cell("joints.csv", 6, 2, "0.1.2"); (d / "joints.csv").write_bytes(b"\xef\xbb\xbf" + (d / "joints.csv").read_bytes().replace(b"\n", b"\r\n"))'
