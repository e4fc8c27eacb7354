"""Probe: evaluations to 1e-8, rule variants; args fn opt lo hi q seeds_from seeds_to"""
import sys, math, numpy as np
import suite, more
from more import preprocessing as pp
fn, opt_name, lo, hi, q = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
seeds = range(int(sys.argv[6]), int(sys.argv[7]) + 1)
CH = []
def rule(y, bounds=None):
    a, m, b = np.percentile(y, [q, 50, 100 - q])
    if not m > a: return False
    r = (b - m) / (m - a)
    CH.append(r < lo or r > hi)
    return bool(r < lo or r > hi)
pp.log_warp_suits = rule
res = []
for s in seeds:
    obj = suite.objective(fn, seed=s, instance=1)
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                              seed=s, options={"reward_transform": "auto"})
    n = 0; best = math.inf
    while n < 20000 and best > 1e-8:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
    res.append(n if best <= 1e-8 else math.inf)
print(fn, opt_name, lo, hi, q, "median", np.median(res), res, "log share %.2f" % np.mean(CH), flush=True)
