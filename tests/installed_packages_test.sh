#!/usr/bin/env bash
# An installed pmcal finds its mechanism packages and default experiment under its own
# prefix (relative to the installed plugins), not in the build tree.
#   tests/installed_packages_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
source_dir=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "installed_packages_test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" 2>&1 ||
  { cat "$work/install.log" >&2; fail "cmake --install failed"; }
pmcal="$work/prefix/bin/pmcal"
share="$work/prefix/share/pmcal"
for m in i4 h4 gough; do
  for f in "$source_dir"/mechanisms/$m/*.yaml; do
    cmp -s "$f" "$share/mechanisms/$m/$(basename "$f")" || fail "not installed: $share/mechanisms/$m/$(basename "$f")"
  done
done
# The build tree out of reach: a renamed copy of the install must still work.
mv "$work/prefix" "$work/moved"
pmcal="$work/moved/bin/pmcal"
"$pmcal" experiment --print-default >"$work/default.yaml" || fail "pmcal experiment --print-default failed"
cmp -s "$work/default.yaml" "$source_dir/mechanisms/i4/experiment.yaml" ||
  fail "the installed default experiment is not mechanisms/i4/experiment.yaml"
# A scene naming only the mechanism: the rest from the installed package's scene.yaml.
printf 'mechanism: gough\nrender: {supersampling: 1}\n' >"$work/scene.yaml"
(cd "$work" && "$pmcal" render scene.yaml -o render >"$work/render.log" 2>&1) ||
  { cat "$work/render.log" >&2; fail "pmcal render of a gough scene failed"; }
[[ -s "$work/render/0.png" ]] || fail "pmcal render wrote no image"
# Without the package's scene.yaml the same scene is refused, naming the file looked for.
rm "$work/moved/share/pmcal/mechanisms/gough/scene.yaml"
if (cd "$work" && "$pmcal" render scene.yaml -o render2 >"$work/render2.log" 2>&1); then
  fail "a scene of a mechanism without scene.yaml was rendered"
fi
grep -qF "missing field 'camera_pose' (mechanism 'gough' has no built-in scene: mechanism 'gough' ships no scene.yaml (looked for $work/moved/share/pmcal/mechanisms/gough/scene.yaml))" "$work/render2.log" ||
  { cat "$work/render2.log" >&2; fail "the refusal does not say why"; }
echo "installed_packages_test: OK"
