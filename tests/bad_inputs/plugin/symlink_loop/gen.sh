#!/usr/bin/env bash
# Writes the input into $1.
set -eu
ln -s pmcal_mechanism_bad.so "$1/pmcal_mechanism_bad.so"
