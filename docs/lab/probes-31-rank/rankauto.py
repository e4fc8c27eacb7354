import numpy as np
from scipy.stats import norm as _N, rankdata
import more.preprocessing as P
_orig = P.Preprocessing.apply
def apply(self, pool, mean, cov, whitening=P.Whitening.from_distribution):
    Z, yn, wh, nm = _orig(self, pool, mean, cov, whitening)
    if self.reward_transform == "auto" and self.current_transform == "log":
        r = rankdata(pool.y); s = _N.ppf((r - 0.5) / len(r)); s = (s - s.mean()) / s.std()
        return Z, s, wh, P.RewardNormalizer.identity()
    return Z, yn, wh, nm
P.Preprocessing.apply = apply
