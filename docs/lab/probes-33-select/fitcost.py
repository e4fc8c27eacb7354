"""CPU seconds per fit of the pool-fitted surrogates, "select" against "auto", interleaved,
best of N, on one pool of 1.5 D samples of a random quadratic. args: d N"""
import sys, time, numpy as np
from more import SamplePool
from more.estimators.ls import LS
from more.estimators.auto import LSAuto
from more.maps.block import Block
from more.maps.lowrank import LowRank
from more.preprocessing import Preprocessing
from more.registry.table import pool_of
d, N = int(sys.argv[1]), int(sys.argv[2])
rng = np.random.default_rng(0)
makers = {"ls": lambda p: LS(p), "ls-block": lambda p: LS(p, Block()),
          "ls-lowrank": lambda p: LS(p, LowRank()), "ls-auto": lambda p: LSAuto(p)}
pools = {"ls": pool_of(LS, d), "ls-block": pool_of(LS, d, Block), "ls-lowrank": pool_of(LS, d, LowRank),
         "ls-auto": min(pool_of(LS, d), 1000)}
for name, make in makers.items():
    n = pools[name]
    X = rng.standard_normal((n, d)); y = -np.sum(X**2, 1) - 1e4 * (rng.random(n) < 0.1)
    pool = SamplePool(d, n); pool.add(X, y)
    best = {}
    for _ in range(N):
        for t in ("auto", "select"):
            s = make(Preprocessing(reward_transform=t))
            c = time.process_time(); s.fit(pool, np.zeros(d), np.eye(d)); c = time.process_time() - c
            best[t] = min(best.get(t, np.inf), c)
    print(f"d={d} {name:11s} pool {n:5d}: auto {best['auto']*1e3:8.1f} ms, select {best['select']*1e3:8.1f} ms, ratio {best['select']/best['auto']:.2f}")
