"""MORE: model-based relative entropy stochastic search (thesis 2.4, Algorithm 2).

Each iteration draws ``samples`` candidates from ``N(mean, cov)``, adds them to the sample
pool, fits the quadratic surrogate, solves the dual for ``eta`` and ``omega``
(:mod:`more.dual`) and updates mean and covariance in closed form (eq. 2.2, corrected).

Entropy bound (thesis 2.4.1, bracket corrected): ``beta = gamma (H(q) - H0) + H0`` where
``H0 = d/2 log(2 pi e min_std^2)`` is the entropy of a minimum-exploration Gaussian
``N(., min_std^2 I)``: each update may remove at most a fraction ``1 - gamma`` of the
entropy above that floor.  ``entropy_loss`` instead fixes the loss per update,
``beta = H(q) - entropy_loss`` (mutually exclusive with ``gamma``).

The thesis leaves the schedule open (2.4.1 gives the relative form, 5.1 names an
"entropy-loss bound" without a value).  Our choice, a *boost* of either loss:

    beta = H(q) - boost * loss,   boost = clip(step_ref / s, 1, max_boost),

where ``s^2`` is an exponential average (weight 0.2) of ``|L^-1 (mu' - mu)|^2``, the
squared mean steps in units of the distribution they started from (``step_ref`` None:
``boost = 1``, the plain schedule).  Why: near an optimum the quadratic model wants to
collapse the distribution, the KL bound is slack (``eta -> 0``) and the entropy bound
alone sets the pace; with ``gamma = 1 - 0.0075/d`` that pace is about a decade of
standard deviation per 200 iterations, so the mean reached ``f < 1e-8`` long before any
sample did.  At that stage the mean moves by ~1e-3 of a standard deviation per update,
while it travels (Rosenbrock's valley) it moves by 0.1-1; the boost therefore
lets the entropy fall up to ``max_boost`` times faster only once the mean has stopped
moving, and the KL bound still caps every update.  A fixed ``entropy_loss`` of 0.2 or
a twice-faster ``gamma`` instead converged prematurely on Rosenbrock (the early phase
needs the slow pace).  Every update still satisfies ``KL <= epsilon`` and
``H(pi) >= beta`` for the ``beta`` in ``last_update_info``.  This is in the spirit of,
not a copy of, the evolution-path entropy schedule of Huettenrauch and Neumann (2024).

``entropy_schedule="path"``: cumulative step-size adaptation (CSA, Hansen and
Ostermeier 2001; Hansen 2016, "The CMA Evolution Strategy: A Tutorial", eq. 43-44)
translated into an entropy target.  After every update the whitened mean step
``z = L^-1 (mu' - mu)`` (``L`` the Cholesky factor of the distribution it started
from) enters an evolution path in units of the KL trust region's radius
``r = sqrt(2 epsilon)`` (the whitened mean step that alone uses up the KL bound):

    p <- (1 - c) p + sqrt(c (2 - c)) z / r,        rho = |p|^2,

and the bound is the thesis's relative schedule (boost 1) corrected by CSA's rule in
its squared-norm form (Hansen 2016, footnote to eq. 44), times ``d`` because the entropy
is ``d log sigma`` plus a constant:

    beta = H(q) - (1 - gamma) (H(q) - H0) + d c / (2 damp) clip(rho - 1, -1, 1).

``rho`` is 1 for uncorrelated steps at the trust region's edge; it grows to
``(2 - c) / c`` when successive steps point the same way at the edge (the mean is
pulled further than the KL bound lets it go: a valley, the stall of issue 10, where
the bound then *forces* the entropy up) and falls to 0 when the mean stops moving
relative to the spread (at an optimum: shrink faster than the thesis's pace, the job
of the boost above).  ``c = path_c`` (default ``4 / (d + 7)``, CSA's ``c_sigma`` with
``mu_eff = 2``) and ``damp = path_damp`` (default ``1 + c``, CSA's damping without its
``mu_eff`` term).  The path starts at 0 (the first update shrinks at most ``d c /
(2 damp)`` nats faster than the thesis's schedule).  ``step_ref`` / ``max_boost`` are
ignored under this schedule.  Where ``beta > H(q)`` and the dual finds no update within
the KL bound, the update is solved again with ``beta = H(q)`` (``last_update_info
["beta_clipped"]``).  Abdolmaleki et al. (2017, "Deriving and improving CMA-ES with
information geometric trust regions", GECCO) derive CMA-ES's mean and covariance
updates from KL trust regions and keep an entropy control of MORE's kind; the
path-driven entropy *target* here is the translation of CSA, not taken from that paper.

The ``path`` bound's model-validity term (``validity_gain > 0``): MORE trusts its
quadratic model over the whole search distribution, and where the objective is not
quadratic at that scale the model's steps are guesses.  Kendall's rank correlation
``tau`` between the last model's predictions and the returns of the *next* batch (drawn
after the fit, so out of sample) measures that, as lq-CMA-ES does to judge its surrogate
(Hansen 2019, "A global surrogate assisted CMA-ES", GECCO).  Its exponential average
``tau_bar`` (weight ``path_c``) lowers the bound while the model ranks badly:

    beta_path <- beta_path - d gain max(0, target - tau_bar),

the trust-region rule (Conn, Gould and Toint 2000, "Trust-region methods", ch. 6) of
shrinking the region in which the model is trusted while its predictions fail, applied
to the entropy, the search distribution's size; ``target`` is ``validity_target``.  A
model that ranks well (``tau_bar >= target``, as on Rosenbrock near its optimum) leaves
the schedule as it was; the KL bound still caps every update.

``entropy_schedule="path-boost"``: the ``thesis`` bound with its boost plus only the
growing half of the path term, ``beta = H(q) - boost loss + d c / (2 damp) clip(rho - 1,
0, 1)``: the path may force the spread up in a valley but never shrinks it faster than the
boost does.  A measured alternative (``docs/more-tuning.md``), not a default.

Restarts (IPOP, Auger and Hansen 2005, "A restart CMA evolution strategy with increasing
population size", CEC): a run that has converged starts again from the initial
distribution with ``restart_growth`` times the samples per iteration, the pool and the
first batch (``max_restarts`` of them; None: until the budget ends).  The thesis's MORE
converges to whichever optimum its first steps lead it into; on Rosenbrock (d >= 4) that is
the local minimum near ``(-1, 1, ..., 1)`` in a few percent of the runs, where the
distribution then shrinks to the resolution of the floating-point returns and no longer
moves.  Converged means every standard deviation below ``tol_std``, or CMA-ES's TolFun
(Hansen 2016, "The CMA Evolution Strategy: A Tutorial", appendix B.3): the range of the
best returns of the last ``10 + ceil(30 d / n)`` iterations and of all returns of the
latest batch below ``tol_fun`` (default 1e-12), here times ``max(1, |best return|)`` so
that a return far from 0 is judged at its own floating-point resolution.  The surrogate
forgets its carried state (:meth:`more.surrogate.Surrogate.reset`); the best sample and
the counts of evaluations and iterations go on.  ``restarts`` counts the restarts done and
``last_update_info["restart"]`` marks the update after which one began.  Without
restarts (``max_restarts=0``, or once they are used up) the run goes on until ``tol_std``
or the budget, as the thesis's MORE does, so that ``max_restarts=0`` repeats the runs made
before restarts existed.

Robust numerics:

* Repair of the surrogate: the quadratic term is projected onto the negative definite
  matrices *in the whitened coordinates of the current distribution* by clipping its
  eigenvalues, ``lam_i <- min(lam_i, -c)`` with ``c = 1e-8 max(|lam|, 1e-12)``; the count
  of clipped eigenvalues is recorded.  (MORE reference implementations do the same; a
  direction without negative curvature is then driven by the linear term and the KL
  bound alone.)
* When nlopt fails on the dual, a one-dimensional solver that always converges takes
  over (:func:`more.dual.solve_profile_dual`); ``dual_fallbacks`` counts those updates
  and ``last_update_info["dual_fallback"]`` marks them.
* A failed update (non-finite model, surrogate exception, infeasible dual, covariance
  not positive definite) keeps the old distribution; the reason is in
  ``last_update_info["reason"]``.  Non-finite numbers never reach ``mean``/``cov``.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from more._validate import (
    at_least_one,
    finite_array,
    in_unit_interval,
    integer,
    non_negative,
    positive,
    restart_limit,
    start_distribution,
)
from more.dual import solve_dual
from more.features import Quadratic
from more.pool import SamplePool
from more.preprocessing import Whitening
from more.surrogate import Surrogate

ENTROPY_SCHEDULES = ("thesis", "path", "path-boost")
"""``thesis``: relative bound and step boost; ``path``: CSA's evolution path; ``path-boost``:
the thesis's boosted bound plus only the growing half of the path term (module doc)."""


