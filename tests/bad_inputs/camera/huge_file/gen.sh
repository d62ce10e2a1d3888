#!/usr/bin/env bash
# Writes the input into $1.
set -eu
printf 'mechanism: i4\ncamera: camera.yaml\n' > "$1/scene.yaml"
truncate -s 100M "$1/camera.yaml"
