#!/usr/bin/env bash
# clang-tidy (the checks of .clang-tidy, findings are errors) on every module's sources: core,
# core/estimation, core/batch, io, tuning, calibration, firmware (C++ and the exported C99 controller),
# sweep, apps and the Python bindings. Needs a configured build/ (its compile_commands.json).
#   scripts/tidy.sh [FILE...]        (default: every module)
# Runs nproc files at once; prints the findings and fails when there is any.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -gt 0 ]; then
  sources=("$@")
else
  sources=(quadsmc/core/*.cc quadsmc/core/estimation/*.cc quadsmc/core/batch/*.cc quadsmc/io/*.cc
           quadsmc/tuning/*.cc quadsmc/calibration/*.cc quadsmc/firmware/*.cc quadsmc/firmware/c/*.c
           quadsmc/sweep/*.cc apps/*.cc)
  # The bindings are in the compile database only when the Python module is built.
  if grep -q '/python/src/module.cc"' build/compile_commands.json; then sources+=(python/src/*.cc); fi
fi
# TIDY_EXCLUDE (an extended regular expression): files of the default list left out, for a local run
# (CI sets none: every file is checked).
if [ -n "${TIDY_EXCLUDE:-}" ]; then
  kept=()
  for f in "${sources[@]}"; do [[ "$f" =~ $TIDY_EXCLUDE ]] || kept+=("$f"); done
  sources=("${kept[@]}")
fi
log=build/clang-tidy.log
# GCC-only flags in the compile database are unknown to clang (pybind11 adds -fno-fat-lto-objects):
# ignore those flags, not findings.
if ! printf '%s\n' "${sources[@]}" | xargs -P "$(nproc)" -n 1 clang-tidy -p build --quiet \
    --extra-arg=-Wno-unknown-warning-option --extra-arg=-Wno-ignored-optimization-argument >"$log" 2>&1; then
  grep -v "warnings generated" "$log"
  exit 1
fi
echo "clang-tidy: ${#sources[@]} files clean"
