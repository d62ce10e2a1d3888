#!/usr/bin/env bash
# Writes the input into $1.
set -eu
printf '\177ELF\002\001\001garbage' > "$1/pmcal_mechanism_bad.so"
