"""Probe: the first pool's top ratio per board/variant (args: opt board... with spec name:inst|seed range)"""
import sys, numpy as np
import suite, more
from more import preprocessing as pp
opt_name = sys.argv[1]
class Stop(Exception): pass
R = []
orig = pp.Preprocessing.apply
def apply(self, pool, mean, cov, whitening=pp.Whitening.from_distribution):
    y = pool.y; lo, med, top = y.min(), np.median(y), y.max()
    R.append((top - med) / (med - lo)); raise Stop
pp.Preprocessing.apply = apply
for spec in sys.argv[2:]:
    name, rng = spec.split(":"); a, b = map(int, rng.split("-"))
    reach = name in ("viapoint", "viapoint-noisy", "hole")
    out = []
    for k in range(a, b + 1):
        obj = suite.objective(name, seed=(0 if reach else k), instance=(k if reach else 1))
        opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=(0 if reach else k))
        R.clear()
        try:
            while True:
                X = opt.ask(); opt.tell(X, obj.evaluate(X).returns)
        except Stop:
            out.append(R[0])
    print(opt_name, name, rng, "top ratios", " ".join(f"{r:.2f}" for r in out), flush=True)
