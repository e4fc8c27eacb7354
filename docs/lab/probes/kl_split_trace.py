"""Probe (issue 37): how each MORE update spends its KL bound, on the mean and on the
covariance, with the dual's entropy multiplier omega (> 0: the entropy bound binds) and the
entropy change dH.  Usage: python kl_split_trace.py TASK NAME INSTANCE BUDGET [opt=value ...]
(the probe's seed is 0 through more.make_optimizer, not the runner's derived seed)."""
import json
import math
import sys

import numpy as np
import threadpoolctl

import more
import suite

threadpoolctl.threadpool_limits(1)
task, name, inst, budget = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
opts = {k: float(v) for k, v in (a.split("=") for a in sys.argv[5:])}
obj = suite.objective(task, seed=0, instance=inst)
opt = more.make_optimizer(name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                          seed=0, options=opts)
search, n, best = opt.search, 0, math.inf
while n < budget:
    m0, c0 = search.mean.copy(), search.cov.copy()
    X = opt.ask()
    ev = obj.evaluate(X)
    opt.tell(X, ev.returns)
    n, best = n + len(X), min(best, float(np.min(ev.errors)))
    info, dm, ci = search.last_update_info, search.mean - m0, np.linalg.inv(c0)
    logdet0, logdet1 = np.linalg.slogdet(c0)[1], np.linalg.slogdet(search.cov)[1]
    kl_cov = 0.5 * (np.trace(ci @ search.cov) - len(dm) + logdet0 - logdet1)
    print(json.dumps({"n": n, "best": round(best, 4), "kl": round(info.get("kl", math.nan), 3),
                      "kl_mean": round(float(0.5 * dm @ ci @ dm), 3),
                      "kl_cov": round(float(kl_cov), 3),
                      "omega": float(f"{info.get('omega', math.nan):.3g}"),
                      "dH": round(float(0.5 * (logdet1 - logdet0)), 3)}), flush=True)
