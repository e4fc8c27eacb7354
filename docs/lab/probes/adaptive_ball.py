"""Lab probe (issue 37): the model-optimum candidate's ball adapted by the candidate's own
success.  After every batch that asked the optimum (the second candidate, after the mean),
the ball doubles where the optimum's return beat the mean's and halves where it did not,
within [low, high]: a realised comparison of two evaluated points, not the model's
predicted gain."""

from __future__ import annotations

from more import make_optimizer
from more.core import MORE


class AdaptiveBall(MORE):
    low, high, grow, shrink = 0.5, 32.0, 2.0, 0.5

    def ask(self):
        X = super().ask()
        self._asked_optimum = self.optimum is not None and self.samples > 1
        return X

    def tell(self, X, returns):
        if getattr(self, "_asked_optimum", False) and len(returns) > 1:
            factor = self.grow if returns[1] > returns[0] else self.shrink
            self.optimum_epsilon = min(self.high, max(self.low, self.optimum_epsilon * factor))
        super().tell(X, returns)

    def restarted(self, growth):
        eps = self.optimum_epsilon
        nxt = super().restarted(growth)
        nxt.__class__ = type(self)
        nxt.optimum_epsilon = eps
        return nxt


def make(dim, mean=None, sigma=1.0, seed=None, *, base="more-rls-opt", low=0.5, high=32.0,
         **options):
    opt = make_optimizer(base, dim=dim, mean=mean, sigma=sigma, seed=seed, **options)
    opt.search.__class__ = type("AdaptiveBall", (AdaptiveBall,), {"low": low, "high": high})
    return opt
