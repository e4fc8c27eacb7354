"""Pool-based structured surrogates: ridge regression on a diagonal or block quadratic, and
the auto ladder whose complexity grows with the evidence (issue 22).

* :class:`LSDiagonal` (``more-ls-diag``), :class:`LSBlock` (``more-ls-block``): the ridge
  regression of :class:`more.ls.LS` on the structured features of
  :mod:`more.structured` (``D = 1 + 2 d``; ``D = 1 + d + (d / b) b (b + 1) / 2``), in the
  coordinates of the block-diagonal whitening (module doc there: a block model in ``z`` is
  one in ``x``).  Like LS they wait until the pool holds ``D`` samples.
* :class:`LSAuto` (``more-ls-auto``): at every fit the model of a ladder (linear,
  diagonal, block, full) *and* the ridge are chosen by the closed-form leave-one-out error
  of ridge regression (:class:`more.structured.RidgePath`), so that a fit is possible from
  the first batch (3 samples) and the full quadratic is taken only once it predicts left-out
  samples better than the structured ones.
* :class:`LSGrowing` (``cas-more``): CAS-MORE's incrementally completed quadratic
  (Hüttenrauch and Neumann 2024): linear, then diagonal, then full as the pool grows,
  each taken once the pool holds ``data_ratio`` times its features (1.1, as the authors'
  code).
* :class:`LSLowRank` (``more-ls-lowrank``): ridge regression on the low-rank-plus-diagonal
  quadratic ``diag(a) + U S U^T`` of :mod:`more.lowrank`, ``U`` the principal Hessian
  directions of the pool, recomputed at every fit (``D = 1 + 2 d + k (k + 1) / 2``).
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections import Counter

import numpy as np

from more._validate import non_negative, positive
from more.features import Quadratic
from more.lowrank import DEFAULT_RANK, LowRankStructure, phd_directions, rank_for
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.structured import (
    BlockStructure,
    RidgePath,
    block_size_for,
    ladder_structures,
    ridge_fit,
    structured_apply,
)
from more.surrogate import Surrogate


class _LSStructured(Surrogate):
    """Ridge regression ``argmin |H beta - y|^2 + ridge |beta_{1:}|^2`` on the features of a
    :class:`~more.structured.BlockStructure` (blocks of ``_block(dim)``)."""

    def __init__(self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6):
        super().__init__(preprocessing)
        self.ridge = non_negative(ridge, "ridge")

    @abstractmethod
    def _block(self, dim: int) -> int:
        """The block size at ``dim`` (1 diagonal, ``b`` block)."""

    def structure(self, dim: int) -> BlockStructure:
        return BlockStructure(dim, self._block(dim))

    def min_samples(self, dim: int) -> int:
        return self.structure(dim).n_features

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        st = self.structure(pool.dim)
        Z, y, wh, norm = structured_apply(self.preprocessing, pool, mean, cov, st.block)
        beta = ridge_fit(st.features(Z), y, self.ridge)
        return self.preprocessing.to_original(st.to_quadratic(beta), wh, norm)


class LSDiagonal(_LSStructured):
    """Ridge regression on the diagonal quadratic ``[1, z, z_i^2]`` (``D = 1 + 2 d``), ``z``
    standardised by the covariance's diagonal (:func:`more.structured.block_whitening`)."""

    name = "ls-diag"

    def _block(self, dim: int) -> int:
        return 1


class LSBlock(_LSStructured):
    """Ridge regression on the block quadratic by joint: blocks of ``block_size``
    consecutive weights (a divisor of ``d``; ``min(block_size, d)``; default
    :func:`~more.structured.default_block`), whitened by the covariance's block-diagonal
    part (:mod:`more.structured`)."""

    name = "ls-block"

    def __init__(
        self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6,
        block_size: int | None = None,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing, ridge=ridge)
        self.block_size = block_size

    def _block(self, dim: int) -> int:
        return block_size_for(self.block_size, dim)


class LSLowRank(Surrogate):
    """Ridge regression on ``diag(a) + U S U^T`` in the diagonal whitening, ``U`` the
    ``min(rank, d)`` principal Hessian directions of the pool (:mod:`more.lowrank`);
    ``rank`` 0 is :class:`LSDiagonal`.  Waits until the pool holds ``D`` samples."""

    name = "ls-lowrank"

    def __init__(
        self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6,
        rank: int = DEFAULT_RANK,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing)
        self.ridge = non_negative(ridge, "ridge")
        rank_for(rank, 1)  # validates rank
        self.rank = rank

    def min_samples(self, dim: int) -> int:
        k = rank_for(self.rank, dim)
        return 1 + 2 * dim + k * (k + 1) // 2

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = structured_apply(self.preprocessing, pool, mean, cov, 1)
        cov_z = wh.W @ cov @ wh.W.T
        st = LowRankStructure(phd_directions(Z, y, cov_z, rank_for(self.rank, pool.dim)))
        beta = ridge_fit(st.features(Z), y, self.ridge)
        return self.preprocessing.to_original(st.to_quadratic(beta), wh, norm)


LADDER = ("linear", "diagonal", "block", "full")
"""The models of :class:`LSAuto`, simplest first."""


