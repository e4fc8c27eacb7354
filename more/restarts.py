"""One restart wrapper for every optimiser that reports convergence (IPOP).

IPOP (Auger and Hansen 2005, "A restart CMA evolution strategy with increasing population
size", CEC): when a search has converged it starts again from the initial distribution
with ``restart_growth`` times the population.  A search that converges to whichever
optimum its first steps lead it into (MORE on Rosenbrock, d >= 4, finds the local minimum
near ``(-1, 1, ..., 1)`` in a few percent of the runs) then gets another chance within
the same budget, and no side of a comparison keeps a converged run idle.

:class:`Restarts` wraps a *restartable* search, an optimiser with two methods besides the
contract:

* ``converged() -> str | None``: why the search has converged (MORE: its ``tol_std`` or
  TolFun, :meth:`more.core.MORE.converged`; CMA-ES: ``cmaes.CMA.should_stop()``;
  BOBYQA: nlopt's run has finished), or None;
* ``restarted(growth) -> search``: the search that follows, from the initial
  distribution, with the population grown by ``growth`` (rounded up) and the same
  random generator (:meth:`more.core.MORE.restarted`, :meth:`more.baselines.cma.CMAES.restarted`;
  BOBYQA asks one point at a time and restarts from its best point,
  :meth:`more.baselines.bobyqa.BOBYQA.restarted`).

After every ``tell`` the wrapper asks ``converged()`` (on a finite covariance) and, while
restarts remain (``max_restarts``; None: until the budget ends), replaces the search by
``restarted(restart_growth)``. The best sample and the count of evaluations go on;
``restarts`` counts the restarts done and ``last_update_info`` marks the update after
which one began (``restart``, ``restart_reason``). Once they are used up (or with
``max_restarts=0``) the search goes on until its own ``stop()``. Attributes the wrapper
does not have are the current search's (``opt.samples``, ``opt.surrogate``,
``opt.popsize``, ...).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from more._validate import at_least_one, restart_limit
from more.contract import count


class Restartable(Protocol):
    """A search :class:`Restarts` can restart (module doc)."""

    def ask(self) -> np.ndarray: ...
    def tell(self, X: np.ndarray, returns: np.ndarray) -> None: ...
    def stop(self) -> str | None: ...
    def converged(self) -> str | None: ...
    def restarted(self, growth: float) -> Restartable: ...
    @property
    def mean(self) -> np.ndarray: ...
    @property
    def cov(self) -> np.ndarray: ...


class Restarts:
    """IPOP restarts of ``search`` on convergence (module doc); keeps the optimiser contract."""

    def __init__(
        self,
        search: Restartable,
        *,
        max_restarts: int | None = None,
        restart_growth: float = 2.0,
    ) -> None:
        self.search = search
        self.max_restarts = restart_limit(max_restarts)
        self.restart_growth = at_least_one(restart_growth, "restart_growth")
        self.restarts = 0
        self.evaluations = 0  # and the best so far: counted over every search (more.contract)
        self.best_return = -math.inf
        self.best_x: np.ndarray | None = None
        self._info: dict[str, Any] | None = None

    def __getattr__(self, name: str) -> Any:
        # only reached for names the wrapper lacks: the current search's attributes
        if name == "search":
            raise AttributeError(name)
        return getattr(self.search, name)

    @property
    def mean(self) -> np.ndarray:
        return self.search.mean

    @property
    def cov(self) -> np.ndarray:
        return self.search.cov

    @property
    def last_update_info(self) -> dict[str, Any]:
        """The search's record of the last update, with the restart marks of the wrapper
        (an AttributeError, as for the search itself, where the search keeps none)."""
        if self._info is None:
            raise AttributeError("last_update_info")  # __getattr__: the search's, if any
        return self._info

    def ask(self) -> np.ndarray:
        """This iteration's candidates, ``(n, dim)`` (see :class:`more.registry.Optimizer`)."""
        return self.search.ask()

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Update on the asked ``X`` and their returns (higher is better)."""
        self.search.tell(X, returns)
        count(self, X, np.asarray(returns, dtype=np.float64))
        self._info = getattr(self.search, "last_update_info", None)
        if self.max_restarts is not None and self.restarts >= self.max_restarts:
            return
        if not np.all(np.isfinite(self.search.cov)):
            return
        reason = self.search.converged()
        if reason is None:
            return
        self.restarts += 1
        if self._info is not None:
            self._info.update(restart=self.restarts, restart_reason=reason)
        self.search = self.search.restarted(self.restart_growth)

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        return self.search.stop()

    def close(self) -> None:
        """Close the current search where it holds resources (BOBYQA's worker thread)."""
        close = getattr(self.search, "close", None)
        if close is not None:
            close()
