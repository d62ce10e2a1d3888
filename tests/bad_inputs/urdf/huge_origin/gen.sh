#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
sed -e '0,/xyz="0 -0.4 0"/s//xyz="1e300 -0.4 0"/' "$common/urdf-i4.urdf" > "$1/robot.urdf"
