"""Trace the first phase: per iteration episodes, best error, mean's error, whitened step, geo-std.
args: task opt inst [budget] [key=value options...]"""
import sys, math, numpy as np
import suite, more
task, name, inst = sys.argv[1], sys.argv[2], int(sys.argv[3])
budget = int(sys.argv[4]) if len(sys.argv) > 4 else 800
opts = {}
for a in sys.argv[5:]:
    k, v = a.split("="); opts[k] = eval(v)
obj = suite.objective(task, seed=0, instance=inst)
opt = more.make_optimizer(name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0, **opts)
n = 0; best = math.inf
marks = {}
while n < budget and best > 0.01:
    inner = getattr(opt, "optimizer", opt)
    m0 = np.array(opt.mean); L = np.linalg.cholesky(np.array(opt.cov))
    X = opt.ask(); ev = obj.evaluate(X); opt.tell(X, ev.returns); n += len(X)
    best = min(best, float(np.min(ev.errors)))
    for t in (0.3, 0.1, 0.03, 0.01):
        if best <= t and t not in marks: marks[t] = n
    z = np.linalg.solve(L, np.array(opt.mean) - m0)
    gstd = math.exp(0.5 * np.mean(np.log(np.linalg.eigvalsh(np.array(opt.cov)))))
    info = getattr(inner, "last_update_info", {})
    print(f"{n:5d} best {best:.3f} batch-med {np.median(ev.errors):.3f} m0err {ev.errors[0]:.3f} |z| {np.linalg.norm(z):.2f} gstd {gstd:.4f} ret0 {ev.returns[0]:.2f} {info.get('reason','')}")
print("marks", marks)
