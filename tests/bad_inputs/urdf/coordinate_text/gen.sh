#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
sed -e 's/<coordinate name="X" value="0.75"/<coordinate name="X" value="far"/' "$common/urdf-i4.urdf" > "$1/robot.urdf"
