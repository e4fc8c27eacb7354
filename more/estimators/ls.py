"""Least squares on the sample pool: ridge regression on any feature map (thesis 4.1.2, eq. 4.2).

:meth:`LS.fit` is the fit template, written once: whiten the pool as the map needs it
(:meth:`more.maps.FeatureMap.whitening`) and normalise the rewards
(:class:`~more.preprocessing.Preprocessing`), let the map adapt to the samples (the
low-rank map's basis), solve ``beta = argmin |H beta - y|^2 + ridge |beta_{1:}|^2``
(:func:`more.estimators.ridge.ridge_fit`; the intercept is not penalised; with ``ridge = 0``
the ordinary least-squares solution ``(X^T X)^-1 X^T y``, which the thesis prints as ``X y``)
and map the model back to the original coordinates.  It waits until the pool holds the
map's ``D`` samples (:meth:`more.maps.MapRule.min_samples`).  The registered forms, by the
map rule (:mod:`more.maps`):

* ``more-ls``: :class:`~more.maps.full.Full`, ``D = 1 + d + d(d+1)/2``;
* ``more-ls-block``: :class:`~more.maps.block.Block` (block-diagonal whitening;
  :class:`~more.maps.block.Diagonal`, ``more-ls-diag``, left the registry:
  ``docs/lab/removed-variants.md``);
* ``more-ls-lowrank``: :class:`~more.maps.lowrank.LowRank`, ``diag(a) + U S U^T``, ``U`` the
  principal Hessian directions of the pool, recomputed at every fit;
* ``cas-more``: :class:`~more.maps.block.Growing`, CAS-MORE's incrementally completed
  quadratic (Hüttenrauch and Neumann 2024): linear, then diagonal, then full as the pool
  grows.  Departures from the authors' code, decided here: the samples are whitened by the
  search distribution, not by the pool's own mean and covariance (the pool's covariance is
  singular until it holds ``d + 1`` samples and mixes the distributions of several
  iterations), and the ridge shrinks towards 0 rather than towards a prior curvature.

(Locally weighted fits, ``locality``, were measured and removed:
``docs/lab/removed-options.md``.)
"""

from __future__ import annotations

import numpy as np

from more._validate import non_negative
from more.estimators.ridge import ridge_fit, ridge_fit_loo
from more.features import Quadratic
from more.maps import FeatureMap, MapRule
from more.maps.full import Full
from more.pool import SamplePool
from more.preprocessing import Preprocessing, to_original
from more.surrogate import Surrogate
from more.transform_rules import loo_agreement


class LS(Surrogate):
    """Ridge regression on the pool on the features of ``maps`` (default the full quadratic;
    module doc).  Where the reward rule gives several candidates (``"select"``,
    :class:`~more.transform_rules.SelectRule`), every fit is solved under each with its
    leave-one-out residuals (:func:`~more.estimators.ridge.ridge_fit_loo`, one factorisation
    where the map does not depend on the rewards) and the model of the rule's choice
    returned; ``last_agreement`` holds the last fit's correlations."""

    selects_transform = True

    def __init__(
        self, preprocessing: Preprocessing | None = None, maps: MapRule | None = None, *,
        ridge: float = 1e-6,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing)
        self.maps = Full() if maps is None else maps
        self.name = "-".join(filter(None, ("ls", self.maps.name)))
        self.ridge = non_negative(ridge, "ridge")
        self.last_agreement: dict[str, float] = {}

    def min_samples(self, dim: int) -> int:
        return self.maps.min_samples(dim)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        fmap = self.maps.at(pool.dim, len(pool))
        pre = self.preprocessing
        methods = pre.rule.candidates(pool)
        if len(methods) > 1:
            return pre.done(self._fit_selected(pool, mean, cov, fmap, methods), pool)
        Z, y, wh, norm = pre.apply(pool, mean, cov, fmap.whitening, methods[0])
        fmap = fmap.adapt(Z, y, wh, cov)
        beta = ridge_fit(fmap.features(Z), y, self.ridge)
        return pre.done(to_original(fmap.to_quadratic(beta), wh, norm), pool)

    def _fit_selected(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray,
                      fmap: FeatureMap, methods: tuple[str, ...]) -> Quadratic:
        """A fit under each of ``methods`` (class doc), the rule's choice returned."""
        pre, fits = self.preprocessing, {}
        first, *others = methods
        Z, y, wh, norm = pre.apply(pool, mean, cov, fmap.whitening, first)  # one whitening
        fits[first] = (fmap.adapt(Z, y, wh, cov), Z, y, wh, norm)
        for method in others:
            y, norm = pre.normalised(pool, method)
            fits[method] = (fmap.adapt(Z, y, wh, cov), Z, y, wh, norm)
        adapted = {id(f[0]) for f in fits.values()}
        if len(adapted) == 1:  # the map does not depend on the rewards: one factorisation
            m, Z = fits[first][:2]
            Y = np.column_stack([fits[t][2] for t in methods])
            beta, e = ridge_fit_loo(m.features(Z), Y, self.ridge)
            solved = {t: (beta[:, k], e[:, k]) for k, t in enumerate(methods)}
        else:
            solved = {}
            for t, (m, Z, y, _, _) in fits.items():
                beta, e = ridge_fit_loo(m.features(Z), y[:, None], self.ridge)
                solved[t] = (beta[:, 0], e[:, 0])
        self.last_agreement = {t: loo_agreement(fits[t][2], solved[t][1]) for t in fits}
        choice = pre.rule.choose(self.last_agreement)
        m, _, _, wh, norm = fits[choice]
        return to_original(m.to_quadratic(solved[choice][0]), wh, norm)
