#!/usr/bin/env bash
# Writes the input into $1.
set -eu
truncate -s 100M "$1/geometry.yaml"
