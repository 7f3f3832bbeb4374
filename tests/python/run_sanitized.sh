#!/bin/sh
# Usage: run_sanitized.sh ASAN_RUNTIME PYTHON PYTEST_ARGS...
# pytest on a module built with AddressSanitizer + UndefinedBehaviorSanitizer. The interpreter is not
# instrumented, so the sanitizer runtime is preloaded into it; inside, before any test runs, the preload
# is dropped from the environment again, because the quadsmc programs the tests start link the runtime
# themselves and refuse a second copy. The interpreter's own allocations live until exit by design, so
# leak checking is off for it and back to the caller's ASAN_OPTIONS for the programs it starts.
set -eu
runtime=$1 python=$2
shift 2
[ -f "$runtime" ] || { echo "run_sanitized.sh: no sanitizer runtime at '$runtime'"; exit 1; }
child_options=${ASAN_OPTIONS:-}
export QUADSMC_CHILD_ASAN_OPTIONS="$child_options"
export ASAN_OPTIONS="${child_options:+$child_options:}detect_leaks=0"
LD_PRELOAD="$runtime" exec "$python" -c '
import os, sys
os.environ.pop("LD_PRELOAD", None)
os.environ["ASAN_OPTIONS"] = os.environ.pop("QUADSMC_CHILD_ASAN_OPTIONS")
import pytest
sys.exit(pytest.main(sys.argv[1:]))
' "$@"
