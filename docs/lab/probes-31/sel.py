"""Probe: selection-style mean step (CMA-ES recombination of the newest batch's best half) while the
auto rule has not settled (the models predict poorly); MORE's covariance update kept.
args task opt inst_from inst_to mode(sel|off) [budget]"""
import sys, math, numpy as np
import suite, more
from more.core import MORE
fn, opt_name = sys.argv[1], sys.argv[2]
insts = range(int(sys.argv[3]), int(sys.argv[4]) + 1)
mode = sys.argv[5]; budget = int(sys.argv[6]) if len(sys.argv) > 6 else 3000
orig = MORE._update
def _update(self, model, info):
    orig(self, model, info)
    pre = self.surrogate.preprocessing
    ag = pre.agreement
    if mode.startswith("sel") and info.get("updated") and not pre._settled and (ag is None or ag < TH):
        X, y = self.pool.newest(self.samples)
        lam = len(y); mu = lam // 2
        w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1)); w /= w.sum()
        idx = np.argsort(-y)[:mu]
        self._mean = w @ X[idx]
MORE._update = _update
TH = float(mode[3:]) if len(mode) > 3 else 9.0
res = []
for k in insts:
    obj = suite.objective(fn, seed=0, instance=k)
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0)
    n = 0; best = math.inf; marks = {}
    targets = [0.3, 0.1, 0.01]
    while n < budget and best > targets[-1]:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
        for t in targets:
            if best <= t and t not in marks: marks[t] = n
    res.append([marks.get(t, math.inf) for t in targets])
r = np.array(res)
print(fn, opt_name, mode, "median", np.median(r, axis=0), r.tolist(), flush=True)
