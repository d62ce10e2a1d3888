#!/usr/bin/env bash
# Writes the input into $1.
set -eu
/usr/bin/python3 -c "import sys; sys.stdout.write('mechanism: i4\nrender: ' + '{a: ' * 50000 + '1' + '}' * 50000 + '\n')" > "$1/scene.yaml"
