#!/usr/bin/env bash
# Writes the input into $1.
set -eu
cp /bin/true "$1/pmcal_mechanism_bad.so"
