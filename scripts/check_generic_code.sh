#!/usr/bin/env bash
# Checks that pmcal's generic code names no mechanism: everything particular to one lives
# in its package, mechanisms/<name>/ (docs/architecture.md). Greps the generic folders for
#   - a mechanism's name in quotes ("i4", or any folder of mechanisms/ and examples/out_of_tree),
#     its kernel's namespace (i4::) or header (i4_kernel.hpp);
#   - a parameter name of the I4 in quotes ("L", "H", "D", "S", "q01".."q04");
#   - a comparison with a plugin's name: `name() ==`, `== "legs"`, `"board" !=`, and the
#     I4's own method, legs4.
# A line that must stay is allow-listed below, each entry with the reason. Exits 1 and
# prints the offending lines if any is found.
#   scripts/check_generic_code.sh [source root, default: this script's repository]
set -euo pipefail

root=$(cd "${1:-$(dirname "${BASH_SOURCE[0]}")/..}" && pwd)
folders=(core loader urdf identification vision observers experiment apps)

# Mechanism names: the in-tree packages and the out-of-tree examples' plugins.
names=()
for dir in "$root"/mechanisms/*/; do names+=("$(basename "$dir")"); done
while IFS= read -r name; do names+=("$name"); done < <(
  grep -rhoE 'pmcal_add_plugin\(mechanism +[A-Za-z0-9_]+' "$root"/examples 2>/dev/null |
    awk '{print $2}' | sort -u)
[[ ${#names[@]} -gt 0 ]] || { echo "check_generic_code: no mechanisms under $root/mechanisms" >&2; exit 2; }
mechanisms=$(IFS='|'; echo "${names[*]}")
# Plugin names of the tree's observers and identifiers, and the I4's method.
plugins="board|legs|ikm|jacobian|joint|legs4"

patterns=(
  "\"($mechanisms)\""
  "\\b($mechanisms)::"
  "\\b($mechanisms)_kernel\\.hpp"
  '"(L|H|D|S|q0[1-4])"'
  '\bname\(\) *(==|!=)'
  "(==|!=) *\"($plugins)\""
  "\"($plugins)\" *(==|!=)"
  "find\\(.*\"($plugins)\""
  '\blegs4\b'
)

# Allowed lines: "path<TAB>extended regex matching the line", each with its reason above it.
allow=(
  # pmcal eval's kinematic functions (ikm, dkm, jacobian) are command words, not plugins.
  $'apps/eval_command.cpp\tfunction == "(ikm|jacobian)"'
  # noise_scaled: all, legs or boards, which observations a noise factor scales.
  $'experiment/src/config.cpp\tc\\.noise_scaled == "legs"'
  $'experiment/src/campaign.cpp\twhich == "legs"'
  # The method alias joint = ikm+legs (load_method).
  $'identification/src/error_term.cpp\tmethod == "joint"'
)

allowed() {  # allowed FILE LINE
  local entry file regex
  for entry in "${allow[@]}"; do
    file=${entry%%$'\t'*}
    regex=${entry#*$'\t'}
    [[ "$1" == "$file" ]] && grep -qE -- "$regex" <<<"$2" && return 0
  done
  return 1
}

hits=()
cd "$root"
existing=()
for f in "${folders[@]}"; do [[ -d "$f" ]] && existing+=("$f"); done
for pattern in "${patterns[@]}"; do
  while IFS= read -r hit; do
    [[ -n "$hit" ]] || continue
    file=${hit%%:*}
    rest=${hit#*:}
    text=${rest#*:}
    allowed "$file" "$text" && continue
    hits+=("$hit")
  done < <(grep -rnE --include='*.cpp' --include='*.hpp' --include='*.h' -- "$pattern" "${existing[@]}" || true)
done

if [[ ${#hits[@]} -gt 0 ]]; then
  printf 'check_generic_code: %s\n' "${hits[@]}" | sort -u >&2
  echo "check_generic_code: generic code names a mechanism, one of its parameters or a plugin" \
       "(above); move it to the mechanism's package (mechanisms/<name>/) or allow-list it in" \
       "scripts/check_generic_code.sh with the reason" >&2
  exit 1
fi
echo "check_generic_code: OK (${existing[*]}: no mechanism (${mechanisms//|/, }), I4 parameter or plugin-name comparison)"
