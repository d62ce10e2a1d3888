#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
sed -e 's/radius="0.008"/radius="-0.008"/g' "$common/urdf-i4.urdf" > "$1/robot.urdf"