def ladder_models(models: str) -> tuple[str, ...]:
    """The option ``models`` (comma-separated names of :data:`LADDER`) as a tuple in the
    ladder's order; a ``ValueError`` naming ``models`` otherwise."""
    names = [m.strip() for m in str(models).split(",") if m.strip()]
    bad = [m for m in names if m not in LADDER]
    if not names or bad:
        raise ValueError(
            f"models: expected comma-separated names of {', '.join(LADDER)}, got {models!r}"
        )
    return tuple(m for m in LADDER if m in names)

DEFAULT_RIDGES = (1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0)
"""The ridges :class:`LSAuto` chooses from, per sample: ``lam = n t`` (the Gram matrix of
``n`` whitened samples has eigenvalues of order ``n``)."""


class LSAuto(Surrogate):
    """The model and its ridge chosen at every fit by leave-one-out error (module doc).

    ``models``: the ladder, comma-separated names of :data:`LADDER`; a model with more
    features than the pool can hold (``pool_size``, known at the first fit) is left out,
    as it never has the evidence (the full quadratic at d = 50 with the default pool).
    ``ridges``: the per-sample ridges ``t`` (``lam = n t``).  Every candidate is fitted in
    its own whitening (:func:`more.structured.block_whitening`: full Cholesky for linear
    and full, the block-diagonal part for block, the diagonal for diagonal); the LOO errors
    compare predictions of the same normalised rewards.  Ties go to the simpler model.
    ``choices`` counts the models chosen; ``last_choice`` is ``(model, t, loo_mse)``.
    """

    name = "ls-auto"

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        *,
        models: str = ",".join(LADDER),
        ridges: float | list[float] = DEFAULT_RIDGES,
        block_size: int | None = None,
    ) -> None:
        super().__init__(preprocessing)
        self.models = ladder_models(models)
        ridges = [ridges] if np.ndim(ridges) == 0 else list(ridges)
        self.ridges = tuple(positive(t, "ridges") for t in ridges)
        if not self.ridges:
            raise ValueError("ridges: expected at least one positive number, got none")
        self.block_size = block_size
        self.choices: Counter[str] = Counter()
        self.last_choice: tuple[str, float, float] | None = None

    def structures(self, dim: int, capacity: int | None = None) -> list[BlockStructure]:
        """The ladder's feature maps at ``dim`` (duplicates dropped: at d <= block the block
        model is the full one), those with more features than ``capacity`` left out."""
        def keep(st: BlockStructure, out: list[BlockStructure]) -> bool:
            return capacity is None or st.n_features <= capacity or not out

        return ladder_structures(self.models, dim, self.block_size, keep)

    def min_samples(self, dim: int) -> int:
        self.structures(dim)  # validates block_size against d
        return 3

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        n = len(pool)
        best_mse, best = math.inf, None
        for st in self.structures(pool.dim, pool.max_size):
            Z, y, wh, norm = structured_apply(self.preprocessing, pool, mean, cov, st.block)
            path = RidgePath(st.features(Z), y)
            for t in self.ridges:
                mse, _ = path.loo(n * t)
                if mse < best_mse:  # strict: ties go to the simpler model, the smaller ridge
                    best_mse, best = mse, (st, t, path, wh, norm)
        if best is None:
            raise ValueError(f"ls-auto: no model has a finite leave-one-out error on {n} samples")
        st, t, path, wh, norm = best
        self.last_choice = (st.name, t, best_mse)
        self.choices[st.name] += 1
        beta = path.coefficients(n * t)
        return self.preprocessing.to_original(st.to_quadratic(beta), wh, norm)


class LSGrowing(Surrogate):
    """CAS-MORE's model (module doc): the richest of linear, diagonal and full quadratic whose
    features ``D`` the pool covers ``data_ratio`` times, by ridge regression in its own
    whitening (:func:`more.structured.block_whitening`: full Cholesky for linear and full,
    the diagonal for diagonal).

    Departures from the authors' code, decided here: the samples are whitened by the search
    distribution, not by the pool's own mean and covariance (the pool's covariance is
    singular until it holds ``d + 1`` samples and mixes the distributions of several
    iterations), and the ridge shrinks towards 0 rather than towards a prior curvature.
    ``choices`` counts the models fitted.
    """

    name = "ls-growing"

    def __init__(
        self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6,
        data_ratio: float = 1.1,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing)
        self.ridge = non_negative(ridge, "ridge")
        self.data_ratio = positive(data_ratio, "data_ratio")
        self.choices: Counter[str] = Counter()

    def structure(self, dim: int, n: int) -> BlockStructure | None:
        """The model for ``n`` samples, None while even the linear one lacks the data."""
        best = None
        for block in (0, 1, dim):
            st = BlockStructure(dim, block)
            if n >= self.data_ratio * st.n_features:
                best = st
        return best

    def min_samples(self, dim: int) -> int:
        return math.ceil(self.data_ratio * BlockStructure(dim, 0).n_features)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        st = self.structure(pool.dim, len(pool))
        if st is None:
            raise ValueError(f"ls-growing: {len(pool)} samples are too few for the linear model")
        Z, y, wh, norm = structured_apply(self.preprocessing, pool, mean, cov, st.block)
        beta = ridge_fit(st.features(Z), y, self.ridge)
        self.choices[st.name] += 1
        return self.preprocessing.to_original(st.to_quadratic(beta), wh, norm)
