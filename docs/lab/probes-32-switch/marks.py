"""Episodes to 30/10/3/1 cm. args: task opt insts(a-b) budget [key=value ...]"""
import sys, math, numpy as np
import suite, more, os
if os.environ.get("PATCH"): exec(open(os.environ["PATCH"]).read())
task, name = sys.argv[1], sys.argv[2]
a, b = map(int, sys.argv[3].split("-")); budget = int(sys.argv[4])
opts = {}
for s in sys.argv[5:]:
    k, v = s.split("=", 1); opts[k] = eval(v)
T = (0.3, 0.1, 0.03, 0.01)
rows = []
for inst in range(a, b + 1):
    obj = suite.objective(task, seed=0, instance=inst)
    opt = more.make_optimizer(name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0, **opts)
    n = 0; best = math.inf; marks = {}
    while n < budget and best > T[-1]:
        X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
        best = min(best, float(np.min(ev.errors)))
        for t in T:
            if best <= t and t not in marks: marks[t] = n
        if opt.stop(): break
    rows.append([marks.get(t, math.inf) for t in T])
r = np.array(rows, float)
def art(col):
    ok = np.isfinite(col); return (np.where(ok, col, budget).sum() / max(ok.sum(), 1)) if ok.any() else math.inf
print(f"{task} {name} {opts} aRT:", " / ".join(f"{art(r[:,j]):.0f}" for j in range(len(T))), " runs:", r[:, [1, 3]].astype(int).tolist() if np.isfinite(r).all() else r[:, [1,3]].tolist(), flush=True)
