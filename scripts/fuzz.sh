#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/ for SECONDS each (default 15), serially, on its seed
# corpus fuzz/corpus/<target> (read only: new inputs go to a scratch folder). Fails on the
# first crash, leak, sanitizer report or timeout; the input that caused it is kept as
# BUILD/fuzz-artifacts/<target>/crash-* (add it to the corpus once fixed).
#   scripts/fuzz.sh [SECONDS] [build dir, default build-asan] [target...]
# The build dir is the one scripts/sanitize.sh configured (clang-16, PMCAL_FUZZ=ON).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-15}
build=${2:-build-asan}
shift $(($# < 2 ? $# : 2))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(csv geometry dataset board_spec camera urdf plugin_info scene
                                     experiment)

# shellcheck source=scripts/sanitizer_env.sh
source scripts/sanitizer_env.sh
if [ ! -f "$build/CMakeCache.txt" ]; then
  mkdir -p "$build"
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++-16 \
    -DCMAKE_C_COMPILER=clang-16 -DPMCAL_FUZZ=ON -DPMCAL_BUILD_BENCH=OFF > "$build/pmcal-configure.log"
fi
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

status=0
for t in "${targets[@]}"; do
  scratch=$(mktemp -d)
  artifacts="$build/fuzz-artifacts/$t"
  mkdir -p "$artifacts"
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb: the memory of a refusal.
  if ! "$build/bin/fuzz_$t" -max_total_time="$seconds" -seed=1 -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$artifacts/" "$scratch" "fuzz/corpus/$t" \
      > "$build/fuzz-$t.log" 2>&1; then
    echo "fuzz: fuzz_$t FAILED (log $build/fuzz-$t.log, input in $artifacts/):"
    grep -E "ERROR|SUMMARY|runtime error|==[0-9]+==" "$build/fuzz-$t.log" | head -n 20 || true
    status=1
  fi
  echo "fuzz: fuzz_$t $(grep -E '^#[0-9]+.*DONE' "$build/fuzz-$t.log" | tail -n 1 || true)"
  rm -rf "$scratch"
done
exit $status
