"""What the extension guide (docs/howto/extend.md) promises, done once: a new feature map
is one MapRule class, a new MORE variant one ``more_variant`` row, and a new baseline one
TellRecord class and one registry row."""

from __future__ import annotations

import numpy as np
import pytest

from more import SamplePool
from more.contract import Seed, TellRecord
from more.estimators.ls import LS
from more.maps import MapRule
from more.maps.block import Block, BlockMap
from more.preprocessing import Preprocessing
from more.registry.options import restartable
from more.registry.table import more_variant


class Pairs(MapRule):
    """A toy rule: the block quadratic over pairs of consecutive coordinates."""

    name = "pairs"

    def at(self, dim: int, n: int = 0) -> BlockMap:
        return BlockMap(dim, 2)


def _pool(rng, d=4, n=40):
    pool = SamplePool(d, n)
    X = rng.standard_normal((n, d))
    R = np.kron(np.eye(d // 2), [[-2.0, 0.5], [0.5, -1.0]])  # coupled within pairs only
    pool.add(X, np.einsum("ni,ij,nj->n", X, R, X) + X @ np.arange(1.0, d + 1))
    return pool, R


def test_a_new_map_rule_is_one_class():
    pool, R = _pool(np.random.default_rng(0))
    mean, cov = np.zeros(4), np.eye(4)
    pre = {"whiten": False, "reward_transform": "standardize"}
    ours = LS(Preprocessing(**pre), Pairs(), ridge=0.0).fit(pool, mean, cov)
    theirs = LS(Preprocessing(**pre), Block(block_size=2), ridge=0.0).fit(pool, mean, cov)
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a, b)  # the same map, so the same model to the bit
    scale = np.std(pool.y)  # the model is of standardised rewards, mapped back affinely
    np.testing.assert_allclose(ours.R, R, rtol=1e-8 * scale)  # an exact fit of pairs


def test_a_new_variant_is_one_row():
    spec = more_variant("more-ls-pairs", "more-ls on the pairs model", LS, Pairs)
    opt = spec.build(4, np.full(4, 2.0), 1.0, 0)
    best = -np.inf
    for _ in range(30):
        X = opt.ask()
        y = -np.sum(X**2, axis=1)
        opt.tell(X, y)
        best = max(best, y.max())
    assert best > -1e-3  # the sphere's optimum, found with the new model
    assert opt.search.surrogate.name == "ls-pairs"


class Elitist(TellRecord):
    """A toy baseline: the mean jumps to the best of each batch, the spread is fixed."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int | None = None,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = self._samples(samples)

    @property
    def cov(self) -> np.ndarray:
        return self.sigma0**2 * np.eye(self.dim)

    def ask(self) -> np.ndarray:
        self._asked = True
        return self._mean + self.sigma0 * self.rng.standard_normal((self.samples, self.dim))

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, returns = self._told(X, returns, "elitist", self.samples)
        self._mean = X[int(np.argmax(returns))].copy()

    def stop(self) -> str | None:
        return None

    def converged(self) -> str | None:
        return None

    def restarted(self, growth: float) -> Elitist:
        return Elitist(self.dim, self._start_mean, self.sigma0, self.rng, samples=self.samples)


def test_a_new_baseline_is_one_class_and_one_row():
    spec = restartable("elitist", "a toy baseline", Elitist, growth=False)
    assert spec.options == ("samples", "max_restarts") and spec.types["samples"] == "int?"
    opt = spec.build(3, np.ones(3), 0.3, 7)
    assert opt.samples == 4 + int(3 * np.log(3))  # the contract's default batch
    again = spec.build(3, np.ones(3), 0.3, 7)
    for _ in range(40):
        X = opt.ask()
        np.testing.assert_array_equal(X, again.ask())  # one seed fixes the run
        opt.tell(X, -np.sum(X**2, axis=1))
        again.tell(X, -np.sum(X**2, axis=1))
    assert opt.best_return > -0.2 and opt.evaluations == 40 * opt.samples  # the record
    with pytest.raises(ValueError, match=r"samples: expected an integer >= 2, got 1"):
        spec.build(3, None, 1.0, 0, samples=1)
    with pytest.raises(ValueError, match=r"seed: expected None or an integer"):
        spec.build(3, None, 1.0, -1)
