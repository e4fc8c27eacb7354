"""Probe: evaluations to 1e-8 on test functions, tuning seeds; args fn opt transform lo hi seeds"""
import sys, math, numpy as np
import suite, more
from more import preprocessing as pp
fn, opt_name, tr, lo, hi = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
seeds = range(int(sys.argv[6]), int(sys.argv[7]) + 1)

res = []
for s in seeds:
    obj = suite.objective(fn, seed=s, instance=1)
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                              seed=s, options={"reward_transform": tr})
    n = 0; best = math.inf
    while n < 20000 and best > 1e-8:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
    res.append(n if best <= 1e-8 else math.inf)
print(fn, opt_name, tr, lo, hi, "median", np.median(res), res, flush=True)
