"""lq-CMA-ES (Hansen 2019) from the ``cma`` package (pycma), bridged to the ask/tell contract.

N. Hansen, "A global surrogate assisted CMA-ES", GECCO 2019
(https://cma-es.github.io/lq-cma): CMA-ES whose population is ranked by a linear, then
diagonal-quadratic, then full-quadratic model of the true values (``cma.fitness_models``:
``LQModel`` inside ``SurrogatePopulation``).  Each generation evaluates only as many
candidates on the true function as the model needs to rank the population well (Kendall
tau >= 0.85 against the true values): first ``1 + max(2 % of the population, ...)``
candidates, the ones the model ranks best, then 1.5 times as many, and so on.

The bridge.  pycma runs the generation in ``SurrogatePopulation.__call__``, which calls the
fitness function itself, one point at a time, from ``EvaluationManager.eval_sequence``.
Within one ``eval_sequence`` call the points it will evaluate are fixed before the first
of them is evaluated (the first unevaluated ones in the model's order, ``idx``, computed
before the call), so the call sequence of ``__call__`` is re-written here as a Python
generator (:func:`_surrogate_generation`), line for line, that *yields* those points
instead of evaluating them: one :meth:`LQCMAES.ask` gives the points of one
``eval_sequence`` call (1 to a few points; the whole population when the model does not
rank well), and :meth:`LQCMAES.tell` sends their values back, after which pycma's own
``eval_sequence`` runs with a fitness that replays them, in its order, so the model gets
the same data rows in the same order.  The outer loop is ``cma.fmin_lq_surr2``'s
(ask, surrogate values, tell, ``countevals``, injection of the model's optimum
``model.xopt``).  No thread: the bridge has nothing to join or unwind at exit.
``tests/more/test_lq_cmaes.py`` holds the evaluated points bit for bit against
``cma.fmin_lq_surr2`` called directly.

Conventions of the adapter:

* maximisation: pycma minimises ``-return``;
* randomness: pycma draws its normal samples from the option ``randn``; here that is a
  ``numpy.random.RandomState`` seeded with ``cma_seed``, an integer drawn from this
  optimiser's Generator (``default_rng(seed)``), so one seed fixes the run and no global
  state is touched.  ``cma.fmin_lq_surr2(f, mean, sigma, {"seed": opt.cma_seed, ...})``
  (which seeds numpy's global ``RandomState``) proposes the same points;
* restarts: none here.  :meth:`LQCMAES.stop` gives pycma's termination conditions
  (``es.stop()``: tolfun, tolx, tolstagnation, conditioncov, ...) at the point where
  ``fmin_lq_surr2`` checks them, after each generation, for the suite's IPOP restart
  wrapper; asked again after that, the search goes on as pycma's ``ask`` would;
* BLAS: pycma's model fits are small dense linear algebra; with several BLAS threads on a
  loaded machine they were measured up to 40x slower (issue 20), so ``ask`` and ``tell``
  run with :data:`BLAS_THREADS` = 1 BLAS thread (``threadpoolctl``) and give the process
  its setting back;
* ``mean`` is pycma's distribution mean, ``cov`` is ``sigma^2 D C D`` (``D`` pycma's
  diagonal ``sigma_vec`` scaling, 1 at the start);
* pycma's options are its defaults except ``popsize`` (``samples``; None: pycma's
  ``4 + floor(3 ln d)``), ``randn`` (above) and no output or log files.  The start is the
  contract's ``mean`` and ``sigma``: pycma's ``CMA_stds`` (a standard deviation per
  coordinate) is not an option of the suite's optimisers.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from typing import Any

import numpy as np
from threadpoolctl import ThreadpoolController

from more._validate import finite_array, integer
from more.contract import Seed, TellRecord, count

BLAS_THREADS = 1
"""BLAS threads during lq-CMA-ES's ``ask`` and ``tell`` (module doc, 'BLAS')."""


def _import_cma() -> Any:
    # pycma takes seconds to import on these machines; only this optimiser needs it
    import cma
    import cma.fitness_models

    return cma