def default_samples(dim: int) -> int:
    """CMA-ES's population size ``4 + floor(3 ln d)`` (Hansen 2006)."""
    return 4 + int(3 * math.log(dim))


def gaussian_entropy(cov: np.ndarray) -> float:
    """``H(N(., cov)) = 1/2 log |2 pi e cov|``."""
    d = cov.shape[0]
    return 0.5 * (d * math.log(2.0 * math.pi * math.e) + float(np.linalg.slogdet(cov)[1]))


def gaussian_kl(mean1, cov1, mean0, cov0) -> float:
    """``KL(N(mean1, cov1) || N(mean0, cov0))``."""
    d = len(mean0)
    L0 = np.linalg.cholesky(cov0)
    A = np.linalg.solve(L0, cov1)
    A = np.linalg.solve(L0, A.T)  # L0^-1 cov1 L0^-T
    dm = np.linalg.solve(L0, np.asarray(mean0) - np.asarray(mean1))
    logdet = 2.0 * np.log(np.diag(L0)).sum() - np.linalg.slogdet(cov1)[1]
    return 0.5 * float(np.trace(A) + dm @ dm - d + logdet)


def kendall_tau(x: np.ndarray, y: np.ndarray) -> float:
    """Kendall's tau-b of two equal-length vectors (NaN when either is constant).

    ``sum_{i<j} sgn(x_i - x_j) sgn(y_i - y_j) / sqrt(n_x n_y)`` with ``n_x``, ``n_y`` the
    pairs not tied in ``x``, ``y``: scipy.stats.kendalltau's default, written for the
    batch sizes MORE ranks (O(n^2), some 50x faster than scipy there).
    """
    sx = np.sign(np.subtract.outer(x, x))
    sy = np.sign(np.subtract.outer(y, y))
    nx, ny = float(np.abs(sx).sum()), float(np.abs(sy).sum())
    if nx == 0.0 or ny == 0.0:
        return math.nan
    return float((sx * sy).sum() / math.sqrt(nx * ny))


