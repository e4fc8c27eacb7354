"""BOBYQA (Powell 2009) from nlopt, bridged to the ask/tell contract.

M. J. D. Powell, "The BOBYQA algorithm for bound constrained optimization without
derivatives", Cambridge NA Report NA2009/06 (2009): a trust-region method that fits a
quadratic model to ``2 dim + 1`` interpolation points and takes one new point per
iteration.  nlopt (``nlopt.LN_BOBYQA``) runs the algorithm in its own loop and calls the
objective; here that loop runs in a worker thread that stops at every call, hands the
point to :meth:`BOBYQA.ask` through a queue and waits for :meth:`BOBYQA.tell`'s value.
So one ask is one point, shape ``(1, dim)``, and the sequence of points is exactly the
one a direct ``nlopt`` run on the same function would evaluate
(``tests/more/test_bobyqa.py`` holds the two together).

Conventions of the bridge:

* maximisation: nlopt minimises ``-return``;
* the initial step (nlopt's ``rhobeg``) is ``sigma``; no stopping tolerances are set, so
  nlopt runs until its trust region cannot shrink further (``ROUNDOFF_LIMITED``);
* restarts: one :class:`BOBYQA` is one nlopt run.  When nlopt finishes,
  :meth:`BOBYQA.converged` says so and the restart wrapper every restartable optimiser
  shares (:class:`more.restarts.Restarts`, registered as ``bobyqa``) starts a fresh run
  from the best point of the finished one with the initial step ``sigma`` again
  (:meth:`BOBYQA.restarted`; one point per ask, so nothing grows), so that a run can spend
  its whole budget (on a noisy objective or a second basin the restart may still improve);
  after ``max_restarts`` restarts (default unlimited) :meth:`BOBYQA.stop` gives nlopt's
  reason;
* ``bounds``: none by default (nlopt's BOBYQA accepts an unbounded problem);
  ``lower``/``upper`` (a number or one per coordinate) make it bound-constrained;
* ``mean`` is the best point of the current nlopt run, which is BOBYQA's trust-region
  centre (its ``xopt``: the interpolation point with the least value);
* ``cov`` is ``step^2 I``: nlopt does not expose the trust-region radius, so ``step``
  is the root mean square distance of the current run's last ``2 dim + 1`` points
  (the size of BOBYQA's interpolation set) from the centre, a measure that follows the
  radius; ``sigma`` before the first value comes back;
* ``seed`` is checked and otherwise unused: BOBYQA is deterministic, so on a noise-free
  objective every seed gives the same run;
* the worker thread: nlopt's loop is C code that calls back into Python, so a thread
  parked in that callback when the interpreter exits is killed inside C++ frames, which
  aborts the process (``FATAL: exception not rethrown``, issue 23).  :meth:`BOBYQA.close`
  therefore ends the run (the callback raises, nlopt unwinds and returns) and *joins* the
  thread, and every run still alive at exit is closed the same way (``atexit``), as is
  one whose optimiser is collected.
"""

from __future__ import annotations

import atexit
import math
import queue
import threading
import weakref
from collections import deque
from typing import Any

import nlopt
import numpy as np

from more.contract import Seed, TellRecord, count

_RESULTS = {
    nlopt.SUCCESS: "SUCCESS",
    nlopt.STOPVAL_REACHED: "STOPVAL_REACHED",
    nlopt.FTOL_REACHED: "FTOL_REACHED",
    nlopt.XTOL_REACHED: "XTOL_REACHED",
    nlopt.MAXEVAL_REACHED: "MAXEVAL_REACHED",
    nlopt.MAXTIME_REACHED: "MAXTIME_REACHED",
}


class _Closed(Exception):
    """Raised inside the nlopt callback to end a run that nobody will tell again."""


