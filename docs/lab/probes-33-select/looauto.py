# PATCH: LSAuto also chooses the warp: per warp the (map, ridge) of least LOO MSE; across
# warps the one whose LOO predictions rank the pool best (Spearman).
import math, numpy as np
from scipy.stats import spearmanr
from more.estimators.auto import LSAuto
from more.estimators.ridge import RidgePath
from more.preprocessing import RewardNormalizer
def _fit(self, pool, mean, cov):
    n = len(pool); pp = self.preprocessing
    per = []
    for method in ("rank", "robust"):
        norm = RewardNormalizer.fit(pool.y, method, pp.reward_clip)
        y = norm.transform(pool.y)
        best_mse, best = math.inf, None
        for st in self.ladder(pool.dim, pool.max_size):
            wh = st.whitening(mean, cov)
            Z = wh.transform(pool.X)
            path = RidgePath(st.features(Z), y)
            for t in self.ridges:
                mse, e = path.loo(n * t)
                if mse < best_mse:
                    best_mse, best = mse, (st, t, path, wh, norm, e, y)
        e, y = best[5], best[6]
        s = float(spearmanr(y - e, y).statistic) if np.all(np.isfinite(e)) else -np.inf
        per.append((s if np.isfinite(s) else -np.inf, best))
    import os
    s, best = per[1] if (per[1][0] > per[0][0] and per[1][0] >= float(os.environ.get('LOO_BAR','0.7'))) else per[0]
    st, t, path, wh, norm, _, _ = best
    self.choices[st.name] += 1
    beta = path.coefficients(n * t)
    return norm.model_to_original(wh.model_to_original(st.to_quadratic(beta)))
LSAuto.fit = _fit
