"""Probe: rule on the newest batch; args fn opt lo hi q seeds_from seeds_to [task-mode]"""
import sys, math, numpy as np
import suite, more
from more import preprocessing as pp
fn, opt_name, lo, hi, q = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
seeds = range(int(sys.argv[6]), int(sys.argv[7]) + 1)
MODE = sys.argv[8] if len(sys.argv) > 8 else "newest"
CH = []
def decide(y):
    a, m, b = np.percentile(y, [q, 50, 100 - q])
    if not m > a: return False
    r = (b - m) / (m - a)
    return bool(r < lo or r > hi)
orig_apply = pp.Preprocessing.apply
def apply(self, pool, mean, cov, whitening=pp.Whitening.from_distribution):
    if self.reward_transform == "auto":
        yb = pool.y[pool.counts == 0] if MODE == "newest" else pool.y
        c = decide(yb if len(yb) >= 3 else pool.y)
        CH.append(c)
        saved = self.reward_transform
        self.reward_transform = "log" if c else "robust"
        try:
            return orig_apply(self, pool, mean, cov, whitening)
        finally:
            self.reward_transform = saved
    return orig_apply(self, pool, mean, cov, whitening)
pp.Preprocessing.apply = apply
reach = fn in ("viapoint", "viapoint-noisy", "hole")
res = []
for s in seeds:
    obj = suite.objective(fn, seed=(0 if reach else s), instance=(s if reach else 1))
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                              seed=(0 if reach else s), options={"reward_transform": "auto"})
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
print(fn, opt_name, lo, hi, q, MODE, "median", np.median(r, axis=0), r.tolist(), "log share %.2f" % np.mean(CH), flush=True)