class _NloptRun:
    """One ``nlopt.opt.optimize`` call in a daemon thread that pauses at every evaluation.

    The thread puts ``("point", x)`` on ``points`` and waits for a value on ``values``;
    when nlopt returns it puts ``("done", reason)`` (or ``("error", text)``) and ends.
    """

    JOIN_TIMEOUT = 10.0
    """Seconds :meth:`close` waits for nlopt to unwind (it returns at its next callback)."""

    def __init__(self, opt: nlopt.opt, x0: np.ndarray) -> None:
        self.points: queue.Queue = queue.Queue()
        self.values: queue.Queue = queue.Queue()
        opt.set_min_objective(self._objective)
        self._thread = threading.Thread(
            target=self._main, args=(opt, x0), name="bobyqa-nlopt", daemon=True
        )
        _LIVE_RUNS.add(self)
        self._thread.start()

    def _objective(self, x: np.ndarray, grad: np.ndarray) -> float:
        self.points.put(("point", np.array(x, dtype=np.float64)))
        value = self.values.get()
        if value is None:
            raise _Closed
        return value

    def _main(self, opt: nlopt.opt, x0: np.ndarray) -> None:
        try:
            opt.optimize(x0)
            message = ("done", _RESULTS.get(opt.last_optimize_result(), "SUCCESS"))
        except nlopt.RoundoffLimited:
            message = ("done", "ROUNDOFF_LIMITED")
        except _Closed:
            return
        except Exception as exc:  # noqa: BLE001 - reported by stop(), not lost in a thread
            message = ("error", f"{type(exc).__name__}: {exc}")
        self.points.put(message)

    def close(self) -> None:
        """End the thread and wait until it has (idempotent; module doc, "worker thread")."""
        _LIVE_RUNS.discard(self)
        if self._thread.is_alive():
            self.values.put(None)
            if threading.current_thread() is not self._thread:
                self._thread.join(self.JOIN_TIMEOUT)


_LIVE_RUNS: weakref.WeakSet[_NloptRun] = weakref.WeakSet()
"""Runs whose thread may still wait in nlopt's callback (closed at interpreter exit)."""


@atexit.register
def _close_live_runs() -> None:
    for run in list(_LIVE_RUNS):
        run.close()


def _bounds(value: Any, name: str, dim: int, default: float) -> np.ndarray:
    """``value`` (None, a number or ``dim`` numbers; +-inf allowed) as a ``(dim,)`` array."""
    if value is None:
        return np.full(dim, default)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a number or {dim} numbers, got {value!r}") from exc
    if arr.ndim == 0:
        arr = np.full(dim, float(arr))
    if arr.shape != (dim,) or np.any(np.isnan(arr)):
        raise ValueError(f"{name}: expected a number or {dim} numbers (no NaN), got {value!r}")
    return arr


def recent_spread(points: deque, centre: np.ndarray, default: float) -> float:
    """Root mean square distance of ``points`` from ``centre`` (``default`` below two)."""
    if len(points) < 2:
        return default
    X = np.asarray(points)
    return float(math.sqrt(np.mean(np.sum((X - centre) ** 2, axis=1))))


