#!/usr/bin/env bash
# Writes the input into $1.
set -eu
: > "$1/pmcal_mechanism_bad.so"
