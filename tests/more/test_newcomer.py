"""What the extension guide (docs/howto/extend.md) promises, done once: a new feature map
is one MapRule class, and a new MORE variant one ``more_variant`` row."""

from __future__ import annotations

import numpy as np

from more import SamplePool
from more.estimators.ls import LS
from more.maps import MapRule
from more.maps.block import Block, BlockMap
from more.preprocessing import Preprocessing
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
