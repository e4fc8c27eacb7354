"""Probe: log warp with scale k*spread; args fn opt k seeds_from seeds_to"""
import sys, math, numpy as np
import suite, more
from more import preprocessing as pp
fn, opt_name, k = sys.argv[1], sys.argv[2], float(sys.argv[3])
seeds = range(int(sys.argv[4]), int(sys.argv[5]) + 1)
RN = pp.RewardNormalizer
orig = RN.fit.__func__
def fit(cls, y, method, clip=pp.DEFAULT_CLIP):
    if method != "log": return orig(cls, y, method, clip)
    y = np.asarray(y, float)
    q25, q75 = np.percentile(y, [25.0, 75.0]); spread = float(q75 - q25) / 1.349
    if not np.isfinite(spread) or spread <= 1e-300: spread = cls._moments(y)[1]
    spread *= k
    base = cls(0.0, 1.0, "robust", float(np.max(y)), spread, 0.0)
    offset, scale = cls._moments(base.warp(y))
    return cls(offset, scale, "robust", base.center, spread, 0.0)
RN.fit = classmethod(fit)
reach = fn in ("viapoint", "viapoint-noisy", "hole")
res = []
for s in seeds:
    obj = suite.objective(fn, seed=(0 if reach else s), instance=(s if reach else 1))
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                              seed=(0 if reach else s), options={"reward_transform": "log"})
    n = 0; best = math.inf; marks = {}
    targets = [0.3, 0.1, 0.01] if reach else [1e-8]
    budget = 6000 if reach else 20000
    while n < budget and best > targets[-1]:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
        for t in targets:
            if best <= t and t not in marks: marks[t] = n
    res.append([marks.get(t, math.inf) for t in targets])
r = np.array(res)
print(fn, opt_name, "k", k, "median", np.median(r, axis=0), r.tolist(), flush=True)
