#!/usr/bin/env bash
# Writes the input into $1.
set -eu
printf 'mechanism: i4\ncamera: camera.yaml\n' > "$1/scene.yaml"
/usr/bin/python3 -c "import sys; sys.stdout.write('%YAML:1.0\n---\nimage_width: ' + '[' * 100000 + ']' * 100000 + '\n')" > "$1/camera.yaml"
