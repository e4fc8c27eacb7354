"""Probe: statistics of the pool's rewards at every fit, along a run (log warp or robust)."""
import sys, math, numpy as np
import suite, more
from more import preprocessing as pp
name, inst, budget, opt_name = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
opts = dict(a.split("=") for a in sys.argv[5:])
REC = []
orig = pp.RewardNormalizer.fit.__func__
def fit(cls, y, method, clip=pp.DEFAULT_CLIP):
    y = np.asarray(y, float)
    d = np.max(y) - y
    q25, q50, q75 = np.percentile(y, [25, 50, 75]); s = (q75 - q25) / 1.349
    dd = np.sort(d)[1:]
    A = math.log10(max(d.max(), 1e-300) / max(s, 1e-300))
    B = math.log10(max(np.percentile(dd, 90), 1e-300) / max(np.percentile(dd, 10), 1e-300))
    C = (np.max(y) - q50) / max(q50 - np.min(y), 1e-300)  # upper half / lower tail
    REC.append((A, B, C))
    return orig(cls, y, method, clip)
pp.RewardNormalizer.fit = classmethod(fit)
obj = suite.objective(name, seed=0, instance=inst)
opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0, options=opts)
n = 0; best = math.inf; nxt = 1
while n < budget:
    X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
    best = min(best, float(np.min(ev.errors)))
    if REC and n >= nxt:
        a = np.array(REC[-10:])
        print(f"{n:6d} err {best:.2e} A {a[:,0].mean():5.2f} B {a[:,1].mean():5.2f} C {a[:,2].mean():5.2f}", flush=True)
        nxt = int(nxt * 1.5) + 1
    if best <= 1e-8 or (name in ("viapoint","hole","viapoint-noisy") and best <= 1e-3): break
print("done", n, best)
