#!/usr/bin/env bash
# scripts/check_generic_code.sh: passes on the source tree, and fails, naming the line, on a
# copy with a mechanism name, an I4 parameter or a plugin-name comparison planted.
#   tests/check_generic_code_test.sh SOURCE_DIR
set -euo pipefail
source_dir=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_generic_code_test: $*" >&2; exit 1; }

"$source_dir/scripts/check_generic_code.sh" "$source_dir" >/dev/null ||
  fail "the source tree does not pass"

plant() {  # plant FILE LINE: a fresh copy with LINE appended to FILE must fail, naming it
  rm -rf "$work/tree" && mkdir -p "$work/tree"
  cp -r "$source_dir"/{scripts,core,loader,urdf,identification,vision,observers,experiment,apps,mechanisms,examples} \
    "$work/tree/"
  echo "$2" >>"$work/tree/$1"
  if "$work/tree/scripts/check_generic_code.sh" "$work/tree" >"$work/out" 2>&1; then
    fail "planted in $1, not found: $2"
  fi
  grep -qF -- "$1:" "$work/out" && grep -qF -- "$2" "$work/out" || {
    cat "$work/out" >&2
    fail "planted in $1, the report does not name it: $2"
  }
}
plant vision/src/observe.cpp '  if (model.name() == "i4") return;'
plant experiment/src/report.cpp '  const bool paper = mechanism == "gough";'
plant apps/eval_command.cpp '  geometry.set("q02", 1.4);'
plant vision/src/observe.cpp '  if (observer->name() == "legs") samples[k].rods.clear();'
plant core/src/camera_pose.cpp '#include "i4_kernel.hpp"'
plant experiment/src/session.cpp '  if (name == "rpr3") return;'
echo "check_generic_code_test: 6 planted lines found, the tree passes"
