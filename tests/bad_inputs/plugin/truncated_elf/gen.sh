#!/usr/bin/env bash
# Writes the input into $1.
set -eu
head -c 3000 "$(command -v ls)" > "$1/pmcal_mechanism_bad.so"
