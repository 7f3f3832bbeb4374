#!/usr/bin/env bash
# clang-tidy (the checks of .clang-tidy, findings are errors) on every module's sources: core,
# core/estimation, core/batch, io, tuning, calibration, firmware (C++ and the exported C99 controller),
# sweep, apps and the Python bindings. Needs a configured build/ (its compile_commands.json).
#   scripts/tidy.sh            every module; each module checked as one unit (scripts/tidy-units.py)
#   scripts/tidy.sh FILE...    only the files given, one call per file (the quick check while you work)
# Runs nproc calls at once; prints the findings and fails when there is any.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=()  # "DB_DIR FILE": each clang-tidy call
if [ $# -gt 0 ]; then
  for f in "$@"; do jobs+=("build $f"); done
else
  # Each of these modules as one unit: the headers they share are read once per module, not once per
  # file (about 3x less CPU for the whole step, docs/development.md). Their sources are reported
  # through the header filter below and analysed by the static analyzer as if they were headers.
  modules=(quadsmc/calibration quadsmc/core quadsmc/core/estimation quadsmc/firmware quadsmc/tuning
           quadsmc/io quadsmc/sweep apps)
  while read -r unit; do jobs+=("build/tidy $unit"); done < <(scripts/tidy-units.py build build/tidy "${modules[@]}")
  # One file per call: the batch kernel (Highway compiles it once per SIMD target by re-including it),
  # the C99 controller, and the bindings, which are in the compile database only when built.
  for f in quadsmc/core/batch/*.cc quadsmc/firmware/c/*.c; do jobs+=("build $f"); done
  if grep -q '/python/src/module.cc"' build/compile_commands.json; then
    for f in python/src/*.cc; do jobs+=("build $f"); done
  fi
fi
log=build/clang-tidy.log
# One clang-tidy call. GCC-only flags in the compile database are unknown to clang (pybind11 adds
# -fno-fat-lto-objects): ignore those flags, not findings.
tidy_one() {
  local db=$1 file=$2 extra=()
  if [ "$db" = build/tidy ]; then
    # The analyzer in its shallow mode (less inlining across calls): it reads a whole module here, and
    # in the default mode it took about 5x the CPU of all other checks together (docs/development.md).
    extra=("--header-filter=(quadsmc|apps)/.*\.(h|cc)$" --extra-arg=-Xclang --extra-arg=-analyzer-opt-analyze-headers
           --extra-arg=-Xclang --extra-arg=-analyzer-config --extra-arg=-Xclang --extra-arg=mode=shallow)
  fi
  clang-tidy -p "$db" --quiet --extra-arg=-Wno-unknown-warning-option \
    --extra-arg=-Wno-ignored-optimization-argument "${extra[@]}" "$file"
}
export -f tidy_one
if ! printf '%s\n' "${jobs[@]}" | xargs -P "$(nproc)" -L 1 bash -c 'tidy_one "$@"' _ >"$log" 2>&1; then
  grep -v "warnings generated" "$log"
  exit 1
fi
echo "clang-tidy: ${#jobs[@]} units clean"
