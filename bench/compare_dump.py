#!/usr/bin/env python3
"""Largest relative change between two `simulate_once --dump` outputs.

usage: bench/compare_dump.py BEFORE AFTER

Both files must list the same scenarios in the same order. For every number,
the relative change is |a - b| / max(|a|, |b|, FLOOR); numbers that are equal
(including both NaN) count as 0. FLOOR = 1e-6 keeps quantities that are zero
up to rounding (an off-diagonal entry of R_WB at 1e-9, an error index of an
untracked axis) from reporting a relative change of their rounding noise.
Prints the largest change, where it is, the largest absolute change, and how
many numbers differ at all.
"""
import math
import sys

FLOOR = 1e-6


def main(before_path, after_path):
    with open(before_path) as f:
        before = f.read().split("\n")
    with open(after_path) as f:
        after = f.read().split("\n")
    if len(before) != len(after):
        print(f"line counts differ: {len(before)} vs {len(after)}")
        return 1
    worst, where, differing, total = 0.0, "", 0, 0
    worst_abs, where_abs = 0.0, ""
    for line_no, (lb, la) in enumerate(zip(before, after), start=1):
        fb, fa = lb.split(), la.split()
        if len(fb) != len(fa) or (fb and fb[0] != fa[0]):
            print(f"line {line_no}: different layout")
            return 1
        for col, (sb, sa) in enumerate(zip(fb[1:], fa[1:]), start=2):
            try:
                b, a = float(sb), float(sa)
            except ValueError:
                continue
            total += 1
            if a == b or (math.isnan(a) and math.isnan(b)):
                continue
            differing += 1
            scale = max(abs(a), abs(b), FLOOR)
            rel = abs(a - b) / scale if math.isfinite(scale) else math.inf
            here = f"line {line_no} ({fb[0]}) column {col}: {sb} -> {sa}"
            if rel > worst:
                worst, where = rel, here
            if not abs(a - b) <= worst_abs:
                worst_abs, where_abs = abs(a - b), here
    print(f"{differing} of {total} numbers differ; largest relative change {worst:.3g}")
    if where:
        print(f"  at {where}")
        print(f"largest absolute change {worst_abs:.3g} at {where_abs}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
