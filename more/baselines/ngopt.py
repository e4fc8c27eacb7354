"""nevergrad's ``NGOpt`` portfolio through its native ask/tell interface.

``NGOpt`` ("nevergrad optimizer") is nevergrad's default: a wizard that picks an algorithm
(CMA variants, meta-model searches, Cobyla, DE, ...) from the dimension, the budget and
the number of parallel workers, following the nevergrad documentation
("Optimizers API", https://facebookresearch.github.io/nevergrad/optimizers_ref.html;
Rapin and Teytaud, "Nevergrad - A gradient-free optimization platform", 2018).
nevergrad is an optional extra: ``pip install reach-bench[nevergrad]``.

Conventions of the adapter:

* maximisation: nevergrad minimises the loss ``-return``;
* the parametrisation is ``ng.p.Array(init=mean)`` with mutation scale ``sigma``;
  nevergrad draws from that parametrisation's ``RandomState``, seeded from this
  optimiser's Generator, so one seed fixes the run;
* ``budget`` (required by NGOpt to choose its algorithm) defaults to ``1000 dim``
  evaluations, the order of this suite's test-function sweeps; give the run's budget
  when it is known.  :meth:`NGOpt.stop` says so once that many points were asked;
* one ask gives ``samples`` points (NGOpt's ``num_workers``; default 1: nevergrad's
  sequential setting);
* ``mean`` is nevergrad's recommendation (``optimizer.recommend()``, its best estimate);
  ``cov`` is ``step^2 I``, ``step`` the root mean square distance of the last
  ``2 dim + 1`` asked points from that recommendation (nevergrad exposes no search
  distribution for a portfolio); ``sigma`` before the first ask.

nevergrad 1.0.12 converts a one-element array to ``float`` in its meta-model
(``nevergrad/optimization/metamodel.py``, upstream issue facebookresearch/nevergrad#1612),
which numpy >= 2.4 refuses with a ``TypeError``; :func:`_import_nevergrad` gives that
module a ``float`` that takes such arrays, once, and only where numpy refuses them.
"""

from __future__ import annotations

import builtins
from collections import deque
from types import ModuleType
from typing import Any

import numpy as np

from more._validate import integer
from more.baselines.bobyqa import recent_spread
from more.contract import Seed, TellRecord, count

INSTALL_HINT = "pip install reach-bench[nevergrad]"


def _scalar_float(value: Any) -> float:
    """``float()`` that also takes a one-element array (numpy >= 2.4 refuses those)."""
    arr = np.asarray(value)
    return builtins.float(arr.reshape(-1)[0]) if arr.size == 1 else builtins.float(value)


def _import_nevergrad() -> ModuleType:
    """nevergrad, or a one-line error saying how to install it."""
    try:
        # optional extra: only the ngopt optimiser needs it, and it is slow to import
        import nevergrad as ng
        from nevergrad.optimization import metamodel
    except ImportError as exc:
        raise ValueError(
            f"optimiser 'ngopt': needs the nevergrad package, which is not installed "
            f"({INSTALL_HINT})"
        ) from exc
    try:
        builtins.float(np.zeros(1))
    except TypeError:
        if getattr(metamodel, "float", builtins.float) is builtins.float:
            metamodel.float = _scalar_float
    return ng


class NGOpt(TellRecord):
    """nevergrad's NGOpt as an ask/tell optimiser (maximises ``returns``; see the module doc)."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        budget: int | None = None,
        samples: int = 1,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.budget = 1000 * self.dim if budget is None else integer(budget, "budget")
        self.samples = integer(samples, "samples")
        ng = _import_nevergrad()
        param = ng.p.Array(init=self._start_mean.copy()).set_mutation(sigma=self.sigma0)
        param.random_state = np.random.RandomState(int(self.rng.integers(2**31 - 1)))
        self._ng = ng.optimizers.NGOpt(
            parametrization=param, budget=self.budget, num_workers=self.samples
        )
        self._pending: list[Any] = []
        self._recent: deque = deque(maxlen=2 * self.dim + 1)

    @property
    def algorithm(self) -> str:
        """The name of the algorithm NGOpt chose for this dimension, budget and batch."""
        return str(self._ng.optim.name)

    @property
    def mean(self) -> np.ndarray:
        return np.array(self._ng.recommend().value, dtype=np.float64)

    @property
    def step(self) -> float:
        """The current step size (see the module doc: spread of the recent points)."""
        return recent_spread(self._recent, self.mean, self.sigma0)

    @property
    def cov(self) -> np.ndarray:
        return self.step**2 * np.eye(self.dim)

    def ask(self) -> np.ndarray:
        """``samples`` new candidates ``(samples, dim)``; asked again untold, the same ones."""
        self._asked = True
        if not self._pending:
            self._pending = [self._ng.ask() for _ in range(self.samples)]
            for c in self._pending:
                self._recent.append(np.array(c.value, dtype=np.float64))
        return np.stack([np.array(c.value, dtype=np.float64) for c in self._pending])

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Returns of the asked candidates; other points are told as nevergrad's 'not asked'."""
        X, returns = self._checked(X, returns, "ngopt")
        asked = {np.array(c.value, dtype=np.float64).tobytes(): c for c in self._pending}
        for x, y in zip(X, returns, strict=True):
            candidate = asked.pop(x.tobytes(), None)
            if candidate is None:
                candidate = self._ng.parametrization.spawn_child(new_value=x.copy())
            self._ng.tell(candidate, -float(y))
        self._pending = []
        count(self, X, returns)

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        if self._ng.num_ask >= self.budget:
            return f"budget: nevergrad's NGOpt was configured for {self.budget} evaluations"
        return None
