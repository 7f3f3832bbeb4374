#!/usr/bin/env bash
# Instructions executed natively inside a function (its calls included), summed over its calls:
#   bench/count_instructions.sh BUILD_DIR SYMBOL PROGRAM [ARGS...]
# e.g. bench/count_instructions.sh build 'quadsmc::SimulateBatch(' build/bench/batch_once 8
# SYMBOL is matched as a fixed string against `nm -C PROGRAM` (it must name one function).
# Single-stepping costs about 40 us per instruction on a virtual machine: ~14 min per 20 M.
set -euo pipefail
if [[ $# -lt 3 ]]; then
  echo "usage: $0 BUILD_DIR SYMBOL PROGRAM [ARGS...]" >&2
  exit 2
fi
build=$1 symbol=$2
shift 2
matches=$(nm -C "$1" | grep -F -- "$symbol" | grep -E ' [Tt] ' | grep -vF '[clone' || true)
if [[ $(printf '%s\n' "$matches" | grep -c .) -ne 1 ]]; then
  echo "$0: '$symbol' names $(printf '%s\n' "$matches" | grep -c .) functions in $1, want 1:" >&2
  printf '%s\n' "$matches" >&2
  exit 2
fi
exec "$build/bench/step_count" "${matches%% *}" "$@"
