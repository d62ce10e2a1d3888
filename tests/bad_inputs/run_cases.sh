#!/usr/bin/env bash
# Runs the bad-input catalogue of one kind: every folder under KIND_DIR is a case.
#
#   run_cases.sh PMCAL_EXE KIND_DIR COMMON_DIR
#
# A case folder holds
#   args     the arguments given to pmcal, on one line. Placeholders: @CASE@ (this
#            folder), @COMMON@ (tests/bad_inputs/common), @GEN@ (a scratch folder that
#            gen.sh filled), @OUT@ (an output path that does not exist beforehand).
#   expect   line 1: the exit status wanted (non-zero); each further line: a phrase that
#            the error output must contain (case-insensitive, fixed string).
#   gen.sh   optional: writes generated inputs (huge or deep files) into the folder $1.
#   why      optional: one line saying what the case is (shown on failure).
# Each case passes when pmcal exits with the wanted status within 120 s, prints every
# phrase, prints no "internal error", and leaves @OUT@ and its parent folder as they were.
set -u
exe=$(realpath "$1") kind_dir=$(realpath "$2") common=$(realpath "$3")
failed=0 total=0
scratch=$(mktemp -d "${TMPDIR:-/tmp}/pmcal_bad_inputs.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
for case_dir in "$kind_dir"/*/; do
  case_dir=${case_dir%/}
  name=$(basename "$case_dir")
  [ -f "$case_dir/args" ] || continue
  total=$((total + 1))
  work="$scratch/$name"
  mkdir -p "$work/gen" "$work/outparent"
  if [ -f "$case_dir/gen.sh" ]; then
    if ! bash "$case_dir/gen.sh" "$work/gen" >"$work/gen.log" 2>&1; then
      echo "FAIL $name: gen.sh failed"; cat "$work/gen.log"; failed=$((failed + 1)); continue
    fi
  fi
  out="$work/outparent/out"
  args=$(head -n 1 "$case_dir/args")
  args=${args//@CASE@/$case_dir}
  args=${args//@COMMON@/$common}
  args=${args//@GEN@/$work/gen}
  args=${args//@OUT@/$out}
  before=$(ls -A "$work/outparent")
  # shellcheck disable=SC2086  # the arguments are split on purpose
  (cd "$work" && timeout 120 "$exe" $args >"$work/stdout" 2>"$work/stderr")
  status=$?
  want=$(head -n 1 "$case_dir/expect")
  problems=()
  [ "$status" = "$want" ] || problems+=("exit status $status, wanted $want")
  [ "$status" = 124 ] && problems+=("timed out after 120 s")
  grep -qi "internal error" "$work/stderr" && problems+=("an internal error")
  while IFS= read -r phrase; do
    [ -z "$phrase" ] && continue
    grep -qiF -- "$phrase" "$work/stderr" || problems+=("no '$phrase' in the message")
  done < <(tail -n +2 "$case_dir/expect")
  [ -e "$out" ] && problems+=("the output path $out was written")
  [ "$(ls -A "$work/outparent")" = "$before" ] || problems+=("files left beside the output")
  if [ ${#problems[@]} -gt 0 ]; then
    failed=$((failed + 1))
    echo "FAIL $name: $(cat "$case_dir/why" 2>/dev/null)"
    printf '  - %s\n' "${problems[@]}"
    echo "  pmcal $args"
    sed 's/^/  stderr: /' "$work/stderr" | head -n 8
  fi
done
echo "$(basename "$kind_dir"): $((total - failed)) of $total cases refused as wanted"
[ "$total" -gt 0 ] && [ "$failed" = 0 ]
