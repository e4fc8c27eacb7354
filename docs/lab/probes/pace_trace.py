"""Probe (issue 37): per-update trace of a MORE variant on a board: the KL of the update, the
dual's entropy multiplier omega (> 0: the entropy bound binds), the spread of the search
distribution.  Usage: python pace_trace.py TASK NAME INSTANCE BUDGET [option=value ...]
(the probe's seed is 0 through more.make_optimizer, not the runner's derived seed)."""
import sys, math, json, numpy as np
import threadpoolctl
threadpoolctl.threadpool_limits(1)
import suite, more
task, name, inst, budget = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
def conv(v):
    for t in (int, float):
        try: return t(v)
        except ValueError: pass
    return {"true": True, "false": False}.get(v, v)
opts = {k: conv(v) for k, v in (a.split("=") for a in sys.argv[5:])}
obj = suite.objective(task, seed=0, instance=inst)
opt = more.make_optimizer(name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0, options=opts)
n = 0; best = math.inf; it = 0; first = {}
while n < budget:
    X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X); it += 1
    best = min(best, float(np.min(ev.errors)))
    for t in (0.1, 0.03, 0.01, 0.001):
        if t not in first and best <= t: first[t] = n
    s = getattr(opt, "search", opt); info = getattr(s, "last_update_info", {})
    if it % 10 == 0 or best <= 0.001:
        cov = s.cov; ev_ = np.linalg.eigvalsh(cov)
        print(json.dumps({"n": n, "best": round(best, 5), "kl": round(info.get("kl", float('nan')), 4),
              "omega": float(f"{info.get('omega', float('nan')):.3g}"), "eta": float(f"{info.get('eta', float('nan')):.3g}"),
              "clip": info.get("clipped_eigenvalues"), "std_max": float(f"{math.sqrt(ev_[-1]):.3g}"),
              "std_min": float(f"{math.sqrt(ev_[0]):.3g}"), "gstd": float(f"{math.exp(np.log(ev_).mean()/2):.3g}")}), flush=True)
    if best <= 0.001: break
print("first", first, "n", n)
