#!/usr/bin/env bash
# Writes the input into $1.
set -eu
mkdir "$1/shard1"
/usr/bin/python3 -c "import sys; sys.stdout.write('[' * 100000 + ']' * 100000)" > "$1/shard1/results.json"
