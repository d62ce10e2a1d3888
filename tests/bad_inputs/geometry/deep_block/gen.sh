#!/usr/bin/env bash
# Writes the input into $1.
set -eu
/usr/bin/python3 -c "import sys; sys.stdout.write('mechanism: i4\nparameters:\n' + ''.join(' ' * (i + 1) + 'k%d:\n' % i for i in range(3000)))" > "$1/geometry.yaml"
