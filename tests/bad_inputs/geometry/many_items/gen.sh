#!/usr/bin/env bash
# Writes the input into $1.
set -eu
/usr/bin/python3 -c "import sys; sys.stdout.write('mechanism: i4\nfixed: [' + 'H,' * 1200000 + 'H]\n')" > "$1/geometry.yaml"
