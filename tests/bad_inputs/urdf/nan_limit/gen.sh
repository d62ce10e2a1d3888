#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
sed -e 's/lower="-0.6954962030773584"/lower="nan"/' "$common/urdf-i4.urdf" > "$1/robot.urdf"
