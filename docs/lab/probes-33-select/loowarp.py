# PATCH: pool-fitted LS picks the warp (rank scores or robust) at every fit by the
# Spearman correlation of its leave-one-out predictions with the pool's returns.
import numpy as np
from scipy.stats import spearmanr
from more.estimators.ls import LS
from more.estimators.ridge import ridge_fit, RidgePath
from more.preprocessing import RewardNormalizer
import os
_BAR = float(os.environ.get("LOO_BAR", "0.7"))
_LOG = os.environ.get("LOO_LOG")
def _fit(self, pool, mean, cov):
    pp = self.preprocessing
    fmap0 = self.maps.at(pool.dim, len(pool))
    wh = fmap0.whitening(mean, cov)
    Z = wh.transform(pool.X)
    cands = []
    for method in ("rank", "robust"):
        norm = RewardNormalizer.fit(pool.y, method, pp.reward_clip)
        y = norm.transform(pool.y)
        fmap = fmap0.adapt(Z, y, wh, cov)
        H = fmap.features(Z)
        _, e = RidgePath(H, y).loo(self.ridge)
        s = float(spearmanr(y - e, y).statistic) if np.all(np.isfinite(e)) else -np.inf
        cands.append((s if np.isfinite(s) else -np.inf, method, fmap, H, y, norm))
    c = cands[1] if (cands[1][0] > cands[0][0] and cands[1][0] >= _BAR) else cands[0]
    if _LOG: print("  loo", len(pool), f"{cands[0][0]:.3f} {cands[1][0]:.3f}", c[1])
    _, _, fmap, H, y, norm = c
    beta = ridge_fit(H, y, self.ridge)
    return norm.model_to_original(wh.model_to_original(fmap.to_quadratic(beta)))
LS.fit = _fit