def cma_options(samples: int | None = None, seed: int | None = None) -> dict[str, Any]:
    """pycma's options for this adapter (without ``randn``); ``seed`` for a direct call.

    With ``seed`` these are the options under which ``cma.fmin_lq_surr2`` proposes the
    adapter's points (it then draws from numpy's global ``RandomState`` seeded with it).
    """
    opts: dict[str, Any] = {"verbose": -9, "verb_disp": 0, "verb_log": 0}
    if samples is not None:
        opts["popsize"] = samples
    if seed is not None:
        opts["seed"] = seed
    return opts


class _Replay:
    """The fitness ``eval_sequence`` calls: the told values of the yielded points, in order."""

    def __init__(self, points: list[np.ndarray], values: Sequence[float]) -> None:
        self._points, self._values, self._next = points, values, 0

    def __call__(self, x: np.ndarray) -> float:
        k = self._next
        if k >= len(self._points) or x is not self._points[k]:
            raise RuntimeError("lq-cmaes: pycma evaluated a point the bridge did not yield")
        self._next += 1
        return self._values[k]

    def check_done(self) -> None:
        if self._next != len(self._points):
            raise RuntimeError("lq-cmaes: pycma evaluated fewer points than the bridge yielded")


def _next_batch(evals: Any, number: int, idx: Any) -> list[int]:
    """The indices ``evals.eval_sequence(number, ..., idx)`` will evaluate, in its order."""
    order = range(len(evals.X)) if idx is None else idx
    done = evals.evaluations
    batch: list[int] = []
    for i in order:
        if done + len(batch) >= number:
            break
        if not evals.evaluated[i]:
            batch.append(int(i))
    return batch


def _surrogate_generation(
    surrogate: Any, X: list[np.ndarray]
) -> Generator[list[np.ndarray], Sequence[float], list[float]]:
    """``cma.fitness_models.SurrogatePopulation.__call__(X)`` (pycma 4) as a generator.

    Yields the points of each ``eval_sequence`` call, receives their true values (to
    minimise) and returns the population's values, with the surrogate's state (model,
    counters) updated as the call would have left it.
    """
    from cma.fitness_models import SurrogatePopulation  # imported by _import_cma already

    sp = surrogate
    sp.count += 1
    model = sp.model
    # the population size changed (pycma's own test): a new model
    if sp.settings.model_max_size_factor * len(X) > model.settings.max_absolute_size:
        if model.settings.max_absolute_size:
            model.reset()
        model.settings.max_absolute_size = sp.settings.model_max_size_factor * len(X)
    evals = SurrogatePopulation.EvaluationManager(X)
    sp.evals = evals
    number_evaluated = int(1 + max((len(X) * sp.settings.min_evals_percent / 100,
                                    3 / model.settings.truncation_ratio - model.size)))
    while evals.remaining:
        idx = np.argsort([model.eval(x) for x in X]) if model.size > 1 else None
        points = [X[i] for i in _next_batch(evals, number_evaluated, idx)]
        values = yield points
        replay = _Replay(points, values)
        evals.eval_sequence(number_evaluated, replay, model.add_data_row, idx)
        replay.check_done()
        model.sort(number_evaluated)
        tau = model.kendall(sp.settings.n_for_tau(len(X), evals.evaluations))
        if evals.last_evaluations == number_evaluated:
            sp.logger.add(tau)
        threshold = (sp.settings.tau_truth_threshold
                     - sp.settings.tau_truth_threshold_correction * evals.evaluation_fraction)
        if tau >= threshold:
            break
        number_evaluated += int(np.ceil(number_evaluated / 2))
    model.sort(sp.settings.model_sort_globally or evals.evaluations)
    model.adapt_max_relative_size(tau)
    sp.logger.add(tau)
    sp.evaluations += evals.evaluations
    if sp.evaluations == 0:
        sp.evaluations = 1e-2
    sp.logger.add(evals.evaluations / len(X))
    if sp.settings.logging_push:
        sp.logger.push()
    return evals.surrogate_values(model.eval, sp.settings.return_true_fitnesses)


