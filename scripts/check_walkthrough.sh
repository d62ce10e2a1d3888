#!/usr/bin/env bash
# Runs docs/adding_a_mechanism.md against an installed pmcal: copies the out-of-tree
# 3-RPR (examples/out_of_tree/rpr3) to a temporary folder, builds it against the
# install and installs it to a prefix of its own (plugin and package data), checks it
# with `pmcal plugins`, `check`, `eval` and `identifiability`, renders in its built-in scene,
# simulates, observes and calibrates one session, and runs its packaged experiment.
# Fails unless every step succeeds and the results are sane: the calibrated geometry
# within 4 standard deviations of the simulated truth, every reported number finite.
#   scripts/check_walkthrough.sh [install prefix, default /tmp/pmcal-install]
set -euo pipefail

prefix=$(realpath "${1:-/tmp/pmcal-install}")
source_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/../examples/out_of_tree/rpr3" && pwd)
pmcal="$prefix/bin/pmcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
start=$(date +%s)

fail() { echo "check_walkthrough: $*" >&2; exit 1; }
run() {  # run a step quietly; on failure show its output
  local log="$work/step.log"
  "$@" >"$log" 2>&1 || { cat "$log" >&2; fail "failed: $*"; }
}
[[ -x "$pmcal" ]] || fail "no pmcal executable at $pmcal (install pmcal to $prefix first)"
python3 -c 'import json' 2>/dev/null || fail "python3 is needed to read the results"

# Steps 1-3: the package, out of tree, built against the installed pmcal and installed to
# a prefix of its own: the plugin and its data (scene.yaml, experiment.yaml, bodies.yaml).
cp -r "$source_dir" "$work/rpr3"
run cmake -S "$work/rpr3" -B "$work/rpr3/build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release
run cmake --build "$work/rpr3/build" -j2
run cmake --install "$work/rpr3/build" --prefix "$work/rpr3-prefix"
plugin_dir=$(find "$work/rpr3-prefix" -name pmcal_mechanism_rpr3.so -printf '%h\n' -quit)
[[ -n "$plugin_dir" ]] || fail "the install made no pmcal_mechanism_rpr3.so"
for f in scene.yaml experiment.yaml bodies.yaml; do
  [[ -f "$work/rpr3-prefix/share/pmcal/mechanisms/rpr3/$f" ]] ||
    fail "the install put no share/pmcal/mechanisms/rpr3/$f"
done
rm -rf "$work/rpr3/build" "$work/rpr3/package"  # from here on, only the install is used
export PMCAL_PLUGIN_PATH="$plugin_dir"
cd "$work/rpr3"

# Step 4: pmcal finds the plugin, `pmcal check` passes on it, and it evaluates;
# DKM(IKM(X)) gives X back.
plugins=$("$pmcal" plugins 2>&1) || { echo "$plugins" >&2; fail "'pmcal plugins' failed"; }
grep -Eq '^mechanism +rpr3 ' <<<"$plugins" || { echo "$plugins" >&2; fail "'pmcal plugins' does not list rpr3"; }
out=$("$pmcal" check rpr3 --poses 50 2>&1) || { echo "$out" >&2; fail "'pmcal check rpr3' failed"; }
"$pmcal" eval rpr3 ikm --input poses.csv >"$work/joints.csv" 2>"$work/step.log" ||
  { cat "$work/step.log" >&2; fail "'pmcal eval rpr3 ikm' failed"; }
"$pmcal" eval rpr3 dkm --input "$work/joints.csv" >"$work/back.csv" 2>"$work/step.log" ||
  { cat "$work/step.log" >&2; fail "'pmcal eval rpr3 dkm' failed"; }
python3 - poses.csv "$work/back.csv" <<'EOF' || fail "DKM(IKM(X)) is not X"
import csv, sys
a = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith('#')))
b = list(csv.DictReader(open(sys.argv[2])))
assert len(a) == len(b) > 0, (len(a), len(b))
worst = max(abs(float(r[k]) - float(s[k])) for r, s in zip(a, b) for k in ('x', 'y', 'theta'))
assert worst < 1e-9, worst
EOF

