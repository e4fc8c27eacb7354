"""MORE: model-based relative entropy stochastic search (thesis 2.4, Algorithm 2).

Each iteration draws ``samples`` candidates from ``N(mean, cov)``, adds them to the sample
pool, fits the quadratic surrogate (:mod:`more.surrogate`), writes it in the whitened
eigenbasis of the current distribution and hands it to the update rule (``update``, an
object of the protocol :class:`more.updates.Update`: MORE's joint update under a KL and an
entropy bound, :class:`more.updates.joint.JointUpdate`, or CAS-MORE's split update,
:class:`more.updates.split.SplitUpdate`), which proposes the new distribution; the core
takes it where it is finite and positive definite.  ``epsilon`` is the KL bound the core
hands the rule: the joint bound of the joint update, the mean's bound of the split one.

The model's optimum as a candidate (``optimum_epsilon``, off by default, on in
``more-rls-opt`` and ``more-ls-lowrank-opt``): at every update the best point of the fitted
model within the KL ball ``1/2 |z|^2 <= optimum_epsilon`` of the distribution it was fitted
for (``z`` its whitened coordinates;
:func:`more.updates.trust_region.mean_step`, the trust-region step of CAS-MORE's mean
update) becomes a candidate of the following batches, the second one (after the mean, with
``evaluate_mean``), until the next successful fit replaces it.  It is evaluated as an
episode of the budget and enters the pool like any sample; the update itself is MORE's.
lq-CMA-ES injects its model's optimum in the same way (Hansen 2019, "A global surrogate
assisted CMA-ES", GECCO).  The reason here: the KL bound keeps MORE's mean within about
``sqrt(2 epsilon)`` standard deviations of the last one, while the model often knows a
better point a little further on; one episode per batch asks it.  Where the model's
optimum lies inside MORE's own step (a concave model close to its optimum) it repeats the
new mean.

Convergence (:meth:`MORE.converged`, what the restart wrapper :class:`more.restarts.Restarts`
asks): every standard deviation below ``tol_std`` (default ``1e-13 sigma``), or CMA-ES's
TolFun (Hansen 2016, "The CMA Evolution Strategy: A Tutorial", appendix B.3): the range of
the best returns of the last ``10 + ceil(30 d / n)`` iterations and of all returns of the
latest batch below ``tol_fun``, here times ``max(1, |best return|)`` so that a return far
from 0 is judged at its own floating-point resolution.  :meth:`MORE.stop` reports only the
first (TolFun only triggers restarts), so that without restarts the run goes on until
``tol_std`` or the budget, as the thesis's MORE does.  :meth:`MORE.restarted` is the IPOP
search that follows (Auger and Hansen 2005): the initial distribution, ``growth`` times the
samples and the pool, the same generator; the surrogate forgets its carried state
(:meth:`more.surrogate.Surrogate.reset`) and the update rule starts again.

Robust numerics (the joint update's repair of the model and its dual fallback are
:mod:`more.updates.joint`'s; ``dual_fallbacks`` counts the updates that needed it):

* A failed update (non-finite model, surrogate exception, infeasible dual, covariance
  not positive definite) keeps the old distribution; the reason is in
  ``last_update_info["reason"]``.  Non-finite numbers never reach ``mean``/``cov``;
  :data:`MAX_FAILURES` failed updates in a row stop the run.

Options measured and removed (mirrored sampling, ``warm_start``, the boosted and
fixed-loss entropy bounds, the model-validity term): ``docs/lab/removed-options.md``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from more._validate import integer, positive
from more.contract import Seed, TellRecord
from more.features import Quadratic
from more.pool import SamplePool
from more.surrogate import Surrogate
from more.updates import Update, UpdateFailed
from more.updates.trust_region import mean_step
from more.whitening import Whitening

MAX_FAILURES = 30
"""Failed updates in a row after which :meth:`MORE.stop` gives up (``"failed: ..."``)."""


class MORE(TellRecord):
    """MORE with a pluggable surrogate and update rule (maximises; module doc).

    Args:
        dim, mean, sigma: the initial distribution ``N(mean, sigma^2 I)`` (``mean`` zeros
            when None).
        seed: of the one ``numpy.random.Generator`` (or that generator itself).
        surrogate: the model learner (:class:`more.surrogate.Surrogate`).
        update: the update rule (:class:`more.updates.Update`: a
            :class:`~more.updates.joint.JointUpdate` or a
            :class:`~more.updates.split.SplitUpdate`).
        samples: candidates per iteration (default ``4 + floor(3 ln d)``).
        pool_size: samples the pool keeps (default the larger of ``samples`` and what the
            surrogate needs).
        epsilon: the KL bound handed to the update rule (module doc).
        optimum_epsilon: the KL ball within which the model's optimum is a candidate of
            every batch (module doc); None: no such candidate.
        evaluate_mean: the first candidate of every batch is the mean itself (the policy
            one would deploy), the others are drawn as usual.
        tol_std, tol_fun: convergence (module doc; ``tol_std`` default ``1e-13 sigma``).
    """

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        surrogate: Surrogate,
        update: Update,
        samples: int | None = None,
        pool_size: int | None = None,
        epsilon: float = 0.5,
        optimum_epsilon: float | None = None,
        evaluate_mean: bool = True,
        tol_std: float | None = None,
        tol_fun: float = 1e-12,
    ) -> None:
        self._start(dim, mean, sigma, seed)  # and the record: evaluations, the best so far
        self.surrogate = surrogate
        self.update = update
        self.samples = self._samples(samples)
        need = surrogate.min_samples(self.dim)
        self.pool_size = (
            max(self.samples, need) if pool_size is None else integer(pool_size, "pool_size")
        )
        if self.pool_size < need:
            raise ValueError(
                f"pool_size: the {surrogate.name} surrogate needs at least {need} samples "
                f"in the pool for dim={self.dim}, got {self.pool_size}"
            )
        if self.pool_size < self.samples:
            raise ValueError(
                f"pool_size: expected at least samples={self.samples}, got {self.pool_size}"
            )
        self.epsilon = positive(epsilon, "epsilon")
        self.optimum_epsilon = (None if optimum_epsilon is None
                                else positive(optimum_epsilon, "optimum_epsilon"))
        self.optimum: np.ndarray | None = None  # the model's optimum, the next candidate
        self.evaluate_mean = bool(evaluate_mean)
        self._start_stagnation(tol_std, tol_fun)
        self.iteration = 0
        self.dual_fallbacks = 0  # updates whose dual nlopt failed on (more.updates.dual, fallback)
        self.last_update_info: dict[str, Any] = {}
        self._cov = self.sigma0**2 * np.eye(self.dim)
        self._chol = self.sigma0 * np.eye(self.dim)
        self.update.reset(self.dim, self.sigma0)
        self.failures = 0
        self.pool = SamplePool(self.dim, self.pool_size)
        self.last_model: Quadratic | None = None

    @property
    def cov(self) -> np.ndarray:
        return self._cov.copy()

    def ask(self) -> np.ndarray:
        """``samples`` candidates, (n, dim); the mean first with ``evaluate_mean``, then the
        model's optimum with ``optimum_epsilon`` (module doc)."""
        Z = self.rng.standard_normal((self.samples, self.dim))
        if self.evaluate_mean:
            Z[0] = 0.0  # the first candidate is the mean itself (class docstring)
        self._asked = True
        X = self._mean + Z @ self._chol.T
        k = int(self.evaluate_mean)
        if self.optimum is not None and self.samples > k:
            X[k] = self.optimum  # the model's optimum (module doc), after the mean
        return X

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Add the evaluated candidates to the pool and update the search distribution."""
        X, returns = self._told(X, returns, "more", min_rows=1)
        self.pool.add(X, returns)
        self.iteration += 1
        info: dict[str, Any] = {"iteration": self.iteration, "updated": False}
        self.last_update_info = info
        self._stagnation.record(returns)
        self._fit_and_update(info)

    def _fit_and_update(self, info: dict[str, Any]) -> None:
        need = self.surrogate.min_samples(self.dim)
        if len(self.pool) < need:
            info["reason"] = f"pool has {len(self.pool)} samples, the surrogate needs {need}"
            return
        try:
            model = self.surrogate.fit(self.pool, self._mean, self._cov)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
            self._fail(info, f"surrogate fit failed: {exc}")
            return
        self.pool.mark_used()
        if not all(np.all(np.isfinite(a)) for a in model):
            self._fail(info, "surrogate has non-finite coefficients")
            return
        self.last_model = model
        self._update(model, info)

    def _fail(self, info: dict[str, Any], reason: str) -> None:
        info["reason"] = reason
        self.failures += 1

    def _update(self, model: Quadratic, info: dict[str, Any]) -> None:
        wh = Whitening(self._mean, np.linalg.inv(self._chol), self._chol, "cholesky")
        Rz, rz, _ = wh.model_to_whitened(model)
        lam, V = np.linalg.eigh(Rz)
        rho = V.T @ rz
        if self.optimum_epsilon is not None:
            self.optimum = self._model_optimum(lam, rho, V)
        try:
            proposal = self.update.propose(lam, rho, V, wh, self._cov, self.epsilon, info)
        except UpdateFailed as exc:
            self.dual_fallbacks += int(info.get("dual_fallback", False))
            self._fail(info, str(exc))
            return
        self.dual_fallbacks += int(info.get("dual_fallback", False))
        old_mean, old_chol = self._mean, self._chol
        if self._accept(V, proposal.mean, proposal.var, info):
            self.update.accepted(proposal, np.linalg.solve(old_chol, self._mean - old_mean), info)

    def _model_optimum(self, lam: np.ndarray, rho: np.ndarray, V: np.ndarray
                       ) -> np.ndarray | None:
        """The model's best point within ``optimum_epsilon`` of the current distribution
        (module doc), from its whitened eigenbasis; None where it is not finite."""
        try:
            m, _ = mean_step(lam, rho, self.optimum_epsilon)
        except (ValueError, ArithmeticError):  # no root of the secular equation
            return None
        x = self._mean + self._chol @ (V @ m)
        return x if np.all(np.isfinite(x)) else None

    def _accept(self, V: np.ndarray, mean_z: np.ndarray, var_z: np.ndarray,
                info: dict[str, Any]) -> bool:
        """Take the distribution ``N(mean_z, diag var_z)`` of the whitened eigenbasis ``V``
        unless it is not finite or not positive definite (then a failed update)."""
        B = self._chol @ V
        mean = self._mean + B @ mean_z
        cov = (B * var_z) @ B.T
        cov = 0.5 * (cov + cov.T)
        try:
            chol = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            self._fail(info, "new covariance is not positive definite")
            return False
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(chol))):
            self._fail(info, "new distribution is not finite")
            return False
        self._mean, self._cov, self._chol = mean, cov, chol
        info.update(updated=True, reason="ok")
        self.failures = 0
        return True

    def converged(self) -> str | None:
        """Why the search has converged (``tol_std`` or ``tol_fun``, module docstring; the
        scale of ``tol_fun`` is the best return so far), or None."""
        return self._stagnation.reason(np.sqrt(np.diag(self._cov)), self.best_return)

    def restarted(self, growth: float) -> MORE:
        """The IPOP search after this one (module doc): the initial distribution, ``growth``
        times the samples and the pool (rounded up), the same generator, surrogate and
        update rule (both start again); the best sample and the counts go on."""
        self.surrogate.reset()
        nxt = MORE(
            self.dim, self._start_mean, self.sigma0, self.rng,
            surrogate=self.surrogate, update=self.update,
            samples=math.ceil(self.samples * growth),
            pool_size=math.ceil(self.pool_size * growth),
            epsilon=self.epsilon, optimum_epsilon=self.optimum_epsilon,
            evaluate_mean=self.evaluate_mean,
            tol_std=self.tol_std, tol_fun=self.tol_fun,
        )  # fmt: skip
        nxt.best_x, nxt.best_return = self.best_x, self.best_return
        nxt.iteration, nxt.evaluations = self.iteration, self.evaluations
        nxt.dual_fallbacks = self.dual_fallbacks
        return nxt

    def stop(self) -> str | None:
        """``"converged"`` (``tol_std``), ``"diverged"``, ``"failed"`` or None."""
        std = np.sqrt(np.diag(self._cov))
        if not (np.all(np.isfinite(self._mean)) and np.all(np.isfinite(std))):
            return "diverged: non-finite search distribution"
        if std.max() < self.tol_std:  # TolFun only triggers restarts (module docstring)
            return f"converged: every standard deviation below tol_std={self.tol_std:g}"
        if std.max() > 1e12 * self.sigma0:
            return "diverged: a standard deviation above 1e12 sigma"
        if self.failures >= MAX_FAILURES:
            reason = self.last_update_info.get("reason")
            return f"failed: {self.failures} updates in a row failed ({reason})"
        return None