def _unused_fitness(x: Any) -> float:
    raise RuntimeError("lq-cmaes: the surrogate called its fitness outside the bridge")


class LQCMAES(TellRecord):
    """lq-CMA-ES (pycma) as an ask/tell optimiser (maximises ``returns``; see the module doc)."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int | None = None,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = None if samples is None else integer(samples, "samples", 2)
        self.cma_seed = int(self.rng.integers(1, 2**31 - 1))
        cma = _import_cma()
        self._blas = ThreadpoolController()
        opts = cma_options(self.samples)
        opts["randn"] = np.random.RandomState(self.cma_seed).randn
        self.generations = 0
        with self._limits():
            self._es = cma.CMAEvolutionStrategy(self._start_mean.copy(), self.sigma0, opts)
            self._surrogate = cma.fitness_models.SurrogatePopulation(_unused_fitness)
            self._stop = self._stop_reason()  # fmin_lq_surr2 checks before its first ask
            self._loop = self._generations()
            self._pending: list[np.ndarray] = next(self._loop)

    def _limits(self) -> Any:
        return self._blas.limit(limits=BLAS_THREADS)

    def _stop_reason(self) -> str | None:
        stop = self._es.stop()
        if not stop:
            return None
        return "converged: pycma " + ", ".join(f"{k}={v}" for k, v in stop.items())

    def _generations(self) -> Generator[list[np.ndarray], Sequence[float], None]:
        """``cma.fmin_lq_surr2``'s loop (one run, no restarts), yielding at true evaluations."""
        es, surrogate = self._es, self._surrogate
        while True:
            X = es.ask()
            F = yield from _surrogate_generation(surrogate, X)
            es.tell(X, F)
            es.countevals = surrogate.evaluations  # count only true evaluations
            es.inject([surrogate.model.xopt])
            self.generations += 1
            self._stop = self._stop_reason()

    @property
    def popsize(self) -> int:
        """pycma's population size (``4 + floor(3 ln d)`` unless ``samples``)."""
        return int(self._es.sp.popsize)

    @property
    def mean(self) -> np.ndarray:
        return np.array(self._es.mean, dtype=np.float64)

    @property
    def cov(self) -> np.ndarray:
        es = self._es
        scale = es.sigma * np.asarray(es.sigma_vec.scaling, dtype=np.float64) * np.ones(self.dim)
        C = np.array(es.sm.covariance_matrix, dtype=np.float64)
        return scale[:, None] * C * scale[None, :]

    def ask(self) -> np.ndarray:
        """The points pycma evaluates next ``(n, dim)``, n from 1 to the population size;
        asked again untold, the same ones."""
        self._asked = True
        return np.stack([np.array(x, dtype=np.float64) for x in self._pending])

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """The returns of the asked points; pycma then runs to its next true evaluation."""
        n = len(self._pending)
        X = finite_array(X, "X", (None, self.dim))
        returns = finite_array(returns, "returns", (X.shape[0],))
        if not self._asked:
            raise ValueError("tell: expected the points of an ask() first, got tell() before ask()")
        if X.shape[0] != n or not all(
            np.array_equal(x, p) for x, p in zip(X, self._pending, strict=True)
        ):
            raise ValueError(
                f"X: expected the {n} point(s) of the last ask() (lq-CMA-ES evaluates only its "
                f"own points), got {X.shape[0]} other point(s)"
            )
        self._asked = False
        count(self, X, returns)
        with self._limits():
            self._pending = self._loop.send([-float(y) for y in returns])

    def stop(self) -> str | None:
        return self._stop

    def converged(self) -> str | None:
        """pycma's stop verdict (what :class:`more.restarts.Restarts` asks)."""
        return self._stop

    def restarted(self, growth: float) -> LQCMAES:
        """IPOP's next search, as for CMA-ES: the initial distribution, ``growth`` times
        pycma's population, the same generator (so one seed still fixes the whole run)."""
        return LQCMAES(self.dim, self._start_mean, self.sigma0, self.rng,
                       samples=math.ceil(self.popsize * growth))

