# Copies the valid dataset of common/ and corrupts it: an empty pose set
set -e
cp -r "$(dirname "$0")/../../common/dataset_i4" "$1/ds"
/usr/bin/python3 - "$1/ds" <<'PY'
import sys, pathlib
d = pathlib.Path(sys.argv[1])
def lines(name): return (d / name).read_text().split("\n")
def put(name, ls): (d / name).write_text("\n".join(ls))
def cell(name, row, col, value):
    ls = lines(name); cells = ls[row].split(","); cells[col] = value; ls[row] = ",".join(cells); put(name, ls)
cell("joints.csv", 4, 1, "  ")
PY
