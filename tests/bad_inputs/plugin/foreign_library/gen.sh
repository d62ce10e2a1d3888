#!/usr/bin/env bash
# Writes the input into $1.
set -eu
cp "$(/usr/bin/python3 -c "import zlib,re;print(re.search(r\"\S*libz\.so\.1\S*\",open(\"/proc/self/maps\").read()).group(0))")" "$1/pmcal_mechanism_bad.so"
