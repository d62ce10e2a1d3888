#!/usr/bin/env bash
# Builds examples/out_of_tree/template against an installed pmcal and checks that the installed
# `pmcal` finds the plugin, passes `pmcal check` on it and runs it.
#   scripts/check_template.sh [install prefix, default /tmp/pmcal-install]
set -euo pipefail

prefix=$(realpath "${1:-/tmp/pmcal-install}")
template=$(cd "$(dirname "${BASH_SOURCE[0]}")/../examples/out_of_tree/template" && pwd)
pmcal="$prefix/bin/pmcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fail() { echo "check_template: $*" >&2; exit 1; }
[[ -x "$pmcal" ]] || fail "no pmcal executable at $pmcal (install pmcal to $prefix first)"

cmake -S "$template" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log" >&2; fail "configuring the template failed"; }
cmake --build "$work/build" -j2 >"$work/build.log" 2>&1 ||
  { cat "$work/build.log" >&2; fail "building the template failed"; }
[[ -f "$work/build/pmcal_mechanism_biglide.so" ]] || fail "the build made no pmcal_mechanism_biglide.so"

export PMCAL_PLUGIN_PATH="$work/build"

plugins=$("$pmcal" plugins 2>&1) || { echo "$plugins" >&2; fail "'pmcal plugins' failed"; }
grep -qw biglide <<<"$plugins" || { echo "$plugins" >&2; fail "'pmcal plugins' does not list biglide"; }

# The kernel against its own truths (Jacobian, round trips, derivatives, rods).
out=$("$pmcal" check biglide 2>&1) || { echo "$out" >&2; fail "'pmcal check biglide' failed"; }

printf 'x,z\n0.0,-0.4\n0.1,-0.3\n' >"$work/poses.csv"
out=$("$pmcal" eval biglide ikm --input "$work/poses.csv" 2>&1) ||
  { echo "$out" >&2; fail "'pmcal eval biglide ikm' failed"; }
grep -Eq '(^|,)q1,q2(,|$)' <<<"$out" || { echo "$out" >&2; fail "'pmcal eval biglide ikm' printed no q1,q2 header"; }

# The template has no closed-form DKM: this runs the framework's generic Newton.
grep -v '^pmcal' <<<"$out" >"$work/joints.csv"
back=$("$pmcal" eval biglide dkm --input "$work/joints.csv" 2>&1) ||
  { echo "$back" >&2; fail "'pmcal eval biglide dkm' failed"; }
head -1 <<<"$back" | grep -qx 'x,z' || { echo "$back" >&2; fail "'pmcal eval biglide dkm' printed no x,z header"; }

echo "check_template: OK (biglide built against $prefix, listed, checked and evaluated)"