# Step 5: identifiability. With the default fixed parameters every method identifies the
# 9 free ones; with all 15 free, 6 directions (the two planar frames) stay unseen.
for method in ikm legs joint; do
  out=$("$pmcal" identifiability rpr3 --method "$method" --poses poses.csv 2>&1) ||
    { echo "$out" >&2; fail "'pmcal identifiability rpr3 --method $method' failed"; }
  grep -q 'rank 9 of 9 free parameters' <<<"$out" || { echo "$out" >&2; fail "$method: not rank 9 of 9"; }
done
out=$("$pmcal" identifiability rpr3 --method ikm --poses poses.csv --geometry all-free.yaml 2>&1) ||
  { echo "$out" >&2; fail "'pmcal identifiability' with all-free.yaml failed"; }
grep -q 'rank 9 of 15 free parameters' <<<"$out" || { echo "$out" >&2; fail "all free: not rank 9 of 15"; }

# Steps 6-8: render (in the package's built-in scene), simulate, observe, calibrate.
run "$pmcal" render scene.yaml -o "$work/render"
[[ -f "$work/render/0.png" && -f "$work/render/truth.csv" ]] || fail "'pmcal render' wrote no image or truth"
run "$pmcal" simulate session.yaml -o "$work/session" --threads 2
run "$pmcal" observe "$work/session" --threads 2
run "$pmcal" calibrate "$work/session" --method legs -o "$work/session/result.yaml"
python3 - "$work/session/result.yaml" "$work/session/truth/geometry.yaml" <<'EOF' ||
import math, re, sys
identified = re.findall(r'^  (\w+): \{value: ([^,]+), sd: ([^,]+),', open(sys.argv[1]).read(), re.M)
truth = dict(re.findall(r'^  (\w+): +(\S+)', open(sys.argv[2]).read(), re.M))
assert len(identified) == 9, identified
for name, value, sd in identified:
    value, sd, true = float(value), float(sd), float(truth[name])
    assert math.isfinite(value) and 0 < sd < 0.01, (name, value, sd)
    assert abs(value - true) < 4 * sd, f'{name}: {value} vs truth {true}, sd {sd}'
EOF
  fail "the calibrated geometry misses the truth (see above)"

# Step 9: the package's experiment, by mechanism name.
run "$pmcal" experiment --mechanism rpr3 -o "$work/report" --threads 2
for f in results.json tables.txt trials.csv monte_carlo.csv report.md; do
  [[ -s "$work/report/$f" ]] || fail "the experiment wrote no $f"
done
python3 - "$work/report/results.json" <<'EOF' || fail "the experiment's results are not sane (see above)"
import json, math, sys
r = json.load(open(sys.argv[1]))
truth = [c['true'] for c in r['combinations']]
assert len(truth) == 9, r['combinations']
trial0 = r['trials'][0]
assert trial0['measurement'] == 'images', trial0['measurement']
assert trial0['observed']['boards'] == trial0['observed']['images'] > 0, trial0['observed']
assert trial0['observed']['rods'] > 0, trial0['observed']
for method, m in trial0['methods'].items():
    if 'error' in m:  # a method the framework refuses for this mechanism: said, not fatal
        assert method not in ('ikm', 'legs'), (method, m['error'])
        print(f'check_walkthrough: {method} refused: {m["error"]}')
        continue
    values, sds = m['combinations'], m['sd']
    assert all(math.isfinite(v) for v in values + sds + [m['gap_rms']]), (method, m)
    z = max(abs(v - t) / s for v, t, s in zip(values, truth, sds))
    print(f'check_walkthrough: trial 0, {method}: worst error {z:.2f} sd, gap RMS {1e3 * m["gap_rms"]:.3f} mm')
    if method in ('ikm', 'legs'):
        assert z < 4, f'{method}: a combination is {z:.1f} sd from the truth'
for method, bound in r['crb'].items():
    assert all(math.isfinite(b) and b > 0 for b in bound), (method, bound)
EOF

echo "check_walkthrough: OK (rpr3 built against $prefix, calibrated and experimented in $(( $(date +%s) - start )) s)"