class BOBYQA(TellRecord):
    """nlopt's BOBYQA as an ask/tell optimiser (maximises ``returns``; see the module doc)."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        lower: float | list[float] | None = None,
        upper: float | list[float] | None = None,
    ) -> None:
        self._start(dim, mean, sigma, seed)  # its generator unused (module doc)
        self.seed, x0 = seed, self._start_mean
        self.lower = _bounds(lower, "lower", self.dim, -math.inf)
        self.upper = _bounds(upper, "upper", self.dim, math.inf)
        if np.any(self.lower >= self.upper):
            i = int(np.argmax(self.lower >= self.upper))
            raise ValueError(
                f"lower, upper: expected lower < upper in every coordinate, got "
                f"{self.lower[i]} >= {self.upper[i]} at index {i}"
            )
        if np.any((x0 < self.lower) | (x0 > self.upper)):
            i = int(np.argmax((x0 < self.lower) | (x0 > self.upper)))
            raise ValueError(
                f"mean: expected a point inside the bounds, got {x0[i]} at index {i} "
                f"outside [{self.lower[i]}, {self.upper[i]}]"
            )
        self._start_record()
        self.last_result: str | None = None  # nlopt's reason of the last finished run
        self._stop: str | None = None
        self._centre = x0.copy()
        self._centre_return = -math.inf
        self._recent: deque = deque(maxlen=2 * self.dim + 1)
        self._pending: np.ndarray | None = None
        self._run: _NloptRun | None = None
        self._holder: list[_NloptRun | None] = [None]  # what the finaliser closes
        weakref.finalize(self, _close_holder, self._holder)
        self._start_nlopt(x0)

    # -- the contract ----------------------------------------------------------------------
    @property
    def mean(self) -> np.ndarray:
        return self._centre.copy()

    @property
    def step(self) -> float:
        """The current step size (see the module doc: spread of the recent points)."""
        return recent_spread(self._recent, self._centre, self.sigma0)

    @property
    def cov(self) -> np.ndarray:
        return self.step**2 * np.eye(self.dim)

    def ask(self) -> np.ndarray:
        """The next point nlopt wants, shape ``(1, dim)`` (the same one until it is told)."""
        if self._pending is None:
            raise RuntimeError(f"bobyqa: nothing to ask, the search has stopped ({self._stop})")
        self._asked = True
        return self._pending[None].copy()

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """The return of the asked point; nlopt then computes its next point."""
        X, returns = self._checked(X, returns, "bobyqa", 1)
        if self._pending is None:
            raise RuntimeError(f"bobyqa: nothing was asked, the search has stopped ({self._stop})")
        if not np.array_equal(X[0], self._pending):
            raise ValueError(
                "X: expected the point of the last ask() (BOBYQA evaluates only its own "
                f"points), got {X[0].tolist()}"
            )
        y = float(returns[0])
        x = self._pending
        self._pending = None
        count(self, x[None], returns)
        if y > self._centre_return:  # BOBYQA's xopt moves on strict improvement only
            self._centre, self._centre_return = x.copy(), y
        self._recent.append(x.copy())
        self._run.values.put(-y)
        self._advance()

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        return self._stop

    def converged(self) -> str | None:
        """nlopt's run has finished (what :class:`more.restarts.Restarts` asks), or None."""
        if self._stop is None or not self._stop.startswith("converged: "):
            return None
        return self._stop.removeprefix("converged: ")

    def restarted(self, growth: float) -> BOBYQA:
        """A fresh nlopt run from the best point of this one, initial step ``sigma``
        (module doc; ``growth`` is unused: BOBYQA takes one point at a time)."""
        self.close()
        nxt = BOBYQA(self.dim, self._centre, self.sigma0, self.seed,
                     lower=self.lower, upper=self.upper)
        nxt.last_result = self.last_result
        return nxt

    def close(self) -> None:
        """End the worker thread now (also done when the optimiser is collected)."""
        _close_holder(self._holder)

    # -- the bridge ------------------------------------------------------------------------
    def _start_nlopt(self, x0: np.ndarray) -> None:
        opt = nlopt.opt(nlopt.LN_BOBYQA, self.dim)
        if np.any(np.isfinite(self.lower)):
            opt.set_lower_bounds(self.lower)
        if np.any(np.isfinite(self.upper)):
            opt.set_upper_bounds(self.upper)
        opt.set_initial_step(self.sigma0)
        self._centre, self._centre_return = x0.copy(), -math.inf
        self._recent.clear()
        self._run = _NloptRun(opt, x0.copy())
        self._holder[0] = self._run
        self._advance()

    def _advance(self) -> None:
        """Wait for nlopt's next point; stop when its run has finished."""
        kind, payload = self._run.points.get()
        if kind == "point":
            self._pending = payload
            return
        if kind == "error":
            self._stop = f"failed: nlopt BOBYQA raised {payload}"
            return
        self.last_result = payload
        self._stop = f"converged: nlopt BOBYQA finished ({payload})"


def _close_holder(holder: list[_NloptRun | None]) -> None:
    if holder[0] is not None:
        holder[0].close()
        holder[0] = None
