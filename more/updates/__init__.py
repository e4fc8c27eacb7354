"""MORE's update rules, peers behind one protocol (:class:`Update`).

The core (:class:`more.core.MORE`) fits the model, writes it in the whitened eigenbasis of
the current distribution ``q = N(mu, C C^T)`` (``z = C^-1 (x - mu)``, ``C^-1 R C^-T = V
diag(lam) V^T``, ``rho = V^T C^T (r + 2 R mu)``) and hands ``lam``, ``rho`` to its update
rule; the rule proposes the new distribution ``N(V m, V diag(s) V^T)`` in those
coordinates (:class:`Proposal`) or refuses (:class:`UpdateFailed`, one line of reason);
the core takes a finite, positive definite proposal and tells the rule
(:meth:`Update.accepted`).  Two rules:

* :class:`~more.updates.joint.JointUpdate`: MORE's joint update (thesis 2.4, eq. 2.2;
  one KL bound on mean and covariance together, an entropy bound from a schedule,
  :mod:`more.updates.schedules`; the dual :mod:`more.updates.dual`);
* :class:`~more.updates.split.SplitUpdate`: CAS-MORE's (Hüttenrauch and Neumann 2024):
  mean and covariance under bounds of their own, the step size by an evolution path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:  # annotations only
    from more.whitening import Whitening


class UpdateFailed(Exception):
    """An update rule found no new distribution; the message is the reason recorded."""


@dataclass
class Proposal:
    """A new distribution ``N(V mean, V diag(var) V^T)`` in the whitened eigenbasis ``V``;
    ``state``: what the rule needs back when the proposal is taken."""

    mean: np.ndarray
    var: np.ndarray
    state: Any = None


class Update(Protocol):
    """What :class:`more.core.MORE` asks of an update rule (module doc)."""

    def reset(self, dim: int, sigma: float) -> None:
        """A search starts from ``N(mean, sigma^2 I)`` (construction and every restart)."""

    def propose(self, lam: np.ndarray, rho: np.ndarray, V: np.ndarray, wh: Whitening,
                cov: np.ndarray, epsilon: float, info: dict[str, Any]) -> Proposal:
        """The new distribution for the model ``z^T diag(lam) z + rho^T z`` (eigenbasis ``V``
        of the whitened quadratic) from ``q`` (whitening ``wh``, covariance ``cov``) under the
        KL bound ``epsilon``; writes its record into ``info``; raises :class:`UpdateFailed`
        where there is none."""

    def accepted(self, proposal: Proposal, step: np.ndarray, info: dict[str, Any]) -> None:
        """The core took ``proposal``; ``step``: the whitened mean step ``C^-1 (mu' - mu)``."""
