#!/usr/bin/env python3
"""Max |difference| between fl_bench --dump output and `fuzzyc eval` CSV (outputs only)."""
import math, sys

fl = [l.split() for l in open(sys.argv[1]) if l.strip()]
ours = [l.strip().split(",") for l in open(sys.argv[2]) if l.strip()][1:]
n_in = int(sys.argv[3])
worst, nan_mismatch = 0.0, 0
for a, b in zip(fl, ours):
    for x, y in zip(a, b[n_in:]):
        x, y = float(x), float(y)
        if math.isnan(x) or math.isnan(y):
            nan_mismatch += math.isnan(x) != math.isnan(y)
            continue
        worst = max(worst, abs(x - y))
print(f"rows {len(fl)}/{len(ours)} max_abs_diff {worst:.3g} nan_mismatch {nan_mismatch}")
