"""MORE's joint update (thesis 2.4, eq. 2.2, corrected): one KL bound, an entropy bound.

    maximise E_pi[f]  subject to  KL(pi || q) <= epsilon,  H(pi) >= beta,

with ``beta`` from an entropy schedule (:mod:`more.updates.schedules`; default
:class:`~more.updates.schedules.PathSchedule`) and the dual solved for ``eta`` and
``omega`` (:mod:`more.updates.dual`, thesis appendix A.1), warm-started from the last
accepted update's multipliers.  Where ``beta > H(q)`` and the dual finds no update within
the KL bound, the update is solved again with ``beta = H(q)``
(``info["beta_clipped"]``).

Repair of the surrogate: the quadratic term is projected onto the negative definite
matrices *in the whitened coordinates of the current distribution* by clipping its
eigenvalues, ``lam_i <- min(lam_i, -c)`` with ``c = 1e-8 max(|lam|, 1e-12)``; the count
of clipped eigenvalues is recorded.  (MORE reference implementations do the same; a
direction without negative curvature is then driven by the linear term and the KL
bound alone.)  When nlopt fails on the dual, a one-dimensional solver that always
converges takes over (:func:`more.updates.dual.solve_profile_dual`; ``info["dual_fallback"]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from more.gaussian import gaussian_entropy
from more.updates import Proposal, UpdateFailed
from more.updates.dual import solve_dual
from more.updates.schedules import EntropySchedule, PathSchedule
from more.whitening import Whitening


def repair_quadratic(lam: np.ndarray) -> tuple[np.ndarray, int]:
    """Clip eigenvalues to ``<= -c`` with ``c = 1e-8 max(max|lam|, 1e-12)``."""
    c = 1e-8 * max(float(np.max(np.abs(lam))), 1e-12)
    clipped = lam > -c
    return np.where(clipped, -c, lam), int(clipped.sum())


class JointUpdate:
    """MORE's update (module doc) with the entropy bound of ``schedule`` (default a fresh
    :class:`~more.updates.schedules.PathSchedule`)."""

    name = "joint"

    def __init__(self, schedule: EntropySchedule | None = None) -> None:
        self.schedule: EntropySchedule = PathSchedule() if schedule is None else schedule
        self.eta, self.omega = 1.0, 1.0

    def reset(self, dim: int, sigma: float) -> None:
        """The schedule starts again; the dual's warm start is back at ``eta = omega = 1``."""
        self.schedule.reset(dim, sigma)
        self.eta, self.omega = 1.0, 1.0

    def propose(self, lam: np.ndarray, rho: np.ndarray, V: np.ndarray, wh: Whitening,
                cov: np.ndarray, epsilon: float, info: dict[str, Any]) -> Proposal:
        """The joint KL/entropy step (thesis 2.4, eq. 2.2; module doc) on the repaired model."""
        lam, n_clipped = repair_quadratic(lam)
        h_q = gaussian_entropy(cov)
        beta = self.schedule.bound(h_q)
        info["beta"] = beta
        beta_z = beta - wh.log_det_W_inv  # entropy in whitened coordinates
        sol = solve_dual(lam, rho, epsilon, beta_z, self.eta, self.omega)
        if not sol.feasible and beta > h_q:
            # a forced entropy growth the KL bound cannot pay for: no growth this time
            info.update(beta=h_q, beta_clipped=True)
            sol = solve_dual(lam, rho, epsilon, h_q - wh.log_det_W_inv, self.eta, self.omega)
        info.update(
            eta=sol.eta,
            omega=sol.omega,
            kl=sol.kl,
            clipped_eigenvalues=n_clipped,
            dual=sol.message,
            dual_evaluations=sol.evaluations,
            dual_fallback=sol.fallback,
        )
        if not sol.feasible:
            raise UpdateFailed(f"dual infeasible: {sol.message}")
        return Proposal(sol.mean, sol.var, (sol, wh, epsilon))

    def accepted(self, proposal: Proposal, step: np.ndarray, info: dict[str, Any]) -> None:
        """The schedule observes the whitened step; the multipliers warm-start the next dual."""
        sol, wh, epsilon = proposal.state
        self.schedule.observe(step, epsilon)
        self.eta, self.omega = max(sol.eta, 1e-10), max(sol.omega, 1e-10)
        info["entropy"] = sol.entropy + wh.log_det_W_inv
