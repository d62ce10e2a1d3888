#!/usr/bin/env bash
# Writes the input into $1.
set -eu
echo "not a library" > "$1/pmcal_method_bad.so"