def repair_quadratic(lam: np.ndarray) -> tuple[np.ndarray, int]:
    """Clip eigenvalues to ``<= -c`` with ``c = 1e-8 max(max|lam|, 1e-12)``."""
    c = 1e-8 * max(float(np.max(np.abs(lam))), 1e-12)
    clipped = lam > -c
    return np.where(clipped, -c, lam), int(clipped.sum())


class MORE:
    """MORE with a pluggable surrogate (maximises).

    Parameters: ``dim``, initial ``mean`` (zeros when None) and ``sigma`` (``cov =
    sigma^2 I``), ``seed`` of the one ``numpy.random.Generator``; ``surrogate``;
    ``samples`` per iteration; ``pool_size``; KL bound ``epsilon``; entropy ``gamma``
    (None together with ``entropy_loss`` None switches the entropy bound off);
    ``entropy_loss``: a fixed loss per update instead of ``gamma``'s; ``step_ref`` and
    ``max_boost``: the boost of the entropy loss (module docstring; ``step_ref`` None
    switches it off); ``min_std`` for ``H0`` (default ``1e-10 sigma``); ``warm_start``:
    samples drawn in the first iteration (default
    ``samples``); ``tol_std``: stop as converged when every standard deviation is below it
    (default ``1e-13 sigma``); ``tol_fun``: CMA-ES's TolFun on the returns (module
    docstring); ``max_restarts`` / ``restart_growth``: IPOP restarts on convergence (module
    docstring; ``max_restarts=0`` switches them off); ``max_failures``: stop after this
    many failed updates in a row; ``evaluate_mean``: the first candidate of every batch is
    the mean itself (the policy one would deploy), the others are drawn as usual;
    ``validity_gain`` / ``validity_target``: the ``path`` bound's model-validity term
    (module docstring; gain 0 switches it off, as in the thesis's MORE); ``mirrored``:
    the random candidates come in pairs ``mean +- L z`` (mirrored sampling, Brockhoff et
    al. 2010, "Mirrored sampling and sequential selection for evolution strategies",
    PPSN; one left unpaired when their number is odd), an option, not a default.
    """

    def __init__(
        self,
        dim: int,
        mean: np.ndarray | None = None,
        sigma: float = 1.0,
        seed: int | None = None,
        *,
        surrogate: Surrogate,
        samples: int | None = None,
        pool_size: int | None = None,
        epsilon: float = 0.5,
        gamma: float | None = 0.99,
        entropy_loss: float | None = None,
        step_ref: float | None = None,
        max_boost: float = 30.0,
        min_std: float | None = None,
        warm_start: int | None = None,
        tol_std: float | None = None,
        tol_fun: float = 1e-12,
        max_restarts: int | None = None,
        restart_growth: float = 2.0,
        max_failures: int = 30,
        evaluate_mean: bool = False,
        entropy_schedule: str = "thesis",
        path_c: float | None = None,
        path_damp: float | None = None,
        validity_gain: float = 0.0,
        validity_target: float = 0.9,
        mirrored: bool = False,
    ) -> None:
        self.dim, self._start_mean, self.sigma0 = start_distribution(dim, mean, sigma)
        self.rng = np.random.default_rng(seed)
        self.surrogate = surrogate
        self.samples = (
            default_samples(self.dim) if samples is None else integer(samples, "samples", 2)
        )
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
        self.gamma = None if gamma is None else in_unit_interval(gamma, "gamma")
        self.entropy_loss = None if entropy_loss is None else positive(entropy_loss, "entropy_loss")
        self.step_ref = None if step_ref is None else positive(step_ref, "step_ref")
        self.max_boost = at_least_one(max_boost, "max_boost")
        if self.gamma is not None and self.entropy_loss is not None:
            raise ValueError(
                "entropy_loss: the entropy bound is either gamma's or entropy_loss's; "
                f"got gamma={gamma!r} and entropy_loss={entropy_loss!r} (set one to None)"
            )
        if entropy_schedule not in ENTROPY_SCHEDULES:
            raise ValueError(
                f"entropy_schedule: expected one of {', '.join(ENTROPY_SCHEDULES)}, "
                f"got {entropy_schedule!r}"
            )
        self.entropy_schedule = entropy_schedule
        c = 4.0 / (self.dim + 7.0) if path_c is None else in_unit_interval(path_c, "path_c")
        self.path_c = c
        self.path_damp = 1.0 + c if path_damp is None else positive(path_damp, "path_damp")
        self.validity_gain = non_negative(validity_gain, "validity_gain")
        self.validity_target = in_unit_interval(validity_target, "validity_target")
        self.min_std = 1e-10 * self.sigma0 if min_std is None else positive(min_std, "min_std")
        self.warm_start = (
            self.samples if warm_start is None else integer(warm_start, "warm_start", 2)
        )
        self.tol_std = 1e-13 * self.sigma0 if tol_std is None else positive(tol_std, "tol_std")
        self.tol_fun = positive(tol_fun, "tol_fun")
        self.max_restarts = restart_limit(max_restarts)
        self.restart_growth = at_least_one(restart_growth, "restart_growth")
        self.max_failures = integer(max_failures, "max_failures")
        self.evaluate_mean = bool(evaluate_mean)
        self.mirrored = bool(mirrored)
        self.restarts = 0
        self.iteration = 0
        self.evaluations = 0
        self.dual_fallbacks = 0  # updates whose dual nlopt failed on (more.dual, fallback)
        self._begin_search()
        self.best_x: np.ndarray | None = None
        self.best_return = -math.inf
        self.last_update_info: dict[str, Any] = {}

    def _begin_search(self) -> None:
        """The state a search starts from: at construction and after every restart."""
        self._mean = self._start_mean.copy()
        self._cov = self.sigma0**2 * np.eye(self.dim)
        self._chol = self.sigma0 * np.eye(self.dim)
        self.path = np.zeros(self.dim)  # evolution path of whitened mean steps / sqrt(2 eps)
        self.mean_step: float | None = None  # EMA of |W (mu' - mu)|^2, see entropy_boost
        self.eta, self.omega = 1.0, 1.0
        self.failures = 0
        self.pool = SamplePool(self.dim, max(self.pool_size, self.warm_start))
        self._first_batch = True  # the next ask draws warm_start candidates
        self._last_returns: np.ndarray | None = None
        self.last_model: Quadratic | None = None  # also ranks the next batch (model_validity)
        self.model_validity: float | None = None  # EMA of Kendall's tau, see _track_validity
        self._best_history: deque[float] = deque(maxlen=self._history_length())

    @property
    def mean(self) -> np.ndarray:
        return self._mean.copy()

    @property
    def cov(self) -> np.ndarray:
        return self._cov.copy()

    @property
    def entropy_floor(self) -> float:
        """``H0 = d/2 log(2 pi e min_std^2)``."""
        return 0.5 * self.dim * math.log(2.0 * math.pi * math.e * self.min_std**2)

    @property
    def entropy_boost(self) -> float:
        """Factor on the allowed entropy loss: ``clip(step_ref / s, 1, max_boost)``.

        ``s`` is the root of an exponential average (weight 0.2) of the squared mean steps
        in the whitened coordinates of the distribution they started from; 1 while
        ``step_ref`` is None or before the first update.
        """
        if self.step_ref is None or self.mean_step is None:
            return 1.0
        s = math.sqrt(max(self.mean_step, 1e-300))
        return min(max(self.step_ref / s, 1.0), self.max_boost)

    def entropy_bound(self, cov: np.ndarray) -> float | None:
        """``beta = H(q) - boost * loss`` for an update from ``q = N(., cov)``, or None.

        ``loss`` is ``entropy_loss`` when set, else ``(1 - gamma) (H(q) - H0)`` (so that
        with ``boost = 1`` ``beta = gamma (H(q) - H0) + H0``); None without either.
        """
        if self.gamma is None and self.entropy_loss is None:
            return None
        h_q = gaussian_entropy(cov)
        if self.entropy_loss is not None:
            loss = self.entropy_loss
        else:
            loss = (1.0 - self.gamma) * (h_q - self.entropy_floor)
        if self.entropy_schedule == "path":
            return h_q - loss + self.path_correction - self.validity_correction
        if self.entropy_schedule == "path-boost":
            return h_q - self.entropy_boost * loss + max(self.path_correction, 0.0)
        return h_q - self.entropy_boost * loss

    @property
    def path_correction(self) -> float:
        """``d c / (2 damp) clip(|p|^2 - 1, -1, 1)``: the ``path`` schedule's change of beta."""
        rho = float(self.path @ self.path)
        return self.dim * self.path_c / (2.0 * self.path_damp) * min(max(rho - 1.0, -1.0), 1.0)

    @property
    def validity_correction(self) -> float:
        """``d gain max(0, target - tau_bar)``: the ``path`` bound's extra loss (module doc)."""
        if self.model_validity is None or self.validity_gain == 0.0:
            return 0.0
        return self.dim * self.validity_gain * max(0.0, self.validity_target - self.model_validity)

    def _track_validity(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Fold Kendall's tau of the last model's predictions on the new batch into its EMA.

        Out of sample: the batch was drawn after that model was fitted and is not yet in
        the pool.  The EMA's weight is ``path_c``, the path's cumulation constant.
        """
        if self.last_model is None or len(returns) < 3:
            return
        tau = kendall_tau(self.last_model(X), returns)
        if not np.isfinite(tau):
            return
        a = self.path_c
        v = self.model_validity
        self.model_validity = float(tau) if v is None else (1.0 - a) * v + a * float(tau)
        self.last_update_info["model_tau"] = float(tau)

    def ask(self) -> np.ndarray:
        """``samples`` candidates (``warm_start`` in the first iteration), (n, dim)."""
        n = self.warm_start if self._first_batch else self.samples
        Z = self.rng.standard_normal((n, self.dim))
        first = 1 if self.evaluate_mean else 0
        if self.evaluate_mean:
            Z[0] = 0.0  # the first candidate is the mean itself (class docstring)
        if self.mirrored:
            pairs = (n - first) // 2  # z and -z (class docstring: mirrored)
            Z[first + pairs : first + 2 * pairs] = -Z[first : first + pairs]
        return self._mean + Z @ self._chol.T

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Add the evaluated candidates to the pool and update the search distribution."""
        X = finite_array(X, "X", (None, self.dim))
        returns = finite_array(returns, "returns", (X.shape[0],))
        if X.shape[0] < 1:
            raise ValueError("X: expected at least one candidate, got 0 rows")
        self.pool.add(X, returns)
        self.evaluations += len(returns)
        i = int(np.argmax(returns))
        if returns[i] > self.best_return:
            self.best_return, self.best_x = float(returns[i]), X[i].copy()
        self.iteration += 1
        self._first_batch = False
        info: dict[str, Any] = {"iteration": self.iteration, "updated": False}
        self.last_update_info = info
        self._track_validity(X, returns)
        self._best_history.append(float(returns[i]))
        self._last_returns = returns
        self._fit_and_update(info)
        self._restart_if_converged(info)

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
        lam, n_clipped = repair_quadratic(lam)
        rho = V.T @ rz
        beta_z = None
        beta = self.entropy_bound(self._cov)
        if beta is not None:
            info["beta"] = beta
            beta_z = beta - wh.log_det_W_inv  # entropy in whitened coordinates
        sol = solve_dual(lam, rho, self.epsilon, beta_z, self.eta, self.omega)
        if not sol.feasible and beta is not None and beta > (h_q := gaussian_entropy(self._cov)):
            # a forced entropy growth the KL bound cannot pay for: no growth this time
            info.update(beta=h_q, beta_clipped=True)
            sol = solve_dual(lam, rho, self.epsilon, h_q - wh.log_det_W_inv, self.eta, self.omega)
        info.update(
            eta=sol.eta,
            omega=sol.omega,
            kl=sol.kl,
            clipped_eigenvalues=n_clipped,
            dual=sol.message,
            dual_evaluations=sol.evaluations,
            dual_fallback=sol.fallback,
        )
        self.dual_fallbacks += int(sol.fallback)
        if not sol.feasible:
            self._fail(info, f"dual infeasible: {sol.message}")
            return
        B = self._chol @ V
        mean = self._mean + B @ sol.mean
        cov = (B * sol.var) @ B.T
        cov = 0.5 * (cov + cov.T)
        try:
            chol = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            self._fail(info, "new covariance is not positive definite")
            return
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(chol))):
            self._fail(info, "new distribution is not finite")
            return
        step = np.linalg.solve(self._chol, mean - self._mean)  # whitened mean step
        s2 = float(step @ step)
        self.mean_step = s2 if self.mean_step is None else 0.8 * self.mean_step + 0.2 * s2
        c = self.path_c
        self.path = (1.0 - c) * self.path + math.sqrt(c * (2.0 - c) / (2.0 * self.epsilon)) * step
        self._mean, self._cov, self._chol = mean, cov, chol
        self.eta, self.omega = max(sol.eta, 1e-10), max(sol.omega, 1e-10)
        info.update(updated=True, reason="ok", entropy=sol.entropy + wh.log_det_W_inv)
        self.failures = 0

    def _history_length(self) -> int:
        """``10 + ceil(30 d / n)`` iterations: TolFun's window (Hansen 2016, B.3)."""
        return 10 + math.ceil(30 * self.dim / self.samples)

    def converged(self) -> str | None:
        """Why the search has converged (``tol_std`` or ``tol_fun``, module docstring), or None."""
        std = np.sqrt(np.diag(self._cov))
        if std.max() < self.tol_std:
            return f"every standard deviation below tol_std={self.tol_std:g}"
        history, returns = self._best_history, self._last_returns
        if returns is None or len(history) < history.maxlen:
            return None
        scale = max(1.0, abs(self.best_return))
        spread = max(max(history) - min(history), float(np.ptp(returns)))
        if spread < self.tol_fun * scale:
            return (
                f"returns of the last {len(history)} iterations within "
                f"tol_fun={self.tol_fun:g} x {scale:.3g}"
            )
        return None

    def _restart_if_converged(self, info: dict[str, Any]) -> None:
        """IPOP's restart (module docstring) once the search has converged."""
        if self.max_restarts is not None and self.restarts >= self.max_restarts:
            return
        if not np.all(np.isfinite(self._cov)) or (reason := self.converged()) is None:
            return
        self.restarts += 1
        info.update(restart=self.restarts, restart_reason=reason)
        self.samples = math.ceil(self.samples * self.restart_growth)
        self.pool_size = math.ceil(self.pool_size * self.restart_growth)
        self.warm_start = math.ceil(self.warm_start * self.restart_growth)
        self.surrogate.reset()
        self._begin_search()

    def stop(self) -> str | None:
        """``"converged"`` (restarts used up), ``"diverged"``, ``"failed"`` or None."""
        std = np.sqrt(np.diag(self._cov))
        if not (np.all(np.isfinite(self._mean)) and np.all(np.isfinite(std))):
            return "diverged: non-finite search distribution"
        if std.max() < self.tol_std:  # TolFun only triggers restarts (module docstring)
            return f"converged: every standard deviation below tol_std={self.tol_std:g}"
        if std.max() > 1e12 * self.sigma0:
            return "diverged: a standard deviation above 1e12 sigma"
        if self.failures >= self.max_failures:
            reason = self.last_update_info.get("reason")
            return f"failed: {self.failures} updates in a row failed ({reason})"
        return None
