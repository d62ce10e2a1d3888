#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
sed -e 's/<robot name/<robut name/' -e 's#</robot>#</robut>#' "$common/urdf-i4.urdf" > "$1/robot.urdf"
