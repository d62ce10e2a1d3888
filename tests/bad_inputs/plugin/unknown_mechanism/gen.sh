#!/usr/bin/env bash
# Writes the input into $1.
set -eu
:
