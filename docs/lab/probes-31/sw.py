"""Probe: log warp until the model predicts the new batches well (EMA of Spearman >= th), then robust.
args fn opt th alpha seeds_from seeds_to"""
import sys, math, numpy as np
import suite, more
from more.core import MORE
from scipy.stats import spearmanr
fn, opt_name, th, alpha = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
seeds = range(int(sys.argv[5]), int(sys.argv[6]) + 1)
orig_tell = MORE.tell
SW = []
def tell(self, X, returns):
    pre = self.surrogate.preprocessing
    if pre.reward_transform == "log" and self.last_model is not None and len(returns) >= 3:
        p = self.last_model(np.atleast_2d(X))
        r = spearmanr(p, returns).statistic
        r = 0.0 if not np.isfinite(r) else r
        self._ema = r if not hasattr(self, "_ema") else (1 - alpha) * self._ema + alpha * r
        if self._ema >= th:
            pre.reward_transform = "robust"; SW.append(self.evaluations + len(returns))
    return orig_tell(self, X, returns)
MORE.tell = tell
reach = fn in ("viapoint", "viapoint-noisy", "hole")
res = []; sw = []
for s in seeds:
    obj = suite.objective(fn, seed=(0 if reach else s), instance=(s if reach else 1))
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                              seed=(0 if reach else s), options={"reward_transform": "log"})
    n = 0; best = math.inf; marks = {}; SW.clear()
    targets = [0.3, 0.1, 0.01] if reach else [1e-8]
    budget = 6000 if reach else 20000
    while n < budget and best > targets[-1]:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
        for t in targets:
            if best <= t and t not in marks: marks[t] = n
    res.append([marks.get(t, math.inf) for t in targets]); sw.append(SW[0] if SW else None)
r = np.array(res)
print(fn, opt_name, "th", th, "alpha", alpha, "median", np.median(r, axis=0), r.tolist(), "switch at", sw, flush=True)
