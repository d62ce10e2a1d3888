#!/usr/bin/env bash
# Writes the input into $1.
set -eu
echo "not a library" > "$1/pmcal_mechanism_bad.so"
