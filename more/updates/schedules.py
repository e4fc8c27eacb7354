"""Entropy schedules of MORE: the lower bound ``beta`` on the entropy of each update.

MORE maximises the expected model return subject to ``KL(pi || q) <= epsilon`` and
``H(pi) >= beta`` (thesis 2.4, eq. 2.1).  The thesis leaves the schedule of ``beta`` open
(2.4.1 gives the relative form; 5.1 names an "entropy-loss bound" without a value).  A
schedule is a small object with one interface, holding its own state:

* :meth:`~RelativeSchedule.reset` ``(dim, sigma)``: a search starts (construction and
  every restart) from ``N(mean, sigma^2 I)`` in ``dim`` dimensions;
* :meth:`~RelativeSchedule.bound` ``(entropy) -> beta``: the bound of the next update
  from a distribution of this entropy ``H(q)``;
* :meth:`~RelativeSchedule.observe` ``(step, epsilon)``: an update has moved the mean by
  the whitened step ``z = L^-1 (mu' - mu)`` (``L`` the Cholesky factor of ``q``) under the
  KL bound ``epsilon``.

Two schedules:

* :class:`RelativeSchedule`, thesis 2.4.1 (bracket corrected):
  ``beta = gamma (H(q) - H0) + H0``, ``H0 = d/2 log(2 pi e min_std^2)`` the entropy of
  ``N(., min_std^2 I)``: each update may remove at most a fraction ``1 - gamma`` of the
  entropy above that floor.
* :class:`PathSchedule` (every registered MORE variant): the relative bound corrected by
  cumulative step-size adaptation (CSA; Hansen and Ostermeier 2001; Hansen 2016, "The CMA
  Evolution Strategy: A Tutorial", eq. 43-44) written as an entropy target.

The default pace ``gamma = 1 - 0.015 / d`` (:func:`default_gamma`) and ``path_damp = 4``
were chosen on tuning seeds and checked on others (``docs/lab/more-tuning.md``).
Experiments measured and removed (the boosted ``"thesis"`` schedule with ``step_ref``,
``entropy_loss``, ``"path-boost"``, the model-validity term) are listed in
``docs/lab/removed-options.md``.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from more._validate import in_unit_interval, positive


class EntropySchedule(Protocol):
    """What :class:`more.core.MORE` asks of an entropy schedule (module doc)."""

    def reset(self, dim: int, sigma: float) -> None: ...
    def bound(self, entropy: float) -> float: ...
    def observe(self, step: np.ndarray, epsilon: float) -> None: ...


def default_gamma(dim: int) -> float:
    """Entropy-bound fraction ``gamma = 1 - 0.015 / d``.

    Each update may remove ``(1 - gamma) (H(q) - H0)`` nats before the path correction, so
    the per-dimension shrink rate of the standard deviations does not grow with ``d``
    while the number of iterations a search needs does; ``gamma`` must approach 1 as ``d``
    grows.  The pace is twice the thesis-era 0.0075 / d: the path term stops the shrink in
    a valley, which the faster pace alone did not (``docs/lab/more-tuning.md``).
    The recursive variants depart from it above d = 26 (twice the pace:
    :func:`more.registry.table.recursive_gamma`).
    """
    return 1.0 - 0.015 / dim


class RelativeSchedule:
    """Thesis 2.4.1: ``beta = H(q) - (1 - gamma) (H(q) - H0)``, i.e. ``gamma (H - H0) + H0``.

    ``gamma`` (default :func:`default_gamma` of the dimension) and ``min_std`` (default
    ``1e-10 sigma``), the standard deviation of the floor ``H0 = d/2 log(2 pi e
    min_std^2)``, are fixed at :meth:`reset`.
    """

    def __init__(self, gamma: float | None = None, min_std: float | None = None) -> None:
        self._gamma = None if gamma is None else in_unit_interval(gamma, "gamma")
        self._min_std = None if min_std is None else positive(min_std, "min_std")
        self.dim = 0
        self.gamma = math.nan
        self.min_std = math.nan
        self.floor = math.nan

    def reset(self, dim: int, sigma: float) -> None:
        """A search in ``dim`` dimensions starts from ``N(., sigma^2 I)``."""
        self.dim = dim
        self.gamma = default_gamma(dim) if self._gamma is None else self._gamma
        self.min_std = 1e-10 * sigma if self._min_std is None else self._min_std
        self.floor = 0.5 * dim * math.log(2.0 * math.pi * math.e * self.min_std**2)

    def bound(self, entropy: float) -> float:
        """``beta`` for an update from a distribution of entropy ``H(q)``."""
        return entropy - (1.0 - self.gamma) * (entropy - self.floor)

    def observe(self, step: np.ndarray, epsilon: float) -> None:
        """The relative bound keeps no state."""


class PathSchedule(RelativeSchedule):
    """The relative bound corrected by CSA's evolution path (module doc).

    After every update the whitened mean step ``z`` enters an evolution path in units of
    the KL trust region's radius ``r = sqrt(2 epsilon)`` (the whitened mean step that
    alone uses up the KL bound):

        p <- (1 - c) p + sqrt(c (2 - c)) z / r,        rho = |p|^2,

    and the bound is the relative one corrected by CSA's rule in its squared-norm form
    (Hansen 2016, footnote to eq. 44), times ``d`` because the entropy is ``d log sigma``
    plus a constant:

        beta = H(q) - (1 - gamma) (H(q) - H0) + d c / (2 damp) clip(rho - 1, -1, 1).

    ``rho`` is 1 for uncorrelated steps at the trust region's edge; it grows to ``(2 - c) /
    c`` when successive steps point the same way at the edge (a valley: the bound then
    forces the entropy up) and falls to 0 when the mean stops moving relative to the spread
    (an optimum: shrink faster than the relative pace).  ``c = path_c`` (default ``4 / (d +
    7)``, CSA's ``c_sigma`` with ``mu_eff = 2``) and ``damp = path_damp`` (default 4,
    ``docs/lab/more-tuning.md``).  The path starts at 0 at every :meth:`reset`.  Where
    ``beta > H(q)`` and the dual finds no update within the KL bound, MORE solves the update
    again with ``beta = H(q)`` (:class:`more.core.MORE`).  Abdolmaleki et al. (2017,
    "Deriving and improving CMA-ES with information geometric trust regions", GECCO) keep
    an entropy control of MORE's kind; the path-driven target here is the translation of
    CSA, not taken from that paper.
    """

    def __init__(
        self,
        gamma: float | None = None,
        min_std: float | None = None,
        path_c: float | None = None,
        path_damp: float = 4.0,
    ) -> None:
        super().__init__(gamma, min_std)
        self._c = None if path_c is None else in_unit_interval(path_c, "path_c")
        self.damp = positive(path_damp, "path_damp")
        self.c = math.nan
        self.path = np.zeros(0)

    def reset(self, dim: int, sigma: float) -> None:
        super().reset(dim, sigma)
        self.c = 4.0 / (dim + 7.0) if self._c is None else self._c
        self.path = np.zeros(dim)

    @property
    def correction(self) -> float:
        """``d c / (2 damp) clip(|p|^2 - 1, -1, 1)``: the path's change of ``beta``."""
        rho = float(self.path @ self.path)
        return self.dim * self.c / (2.0 * self.damp) * min(max(rho - 1.0, -1.0), 1.0)

    def bound(self, entropy: float) -> float:
        return super().bound(entropy) + self.correction

    def observe(self, step: np.ndarray, epsilon: float) -> None:
        """``p <- (1 - c) p + sqrt(c (2 - c)) z / sqrt(2 epsilon)``."""
        c = self.c
        self.path = (1.0 - c) * self.path + math.sqrt(c * (2.0 - c) / (2.0 * epsilon)) * step
