#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, ASan + UBSan) in build-fuzz/ (or QUADSMC_FUZZ_BUILD) and
# runs each for a bounded number of inputs from its committed seed corpus (fuzz/corpus/<target>/),
# with a fixed seed: the same binary runs the same inputs on any machine, so the verdict does not
# depend on the machine's speed.
# Fails on any crash, leak, timeout, out-of-memory or undefined behaviour; the input that triggered it
# is left in the tree's findings/ folder.
#   scripts/fuzz.sh [RUNS_PER_TARGET] [TARGET...]      (default 2000 inputs, every target)
# QUADSMC_FUZZ_BUILD=DIR uses a tree already configured with QUADSMC_FUZZ=ON (CI's sanitizer tree,
# which also holds the tests) instead of configuring build-fuzz/ with the tests off.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-2000}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(scenario gains vehicle tuning_config calibration trajectory_csv flight_log sweep_config calibrate_options)
fi

t0=$SECONDS
build=${QUADSMC_FUZZ_BUILD:-build-fuzz}
if [ -n "${QUADSMC_FUZZ_BUILD:-}" ]; then
  if ! grep -q '^QUADSMC_FUZZ:BOOL=ON' "$build/CMakeCache.txt" 2>/dev/null; then
    echo "fuzz.sh: QUADSMC_FUZZ_BUILD=$build is not a tree configured with -DQUADSMC_FUZZ=ON" >&2
    exit 1
  fi
else
  generator=()
  if [ ! -f build-fuzz/CMakeCache.txt ] && command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
  cmake -S . -B build-fuzz "${generator[@]}" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_C_COMPILER=clang-14 -DQUADSMC_SANITIZERS=ON -DQUADSMC_FUZZ=ON -DQUADSMC_BUILD_TESTS=OFF \
    -DQUADSMC_BUILD_BENCH=OFF -DQUADSMC_BUILD_PYTHON=OFF -DQUADSMC_WERROR=OFF >/dev/null
fi
cmake --build "$build" -j"$(nproc)" --target fuzzers
echo "-- fuzz.sh: build $(( SECONDS - t0 )) s"

findings=$build/findings
mkdir -p "$findings"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for t in "${targets[@]}"; do
  # libFuzzer adds what it finds to the first corpus folder: work on a copy, keep the committed seeds.
  t0=$SECONDS
  work=$(mktemp -d)
  cp -r "fuzz/corpus/$t/." "$work/"
  echo "== fuzz_$t: ${runs} inputs"
  # -runs and -seed: a budget of inputs, not of seconds; -max_total_time is only a safety net.
  # -timeout: one input taking > 10 s is a finding (a parser must be fast on any input);
  # -rss_limit_mb: an input that needs > 2 GB is a finding; -max_len: files of up to 64 kB.
  if ! "$build/fuzz/fuzz_$t" "$work" -runs="$runs" -seed=1 -max_total_time=900 -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/${t}-" \
      >"$findings/fuzz_$t.log" 2>&1; then
    tail -n 60 "$findings/fuzz_$t.log"
    echo "fuzz_$t: FAILED; input(s) in $findings/${t}-*" >&2
    rm -rf "$work"
    exit 1
  fi
  grep -E "stat::number_of_executed_units|cov:" "$findings/fuzz_$t.log" | tail -n 2
  echo "-- fuzz.sh: fuzz_$t $(( SECONDS - t0 )) s"
  rm -rf "$work"
done
echo "fuzz: ${#targets[@]} target(s) clean"
