#!/usr/bin/env bash
# The sanitizer suite (docs/reliability.md): configures build-asan with clang-16 and
# -fsanitize=address,undefined on every library, plugin and test (PMCAL_FUZZ=ON, so that
# scripts/fuzz.sh reuses the same objects), builds a subset of the tests, and runs them.
#   scripts/sanitize.sh [build dir, default build-asan]
#
# The subset: the tests of the parsers and the core (parameters, dataset, URDF, camera,
# CLI, plugins), the legs library's, and the bad-input catalogue run through the sanitized
# `pmcal`. Left out for time (the campaigns and image pipelines run ~10x slower under
# ASan): test_experiment, test_methods, test_legs4_session, test_render*, test_observers,
# test_calibrate, test_imperfect_data, test_generality, test_povray, test_board_light.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-asan}

# shellcheck source=scripts/sanitizer_env.sh
source scripts/sanitizer_env.sh

tests=(test_parameters test_dataset test_urdf test_camera test_cli test_plugins test_check
       test_kinematics test_legs_limbs test_legs_visibility test_legs_edges test_legs_profile
       test_legs_axis test_legs_strip)
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++-16 \
  -DCMAKE_C_COMPILER=clang-16 -DPMCAL_FUZZ=ON -DPMCAL_BUILD_BENCH=OFF > "$build.configure.log"
cmake --build "$build" -j"$(nproc)" --target "${tests[@]}" pmcal
regex="^(bad_inputs: |$(IFS='|'; echo "${tests[*]}"): )"
ctest --test-dir "$build" -R "$regex" --output-on-failure -j"$(nproc)"
