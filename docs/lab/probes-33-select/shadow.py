# PATCH: a recursive surrogate with a shadow: two copies of the registered filter, one on
# the rank scores and one on robust, both fitted every time; each copy's last model is
# scored on the new batch (Spearman, running mean of weight AUTO_MEMORY, as "auto"); the
# robust copy's model is taken where its agreement >= AUTO_SWITCH and above the rank one's.
import copy, os, numpy as np, more
from scipy.stats import spearmanr
from more.surrogate import Surrogate
from more.preprocessing import AUTO_SWITCH, AUTO_MEMORY
_LOG = os.environ.get("SHADOW_LOG")
class Shadow(Surrogate):
    def __init__(self, base):
        self.preprocessing = base.preprocessing
        self.copies = {}
        for t in ("rank", "robust"):
            c = copy.deepcopy(base)
            c.preprocessing.reward_transform = t; c.preprocessing.current_transform = t
            self.copies[t] = c
        self.models, self.agree, self.judged, self.n = {}, {"rank": None, "robust": None}, None, 0
    def min_samples(self, d): return self.copies["rank"].min_samples(d)
    def reset(self):
        for c in self.copies.values(): c.reset()
    def fit(self, pool, mean, cov):
        new = pool.counts == 0
        key = hash(pool.y[new].tobytes())
        if self.models and new.sum() >= 3 and key != self.judged:
            self.judged = key
            for t, m in self.models.items():
                rho = float(spearmanr(m(pool.X[new]), pool.y[new]).statistic)
                rho = rho if np.isfinite(rho) else 0.0
                a = self.agree[t]
                self.agree[t] = rho if a is None else (1 - AUTO_MEMORY) * a + AUTO_MEMORY * rho
        self.models = {t: c.fit(pool, mean, cov) for t, c in self.copies.items()}
        ar, ab = self.agree["rank"], self.agree["robust"]
        use = "robust" if (ab is not None and ab >= AUTO_SWITCH and (ar is None or ab > ar)) else "rank"
        self.n += 1
        if _LOG and self.n % 5 == 0: print("  shadow", self.n, ar, ab, use)
        return self.models[use]
_make = more.make_optimizer
def make(name, **kw):
    opt = _make(name, **kw)
    opt.search.surrogate = Shadow(opt.search.surrogate)
    return opt
more.make_optimizer = make
