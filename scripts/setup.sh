#!/usr/bin/env bash
# Installs pmcal's dependencies (Debian 12 packages) and builds it in build/.
set -euo pipefail
cd "$(dirname "$0")/.."

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo=sudo; fi
mapfile -t packages < scripts/debian-packages.txt
if dpkg -s "${packages[@]}" > /dev/null 2>&1; then
  echo "setup: the Debian packages are installed"
else
  $sudo apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${packages[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
