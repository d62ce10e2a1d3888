#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
head -c 6000 "$common/urdf-i4.urdf" > "$1/robot.urdf"
