#!/usr/bin/env bash
# Writes the input into $1.
set -eu
common="$(cd "$(dirname "$0")/../../common" && pwd)"
sed -e 's/mechanism="i4"/mechanism="i9"/' "$common/urdf-i4.urdf" > "$1/robot.urdf"
