"""A KL bound that adapts as a trust region's radius does: by realised / predicted improvement.

MORE's KL bound ``epsilon`` plays the part of a trust region's radius: in the whitened
coordinates of the search distribution a mean step ``m`` alone costs ``KL = |m|^2 / 2``,
so the radius of the mean's step is ``sqrt(2 epsilon)``. A trust-region method (Conn,
Gould and Toint 2000, *Trust-Region Methods*, Algorithm 6.1.1; BOBYQA's radius rule,
Powell 2009) judges each step by the ratio

    ratio = (realised improvement) / (improvement the model predicted)

and grows the radius after a very successful step that was limited by it, shrinks it
after a poor one, keeps it otherwise. :class:`RatioBound` does that for any update rule
behind the :class:`~more.updates.Update` protocol (the joint update and CAS-MORE's split
update alike), between ``epsilon_min`` and ``epsilon_max``:

- *predicted*: the model's improvement at the new mean over the old one, ``f(mu') - f(mu)``
  (in whitened eigen coordinates ``sum(lam m^2) + rho . m``, ``m`` the new mean), turned
  into units of the returns by the slope of the pool's returns on the model's values
  (least squares; the model is fitted to transformed rewards, and the transform is
  monotone but not always affine: this is its first-order scale). A slope that is not
  positive (the model ranks the pool backwards) makes the step poor.
- *realised*: the return of the new mean, which the next batch evaluates as its first
  candidate (``evaluate_mean``), less the return of the old one.

The constants are CGT's recommended ones (their section 6.1, eqs. 6.1.3-6.1.4): a step is
very successful at ``ratio >= 0.75`` (``eta_2``), unsuccessful below ``0.25`` (``eta_1``);
the radius doubles or halves, so the KL bound, which grows with the radius squared, is
multiplied by 4 or by 1/4. Growth needs the bound to have limited the step: the update's
KL reached at least 0.9 of the bound (a step inside the region, the model's own optimum,
gains nothing from a larger one; CGT's condition ``||s|| = Delta``). On an exact quadratic
model every ratio is 1, so the bound grows until the step is the model's optimum (the
Newton step in whitened coordinates).

A sampled model on noisy returns needs one more condition, since a single ratio is then
mostly noise: growth needs the realised gain to be significant, at least ``2 sqrt(2)``
times the standard deviation of the pool's returns about the model (the noise of a
difference of two returns, at two sigma). On returns that nothing predicts the ratio's
sign is a coin toss: shrinking stays possible at every step and growing almost never is,
so the bound falls to ``epsilon_min``.

Decided here where the thesis is silent: the bound starts at the core's ``epsilon`` and at
every restart starts there again; the first update of a search has no ratio; a predicted
gain below ``1e-9 max(1, |return|)`` (near an optimum, where the ratio is rounding) is not
judged.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from more.updates import Proposal, Update

if TYPE_CHECKING:  # annotations only
    from more.preprocessing import Whitening

VERY_SUCCESSFUL = 0.75  # eta_2 of Conn, Gould and Toint (2000), eq. 6.1.3
UNSUCCESSFUL = 0.25  # eta_1
GROWTH = 4.0  # the radius doubles: the KL bound (radius^2 / 2) is multiplied by 4
SHRINK = 0.25  # the radius halves
ACTIVE = 0.9  # the step was limited by the bound: its KL at least this fraction of it
SIGNIFICANT = 2.0 * math.sqrt(2.0)  # growth needs a gain of 2 sigma of a difference of two
# returns, sigma: what the model leaves unexplained in the pool
RESOLUTION = 1e-9  # a predicted gain below this times max(1, |return|) is rounding, not judged


class RatioBound:
    """An update rule whose KL bound adapts by the ratio of realised to predicted
    improvement of the mean (module doc); ``inner`` proposes under the current bound.

    Args:
        inner: the update rule that proposes (:class:`~more.updates.joint.JointUpdate`,
            :class:`~more.updates.split.SplitUpdate`).
        epsilon_min, epsilon_max: the limits of the bound.
    """

    measures_steps = True  # the core hands it the returns it needs (more.core.MORE)

    def __init__(self, inner: Update, epsilon_min: float = 0.01,
                 epsilon_max: float = 10.0) -> None:
        if not 0 < epsilon_min <= epsilon_max:
            raise ValueError(f"epsilon_min, epsilon_max: expected 0 < epsilon_min <= "
                             f"epsilon_max, got {epsilon_min!r}, {epsilon_max!r}")
        self.inner = inner
        self.name = f"{inner.name}, ratio bound"
        self.epsilon_min, self.epsilon_max = float(epsilon_min), float(epsilon_max)
        self.bound: float | None = None
        # (predicted gain, the old mean's return, limited by the bound, the returns' noise)
        self._pending: tuple[float, float, bool, float] | None = None
        self._model: tuple[np.ndarray, np.ndarray, float, float] | None = None

    def reset(self, dim: int, sigma: float) -> None:
        """A search starts: the bound goes back to the core's epsilon at the next update."""
        self.inner.reset(dim, sigma)
        self.bound, self._pending, self._model = None, None, None

    def _judge(self, info: dict[str, Any]) -> None:
        """Move the bound by the ratio of the step taken last (module doc)."""
        mean_return = info.get("mean_return")
        if self._pending is None or mean_return is None or self.bound is None:
            return
        predicted, old_return, active, noise = self._pending
        self._pending = None
        if predicted == 0.0:
            return  # the model predicted no gain of the mean: nothing to judge by
        realised = float(mean_return) - old_return
        ratio = realised / predicted if predicted > 0 else -math.inf
        info["step_ratio"] = ratio
        if ratio < UNSUCCESSFUL:
            self.bound = max(self.epsilon_min, self.bound * SHRINK)
        elif ratio >= VERY_SUCCESSFUL and active and realised > SIGNIFICANT * noise:
            self.bound = min(self.epsilon_max, self.bound * GROWTH)

    def propose(self, lam: np.ndarray, rho: np.ndarray, V: np.ndarray, wh: Whitening,
                cov: np.ndarray, epsilon: float, info: dict[str, Any]) -> Proposal:
        """The inner rule's proposal under the adapted bound (``epsilon``: where it starts)."""
        if self.bound is None:
            self.bound = min(max(float(epsilon), self.epsilon_min), self.epsilon_max)
        self._judge(info)
        info["kl_bound"] = self.bound
        scale, noise = info.get("return_scale", (math.nan, math.nan))
        self._model = (lam, rho, float(scale), float(noise))
        return self.inner.propose(lam, rho, V, wh, cov, self.bound, info)

    def accepted(self, proposal: Proposal, step: np.ndarray, info: dict[str, Any]) -> None:
        """The step is taken: remember what the model predicted of it (module doc)."""
        self.inner.accepted(proposal, step, info)
        mean_return = info.get("mean_return")
        if self._model is None or mean_return is None:
            return
        lam, rho, scale, noise = self._model
        m = proposal.mean
        gain = float(np.dot(lam, m * m) + np.dot(rho, m))  # f(mu') - f(mu), model units
        if not (np.isfinite(scale) and scale > 0):
            predicted = -math.inf  # the model ranks the pool backwards: the step is poor
        else:
            predicted = gain * scale
            if not predicted > RESOLUTION * max(1.0, abs(float(mean_return))):
                predicted = 0.0  # no gain above the returns' resolution: not judged
        active = float(info.get("kl", 0.0)) >= ACTIVE * (self.bound or 0.0)
        self._pending = (predicted, float(mean_return), active,
                         noise if np.isfinite(noise) else 0.0)


def return_scale(model_values: np.ndarray, returns: np.ndarray) -> tuple[float, float]:
    """``(slope, noise)``: the least-squares slope of ``returns`` on ``model_values`` (the
    pool's), the model's unit in units of the returns, and the standard deviation of the
    returns about that line, what the model does not explain (NaN, NaN where the model's
    values do not vary)."""
    dv = model_values - model_values.mean()
    var = float(dv @ dv)
    if var <= 0 or not np.isfinite(var):
        return math.nan, math.nan
    dy = returns - returns.mean()
    slope = float(dv @ dy) / var
    return slope, float(np.sqrt(np.mean((dy - slope * dv) ** 2)))
