#!/usr/bin/env python3
"""CPU cost of a build, sampled: compiles every STEP-th translation unit of a compile database
(sorted by file, starting at OFFSET) alone, with the database's own command and ccache off, and
prints each unit's CPU time (user + system) and the mean scaled by the database's number of units.
Objects go to a scratch file; the build folder is not touched. CPU time, not wall time, so that the
estimate means something on a shared machine.
  scripts/compile-cost.py BUILD_DIR/compile_commands.json [STEP=10] [OFFSET=5]"""
import json
import os
import resource
import shlex
import subprocess
import sys
import tempfile


def main():
    db = sorted(json.load(open(sys.argv[1])), key=lambda e: e["file"])
    step = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    offset = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    sample = db[offset::step]
    env = dict(os.environ, CCACHE_DISABLE="1")
    total = 0.0
    with tempfile.TemporaryDirectory() as scratch:
        for e in sample:
            args = shlex.split(e["command"]) if "command" in e else list(e["arguments"])
            if os.path.basename(args[0]) == "ccache":
                args = args[1:]
            args[args.index("-o") + 1] = os.path.join(scratch, "unit.o")
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            rc = subprocess.run(args, cwd=e["directory"], env=env, stdout=subprocess.DEVNULL).returncode
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            total += cpu
            print(f"{cpu:7.1f} s  {'' if rc == 0 else f'(exit {rc}) '}{e['file']}", flush=True)
    mean = total / len(sample)
    print(f"units {len(db)}, sampled {len(sample)}, mean {mean:.2f} s, estimated total {mean * len(db):.0f} s CPU")


if __name__ == "__main__":
    main()
