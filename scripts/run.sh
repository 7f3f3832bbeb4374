#!/usr/bin/env bash
# Installs what is missing, builds the `quadsmc` program if needed, and runs it
# with the given arguments, e.g. `scripts/run.sh tune --out out/tune`.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$root/build" -j"$jobs" --target quadsmc >/dev/null
exec "$root/build/apps/quadsmc" "$@"
