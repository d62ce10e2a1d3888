#!/usr/bin/env bash
# The sanitizer suite (docs/reliability.md): configures build-asan with clang-16 and
# -fsanitize=address,undefined on every library, plugin and test (PMCAL_FUZZ=ON, so that
# scripts/fuzz.sh reuses the same objects), builds a subset of the tests, and runs them.
#   scripts/sanitize.sh [--all] [build dir, default build-asan]
#
# The subset CI runs (its budget: docs/reliability.md): the tests of the geometry and
# dataset readers (test_parameters, test_dataset), on the libraries CI's fuzzers need
# anyway. `--all` adds the loader's, the legs library's, the CLI, URDF and camera tests and
# the bad-input catalogue run through the sanitized `pmcal` (an estimated 15 more minutes of build
# on two cores). Left out of both (campaigns and image pipelines run ~10x slower under
# ASan): test_experiment, test_methods, test_legs4_session, test_render*, test_observers,
# test_calibrate, test_imperfect_data, test_generality, test_povray, test_board_light,
# test_kinematics and test_check.
set -euo pipefail
cd "$(dirname "$0")/.."
all=0
if [ "${1:-}" = "--all" ]; then all=1; shift; fi
build=${1:-build-asan}

# shellcheck source=scripts/sanitizer_env.sh
source scripts/sanitizer_env.sh

tests=(test_parameters test_dataset)
extra=()
if [ $all = 1 ]; then
  tests+=(test_plugins test_legs_limbs test_legs_visibility test_legs_edges test_legs_profile
          test_legs_axis test_legs_strip test_cli test_urdf test_camera)
  extra=(pmcal)
fi
mkdir -p "$build"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++-16 \
  -DCMAKE_C_COMPILER=clang-16 -DPMCAL_FUZZ=ON -DPMCAL_BUILD_BENCH=OFF > "$build/pmcal-configure.log"
cmake --build "$build" -j"$(nproc)" --target "${tests[@]}" "${extra[@]}"
regex="^($(IFS='|'; echo "${tests[*]}")):"  # Catch2 cases are named "test_x:case"
[ $all = 1 ] && regex="^(($(IFS='|'; echo "${tests[*]}")):|bad_inputs: )"
ctest --test-dir "$build" -R "$regex" --output-on-failure -j"$(nproc)"
