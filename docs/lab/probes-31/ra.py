"""Probe: reaching tuning instances with a reward_transform; args task opt transform inst_from inst_to [budget]"""
import sys, math, numpy as np
import suite, more
fn, opt_name, tr = sys.argv[1], sys.argv[2], sys.argv[3]
insts = range(int(sys.argv[4]), int(sys.argv[5]) + 1)
budget = int(sys.argv[6]) if len(sys.argv) > 6 else 6000
res = []; sw = []
for k in insts:
    obj = suite.objective(fn, seed=0, instance=k)
    opt = more.make_optimizer(opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                              seed=0, options={"reward_transform": tr})
    pre = opt.surrogate.preprocessing
    n = 0; best = math.inf; marks = {}; first_robust = None
    targets = [0.3, 0.1, 0.01]
    while n < budget and best > targets[-1]:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
        if tr == "auto" and first_robust is None and getattr(pre, "_settled", False): first_robust = n
        for t in targets:
            if best <= t and t not in marks: marks[t] = n
    res.append([marks.get(t, math.inf) for t in targets]); sw.append(first_robust)
r = np.array(res)
print(fn, opt_name, tr, "median", np.median(r, axis=0), r.tolist(), "settled robust at", sw, flush=True)
