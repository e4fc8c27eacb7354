"""Evaluations to 1e-8 on a test function, median over seeds. args: task opt seeds(a-b) budget [k=v]"""
import sys, math, os, numpy as np
import suite, more
if os.environ.get("PATCH"): exec(open(os.environ["PATCH"]).read())
task, name = sys.argv[1], sys.argv[2]
a, b = map(int, sys.argv[3].split("-")); budget = int(sys.argv[4])
opts = {}
for s in sys.argv[5:]:
    k, v = s.split("=", 1); opts[k] = eval(v)
res = []
for s in range(a, b + 1):
    obj = suite.objective(task, seed=s, instance=1)
    opt = more.make_optimizer(name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=s, **opts)
    n = 0; best = math.inf
    while n < budget and best > 1e-8:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
        if opt.stop(): break
    res.append(n if best <= 1e-8 else math.inf)
print(f"{task} {name} {opts} {os.environ.get('PATCH','-').split('/')[-1]} median {np.median(res):.0f} {res}", flush=True)
