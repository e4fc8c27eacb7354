"""Trace the auto rule: per judged batch, evaluations, pool size, rho, agreement. args: task opt seed budget"""
import sys, math, numpy as np
import suite, more
import more.preprocessing as P
task, name, seed, budget = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
orig = P.Preprocessing.auto_transform
state = {"n": 0}
def traced(self, pool):
    before = self.agreement
    out = orig(self, pool)
    if self.agreement is not before:
        print(f"  n={state['n']} pool={len(pool.y)} new={(pool.counts==0).sum()} agree={self.agreement:.3f} -> {out}")
    return out
P.Preprocessing.auto_transform = traced
obj = suite.objective(task, seed=seed, instance=1)
opt = more.make_optimizer(name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=seed)
best = math.inf
while state["n"] < budget and best > 1e-8:
    X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); state["n"] += len(X)
    best = min(best, float(np.min(ev.errors)))
    if opt.stop(): break
print(task, name, seed, "evals", state["n"], "best", best)
