# Run on job e's machine after its tests: PYTHONPATH=/tmp/site_rd:/tmp/site python /tmp/diag.py
# (from /tmp, with the tests copied to /tmp/t): which inputs of the first version of
# test_length_is_warps_exactly_rounded_length differed from wp.length on CUDA.
import numpy as np, warp as wp
wp.config.quiet = True
import sys; sys.path.insert(0, "/tmp")
from t.test_rounded import both_lengths, run
rng = np.random.default_rng(5); n = 1 << 18
a = rng.standard_normal((n, 3)) * 10.0 ** rng.uniform(-15, 15, (n, 1)); a[:16] = 0.0; a[16:32, 1:] = 0.0
a = a.astype(np.float32)
ours, warps = run(both_lengths, a, "cuda:0")
bad = ours.view(np.uint32) != warps.view(np.uint32)
sq = (a.astype(np.float64) ** 2).sum(1)
print("mismatches", bad.sum(), "of", n, "squares of the mismatched: min", sq[bad].min() if bad.any() else None, "max", sq[bad].max() if bad.any() else None)
print("mismatched above 2^-100:", (bad & (sq > 2.0**-100)).sum())
i = np.flatnonzero(bad & (sq > 2.0**-100))[:5]
for k in i: print(a[k], ours[k], warps[k], sq[k])
