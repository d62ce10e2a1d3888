#!/usr/bin/env bash
# Writes the input into $1.
set -eu
/usr/bin/python3 -c "import sys; sys.stdout.write('<robot name=\"x\">' + '<a>' * 100000 + '</a>' * 100000 + '</robot>\n')" > "$1/robot.urdf"
