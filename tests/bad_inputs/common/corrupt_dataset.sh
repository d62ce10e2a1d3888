#!/usr/bin/env bash
# For the dataset cases' gen.sh: copies the valid dataset_i4 beside this script to OUT/ds,
# then runs the Python statements given on it, with d (the copy's folder), lines(name),
# put(name, lines) and cell(name, row, column, value) defined.
#   corrupt_dataset.sh OUT STATEMENTS
set -e
cp -r "$(dirname "$0")/dataset_i4" "$1/ds"
/usr/bin/python3 - "$1/ds" "$2" <<'PY'
import sys, pathlib
d = pathlib.Path(sys.argv[1])
def lines(name): return (d / name).read_text().split("\n")
def put(name, ls): (d / name).write_text("\n".join(ls))
def cell(name, row, col, value):
    ls = lines(name); cells = ls[row].split(","); cells[col] = value; ls[row] = ",".join(cells); put(name, ls)
exec(sys.argv[2])
PY
